//! The world model the task layer reasons over: objects, bins, places and what the robot holds.
//! Filled from the simulator's ground truth or from perception; which one is always recorded in
//! [`WorldModel::source`].

use serde::{Deserialize, Serialize};

/// Where the world model's object list came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelSource {
    /// Read from the simulator's state (exact).
    GroundTruth,
    /// Built from the robot's camera through ferrobot-perception.
    Perception,
}

/// What the task layer knows about the world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldModel {
    /// Where the object list came from.
    pub source: ModelSource,
    /// The robot doing the task.
    pub robot: RobotInfo,
    /// Movable objects.
    pub objects: Vec<ObjectInfo>,
    /// Drop zones.
    pub bins: Vec<BinInfo>,
    /// Named places (floor-line nodes, shelves, rooms, the dock).
    pub places: Vec<PlaceInfo>,
    /// Fixed things people may name but the robot cannot move (`wall`, `table`, `shelf`, and the
    /// kinds of non-graspable objects), for "I can't lift the wall".
    pub fixtures: Vec<String>,
    /// The region the robot may drive in, `[min_x, min_y, max_x, max_y]` (m); `None` when not
    /// known (goals are then not checked against it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<[f64; 4]>,
    /// The fixed solid things with their footprints, for checking goals ("(1.3, 3.5) is inside
    /// the table").
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub solids: Vec<SolidInfo>,
}

/// A fixed solid thing: a wall, a table, a pillar.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolidInfo {
    /// What people call it (`table`; `obstacle 3` when the world does not say).
    pub name: String,
    /// Its footprint in its own frame.
    pub shape: ferrobot_core::Shape,
    /// Where it stands: x (m), y (m), yaw (rad).
    pub pose: [f64; 3],
}

/// The robot's state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotInfo {
    /// Name.
    pub name: String,
    /// Pose now: x (m), y (m), yaw (rad).
    pub pose: [f64; 3],
    /// Pose where the task session started ("home", "back").
    pub home: [f64; 3],
    /// The object in its gripper.
    pub holding: Option<String>,
    /// Whether it has an arm and gripper at all.
    pub has_arm: bool,
    /// Radius of a disc covering its footprint (m): how close to a solid thing its centre can go.
    #[serde(default)]
    pub radius_m: f64,
}

/// One movable object.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectInfo {
    /// Unique name.
    pub name: String,
    /// Type word (`ball`).
    pub kind: String,
    /// Colour word, when it has a named colour.
    pub colour: Option<String>,
    /// Centre (m).
    pub position: [f64; 2],
    /// Largest extent (m), for size words.
    pub size_m: f64,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Whether a gripper may pick it up.
    pub graspable: bool,
    /// The bin it lies in.
    pub in_bin: Option<String>,
    /// Whether the robot is holding it.
    pub held: bool,
}

/// One drop zone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BinInfo {
    /// Unique name.
    pub name: String,
    /// Colour word.
    pub colour: Option<String>,
    /// Centre (m).
    pub position: [f64; 2],
}

/// A named place.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlaceInfo {
    /// Unique name (`n4`, `kitchen`, `dock`).
    pub name: String,
    /// Where (m).
    pub position: [f64; 2],
    /// What it is.
    pub kind: PlaceKind,
}

/// Kinds of named places.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlaceKind {
    /// A floor-line node.
    LineNode,
    /// A named area or waypoint.
    Waypoint,
    /// A shelf (a place to put things).
    Shelf,
    /// The charging dock.
    Dock,
}
