//! The exports opened by programs we did not write: LibreOffice converts the DOCX and XLSX to
//! PDF, and poppler's `pdftotext` reads those and our own PDF back. Skipped when the tools are
//! missing, unless `FERROBOT_REQUIRE_OFFICE=1` (CI sets it: `.ci/services` installs Debian's
//! libreoffice-writer-nogui, libreoffice-calc-nogui and poppler-utils).

use std::path::{Path, PathBuf};
use std::process::Command;

use ferrobot_sysplan::{ExportFormat, export};

/// The first of `names` that runs (pdftotext has no `--version`: `-v` is enough to start it).
fn tool(names: &[&str]) -> Option<String> {
    names.iter().find(|n| Command::new(n).arg("-v").output().is_ok()).map(|n| n.to_string())
}

fn required() -> bool {
    std::env::var("FERROBOT_REQUIRE_OFFICE").is_ok_and(|v| v == "1")
}

fn pdftotext(pdf: &Path) -> String {
    let out = Command::new("pdftotext").args(["-layout"]).arg(pdf).arg("-").output().expect("pdftotext runs");
    assert!(out.status.success(), "pdftotext {}: {}", pdf.display(), String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).expect("pdftotext writes UTF-8")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ferrobot-sysplan-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch folder");
    dir
}

/// What every rendering of the delivery robot's spec must show, read back as text (words only:
/// a table's columns wrap differently in each program).
const EXPECTED: [&str; 6] = ["Delivery robot", "robot.kind", "A*", "astar", "pathfinding", "Safety limits"];

fn assert_says(text: &str, what: &str) {
    let words = text.split_whitespace().collect::<Vec<_>>().join(" ");
    for e in EXPECTED {
        assert!(words.contains(e), "{what}: `{e}` is missing from:\n{text}");
    }
}

fn delivery_robot() -> ferrobot_sysplan::SystemSpec {
    let path = crate::shipped_specs().into_iter().find(|p| p.ends_with("delivery_robot.yaml")).expect("shipped");
    crate::read(&path)
}

#[test]
fn our_pdf_reads_back_with_pdftotext() {
    if tool(&["pdftotext"]).is_none() {
        assert!(
            !required(),
            "FERROBOT_REQUIRE_OFFICE=1 but pdftotext is not installed (apt-get install poppler-utils)"
        );
        eprintln!("skipped: pdftotext is not installed");
        return;
    }
    let dir = scratch("pdf");
    for path in crate::shipped_specs() {
        let spec = crate::read(&path);
        let pdf = dir.join(format!("{}.pdf", path.file_stem().unwrap_or_default().to_string_lossy()));
        std::fs::write(&pdf, export(&spec, ExportFormat::Pdf).expect("exports")).expect("writes");
        let text = pdftotext(&pdf);
        let words = text.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(words.contains(&spec.name), "{}: the name is missing:\n{text}", path.display());
        assert!(
            words.contains(&format!("robot.kind {}", catalogue_label(&spec.robot.kind))),
            "{}:\n{text}",
            path.display()
        );
    }
    assert_says(&pdftotext(&dir.join("delivery_robot.pdf")), "our PDF");
    let _ = std::fs::remove_dir_all(&dir);
}

fn catalogue_label(kind: &str) -> &'static str {
    ferrobot_sysplan::catalogue().robot_kinds.iter().find(|c| c.id == kind).map_or("?", |c| c.label)
}

#[test]
fn libreoffice_opens_the_docx_and_the_xlsx() {
    let office = tool(&["soffice", "libreoffice"]);
    let (Some(office), Some(_)) = (office, tool(&["pdftotext"])) else {
        assert!(
            !required(),
            "FERROBOT_REQUIRE_OFFICE=1 but LibreOffice or pdftotext is missing (apt-get install libreoffice-writer-nogui libreoffice-calc-nogui poppler-utils)"
        );
        eprintln!("skipped: LibreOffice or pdftotext is not installed");
        return;
    };
    let dir = scratch("office");
    let spec = delivery_robot();
    for format in [ExportFormat::Docx, ExportFormat::Xlsx] {
        let file = dir.join(format!("delivery_robot.{}", format.extension()));
        std::fs::write(&file, export(&spec, format).expect("exports")).expect("writes");
        // Its own profile folder: a first start writes one, and two tests must not share it.
        let profile =
            format!("-env:UserInstallation=file://{}", dir.join(format!("profile-{}", format.extension())).display());
        let out = Command::new(&office)
            .arg(&profile)
            .args(["--headless", "--convert-to", "pdf", "--outdir"])
            .arg(dir.join(format.extension()))
            .arg(&file)
            .output()
            .expect("LibreOffice runs");
        assert!(out.status.success(), "{office} {format:?}: {}", String::from_utf8_lossy(&out.stderr));
        let pdf = dir.join(format.extension()).join("delivery_robot.pdf");
        assert!(pdf.is_file(), "{office} wrote no PDF for {format:?}: {}", String::from_utf8_lossy(&out.stdout));
        assert_says(&pdftotext(&pdf), &format!("LibreOffice's PDF of the {format:?}"));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
