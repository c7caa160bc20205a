//! Exports: each format's magic bytes, the same spec giving the same bytes, and the data
//! formats reading back to the spec.

use ferrobot_sysplan::{Document, ExportFormat, Format, export, read_spec};

#[test]
fn every_format_writes_its_magic_bytes_and_the_same_bytes_twice() {
    for path in crate::shipped_specs() {
        let spec = crate::read(&path);
        for format in ExportFormat::ALL {
            let bytes = export(&spec, format).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let again = export(&spec, format).expect("exports twice");
            assert!(bytes == again, "{} {format:?}: two exports differ", path.display());
            match format {
                // DOCX and XLSX are ZIP files; PDF starts with its header.
                ExportFormat::Docx | ExportFormat::Xlsx => assert_eq!(&bytes[..4], b"PK\x03\x04"),
                ExportFormat::Pdf => assert_eq!(&bytes[..5], b"%PDF-"),
                ExportFormat::Yaml => {
                    let text = String::from_utf8(bytes).expect("UTF-8");
                    assert_eq!(read_spec(&text, Format::Yaml, "export").expect("reads back"), spec);
                }
                ExportFormat::Json => {
                    let text = String::from_utf8(bytes).expect("UTF-8");
                    assert_eq!(read_spec(&text, Format::Json, "export").expect("reads back"), spec);
                }
            }
        }
    }
}

#[test]
fn the_document_names_what_implements_each_choice_and_its_figure() {
    let path = crate::shipped_specs().into_iter().find(|p| p.ends_with("delivery_robot.yaml")).expect("shipped");
    let doc = Document::of(&crate::read(&path));
    let row = doc.sections.iter().flat_map(|s| &s.rows).find(|r| r.field == "planning.grid").expect("a planning row");
    assert_eq!(row.value, "A* (astar)");
    assert!(row.figure.contains("100 % optimal on the shipped MovingAI maps"), "{}", row.figure);
    assert!(row.figure.contains("README.md § Maps and grid/graph planning"), "{}", row.figure);
    let speed = doc.sections.iter().flat_map(|s| &s.rows).find(|r| r.field == "safety.max_speed_mps").expect("row");
    assert_eq!(speed.value, "0.2 (set by the spec)");
    assert_eq!(doc.runs, ["2 task(s) on the mobile robot: put the red ball in the red bin; go to the dock"]);
}

#[test]
fn an_unknown_format_is_named() {
    let error = ExportFormat::parse("odt").expect_err("not a format");
    assert_eq!(error.to_string(), "unknown export format `odt`; choose docx, xlsx, pdf, yaml or json");
}
