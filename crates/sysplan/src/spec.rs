//! The system spec: what the planner page edits, what `ferrobot spec` reads, as YAML or JSON.
//!
//! Every section maps onto something this build has (the [catalogue](crate::catalogue)); the
//! field names are the paths validation errors use (`perception.detectors[0]`).

use serde::{Deserialize, Serialize};

/// A robot's AI stack: the robot, what it perceives, how it decides, plans and learns, its
/// safety limits and where it runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SystemSpec {
    /// The system's name ("Delivery robot").
    pub name: String,
    /// What it is for, in a sentence or two.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Remarks carried into the exports: what was substituted and why, open questions.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// The robot (or robots).
    pub robot: RobotSection,
    /// What it perceives with.
    #[serde(default)]
    pub perception: PerceptionSection,
    /// How it decides what to do.
    pub decision: DecisionSection,
    /// Which planners it uses.
    #[serde(default)]
    pub planning: PlanningSection,
    /// A training run to start, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub learning: Option<LearningSection>,
    /// A swarm's formation (for `robot.kind: swarm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swarm: Option<SwarmSection>,
    /// Safety limits; unset fields keep the robot's own.
    #[serde(default)]
    pub safety: SafetySection,
    /// Where it runs.
    #[serde(default)]
    pub deployment: DeploymentSection,
}

/// The robot: its kind, how many, the world it lives in, its sensors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// `mobile`, `arm`, `swarm` or `fleet` (see the catalogue).
    pub kind: String,
    /// Robots: 1 for `mobile` and `arm`, the fleet's or swarm's size otherwise (the swarm's
    /// leader included).
    #[serde(default = "one")]
    pub count: usize,
    /// A world of the catalogue (`home`, `pick-and-sort`, `bookshelf`, …) or a scenario YAML
    /// file, relative to the spec's folder; unset: the kind's default world.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world: Option<String>,
    /// Seed of the world (noise, randomization) and of every random process the spec starts.
    #[serde(default)]
    pub seed: u64,
    /// The sensors the system relies on; each must be one the robot has.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sensors: Vec<SensorSpec>,
}

fn one() -> usize {
    1
}

/// One sensor and the rate the system expects of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// `lidar`, `camera`, `odometry`, `imu`, `wrist-camera`, `overhead-camera`, `force-torque`, …
    pub kind: String,
    /// The rate the system expects (Hz); unset: whatever the robot gives.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
}

/// Perception: which detectors, from which camera.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerceptionSection {
    /// The camera detections come from (`first-person`, `overhead`); unset: the detector's own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<String>,
    /// Detectors (`colour-shape`, `ground-truth`); empty: ground truth.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub detectors: Vec<String>,
}

/// Decision making: plain-language tasks, a behavior tree, or a state machine.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecisionSection {
    /// `tasks`, `behavior-tree` or `fsm`.
    pub framework: String,
    /// Plain-language tasks, run one after the other (`tasks`; also the tasks a fleet gets).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tasks: Vec<String>,
    /// The tree (`behavior-tree`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub behavior_tree: Option<BehaviorTreeSpec>,
    /// The machine (`fsm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fsm: Option<FsmSpec>,
}

/// A BehaviorTree.CPP v4 tree: a file or the XML itself, ticked with scripted leaves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BehaviorTreeSpec {
    /// The tree file, relative to the spec's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// The tree's XML inline (what the page's upload writes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub xml: Option<String>,
    /// The scripted leaves: ferrobot-bt's mock specification (JSON object), inline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mock: Option<serde_json::Value>,
    /// The tree to run (default: the file's main tree).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tree: Option<String>,
}

/// A finite-state machine: states, transitions, and the events to replay through it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FsmSpec {
    /// The state it starts in.
    pub initial: String,
    /// Transitions: in state `from`, event `event` leads to `to`.
    pub transitions: Vec<FsmTransitionSpec>,
    /// Events delivered in order when the spec runs.
    #[serde(default)]
    pub events: Vec<String>,
    /// The state the run should end in (checked when given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expect_final: Option<String>,
}

/// One transition of an [`FsmSpec`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FsmTransitionSpec {
    /// The state it leaves.
    pub from: String,
    /// The event that fires it.
    pub event: String,
    /// The state it enters.
    pub to: String,
}

/// Planners: one per kind of problem the system has.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanningSection {
    /// Grid planner for driving (`astar`, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<String>,
    /// Sampling planner for an arm or an SE(2) body (`rrt-connect`, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampling: Option<String>,
    /// Multi-agent path finding (`lacam`, `cbs`, `pp`, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mapf: Option<String>,
}

/// A training run: algorithm, environment and budget.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearningSection {
    /// An algorithm of `ferrobot rl train` (`q-learning`, `dqn`, `td3`, …).
    pub algorithm: String,
    /// An environment of `ferrobot rl train` (`pick-and-sort`, `CartPole-v1`, …).
    pub env: String,
    /// The budget in environment steps.
    pub steps: usize,
    /// Evaluation episodes after training.
    #[serde(default = "default_eval_episodes")]
    pub eval_episodes: usize,
}

fn default_eval_episodes() -> usize {
    10
}

/// A swarm's formation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwarmSection {
    /// `line`, `circle`, `square`, `triangle`.
    pub shape: String,
    /// Slot assignment: `hungarian` or `auction`.
    #[serde(default = "default_assignment")]
    pub assignment: String,
    /// Simulated time the formation may take (s).
    #[serde(default = "default_formation_limit")]
    pub time_limit_s: f64,
}

fn default_assignment() -> String {
    "hungarian".into()
}

fn default_formation_limit() -> f64 {
    120.0
}

/// Safety limits the run enforces (through the task layer's safety monitor); an unset field
/// keeps the robot's own limit.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetySection {
    /// Largest forward speed (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed_mps: Option<f64>,
    /// Largest yaw rate (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_yaw_rate_radps: Option<f64>,
    /// Largest forward acceleration (m/s²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_accel_mps2: Option<f64>,
    /// Smallest clearance to an obstacle ahead (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_clearance_m: Option<f64>,
    /// Largest gripper force (N).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_grip_force_n: Option<f64>,
    /// Simulated time a task may take before it fails (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task_time_limit_s: Option<f64>,
}

/// Where the system runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeploymentSection {
    /// `in-process`, `ros2-zenoh` or `fleet`.
    #[serde(default = "default_target")]
    pub target: String,
}

fn default_target() -> String {
    "in-process".into()
}

impl Default for DeploymentSection {
    fn default() -> Self {
        DeploymentSection { target: default_target() }
    }
}
