//! The Word export (docx-rs): a title, the description and notes, one table per section.

use docx_rs::{Docx, PageMargin, Paragraph, Run, RunFonts, Shading, ShdType, Table, TableCell, TableRow, WidthType};

use super::{COLUMNS, Document};
use crate::error::SysplanError;

/// Column widths in twentieths of a point (A4 landscape less 1.5 cm margins: 15,138).
const WIDTHS: [usize; 4] = [2800, 3700, 3900, 4738];

/// The font every run names (DejaVu Sans: the one the PDF embeds; LibreOffice and Word fall
/// back to a similar sans where it is missing).
const FONT: &str = "DejaVu Sans";

fn run(text: &str) -> Run {
    Run::new().add_text(text).fonts(RunFonts::new().ascii(FONT).hi_ansi(FONT).cs(FONT))
}

fn cell(text: &str, width: usize, header: bool) -> TableCell {
    let mut r = run(text).size(18);
    if header {
        r = r.bold();
    }
    let mut c = TableCell::new().add_paragraph(Paragraph::new().add_run(r)).width(width, WidthType::Dxa);
    if header {
        c = c.shading(Shading::new().shd_type(ShdType::Clear).fill("D9E2F3"));
    }
    c
}

pub(super) fn write(doc: &Document) -> Result<Vec<u8>, SysplanError> {
    let mut docx = Docx::new()
        .page_size(16838, 11906)
        .page_margin(PageMargin::new().top(850).bottom(850).left(850).right(850))
        .default_fonts(RunFonts::new().ascii(FONT).hi_ansi(FONT).cs(FONT))
        .add_paragraph(Paragraph::new().add_run(run(&doc.title).bold().size(36)))
        .add_paragraph(Paragraph::new().add_run(run("AI system specification — ferrobot System Planner").size(20)));
    if !doc.description.is_empty() {
        docx = docx.add_paragraph(Paragraph::new().add_run(run(&doc.description)));
    }
    for note in &doc.notes {
        docx = docx.add_paragraph(Paragraph::new().add_run(run(&format!("Note: {note}")).italic()));
    }
    for section in &doc.sections {
        docx = docx.add_paragraph(Paragraph::new().add_run(run(&section.title).bold().size(28)).keep_next(true));
        let mut rows = vec![TableRow::new(COLUMNS.iter().zip(WIDTHS).map(|(h, w)| cell(h, w, true)).collect())];
        for r in &section.rows {
            let texts = [&r.field, &r.value, &r.implemented_by, &r.figure];
            rows.push(TableRow::new(texts.iter().zip(WIDTHS).map(|(t, w)| cell(t, w, false)).collect()).cant_split());
        }
        docx = docx.add_table(Table::new(rows).set_grid(WIDTHS.to_vec()).width(WIDTHS.iter().sum(), WidthType::Dxa));
    }
    docx = docx.add_paragraph(Paragraph::new().add_run(run("What `ferrobot spec run` starts").bold().size(28)));
    for line in &doc.runs {
        docx = docx.add_paragraph(Paragraph::new().add_run(run(&format!("• {line}"))));
    }
    let mut bytes = std::io::Cursor::new(Vec::new());
    docx.build().pack(&mut bytes).map_err(|e| SysplanError::Export { format: "docx", message: e.to_string() })?;
    Ok(bytes.into_inner())
}
