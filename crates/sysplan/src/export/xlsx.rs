//! The Excel export (rust_xlsxwriter): one sheet, a row per field, the section in column A.

use rust_xlsxwriter::{DocProperties, ExcelDateTime, Format, FormatAlign, Workbook};

use super::{COLUMNS, Document};
use crate::error::SysplanError;

fn failed(e: rust_xlsxwriter::XlsxError) -> SysplanError {
    SysplanError::Export { format: "xlsx", message: e.to_string() }
}

pub(super) fn write(doc: &Document) -> Result<Vec<u8>, SysplanError> {
    let mut book = Workbook::new();
    // A fixed creation date: the writer would stamp the current time, and the same spec must
    // give the same bytes.
    let epoch = ExcelDateTime::from_ymd(1970, 1, 1).map_err(failed)?;
    book.set_properties(&DocProperties::new().set_title(&doc.title).set_creation_datetime(&epoch));
    let bold = Format::new().set_bold();
    let title = Format::new().set_bold().set_font_size(16);
    let header = Format::new().set_bold().set_background_color(0xD9E2F3).set_text_wrap();
    let wrap = Format::new().set_text_wrap().set_align(FormatAlign::Top);
    let sheet = book.add_worksheet();
    sheet.set_name("System spec").map_err(failed)?;
    // Printed (or converted to PDF), the table fits the page's width in landscape.
    sheet.set_landscape().set_paper_size(9).set_print_fit_to_pages(1, 0);
    sheet.write_string_with_format(0, 0, &doc.title, &title).map_err(failed)?;
    let mut row = 1u32;
    if !doc.description.is_empty() {
        sheet.write_string(row, 0, &doc.description).map_err(failed)?;
        row += 1;
    }
    for note in &doc.notes {
        sheet.write_string(row, 0, format!("Note: {note}")).map_err(failed)?;
        row += 1;
    }
    row += 1;
    sheet.write_string_with_format(row, 0, "Section", &header).map_err(failed)?;
    for (i, c) in COLUMNS.iter().enumerate() {
        sheet.write_string_with_format(row, i as u16 + 1, *c, &header).map_err(failed)?;
    }
    row += 1;
    for section in &doc.sections {
        for r in &section.rows {
            sheet.write_string_with_format(row, 0, &section.title, &bold).map_err(failed)?;
            for (i, text) in [&r.field, &r.value, &r.implemented_by, &r.figure].iter().enumerate() {
                sheet.write_string_with_format(row, i as u16 + 1, text.as_str(), &wrap).map_err(failed)?;
            }
            row += 1;
        }
    }
    row += 1;
    sheet.write_string_with_format(row, 0, "Runs", &bold).map_err(failed)?;
    for line in &doc.runs {
        sheet.write_string(row, 1, line).map_err(failed)?;
        row += 1;
    }
    for (col, width) in [(0u16, 16.0), (1, 28.0), (2, 36.0), (3, 44.0), (4, 60.0)] {
        sheet.set_column_width(col, width).map_err(failed)?;
    }
    book.save_to_buffer().map_err(failed)
}
