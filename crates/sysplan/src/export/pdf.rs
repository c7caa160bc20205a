//! The PDF export (krilla): A4 landscape, DejaVu Sans embedded and subset, one ruled table per
//! section with its header repeated on every page it runs onto, cells wrapped to their width.

use krilla::Document as Pdf;
use krilla::color::rgb;
use krilla::geom::{PathBuilder, Point, Rect};
use krilla::page::PageSettings;
use krilla::paint::{Fill, Stroke};
use krilla::surface::Surface;
use krilla::text::{Font, TextDirection};

use super::{COLUMNS, Document, Row};
use crate::error::SysplanError;

/// DejaVu Sans (Bitstream Vera licence, see crates/render/fonts/LICENSE), the font ferrobot's
/// renderer already ships: the same file, not a second copy.
const FONT_DATA: &[u8] = include_bytes!("../../../render/fonts/DejaVuSans.ttf");

/// A4 landscape (pt).
const PAGE_W: f32 = 841.89;
const PAGE_H: f32 = 595.28;
const MARGIN: f32 = 40.0;
/// Column widths (pt), adding up to the text width.
const WIDTHS: [f32; 4] = [150.0, 190.0, 210.0, 211.89];
const CELL_PT: f32 = 8.0;
const LEADING: f32 = 1.25;
const PAD: f32 = 3.0;

fn failed(message: impl Into<String>) -> SysplanError {
    SysplanError::Export { format: "pdf", message: message.into() }
}

/// Advance widths from the font's own tables, to wrap lines before drawing them.
struct Measure<'a> {
    face: rustybuzz::Face<'a>,
}

impl Measure<'_> {
    fn width(&self, text: &str, size: f32) -> f32 {
        let units = self.face.units_per_em().max(1) as f32;
        text.chars()
            .map(|c| self.face.glyph_index(c).and_then(|g| self.face.glyph_hor_advance(g)).map_or(0.0, f32::from))
            .sum::<f32>()
            * size
            / units
    }

    /// `text` broken into lines no wider than `width` (pt): at spaces, and inside a word only
    /// when the word alone is wider.
    fn wrap(&self, text: &str, size: f32, width: f32) -> Vec<String> {
        let mut lines = Vec::new();
        for paragraph in text.split('\n') {
            let mut line = String::new();
            for word in paragraph.split(' ') {
                let candidate = if line.is_empty() { word.to_string() } else { format!("{line} {word}") };
                if self.width(&candidate, size) <= width {
                    line = candidate;
                    continue;
                }
                if !line.is_empty() {
                    lines.push(std::mem::take(&mut line));
                }
                // A word wider than the column is cut where it overflows.
                for c in word.chars() {
                    line.push(c);
                    if self.width(&line, size) > width {
                        line.pop();
                        lines.push(std::mem::replace(&mut line, c.to_string()));
                    }
                }
            }
            lines.push(line);
        }
        lines
    }
}

/// Where the next line goes, and the page it goes on.
struct Cursor {
    y: f32,
}

struct Writer<'a> {
    font: Font,
    measure: Measure<'a>,
    pages: Vec<Vec<Op>>,
    cursor: Cursor,
}

/// What is drawn on a page, collected first so a page is written in one go.
enum Op {
    Text { x: f32, y: f32, size: f32, text: String },
    Rect { x: f32, y: f32, w: f32, h: f32, fill: bool },
}

impl Writer<'_> {
    fn new_page(&mut self) {
        self.pages.push(Vec::new());
        self.cursor.y = MARGIN;
    }

    fn op(&mut self, op: Op) {
        if let Some(page) = self.pages.last_mut() {
            page.push(op);
        }
    }

    fn ensure(&mut self, height: f32) {
        if self.cursor.y + height > PAGE_H - MARGIN {
            self.new_page();
        }
    }

    /// A paragraph across the text width.
    fn paragraph(&mut self, text: &str, size: f32, space_after: f32) {
        let lines = self.measure.wrap(text, size, PAGE_W - 2.0 * MARGIN);
        for line in lines {
            self.ensure(size * LEADING);
            self.cursor.y += size * LEADING;
            let y = self.cursor.y - size * 0.25;
            self.op(Op::Text { x: MARGIN, y, size, text: line });
        }
        self.cursor.y += space_after;
    }

    fn cells(&self, texts: &[&str]) -> (Vec<Vec<String>>, f32) {
        let wrapped: Vec<Vec<String>> =
            texts.iter().zip(WIDTHS).map(|(t, w)| self.measure.wrap(t, CELL_PT, w - 2.0 * PAD)).collect();
        let lines = wrapped.iter().map(Vec::len).max().unwrap_or(1).max(1);
        (wrapped, lines as f32 * CELL_PT * LEADING + 2.0 * PAD)
    }

    fn table_row(&mut self, texts: &[&str], header: bool) {
        let (wrapped, height) = self.cells(texts);
        let mut x = MARGIN;
        let top = self.cursor.y;
        for (lines, w) in wrapped.iter().zip(WIDTHS) {
            self.op(Op::Rect { x, y: top, w, h: height, fill: header });
            for (k, line) in lines.iter().enumerate() {
                let y = top + PAD + (k as f32 + 1.0) * CELL_PT * LEADING - CELL_PT * 0.3;
                self.op(Op::Text { x: x + PAD, y, size: CELL_PT, text: line.clone() });
            }
            x += w;
        }
        self.cursor.y += height;
    }

    fn table(&mut self, rows: &[Row]) {
        let header: Vec<&str> = COLUMNS.to_vec();
        let (_, header_h) = self.cells(&header);
        let first = rows.first().map(|r| self.cells(&[&r.field, &r.value, &r.implemented_by, &r.figure]).1);
        self.ensure(header_h + first.unwrap_or(0.0));
        self.table_row(&header, true);
        for r in rows {
            let texts = [r.field.as_str(), r.value.as_str(), r.implemented_by.as_str(), r.figure.as_str()];
            let (_, h) = self.cells(&texts);
            if self.cursor.y + h > PAGE_H - MARGIN {
                self.new_page();
                self.table_row(&header, true);
            }
            self.table_row(&texts, false);
        }
        self.cursor.y += 10.0;
    }
}

fn draw(surface: &mut Surface<'_>, font: &Font, ops: &[Op]) {
    for op in ops {
        match op {
            Op::Rect { x, y, w, h, fill } => {
                let Some(rect) = Rect::from_xywh(*x, *y, *w, *h) else { continue };
                let mut path = PathBuilder::new();
                path.push_rect(rect);
                let Some(path) = path.finish() else { continue };
                if *fill {
                    surface.set_stroke(None);
                    surface.set_fill(Some(Fill { paint: rgb::Color::new(0xD9, 0xE2, 0xF3).into(), ..Fill::default() }));
                    surface.draw_path(&path);
                }
                surface.set_fill(None);
                surface.set_stroke(Some(Stroke {
                    width: 0.5,
                    paint: rgb::Color::new(0x60, 0x60, 0x60).into(),
                    ..Stroke::default()
                }));
                surface.draw_path(&path);
            }
            Op::Text { x, y, size, text } => {
                surface.set_stroke(None);
                surface.set_fill(Some(Fill::default()));
                surface.draw_text(Point::from_xy(*x, *y), font.clone(), *size, text, false, TextDirection::Auto);
            }
        }
    }
}

pub(super) fn write(doc: &Document) -> Result<Vec<u8>, SysplanError> {
    let font = Font::new(FONT_DATA.to_vec().into(), 0).ok_or_else(|| failed("the embedded font does not load"))?;
    let face = rustybuzz::Face::from_slice(FONT_DATA, 0).ok_or_else(|| failed("the embedded font does not parse"))?;
    let mut w =
        Writer { font: font.clone(), measure: Measure { face }, pages: Vec::new(), cursor: Cursor { y: MARGIN } };
    w.new_page();
    w.paragraph(&doc.title, 18.0, 2.0);
    w.paragraph("AI system specification — ferrobot System Planner", 9.0, 6.0);
    if !doc.description.is_empty() {
        w.paragraph(&doc.description, 10.0, 4.0);
    }
    for note in &doc.notes {
        w.paragraph(&format!("Note: {note}"), 9.0, 2.0);
    }
    w.cursor.y += 6.0;
    for section in &doc.sections {
        w.ensure(40.0);
        w.paragraph(&section.title, 13.0, 3.0);
        w.table(&section.rows);
    }
    w.ensure(40.0);
    w.paragraph("What `ferrobot spec run` starts", 13.0, 3.0);
    for line in &doc.runs {
        w.paragraph(&format!("• {line}"), 9.0, 1.0);
    }
    let settings = PageSettings::from_wh(PAGE_W, PAGE_H).ok_or_else(|| failed("bad page size"))?;
    let mut pdf = Pdf::new();
    pdf.set_metadata(
        krilla::metadata::Metadata::new().title(doc.title.clone()).creator("ferrobot System Planner".into()),
    );
    for ops in &w.pages {
        let mut page = pdf.start_page_with(settings.clone());
        let mut surface = page.surface();
        draw(&mut surface, &w.font, ops);
        surface.finish();
        page.finish();
    }
    pdf.finish().map_err(|e| failed(format!("{e:?}")))
}
