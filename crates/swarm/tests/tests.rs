//! Integration tests of ferrobot-swarm: one binary, one module per area.

#[path = "suite/flocking.rs"]
mod flocking;
#[path = "suite/formation.rs"]
mod formation;
#[path = "suite/formation_env.rs"]
mod formation_env;
#[path = "suite/mapf.rs"]
mod mapf;
#[path = "suite/orca.rs"]
mod orca;
#[path = "suite/render.rs"]
mod render;

/// The crate's test data folder.
pub fn data(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}
