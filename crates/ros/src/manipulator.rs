//! Task-level manipulation over ROS 2: "pick this object", "put it down there", and where the
//! objects are.
//!
//! ROS 2 has no standard message for a task-level pick (MoveIt's actions plan joint motions; a
//! gripper action only opens and closes), so this is ferrobot's own small protocol, JSON in
//! `std_msgs/String` so that any ROS 2 tool can read and send it (`ros2 topic echo`, `ros2 topic
//! pub`):
//!
//! | topic | direction | payload |
//! |---|---|---|
//! | `manipulator/command` | to the robot | `{"id": 7, "pick": {"object": "red_ball"}}`, `{"id": 8, "place": {"at": [1.2, 0.4]}}` |
//! | `manipulator/result` | from the robot | `{"id": 7, "ok": true, "holding": "red_ball", "placed_in": null, "error": null, "out_of_reach_m": null}` |
//! | `objects` | from the robot, 5 Hz | `[{"name": "red_ball", "pose": [x, y, yaw], "held": false}, …]` |
//!
//! ```
//! use ferrobot_ros::manipulator::{ManipulatorAction, ManipulatorCommand};
//! let command: ManipulatorCommand = serde_json::from_str(r#"{"id": 7, "pick": {"object": "red_ball"}}"#)?;
//! assert_eq!(command.action, ManipulatorAction::Pick { object: "red_ball".into() });
//! # Ok::<(), serde_json::Error>(())
//! ```

use serde::{Deserialize, Serialize};

/// Commands to the robot's manipulator, relative to the robot's topic namespace.
pub const COMMAND_TOPIC: &str = "manipulator/command";
/// Results of those commands.
pub const RESULT_TOPIC: &str = "manipulator/result";
/// The objects the robot knows of, with their poses.
pub const OBJECTS_TOPIC: &str = "objects";

/// One command.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ManipulatorCommand {
    /// The sender's number for it; the result carries it back.
    pub id: u64,
    /// What to do.
    #[serde(flatten)]
    pub action: ManipulatorAction,
}

/// What the manipulator is asked to do.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ManipulatorAction {
    /// Grasp the named object and lift it.
    Pick {
        /// The object's name.
        object: String,
    },
    /// Put what the gripper holds down at a point of the map frame.
    Place {
        /// Where (m).
        at: [f64; 2],
    },
}

/// What happened to one command.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ManipulatorResult {
    /// The command's id.
    pub id: u64,
    /// Whether it was done.
    pub ok: bool,
    /// What the gripper holds now.
    pub holding: Option<String>,
    /// The bin a placed object landed in.
    pub placed_in: Option<String>,
    /// Why not, in the robot's words.
    pub error: Option<String>,
    /// How far the target was from the arm's base when it was out of reach (m).
    pub out_of_reach_m: Option<f64>,
}

/// One object as the robot sees it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectState {
    /// Its name.
    pub name: String,
    /// Its pose in the map frame (m, m, rad).
    pub pose: [f64; 3],
    /// Whether this robot's gripper holds it.
    pub held: bool,
}
