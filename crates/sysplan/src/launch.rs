//! What a valid spec starts: the runs `ferrobot spec run` (and the server's Run) carry out.

use serde::Serialize;

use crate::spec::{FsmSpec, SafetySection, SystemSpec};

/// How the task layer's Detect skill sees (ferrobot-task's `Detector`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Sight {
    /// Line of sight from the simulator's state.
    GroundTruth,
    /// Colour blobs in the first-person camera.
    Camera,
    /// A world model built from camera detections only.
    Perception,
}

/// Where a tree's XML comes from.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TreeSource {
    /// A file, relative to the spec's folder.
    File(String),
    /// The XML itself.
    Xml(String),
}

/// One thing a spec starts.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "launch", rename_all = "snake_case")]
pub enum Launch {
    /// Plain-language tasks on one robot in this process, one after another.
    Tasks {
        /// `mobile` or `arm`.
        robot: String,
        /// The world (a catalogue name or a scenario file); `None`: the kind's default.
        world: Option<String>,
        /// Seed of the world.
        seed: u64,
        /// The tasks.
        tasks: Vec<String>,
        /// How Detect sees.
        sight: Sight,
        /// The limits to run under.
        safety: SafetySection,
    },
    /// Tasks for robot processes on ROS 2 / Zenoh (a fleet, or one robot deployed over ROS 2).
    FleetTasks {
        /// Robot processes.
        robots: usize,
        /// The world.
        world: Option<String>,
        /// Seed of the world and of generated tasks.
        seed: u64,
        /// The tasks.
        tasks: Vec<String>,
    },
    /// An RL training run.
    Training {
        /// Algorithm name.
        algorithm: String,
        /// Environment name.
        env: String,
        /// Budget in environment steps.
        steps: usize,
        /// Seed of the run.
        seed: u64,
        /// Evaluation episodes.
        eval_episodes: usize,
    },
    /// A swarm formation.
    Formation {
        /// Robots including the leader.
        robots: usize,
        /// Shape name.
        shape: String,
        /// Assignment name.
        assignment: String,
        /// Seed of the start positions.
        seed: u64,
        /// Simulated time limit (s).
        time_limit_s: f64,
    },
    /// A behavior tree ticked with scripted leaves.
    BehaviorTree {
        /// The tree.
        source: TreeSource,
        /// ferrobot-bt's mock specification.
        mock: Option<serde_json::Value>,
        /// The tree to run.
        tree: Option<String>,
    },
    /// A state machine fed the spec's events.
    StateMachine(FsmSpec),
}

impl Launch {
    /// A short name for reports (`tasks`, `training`, …).
    pub fn name(&self) -> &'static str {
        match self {
            Launch::Tasks { .. } => "tasks",
            Launch::FleetTasks { .. } => "fleet_tasks",
            Launch::Training { .. } => "training",
            Launch::Formation { .. } => "formation",
            Launch::BehaviorTree { .. } => "behavior_tree",
            Launch::StateMachine(_) => "state_machine",
        }
    }
}

/// What a spec starts, in order: its robot's runs (tasks, a fleet or a formation), its decision
/// artefact (a tree or a machine), then its training run. The spec is assumed valid
/// ([`validate`](crate::validate()) returned nothing).
pub fn launches(spec: &SystemSpec) -> Vec<Launch> {
    let mut out = Vec::new();
    let r = &spec.robot;
    let d = &spec.decision;
    match r.kind.as_str() {
        "swarm" => {
            if let Some(s) = &spec.swarm {
                out.push(Launch::Formation {
                    robots: r.count,
                    shape: s.shape.clone(),
                    assignment: s.assignment.clone(),
                    seed: r.seed,
                    time_limit_s: s.time_limit_s,
                });
            }
        }
        "fleet" => out.push(Launch::FleetTasks {
            robots: r.count,
            world: r.world.clone(),
            seed: r.seed,
            tasks: d.tasks.clone(),
        }),
        kind if !d.tasks.is_empty() => {
            if spec.deployment.target == "ros2-zenoh" {
                out.push(Launch::FleetTasks {
                    robots: 1,
                    world: r.world.clone(),
                    seed: r.seed,
                    tasks: d.tasks.clone(),
                });
            } else {
                let sight =
                    match (spec.perception.detectors.first().map(String::as_str), spec.perception.camera.as_deref()) {
                        (Some("colour-shape"), Some("overhead")) => Sight::Perception,
                        (Some("colour-shape"), _) => Sight::Camera,
                        _ => Sight::GroundTruth,
                    };
                out.push(Launch::Tasks {
                    robot: kind.to_string(),
                    world: r.world.clone(),
                    seed: r.seed,
                    tasks: d.tasks.clone(),
                    sight,
                    safety: spec.safety.clone(),
                });
            }
        }
        _ => {}
    }
    if let Some(bt) = &d.behavior_tree {
        let source = match (&bt.file, &bt.xml) {
            (Some(file), _) => TreeSource::File(file.clone()),
            (None, Some(xml)) => TreeSource::Xml(xml.clone()),
            (None, None) => TreeSource::Xml(String::new()),
        };
        out.push(Launch::BehaviorTree { source, mock: bt.mock.clone(), tree: bt.tree.clone() });
    }
    if let Some(fsm) = &d.fsm {
        out.push(Launch::StateMachine(fsm.clone()));
    }
    if let Some(l) = &spec.learning {
        out.push(Launch::Training {
            algorithm: l.algorithm.clone(),
            env: l.env.clone(),
            steps: l.steps,
            seed: r.seed,
            eval_episodes: l.eval_episodes,
        });
    }
    out
}
