//! Scenes for the perception benchmarks (`ferrobot bench perception`), rendered by the
//! simulator with their ground truth: the top-down camera ([`top_down`]) and the robot's
//! forward camera ([`first_person`]).
//!
//! Behind the `bench` feature: it is the only part of this crate that needs `ferrobot-sim`, so
//! the detector itself builds without the simulator (and the simulator may one day use it).

pub mod first_person;
pub mod top_down;

use crate::{PerceptionError, Result};
use ferrobot_core::Pose2;
use ferrobot_sim::{Object, Shape};
use rand::Rng;

/// The named colours bench objects are painted in.
pub const SCENE_COLOURS: [&str; 8] = ["red", "orange", "yellow", "green", "cyan", "blue", "purple", "magenta"];

/// A scene that could not be built: which step, and the simulator's answer.
fn scene_error(what: &str, reason: impl std::fmt::Display) -> PerceptionError {
    PerceptionError::BenchScene { reason: format!("{what}: {reason}") }
}

/// A graspable 0.2 kg bench object at (x, y) with a random heading, in a named scene colour.
fn scene_object(
    index: usize,
    kind: &str,
    colour: &str,
    shape: Shape,
    x: f64,
    y: f64,
    rng: &mut impl Rng,
) -> Result<Object> {
    Ok(Object {
        name: format!("object{index}"),
        kind: kind.to_string(),
        colour: ferrobot_sim::colour_by_name(colour)
            .ok_or_else(|| PerceptionError::BenchScene { reason: format!("scene colour `{colour}` is not known") })?,
        colour_name: Some(colour.to_string()),
        shape,
        pose: Pose2::new(x, y, rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)),
        mass_kg: 0.2,
        graspable: true,
        held_by: None,
    })
}
