//! Measures the closed form's FK error and the DLS convergence rate on the UR5 over random
//! configurations: the IK figures of issue 10 (`ferrobot kin check` prints the same report).
//!
//! `cargo run --release -p ferrobot-kin --example ik_check -- [samples=10000] [seed=1]`

use ferrobot_kin::{Chain, DlsSolver, UrKinematics, check_closed_form, check_dls};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let samples: usize = args.next().map_or(Ok(10_000), |s| s.parse())?;
    let seed: u64 = args.next().map_or(Ok(1), |s| s.parse())?;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ur5_kinematic.urdf");
    let chain = Chain::from_urdf_file(path, Some("ee_link"))?;
    let model = UrKinematics::from_chain(&chain)?;
    let closed_form = check_closed_form(&chain, &model, samples, seed)?;
    println!("closed form: {}", serde_json::to_string(&closed_form)?);
    let dls = check_dls(&chain, &DlsSolver::default(), samples, seed)?;
    println!("dls: {}", serde_json::to_string(&dls)?);
    Ok(())
}
