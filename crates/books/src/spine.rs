//! Book spines as a wrist camera sees them: the spine's print (title and first author down the
//! spine, in one of several real typefaces), a book standing among neighbours on a shelf, and
//! the camera's picture of it, cut to the spine and turned so its text reads left to right.

use std::path::{Path, PathBuf};

use ferrobot_render::{
    Camera, CuboidFace, Font, Intrinsics, Material, Mesh, Renderer, Rgb, Scene, Surface, TextDirection, TextStyle,
    Texture,
};
use nalgebra::{Isometry3, Point3, Vector3};
use rand::Rng;

use crate::{Book, BooksError, Result};

/// Texels of a spine's print per metre of spine: fine enough that a camera a few tens of
/// centimetres away, not the texture, limits what can be read.
pub const PRINT_TEXELS_PER_M: f64 = 3000.0;

/// The typefaces spines are set in: (name, file name, the folders under
/// `/usr/share/fonts/truetype` that Debian's packages put it in).
pub const FACES: [(&str, &str, &[&str]); 7] = [
    ("DejaVu Sans", "DejaVuSans.ttf", &["dejavu"]),
    ("DejaVu Sans Bold", "DejaVuSans-Bold.ttf", &["dejavu"]),
    ("DejaVu Serif", "DejaVuSerif.ttf", &["dejavu"]),
    ("DejaVu Serif Bold", "DejaVuSerif-Bold.ttf", &["dejavu"]),
    ("DejaVu Sans Mono", "DejaVuSansMono.ttf", &["dejavu"]),
    ("Liberation Serif", "LiberationSerif-Regular.ttf", &["liberation2", "liberation"]),
    ("Liberation Sans", "LiberationSans-Regular.ttf", &["liberation2", "liberation"]),
];

/// The folder searched first for the [`FACES`]' files (then Debian's font folders).
pub const FONTS_DIR_VAR: &str = "FERROBOT_FONTS_DIR";

/// A loaded typeface.
#[derive(Clone, Debug)]
pub struct Face {
    /// Its name ("DejaVu Serif").
    pub name: &'static str,
    /// The font.
    pub font: Font,
}

/// The [`FACES`] found on this machine, and the names of those that are not. When none is
/// found, DejaVu Sans from `ferrobot-render` stands in, so there is always one face.
pub fn load_faces() -> (Vec<Face>, Vec<&'static str>) {
    let own: Option<PathBuf> = std::env::var_os(FONTS_DIR_VAR).map(PathBuf::from);
    let system = Path::new("/usr/share/fonts/truetype");
    let (mut faces, mut missing) = (Vec::new(), Vec::new());
    for (name, file, subdirs) in FACES {
        let folders: Vec<PathBuf> = own.iter().cloned().chain(subdirs.iter().map(|d| system.join(d))).collect();
        let font = folders
            .iter()
            .find_map(|dir| std::fs::read(dir.join(file)).ok())
            .and_then(|bytes| Font::from_ttf(bytes).ok());
        match font {
            Some(font) => faces.push(Face { name, font }),
            None => missing.push(name),
        }
    }
    if faces.is_empty() {
        if let Ok(font) = Font::dejavu_sans() {
            faces.push(Face { name: "DejaVu Sans", font });
            missing.retain(|n| *n != "DejaVu Sans");
        }
    }
    (faces, missing)
}

impl Book {
    /// The author as a spine prints it: the first credited author, without "et al."
    /// ("Sebastian Thrun" of "Sebastian Thrun, Wolfram Burgard and Dieter Fox").
    pub fn spine_author(&self) -> String {
        let first = self.author.split([',', ';']).next().unwrap_or(&self.author);
        let first = first.split(" and ").next().unwrap_or(first).trim();
        let first = first.strip_suffix("et al.").or_else(|| first.strip_suffix("et al")).unwrap_or(first);
        first.trim().to_string()
    }

    /// The spine's one line of print: main title, then the first author.
    pub fn spine_text(&self) -> String {
        format!("{} {}", self.main_title(), self.spine_author())
    }
}

/// A book's outside, metres: thickness (the spine's width), height, depth (front to back).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BookSize {
    /// The spine's width.
    pub thickness: f64,
    /// The spine's length, standing.
    pub height: f64,
    /// Spine to fore-edge.
    pub depth: f64,
}

/// How one spine is printed: the face (an index into the loaded faces), the cover and ink
/// colours, and the book's size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpineLook {
    /// Index into the faces the look was drawn for.
    pub face: usize,
    /// The spine's colour.
    pub cover: Rgb,
    /// The print's colour.
    pub ink: Rgb,
    /// The book's size.
    pub size: BookSize,
}

/// A book size like a shelf's: 2–5 cm thick, 18–28 cm tall, 14–22 cm deep.
pub fn random_size(rng: &mut impl Rng) -> BookSize {
    BookSize {
        thickness: rng.random_range(0.02..0.05),
        height: rng.random_range(0.18..0.28),
        depth: rng.random_range(0.14..0.22),
    }
}

/// A random look among `faces` faces: a cover colour and an ink that stands out from it
/// (light on a dark cover, dark on a light one, as publishers print them).
pub fn random_look(rng: &mut impl Rng, faces: usize) -> SpineLook {
    let cover: Rgb = [rng.random_range(20..236), rng.random_range(20..236), rng.random_range(20..236)];
    let ink: Rgb = if luma(cover) > 140.0 {
        [rng.random_range(0..50), rng.random_range(0..50), rng.random_range(0..50)]
    } else {
        [rng.random_range(215..=255), rng.random_range(205..=255), rng.random_range(180..=255)]
    };
    SpineLook { face: rng.random_range(0..faces.max(1)), cover, ink, size: random_size(rng) }
}

fn luma(c: Rgb) -> f64 {
    0.299 * f64::from(c[0]) + 0.587 * f64::from(c[1]) + 0.114 * f64::from(c[2])
}

/// The spine's print as a texture for the −Y face of a standing book (`u` across the spine,
/// `v` down it): the main title down the upper 68 % of the spine, the first author below it
/// at 0.7 times the title's size, letters' tops towards `u = 1` (an English spine).
pub fn spine_texture(book: &Book, look: &SpineLook, faces: &[Face]) -> Result<Texture> {
    let face = faces
        .get(look.face)
        .ok_or_else(|| BooksError::Invalid(format!("spine look names face {} of {} loaded", look.face, faces.len())))?;
    let width = ((look.size.thickness * PRINT_TEXELS_PER_M).round() as u32).max(8);
    let height = ((look.size.height * PRINT_TEXELS_PER_M).round() as u32).max(16);
    let title_rows = (f64::from(height) * 0.68).round() as u32;
    let author_rows = height - title_rows;
    let title_px = width as f32 * 0.6;
    let render = |text: &str, px: f32, rows: u32| -> Result<Texture> {
        let mut style = TextStyle::new(px, look.ink, look.cover).with_direction(TextDirection::TopToBottom);
        style.margin_px = (rows / 20).max(2);
        Texture::text_with_font(&face.font, text, &style, width, rows).map_err(render_error)
    };
    let title = render(book.main_title(), title_px, title_rows)?;
    let author = render(&book.spine_author(), title_px * 0.7, author_rows)?;
    let mut rgb = Vec::with_capacity(3 * width as usize * height as usize);
    rgb.extend_from_slice(title.rgb());
    rgb.extend_from_slice(author.rgb());
    Texture::new(width, height, rgb).map_err(render_error)
}

fn render_error(e: ferrobot_render::RenderError) -> BooksError {
    BooksError::Invalid(format!("rendering a spine: {e}"))
}

/// The wrist camera that photographs spines, and how it is held: a pinhole camera of
/// `width × height` pixels and `hfov_deg`, `distance_m` from the spine's centre, turned up to
/// `angle_deg` off square in yaw and pitch, with Gaussian sensor noise of `noise` grey levels.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct WristCamera {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Horizontal field of view, degrees.
    pub hfov_deg: f64,
    /// Nearest and farthest distance to the spine, metres.
    pub distance_m: (f64, f64),
    /// The largest yaw and pitch off square to the spine, degrees.
    pub angle_deg: f64,
    /// Standard deviation of the sensor noise, grey levels (0..255).
    pub noise: f64,
}

impl Default for WristCamera {
    /// 640 × 480, 70° across, 25–40 cm away, up to 12° off square, noise 2 grey levels.
    fn default() -> Self {
        Self { width: 640, height: 480, hfov_deg: 70.0, distance_m: (0.25, 0.40), angle_deg: 12.0, noise: 2.0 }
    }
}

impl WristCamera {
    /// Checks the settings, naming the one that is wrong.
    pub fn check(&self) -> Result<()> {
        if !(16..=4096).contains(&self.width) || !(16..=4096).contains(&self.height) {
            return Err(BooksError::Invalid(format!(
                "camera pixels {}x{}: each side must be 16..=4096",
                self.width, self.height
            )));
        }
        if !(self.hfov_deg > 1.0 && self.hfov_deg < 170.0) {
            return Err(BooksError::Invalid(format!("camera hfov {}°: must be in (1, 170)", self.hfov_deg)));
        }
        let (near, far) = self.distance_m;
        if !(near.is_finite() && far.is_finite() && near >= 0.05 && near <= far && far <= 5.0) {
            return Err(BooksError::Invalid(format!("camera distance {near}-{far} m: need 0.05 <= near <= far <= 5")));
        }
        if !(0.0..=45.0).contains(&self.angle_deg) {
            return Err(BooksError::Invalid(format!("camera angle {}°: must be 0..=45", self.angle_deg)));
        }
        if !(0.0..=64.0).contains(&self.noise) {
            return Err(BooksError::Invalid(format!("camera noise {}: must be 0..=64 grey levels", self.noise)));
        }
        Ok(())
    }
}

/// A grey picture, row by row from the top-left pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Crop {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `width · height` grey levels.
    pub grey: Vec<u8>,
}

impl Crop {
    /// The picture as a binary PGM (P5), which Tesseract's Leptonica reads.
    pub fn to_pgm(&self) -> Vec<u8> {
        let mut out = format!("P5\n{} {}\n255\n", self.width, self.height).into_bytes();
        out.extend_from_slice(&self.grey);
        out
    }

    /// Grey level at column `x`, row `y`.
    pub fn at(&self, x: u32, y: u32) -> u8 {
        self.grey[(y * self.width + x) as usize]
    }
}

/// Object id of the photographed book in the scene; its neighbours count up from 2.
const TARGET: u32 = 1;

/// The wrist camera's picture of `book` standing on a shelf among six plain neighbours (three
/// each side, random sizes and colours), the camera `camera.distance_m` away and turned as
/// drawn from `rng`: rendered at twice the resolution and averaged 2 × 2 (the lens's blur),
/// cut to the spine (the rows and columns at least 60 % spine, one pixel in), turned a quarter
/// counter-clockwise so the text reads left to right, with sensor noise. `None` when the
/// spine covers too few pixels to cut.
pub fn photograph(
    book: &Book,
    look: &SpineLook,
    faces: &[Face],
    camera: &WristCamera,
    rng: &mut impl Rng,
) -> Result<Option<Crop>> {
    camera.check()?;
    let mut scene = Scene::new();
    scene.background = [30, 28, 26];
    let spine = scene.add_texture(spine_texture(book, look, faces)?);
    let place = |scene: &mut Scene, size: BookSize, x: f64, material: Material, id: u32| -> Result<()> {
        let mesh = scene
            .add_mesh(Mesh::cuboid([size.thickness / 2.0, size.depth / 2.0, size.height / 2.0]).map_err(render_error)?);
        let pose = Isometry3::translation(x, size.depth / 2.0, size.height / 2.0);
        scene.add_item(mesh, pose, material, id).map(|_| ()).map_err(render_error)
    };
    let pages: Rgb = [232, 226, 208];
    let book_material = |spine: Surface, cover: Rgb| {
        Material::colour(pages)
            .with_face(CuboidFace::NegY.tag(), spine)
            .with_face(CuboidFace::PosX.tag(), Surface::Colour(cover))
            .with_face(CuboidFace::NegX.tag(), Surface::Colour(cover))
    };
    let size = look.size;
    place(&mut scene, size, 0.0, book_material(Surface::Texture(spine), look.cover), TARGET)?;
    // Neighbours alternate right and left, each 2 mm from the last on its side.
    let (mut right, mut left) = (size.thickness / 2.0, -size.thickness / 2.0);
    for k in 0..6u32 {
        let other = random_look(rng, 1);
        let gap = 0.002;
        let x = if k % 2 == 0 {
            let x = right + gap + other.size.thickness / 2.0;
            right += gap + other.size.thickness;
            x
        } else {
            let x = left - gap - other.size.thickness / 2.0;
            left -= gap + other.size.thickness;
            x
        };
        place(&mut scene, other.size, x, book_material(Surface::Colour(other.cover), other.cover), TARGET + 1 + k)?;
    }
    // The shelf board under them and the bookcase's back behind.
    let board = scene.add_mesh(Mesh::cuboid([0.6, 0.15, 0.01]).map_err(render_error)?);
    scene
        .add_item(board, Isometry3::translation(0.0, 0.13, -0.01), Material::colour([140, 100, 60]), 50)
        .map_err(render_error)?;
    let back = scene.add_mesh(Mesh::cuboid([0.6, 0.005, 0.3]).map_err(render_error)?);
    scene
        .add_item(back, Isometry3::translation(0.0, 0.285, 0.3), Material::colour([100, 70, 45]), 51)
        .map_err(render_error)?;

    // The camera, square to the spine's centre and turned off square by a yaw and a pitch.
    let (near, far) = camera.distance_m;
    let distance = if far > near { rng.random_range(near..=far) } else { near };
    let max = camera.angle_deg.to_radians();
    let (yaw, pitch) =
        if max > 0.0 { (rng.random_range(-max..=max), rng.random_range(-max..=max)) } else { (0.0, 0.0) };
    let target = Point3::new(0.0, 0.0, size.height / 2.0);
    let towards_camera = Vector3::new(yaw.sin() * pitch.cos(), -yaw.cos() * pitch.cos(), pitch.sin());
    let intrinsics =
        Intrinsics::from_hfov(2 * camera.width, 2 * camera.height, camera.hfov_deg).map_err(render_error)?;
    let view = Camera::look_at(intrinsics, 0.02, 5.0, target + distance * towards_camera, target, Vector3::z())
        .map_err(render_error)?;
    let frame = Renderer::new().render(&scene, &view).map_err(render_error)?;

    Ok(cut_spine(&frame, TARGET, camera.noise, rng))
}

/// The spine of object `id` cut from `frame`, a picture rendered at twice the camera's
/// resolution with the spine upright (the top of the book towards the top of the image, its
/// print's letters' tops to the right): averaged 2 × 2 into grey (the lens's blur), cut to the
/// rows and columns at least 60 % spine (one pixel in), turned a quarter counter-clockwise so the
/// print reads left to right, with Gaussian noise of `noise` grey levels. `None` when the spine
/// covers too few pixels to cut.
pub fn cut_spine(frame: &ferrobot_render::RgbdImage, id: u32, noise: f64, rng: &mut impl Rng) -> Option<Crop> {
    // Average 2 × 2 into grey, counting spine pixels per output pixel.
    let (w, h) = (frame.width as usize / 2, frame.height as usize / 2);
    let (mut grey, mut spine_count) = (vec![0.0f64; w * h], vec![0u8; w * h]);
    let fw = frame.width as usize;
    for y in 0..h {
        for x in 0..w {
            let (mut sum, mut count) = (0.0, 0u8);
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let i = (2 * y + dy) * fw + 2 * x + dx;
                sum += luma([frame.rgb[3 * i], frame.rgb[3 * i + 1], frame.rgb[3 * i + 2]]);
                count += u8::from(frame.object_id[i] == id);
            }
            grey[y * w + x] = sum / 4.0;
            spine_count[y * w + x] = count;
        }
    }
    let is_spine = |x: usize, y: usize| spine_count[y * w + x] >= 3;
    let rows: Vec<usize> = (0..h).map(|y| (0..w).filter(|&x| is_spine(x, y)).count()).collect();
    let cols: Vec<usize> = (0..w).map(|x| (0..h).filter(|&y| is_spine(x, y)).count()).collect();
    let span = |counts: &[usize]| -> Option<(usize, usize)> {
        let top = *counts.iter().max()?;
        if top == 0 {
            return None;
        }
        let full: Vec<usize> = (0..counts.len()).filter(|&i| counts[i] * 10 >= top * 6).collect();
        let (first, last) = (*full.first()? + 1, full.last()?.checked_sub(1)?);
        (last >= first + 3).then_some((first, last))
    };
    let (Some((y0, y1)), Some((x0, x1))) = (span(&rows), span(&cols)) else {
        return None;
    };
    // A quarter turn counter-clockwise: the spine's right edge (the letters' tops) goes up.
    let (cw, ch) = (y1 - y0 + 1, x1 - x0 + 1);
    let mut out = Vec::with_capacity(cw * ch);
    for r in 0..ch {
        for c in 0..cw {
            let value = grey[(y0 + c) * w + (x1 - r)] + noise * gaussian(rng);
            out.push(value.round().clamp(0.0, 255.0) as u8);
        }
    }
    Some(Crop { width: cw as u32, height: ch as u32, grey: out })
}

/// A standard normal draw (Box–Muller).
fn gaussian(rng: &mut impl Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
