//! What the fleet's processes say to each other, on three ROS 2 topics of
//! `std_msgs/msg/String` carrying JSON (as the robots' `manipulator/*` topics do): any ROS 2
//! tool can watch them (`ros2 topic echo /fleet/status`), and no custom message package has to
//! be installed on the robots' side.
//!
//! - [`STATUS_TOPIC`]: every agent, 10 times a second: where it is, how fast it goes, what it
//!   runs, which narrow passage it claims. The other agents avoid it from this; the dispatcher
//!   reads its state and acknowledgements from it.
//! - [`ASSIGNMENT_TOPIC`]: the dispatcher, to one agent by name: run this attempt of this
//!   task. Sent again until the agent's status shows it (a lost message costs a repeat, never
//!   the task); an attempt not started by its deadline is never started.
//! - [`RESULT_TOPIC`]: an agent, when an attempt ends: success or the failure's reason, with
//!   the task layer's report of the run.
//! - [`CONTROL_TOPIC`]: the dispatcher, to one agent or all: cancel this attempt, press or
//!   release the emergency stop. Sent again while it has not taken effect.

use ferrobot_task::{TaskReport, TaskSpec};
use serde::{Deserialize, Serialize};

/// The agents' states, 10 Hz.
pub const STATUS_TOPIC: &str = "/fleet/status";
/// The dispatcher's assignments.
pub const ASSIGNMENT_TOPIC: &str = "/fleet/assignments";
/// The agents' results.
pub const RESULT_TOPIC: &str = "/fleet/results";
/// The dispatcher's cancellations and emergency stops.
pub const CONTROL_TOPIC: &str = "/fleet/control";
/// The dispatcher's node name (agents watch its liveliness token).
pub const DISPATCHER_NODE: &str = "fleet_dispatcher";
/// Prefix of an agent's node name: `fleet_agent_<robot>`.
pub const AGENT_NODE_PREFIX: &str = "fleet_agent_";

/// The node name of robot `robot`'s agent.
pub fn agent_node_name(robot: &str) -> String {
    format!("{AGENT_NODE_PREFIX}{}", robot.replace(|c: char| !c.is_ascii_alphanumeric() && c != '_', "_"))
}

/// Which attempt of which task.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct AttemptId {
    /// The task (the dispatcher's number, from 0).
    pub task: u32,
    /// The attempt (from 1; a new one each time the task is handed out again).
    pub attempt: u32,
}

/// What an agent is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AgentState {
    /// Waiting for a task.
    Idle,
    /// Running one.
    Busy,
    /// Running one, held back for another robot at a narrow passage.
    Holding,
}

/// A narrow passage an agent claims (it is in it, or about to enter it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LaneClaim {
    /// The passage's number on the floor plan (every agent computes the same plan from the
    /// same map).
    pub lane: u32,
    /// When the claim began (s, Unix time): the earlier claim wins.
    pub since_s: f64,
}

/// One agent's state, as it publishes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentStatus {
    /// The robot's name.
    pub robot: String,
    /// When (s, Unix time).
    pub stamp_s: f64,
    /// Where it is in the map frame: x, y (m), yaw (rad).
    pub pose: [f64; 3],
    /// Its velocity in the map frame (m/s).
    pub velocity: [f64; 2],
    /// Its footprint radius (m).
    pub radius_m: f64,
    /// What it does.
    pub state: AgentState,
    /// The attempt it runs, if any.
    pub running: Option<AttemptId>,
    /// The last attempt it finished (so a dispatcher that missed the result can still see it).
    pub finished: Option<AttemptId>,
    /// The passage it claims.
    pub claim: Option<LaneClaim>,
    /// Where its path ends, while it runs a task (m): an idle robot standing there makes way.
    #[serde(default)]
    pub goal: Option<[f64; 2]>,
    /// Attempts it has finished since it started.
    pub done: u32,
    /// The path it follows, while it runs a task (m, at most [`STATUS_PATH_POINTS`] points,
    /// its end exact): for live views.
    #[serde(default)]
    pub path: Vec<[f64; 2]>,
}

/// Most points of a path an agent's status carries (its path thinned evenly).
pub const STATUS_PATH_POINTS: usize = 32;

/// `path` thinned to at most [`STATUS_PATH_POINTS`] points, keeping its first and last.
pub fn thin_path(path: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let n = path.len();
    if n <= STATUS_PATH_POINTS {
        return path.to_vec();
    }
    let last = STATUS_PATH_POINTS - 1;
    (0..STATUS_PATH_POINTS).map(|i| path[i * (n - 1) / last]).collect()
}

/// The dispatcher's order to one agent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Assignment {
    /// Whose it is.
    pub robot: String,
    /// Which attempt.
    pub id: AttemptId,
    /// The task as the person said it.
    pub command: String,
    /// The task, parsed (the agent parses `command` itself when absent).
    pub spec: Option<TaskSpec>,
    /// Not to be started after this (s, Unix time): the dispatcher hands the task to another
    /// robot only after this has passed, so one attempt is never started twice.
    pub start_by_s: f64,
}

/// How an attempt ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttemptResult {
    /// Who ran it.
    pub robot: String,
    /// Which attempt.
    pub id: AttemptId,
    /// Whether the task was done.
    pub success: bool,
    /// Why not.
    pub reason: Option<String>,
    /// How long it ran (s).
    pub duration_s: f64,
    /// How far the robot drove (m).
    pub distance_m: f64,
    /// Safety monitor interventions during it.
    pub safety_violations: u32,
    /// The task layer's report of the run (its tree, events and figures), when it ran.
    #[serde(default)]
    pub report: Option<TaskReport>,
}

/// The dispatcher's order to stop something.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Control {
    /// Whom it is for (`None`: every agent).
    pub robot: Option<String>,
    /// Stop this attempt (it ends as failed with the reason; one not started yet never starts).
    #[serde(default)]
    pub cancel: Option<AttemptId>,
    /// Why (for the attempt's reason).
    #[serde(default)]
    pub reason: Option<String>,
    /// Press (`true`) or release (`false`) the emergency stop.
    #[serde(default)]
    pub estop: Option<bool>,
}

/// Seconds since the Unix epoch now.
pub fn now_s() -> f64 {
    ferrobot_ros::wire::system_time_ns() as f64 * 1e-9
}
