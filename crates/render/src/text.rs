//! Text textures (feature `text`): a title drawn with a real TrueType font into a [`Texture`],
//! so a book's spine or cover can carry it. The font shipped is DejaVu Sans 2.37 (Bitstream Vera
//! licence; `fonts/LICENSE` and `fonts/SOURCE.md` in the crate).

use ab_glyph::{Font as _, FontArc, PxScale, ScaleFont as _, point};

use crate::RenderError;
use crate::scene::{Rgb, Texture};

static DEJAVU_SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// A TrueType/OpenType font for [`Texture::text_with_font`]; cheap to clone.
#[derive(Clone)]
pub struct Font(FontArc);

impl std::fmt::Debug for Font {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Font").field("glyphs", &self.0.glyph_count()).finish()
    }
}

impl Font {
    /// DejaVu Sans, shipped inside the crate.
    pub fn dejavu_sans() -> Result<Self, RenderError> {
        ab_glyph::FontRef::try_from_slice(DEJAVU_SANS)
            .map(|f| Self(FontArc::new(f)))
            .map_err(|e| RenderError::BadFont(e.to_string()))
    }

    /// A font from the bytes of a `.ttf` or `.otf` file.
    pub fn from_ttf(bytes: Vec<u8>) -> Result<Self, RenderError> {
        FontArc::try_from_vec(bytes).map(Self).map_err(|e| RenderError::BadFont(e.to_string()))
    }
}

/// Which way the text runs across the texture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TextDirection {
    /// Left to right, upright.
    Horizontal,
    /// Top to bottom, the letters' tops towards `u = 1`: an English book spine (standing book, spine
    /// face tagged [`CuboidFace::NegY`](crate::CuboidFace::NegY) of the shelf scene's books).
    TopToBottom,
}

/// How a title is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextStyle {
    /// Font size (the font's ascent-to-descent height), texels; shrunk to fit when the title is too long.
    pub font_px: f32,
    /// The letters' colour.
    pub ink: Rgb,
    /// The background colour.
    pub paper: Rgb,
    /// Which way the text runs.
    pub direction: TextDirection,
    /// Space kept free at each end of the line and above and below it, texels.
    pub margin_px: u32,
}

impl TextStyle {
    /// Ink on paper at a size, horizontal, a 2-texel margin.
    pub fn new(font_px: f32, ink: Rgb, paper: Rgb) -> Self {
        Self { font_px, ink, paper, direction: TextDirection::Horizontal, margin_px: 2 }
    }

    /// This style, running the other way.
    pub fn with_direction(mut self, direction: TextDirection) -> Self {
        self.direction = direction;
        self
    }
}

impl Texture {
    /// A `width × height` texture with `title` centred on one line in DejaVu Sans (anti-aliased:
    /// edge texels blend ink into paper). A title longer than the line is drawn smaller to fit.
    pub fn text(title: &str, style: &TextStyle, width: u32, height: u32) -> Result<Self, RenderError> {
        Self::text_with_font(&Font::dejavu_sans()?, title, style, width, height)
    }

    /// As [`Texture::text`], in another font.
    pub fn text_with_font(
        font: &Font,
        title: &str,
        style: &TextStyle,
        width: u32,
        height: u32,
    ) -> Result<Self, RenderError> {
        if !(style.font_px.is_finite() && style.font_px > 0.0) {
            return Err(RenderError::BadShape {
                shape: "text",
                field: "font_px",
                requirement: "finite and positive",
                value: f64::from(style.font_px),
            });
        }
        if width == 0 || height == 0 {
            return Err(RenderError::BadTexture {
                width,
                height,
                expected: 3 * width as usize * height as usize,
                got: 0,
            });
        }
        // Lay the line out on an upright canvas: the texture itself, or it turned a quarter.
        let (cw, ch) = match style.direction {
            TextDirection::Horizontal => (width, height),
            TextDirection::TopToBottom => (height, width),
        };
        let coverage = lay_out(&font.0, title, style, cw, ch);
        let blend = |c: f32| -> Rgb {
            let mix = |p: u8, i: u8| (f32::from(p) + (f32::from(i) - f32::from(p)) * c + 0.5) as u8;
            [mix(style.paper[0], style.ink[0]), mix(style.paper[1], style.ink[1]), mix(style.paper[2], style.ink[2])]
        };
        let mut rgb = Vec::with_capacity(3 * width as usize * height as usize);
        for ty in 0..height {
            for tx in 0..width {
                // Canvas (x, y) lands at texture (ch − 1 − y, x) when turned clockwise: the line
                // starts at the top, the letters' tops face +u.
                let (x, y) = match style.direction {
                    TextDirection::Horizontal => (tx, ty),
                    TextDirection::TopToBottom => (ty, ch - 1 - tx),
                };
                rgb.extend(blend(coverage[(y * cw + x) as usize]));
            }
        }
        Texture::new(width, height, rgb)
    }
}

/// Ink coverage (0..1) of the title centred on a `cw × ch` canvas, row by row.
fn lay_out(font: &FontArc, title: &str, style: &TextStyle, cw: u32, ch: u32) -> Vec<f32> {
    let mut coverage = vec![0.0f32; cw as usize * ch as usize];
    let margin = style.margin_px as f32;
    let (room_w, room_h) = ((cw as f32 - 2.0 * margin).max(1.0), (ch as f32 - 2.0 * margin).max(1.0));
    let line_width = |px: f32| {
        let scaled = font.as_scaled(PxScale::from(px));
        let mut w = 0.0;
        let mut previous = None;
        for c in title.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = previous {
                w += scaled.kern(p, id);
            }
            w += scaled.h_advance(id);
            previous = Some(id);
        }
        w
    };
    // The size that fits: as asked, no taller than the room, no wider than the line.
    let mut px = style.font_px.min(room_h);
    let w = line_width(px);
    if w > room_w {
        px *= room_w / w;
    }
    let scaled = font.as_scaled(PxScale::from(px));
    let w = line_width(px);
    let mut x = (cw as f32 - w) / 2.0;
    let baseline = (ch as f32 - (scaled.ascent() - scaled.descent())) / 2.0 + scaled.ascent();
    let mut previous = None;
    for c in title.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = previous {
            x += scaled.kern(p, id);
        }
        let glyph = id.with_scale_and_position(PxScale::from(px), point(x, baseline));
        x += scaled.h_advance(id);
        previous = Some(id);
        if let Some(outline) = font.outline_glyph(glyph) {
            let bounds = outline.px_bounds();
            outline.draw(|gx, gy, c| {
                let (px_x, px_y) = (bounds.min.x as i64 + i64::from(gx), bounds.min.y as i64 + i64::from(gy));
                if px_x >= 0 && px_y >= 0 && px_x < i64::from(cw) && px_y < i64::from(ch) {
                    let cell = &mut coverage[(px_y as u32 * cw + px_x as u32) as usize];
                    *cell = (*cell + c).min(1.0);
                }
            });
        }
    }
    coverage
}
