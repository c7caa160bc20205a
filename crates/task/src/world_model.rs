//! The world model the task layer reasons over: objects, bins, places and what the robot holds,
//! and how it is read from a robot's scene. Filled from the simulator's ground truth or from
//! perception; which one is always recorded in [`WorldModel::source`].

use ferrobot_core::robot::Robot;
use ferrobot_core::scene::{LineGraph, Scene};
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
    /// What is written on it (a book's spine), when the robot can read it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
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

/// Things people may name that no robot can move.
const FIXTURES: [&str; 6] = ["wall", "table", "shelf", "pillar", "floor", "door"];

/// The kind of a named place: line-graph nodes without edges are named places; `dock` is the
/// dock, names starting with `shelf` are shelves.
fn place_kind(graph: &LineGraph, index: usize) -> PlaceKind {
    let name = graph.nodes[index].name.as_str();
    if name == "dock" || name.starts_with("dock_") {
        PlaceKind::Dock
    } else if name.starts_with("shelf") {
        PlaceKind::Shelf
    } else if graph.edges.iter().any(|&(a, b)| a == index || b == index) {
        PlaceKind::LineNode
    } else {
        PlaceKind::Waypoint
    }
}

impl WorldModel {
    /// The world model of `robot` read from its scene (exact positions in a simulator); `home`
    /// is where the task session started. The source is [`ModelSource::GroundTruth`].
    pub fn from_robot(robot: &dyn Robot, home: [f64; 3]) -> WorldModel {
        let world = robot.scene();
        let held = robot.manipulator_state().and_then(|(_, held)| held);
        let holding = held.and_then(|i| world.objects().get(i)).map(|o| o.name.clone());
        let pose = robot.pose();
        let robot_info = RobotInfo {
            name: robot.name().to_string(),
            pose: [pose.x, pose.y, pose.theta],
            home,
            holding,
            has_arm: robot.manipulator_state().is_some(),
            radius_m: robot.footprint_radius_m(),
        };
        let mut model = WorldModel::from_scene(world, robot_info);
        // A robot that draws its world in 3-D labels its bodies with what is written on them.
        for body in robot.bodies_3d().unwrap_or_default() {
            if let (Some(i), Some(label)) = (body.object, body.label)
                && let Some(o) = model.objects.get_mut(i)
            {
                o.title = Some(label);
            }
        }
        model
    }

    /// The world model of a scene for a robot described by `robot_info`.
    fn from_scene(world: &dyn Scene, robot_info: RobotInfo) -> WorldModel {
        let objects = world
            .objects()
            .iter()
            .enumerate()
            .map(|(i, o)| ObjectInfo {
                name: o.name.clone(),
                kind: o.kind.clone(),
                colour: o.colour_name.clone(),
                position: [o.pose.x, o.pose.y],
                size_m: 2.0 * o.shape.bounding_radius(),
                mass_kg: o.mass_kg,
                graspable: o.graspable,
                in_bin: world.bin_of(i).map(|b| world.bins()[b].name.clone()),
                held: o.held_by.is_some(),
                title: None,
            })
            .collect();
        let bins = world
            .bins()
            .iter()
            .map(|b| BinInfo { name: b.name.clone(), colour: b.colour_name.clone(), position: [b.pose.x, b.pose.y] })
            .collect();
        let graph = world.line_graph();
        let places = (0..graph.nodes.len())
            .map(|i| PlaceInfo {
                name: graph.nodes[i].name.clone(),
                position: [graph.nodes[i].position.x, graph.nodes[i].position.y],
                kind: place_kind(graph, i),
            })
            .collect();
        let mut fixtures: Vec<String> = FIXTURES.iter().map(|s| s.to_string()).collect();
        for o in world.objects().iter().filter(|o| !o.graspable) {
            if !fixtures.contains(&o.kind) {
                fixtures.push(o.kind.clone());
            }
        }
        let b = world.bounds();
        let solids = world
            .obstacles()
            .iter()
            .enumerate()
            .map(|(i, o)| SolidInfo {
                name: o.name.clone().unwrap_or_else(|| format!("obstacle {i}")),
                shape: o.shape.clone(),
                pose: [o.pose.x, o.pose.y, o.pose.theta],
            })
            .collect();
        WorldModel {
            source: ModelSource::GroundTruth,
            robot: robot_info,
            objects,
            bins,
            places,
            fixtures,
            bounds: Some([b.min.x, b.min.y, b.max.x, b.max.y]),
            solids,
        }
    }

    /// The perception world model: the robot's own state (pose from localization, what its
    /// gripper holds), the map's bins, places and fixed things, and only the objects in
    /// `perceived` (what the camera has detected so far). The scene's object list is not
    /// read. The source is [`ModelSource::Perception`].
    pub fn from_perception(robot: &dyn Robot, home: [f64; 3], perceived: &[ObjectInfo]) -> WorldModel {
        let mut model = WorldModel::from_robot(robot, home);
        // What the robot holds is its own state; the rest of the object list is unknown, and
        // so are the fixed things only the object list names.
        model.fixtures.truncate(FIXTURES.len());
        model.objects = perceived.to_vec();
        model.source = ModelSource::Perception;
        model
    }
}
