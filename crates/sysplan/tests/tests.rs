//! ferrobot-sysplan's tests, one binary.

mod export;
mod office;
mod validate;

use std::path::PathBuf;

/// The repository's shipped specs (`specs/*.yaml`).
pub fn shipped_specs() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../specs");
    let mut specs: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("specs/ exists")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    specs.sort();
    specs
}

/// A shipped spec, read and validated.
pub fn read(path: &std::path::Path) -> ferrobot_sysplan::SystemSpec {
    let text = std::fs::read_to_string(path).expect("readable spec");
    ferrobot_sysplan::read_spec(&text, ferrobot_sysplan::Format::Yaml, &path.display().to_string())
        .unwrap_or_else(|e| panic!("{e}"))
}
