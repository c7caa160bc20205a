//! The documents stay true: every `crates/…` path the README names exists, and the crate graph
//! written in `docs/ARCHITECTURE.md` is the one `cargo metadata` reports.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `crates/…` paths in a text, up to the first character that cannot be part of one.
fn named_paths(text: &str) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    for (i, _) in text.match_indices("crates/") {
        if i > 0 && text[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_' || c == '-' || c == '/') {
            continue;
        }
        let path: String = text[i..].chars().take_while(|c| c.is_ascii_alphanumeric() || "/._-".contains(*c)).collect();
        let path = path.trim_end_matches(['.', '/']).to_string();
        // Globs and name patterns ("crates/<name>", "crates/*") name no file.
        if path != "crates" && !path.contains('*') {
            found.insert(path);
        }
    }
    found
}

#[test]
fn every_path_the_readme_names_is_in_the_checkout() {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let paths = named_paths(&readme);
    assert!(paths.len() >= 5, "{paths:?}");
    let missing: Vec<&String> = paths.iter().filter(|p| !root().join(p).exists()).collect();
    assert!(missing.is_empty(), "the README names files that are not in the checkout: {missing:?}");
}

/// The ```crate-graph block of ARCHITECTURE.md: `package: dep, dep` per line.
fn documented_graph(text: &str) -> BTreeMap<String, BTreeSet<String>> {
    let block = text.split("```crate-graph\n").nth(1).and_then(|b| b.split("```").next()).expect("a crate-graph block");
    block
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let (name, deps) = l.split_once(':').unwrap_or((l, ""));
            let deps = deps.split(',').map(str::trim).filter(|d| !d.is_empty()).map(str::to_string).collect();
            (name.trim().to_string(), deps)
        })
        .collect()
}

/// Each workspace package's normal (not dev, not build) dependencies on workspace packages.
fn actual_graph() -> BTreeMap<String, BTreeSet<String>> {
    let out = std::process::Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--no-deps", "--offline"])
        .current_dir(root())
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata JSON");
    let packages = meta["packages"].as_array().expect("packages");
    let names: BTreeSet<String> = packages.iter().map(|p| p["name"].as_str().unwrap_or("").to_string()).collect();
    packages
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .into_iter()
                .flatten()
                .filter(|d| d["kind"].is_null())
                .filter_map(|d| d["name"].as_str())
                .filter(|d| names.contains(*d))
                .map(str::to_string)
                .collect();
            (p["name"].as_str().unwrap_or("").to_string(), deps)
        })
        .collect()
}

#[test]
fn the_crate_graph_in_the_architecture_document_is_the_real_one() {
    let doc = std::fs::read_to_string(root().join("docs/ARCHITECTURE.md")).expect("docs/ARCHITECTURE.md");
    let written = documented_graph(&doc);
    let actual = actual_graph();
    let mut differences = Vec::new();
    for name in written.keys().chain(actual.keys()).collect::<BTreeSet<_>>() {
        match (written.get(name), actual.get(name)) {
            (Some(w), Some(a)) if w == a => {}
            (Some(w), Some(a)) => differences.push(format!("{name}: written {w:?}, actual {a:?}")),
            (Some(_), None) => differences.push(format!("{name}: written but not in the workspace")),
            (None, Some(a)) => differences.push(format!("{name}: in the workspace (depends on {a:?}) but not written")),
            (None, None) => {}
        }
    }
    assert!(differences.is_empty(), "docs/ARCHITECTURE.md is out of date:\n{}", differences.join("\n"));
}
