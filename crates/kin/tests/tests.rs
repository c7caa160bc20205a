//! The one integration-test binary of ferrobot-kin; each module is a file in `tests/tests/`.

#[path = "tests/arm.rs"]
mod arm;
#[path = "tests/chain.rs"]
mod chain;
#[path = "tests/cspace.rs"]
mod cspace;
#[path = "tests/cspace_prm.rs"]
mod cspace_prm;
#[path = "tests/ik.rs"]
mod ik;
#[path = "tests/ur.rs"]
mod ur;

/// Path of a fixture in `tests/data/`.
pub fn data(name: &str) -> String {
    format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The UR5 chain from base_link to ee_link.
pub fn ur5() -> ferrobot_kin::Chain {
    ferrobot_kin::Chain::from_urdf_file(data("ur5_kinematic.urdf"), Some("ee_link")).unwrap()
}
