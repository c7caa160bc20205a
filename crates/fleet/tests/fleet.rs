//! The fleet crate's tests: the floor plan, the traffic rule, the dispatcher's book-keeping and the
//! carry world's beam.

mod carry;
mod dispatch;
mod floor;
mod formation;
mod traffic;

use std::path::Path;

use ferrobot_core::scene::SceneData;

/// The corridor world's scene (two rooms, one 0.40 m corridor).
pub fn corridor() -> SceneData {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/corridor.yaml");
    let world = ferrobot_sim::load_world(&path, 0).expect("the corridor world loads");
    ferrobot_fleet::world::prior_scene(&world)
}
