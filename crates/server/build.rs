//! Embeds the dashboard's files from `assets/` (written alongside this crate). A missing file is
//! replaced by a short placeholder so the server still builds while the dashboard is written.

use std::fmt::Write as _;
use std::path::Path;

fn main() {
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    println!("cargo:rerun-if-changed=assets");
    let mut code = String::new();
    for (constant, file, placeholder) in [
        (
            "INDEX_HTML",
            "index.html",
            "<!doctype html><title>ferrobot</title><p>The dashboard is not built into this binary.",
        ),
        ("APP_JS", "app.js", "// no dashboard script in this build\n"),
        ("STYLE_CSS", "style.css", "/* no dashboard style in this build */\n"),
    ] {
        let path = Path::new(&manifest).join("assets").join(file);
        println!("cargo:rerun-if-changed={}", path.display());
        if path.is_file() {
            let _ =
                writeln!(code, "pub(super) const {constant}: &str = include_str!({:?});", path.display().to_string());
        } else {
            let _ = writeln!(code, "pub(super) const {constant}: &str = {placeholder:?};");
        }
    }
    std::fs::write(Path::new(&out).join("assets.rs"), code).expect("OUT_DIR is writable");
}
