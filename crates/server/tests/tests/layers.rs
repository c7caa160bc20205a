//! The server's modules are layers: each is readable knowing only the modules it names, because
//! none names (with `use crate::…` or a `crate::x::` path) a module that names it back, however
//! indirectly. Run with `--nocapture` to see the edges.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Each module of `src/` (lib.rs aside) and the modules its code names; comment lines skipped.
fn module_edges() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut sources = BTreeMap::new();
    for entry in std::fs::read_dir(&src).expect("src/ is readable") {
        let path = entry.expect("a directory entry").path();
        let Some(stem) = path.file_stem().and_then(|s| s.to_str()) else { continue };
        if path.extension().is_some_and(|e| e == "rs") && stem != "lib" {
            let text = std::fs::read_to_string(&path).expect("a module is UTF-8");
            let code: Vec<&str> = text.lines().filter(|l| !l.trim_start().starts_with("//")).collect();
            sources.insert(stem.to_owned(), code.join("\n"));
        }
    }
    let mut edges = BTreeMap::new();
    for (module, code) in &sources {
        let mut names = BTreeSet::new();
        for (at, _) in code.match_indices("crate::") {
            let rest = &code[at + "crate::".len()..];
            if let Some(group) = rest.strip_prefix('{') {
                // `use crate::{a, b::c};`: the first segment of each item.
                let group = &group[..group.find('}').expect("a use group closes")];
                names.extend(group.split(',').map(|item| item.trim().split("::").next().unwrap_or("").to_owned()));
            } else {
                let end = rest.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(rest.len());
                names.insert(rest[..end].to_owned());
            }
        }
        names.remove("");
        for name in &names {
            // A path through the crate root (`crate::Server`) would hide which module it reaches.
            assert!(sources.contains_key(name), "{module}.rs names `crate::{name}`, which is not a module of src/");
        }
        names.remove(module);
        edges.insert(module.clone(), names);
    }
    edges
}

/// A cycle through `module`, if its imports lead back to one on `path`.
fn find_cycle(
    edges: &BTreeMap<String, BTreeSet<String>>,
    module: &str,
    path: &mut Vec<String>,
    done: &mut BTreeSet<String>,
) -> Option<Vec<String>> {
    if let Some(start) = path.iter().position(|m| m == module) {
        let mut cycle = path[start..].to_vec();
        cycle.push(module.to_owned());
        return Some(cycle);
    }
    if done.contains(module) {
        return None;
    }
    path.push(module.to_owned());
    for next in &edges[module] {
        if let Some(cycle) = find_cycle(edges, next, path, done) {
            return Some(cycle);
        }
    }
    path.pop();
    done.insert(module.to_owned());
    None
}

#[test]
fn no_module_imports_one_that_imports_it_back() {
    let edges = module_edges();
    for (module, names) in &edges {
        println!("{module} -> {}", names.iter().cloned().collect::<Vec<_>>().join(", "));
    }
    // The layering this test keeps, checked here so the test cannot pass by reading nothing.
    assert!(edges["api"].contains("state") && edges["server"].contains("api"), "{edges:?}");
    let mut done = BTreeSet::new();
    for module in edges.keys() {
        if let Some(cycle) = find_cycle(&edges, module, &mut Vec::new(), &mut done) {
            panic!("an import circle: {}", cycle.join(" -> "));
        }
    }
}
