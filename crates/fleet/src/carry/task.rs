//! The carry task in plain language: "carry the long beam to the kitchen". A small parser of
//! its own (the verb and the thing: the task layer has no `carry` verb, and the lead is
//! changing its grammar), and the task layer's own place resolution for the destination: the
//! words after "to" go to [`ferrobot_task::Session::parse`] as "go to …", so a place is named,
//! misspelt, or given as a point exactly as in every other task.

use ferrobot_core::Vec2;
use ferrobot_sim::{SimulatedRobot, World};
use ferrobot_task::Session;

use crate::error::{FleetError, Result};

/// A parsed carry task.
#[derive(Clone, Debug, PartialEq)]
pub struct CarryTask {
    /// The words given.
    pub text: String,
    /// The destination as named ("the kitchen").
    pub destination: String,
    /// Where the beam's centre goes (m).
    pub goal: Vec2,
}

/// Parses `text` ("carry the long beam to the kitchen") against `world`'s places.
pub fn parse_carry(text: &str, world: &World) -> Result<CarryTask> {
    let refuse = |message: String| FleetError::Task { index: 0, text: text.to_string(), message };
    let lowered = text.trim().trim_end_matches(['.', '!']).trim().to_lowercase();
    let words = lowered.strip_prefix("please ").unwrap_or(&lowered).trim();
    let Some(rest) = words.strip_prefix("carry ") else {
        return Err(refuse(
            "a carry task starts with `carry`, e.g. \"carry the long beam to the kitchen\"".to_string(),
        ));
    };
    let Some((thing, destination)) = rest.split_once(" to ") else {
        return Err(refuse("say where to: \"carry the long beam to PLACE\"".to_string()));
    };
    let thing = thing.trim();
    if !matches!(thing, "the long beam" | "the beam" | "long beam" | "beam") {
        return Err(refuse(format!("the only thing to carry here is the long beam, not `{thing}`")));
    }
    let destination = destination.trim().to_string();
    if destination.is_empty() {
        return Err(refuse("say where to: \"carry the long beam to PLACE\"".to_string()));
    }
    let robot = SimulatedRobot::new(world.clone(), 0)?;
    let mut session = Session::new(Box::new(robot));
    let spec = session.parse(&format!("go to {destination}")).map_err(|c| refuse(c.error))?;
    let goal = crate::waypoints_of(&spec, world)
        .last()
        .copied()
        .ok_or_else(|| refuse(format!("`{destination}` is not a place the beam can be carried to")))?;
    Ok(CarryTask { text: text.to_string(), destination, goal })
}
