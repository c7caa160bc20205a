//! What this build can do, choice by choice: the module or command behind each, the figure it
//! was measured at and where that figure is written down.
//!
//! The page offers exactly these choices, and validation accepts exactly these. A choice whose
//! `in_spec_run` is false is part of the build but not started by `ferrobot spec run` (its
//! `implemented_by` names the command that runs it); the page shows it greyed with that command.
//! The CLI's tests check the names against the crates that implement them (the grid planners
//! against `ferrobot_plan::grid::Algorithm`, the RL names against `ferrobot_learn::RUN_ALGOS`
//! and `RUN_ENVS`, …), so the catalogue cannot drift from the code.

use serde::Serialize;

/// One choice on the page.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Choice {
    /// The value a spec writes (`astar`).
    pub id: &'static str,
    /// What a person reads (`A*`).
    pub label: &'static str,
    /// What it is, in a phrase.
    pub summary: &'static str,
    /// The ferrobot module or command that implements it.
    pub implemented_by: &'static str,
    /// The measured figure, if there is one ("100 % optimal on …").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub figure: Option<&'static str>,
    /// Where the figure is written down (`README.md § …`), with the command that measures it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub source: Option<&'static str>,
    /// The robot kinds it applies to (empty: every kind).
    pub kinds: &'static [&'static str],
    /// Whether `ferrobot spec run` starts it (false: part of the build, run by `implemented_by`).
    pub in_spec_run: bool,
}

/// A sensor a robot kind has, at the rate it runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SensorChoice {
    /// The choice itself.
    #[serde(flatten)]
    pub choice: Choice,
    /// The rate the robot gives it at (Hz); `None`: on demand.
    pub rate_hz: Option<f64>,
}

/// An RL environment and the algorithms a training run pairs with it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnvChoice {
    /// The choice itself.
    #[serde(flatten)]
    pub choice: Choice,
    /// The algorithms `ferrobot rl train` runs on it.
    pub algorithms: &'static [&'static str],
}

/// The range a safety limit may be set in, for one robot kind.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LimitRange {
    /// The field of [`SafetySection`](crate::SafetySection).
    pub field: &'static str,
    /// What it limits, with the unit.
    pub label: &'static str,
    /// Smallest value accepted.
    pub min: f64,
    /// Largest value accepted (the robot's own limit where it has one).
    pub max: f64,
    /// The robot's own value when the spec leaves it unset.
    pub default: f64,
    /// The robot kinds it applies to.
    pub kinds: &'static [&'static str],
    /// What enforces it.
    pub implemented_by: &'static str,
}

/// Everything the page offers, section by section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Catalogue {
    /// This build's version.
    pub version: &'static str,
    /// `robot.kind`.
    pub robot_kinds: Vec<Choice>,
    /// `robot.world`.
    pub worlds: Vec<Choice>,
    /// `robot.sensors[].kind`.
    pub sensors: Vec<SensorChoice>,
    /// `perception.camera`.
    pub cameras: Vec<Choice>,
    /// `perception.detectors[]`.
    pub detectors: Vec<Choice>,
    /// `decision.framework`.
    pub decision_frameworks: Vec<Choice>,
    /// `planning.grid`.
    pub grid_planners: Vec<Choice>,
    /// `planning.sampling`.
    pub sampling_planners: Vec<Choice>,
    /// `planning.mapf`.
    pub mapf_solvers: Vec<Choice>,
    /// `learning.algorithm`.
    pub rl_algorithms: Vec<Choice>,
    /// `learning.env`.
    pub rl_envs: Vec<EnvChoice>,
    /// `swarm.shape`.
    pub formation_shapes: Vec<Choice>,
    /// `swarm.assignment`.
    pub assignments: Vec<Choice>,
    /// `deployment.target`.
    pub deployments: Vec<Choice>,
    /// `safety.*`.
    pub safety_limits: Vec<LimitRange>,
}

const MOBILE: &[&str] = &["mobile", "fleet"];
const MOBILE_ONLY: &[&str] = &["mobile"];
const ARM: &[&str] = &["arm"];
const SWARM: &[&str] = &["swarm"];
const FLEET: &[&str] = &["fleet"];
const DRIVEN: &[&str] = &["mobile", "arm", "fleet"];
const ALL: &[&str] = &[];

/// A shorthand for the table below.
#[allow(clippy::too_many_arguments)]
const fn choice(
    id: &'static str,
    label: &'static str,
    summary: &'static str,
    implemented_by: &'static str,
    figure: Option<&'static str>,
    source: Option<&'static str>,
    kinds: &'static [&'static str],
    in_spec_run: bool,
) -> Choice {
    Choice { id, label, summary, implemented_by, figure, source, kinds, in_spec_run }
}

const GRID_SOURCE: &str =
    "README.md § Maps and grid/graph planning (`ferrobot plan grid --algo … --json`, `ferrobot bench grid --json`)";
const RL_SOURCE: &str = "README.md § Learning (`ferrobot rl train … --json`)";
const SWARM_SOURCE: &str =
    "README.md § Swarms (`ferrobot swarm gallery --json`, `ferrobot swarm train-formation --json`)";

/// This build's catalogue.
pub fn catalogue() -> Catalogue {
    Catalogue {
        version: env!("CARGO_PKG_VERSION"),
        robot_kinds: vec![
            choice(
                "mobile",
                "Mobile robot (differential drive)",
                "a TurtleBot3 Burger-sized diff-drive robot with LiDAR, camera, odometry and a small arm, in the 2-D simulator, running plain-language tasks under the safety monitor",
                "ferrobot-sim SimulatedRobot + ferrobot-task Session (`ferrobot task run`)",
                Some(
                    "339/340 bench instructions done in 5 randomized worlds, 0 safety violations, mean 25.7 s simulated",
                ),
                Some("README.md § Plain-language tasks (`ferrobot bench tasks --worlds 5 --seed 1 --json`)"),
                ALL,
                true,
            ),
            choice(
                "arm",
                "Manipulator (UR5 + gripper)",
                "a UR5 with a parallel-jaw gripper at a table and a bookcase in the 3-D arm world (rapier3d), running the same plain-language tasks behind the robot seam",
                "ferrobot-sim3d ArmRobot + ferrobot-task Session (`ferrobot serve --robot arm`)",
                Some(
                    "grasp success 100 % (100/100), motion planning 100 %, pick-and-place 11.8 s mean, 0 safety violations",
                ),
                Some("README.md § The 3-D arm world (`ferrobot bench arm-tasks --json`)"),
                ALL,
                true,
            ),
            choice(
                "swarm",
                "Swarm (leader + followers)",
                "robots forming a shape around a leader that broadcasts the slots on a message bus; optimal assignment, ORCA between robots",
                "ferrobot-swarm run_formation (`ferrobot swarm form`)",
                Some(
                    "13 robots form line, circle, square and triangle with 0 collisions; assignment + ORCA 20/20 formations, 3.5 s to form",
                ),
                Some(SWARM_SOURCE),
                ALL,
                true,
            ),
            choice(
                "fleet",
                "Fleet (one process per robot)",
                "N robot processes on ROS 2 / Zenoh; tasks dispatched by cost (Hungarian), exactly once, handed on when a robot dies",
                "ferrobot-fleet Coordinator (`ferrobot fleet run`)",
                Some("8 robots, 40 tasks: 40/40 done, 0 collisions, makespan 47.7 s (2.55× faster than greedy)"),
                Some("README.md § A fleet across processes (`ferrobot bench fleet --json`)"),
                ALL,
                true,
            ),
        ],
        worlds: vec![
            choice(
                "home",
                "Home (6 × 4.5 m)",
                "the default world: rooms, a kitchen, a dock, coloured objects and bins",
                "crates/sim/worlds/home.yaml (`ferrobot_sim::home_world`)",
                None,
                None,
                MOBILE,
                true,
            ),
            choice(
                "pick-and-sort",
                "Pick-and-sort room (4.2 × 3.2 m)",
                "the pick-and-sort project's room: a graph of floor lines, coloured objects beside its nodes, bins of matching colours",
                "crates/sim/scenarios/pick_and_sort.yaml",
                None,
                None,
                MOBILE,
                true,
            ),
            choice(
                "bookshelf",
                "Bookshelf (3-D arm world)",
                "a UR5 at a table with books and a three-board bookcase",
                "ferrobot_sim3d::ArmWorld::bookshelf",
                None,
                None,
                ARM,
                true,
            ),
            choice(
                "open",
                "Open floor (10 × 10 m)",
                "an empty floor for large fleets",
                "crates/fleet/worlds/open.yaml",
                Some("50 robots, 100 tasks: 100/100 done once, 0 collisions, makespan 94.0 s"),
                Some("README.md § A fleet across processes"),
                FLEET,
                true,
            ),
            choice(
                "open-field",
                "Open field (formation)",
                "the formation's obstacle-free plane; robots start at seeded random positions",
                "ferrobot_swarm::FormationConfig",
                None,
                None,
                SWARM,
                true,
            ),
        ],
        sensors: vec![
            sensor(
                "lidar",
                "2-D LiDAR (360 beams, 3.5 m)",
                "the LDS-01's beams, ray-cast through an f64 BVH",
                "ferrobot-sim sensing (LidarSpec::LDS01)",
                Some("30–34 M rays/s on one core; exact to 1e-9 m"),
                Some("README.md § Simulation (`ferrobot bench sim --json`)"),
                MOBILE,
                Some(20.0),
            ),
            sensor(
                "camera",
                "First-person colour camera",
                "320 × 240, 62° forward camera (64 × 48 in the pick-and-sort room)",
                "ferrobot-sim sensing (CameraKind::FirstPerson)",
                None,
                None,
                MOBILE,
                Some(20.0),
            ),
            sensor(
                "odometry",
                "Wheel odometry",
                "integrated wheel speeds with seeded noise",
                "ferrobot-sim robot (OdometrySpec)",
                None,
                None,
                MOBILE,
                Some(20.0),
            ),
            sensor(
                "imu",
                "IMU (gyro)",
                "yaw rate with seeded noise",
                "ferrobot-sim robot (ImuSpec)",
                None,
                None,
                MOBILE,
                Some(20.0),
            ),
            sensor(
                "wrist-camera",
                "Wrist RGB-D camera",
                "320 × 240 RGB-D from the gripper, rendered by ferrobot-render",
                "ferrobot-sim3d camera.rs",
                Some("1.09 ms per 320 × 240 RGB-D frame"),
                Some("README.md § The 3-D arm world (`ferrobot bench arm-tasks --json`)"),
                ARM,
                None,
            ),
            sensor(
                "overhead-camera",
                "Overhead RGB-D camera",
                "320 × 240 RGB-D from above the table",
                "ferrobot-sim3d camera.rs",
                Some("1.04 ms per 320 × 240 RGB-D frame"),
                Some("README.md § The 3-D arm world (`ferrobot bench arm-tasks --json`)"),
                ARM,
                None,
            ),
            sensor(
                "force-torque",
                "Wrist force/torque sensor",
                "forces from contact impulses at the physics rate",
                "ferrobot-sim3d world.rs",
                Some("a block at rest reads m·g within 0.0003 %"),
                Some("README.md § The 3-D arm world (`ferrobot arm check --json`)"),
                ARM,
                Some(500.0),
            ),
            sensor(
                "joint-encoders",
                "Joint encoders",
                "the UR5's joint angles and torques",
                "ferrobot-sim3d world.rs",
                None,
                None,
                ARM,
                Some(500.0),
            ),
        ],
        cameras: vec![
            choice(
                "first-person",
                "First-person camera",
                "the robot's own forward camera: detections at the bearing of a colour blob",
                "ferrobot-task Detector::Camera",
                Some("mAP@0.5 0.955 through the robot's own camera (100 scenes, seed 1)"),
                Some("README.md § Perception (`ferrobot bench perception --camera first-person --json`)"),
                MOBILE_ONLY,
                true,
            ),
            choice(
                "overhead",
                "Top-down view around the robot",
                "the world model is built from camera detections only; Find searches viewpoints",
                "ferrobot-task Detector::Perception",
                Some("mAP@0.5 1.0 on 100 scenes; \"find the blue cube\" found after 40.4 s, within 1 mm"),
                Some(
                    "README.md § Perception and § Plain-language tasks (`ferrobot bench perception --scenes 100 --seed 1 --json`)",
                ),
                MOBILE_ONLY,
                true,
            ),
        ],
        detectors: vec![
            choice(
                "ground-truth",
                "Ground truth (line of sight)",
                "objects are seen when in line of sight within range, from the simulator's state",
                "ferrobot-task Detector::GroundTruth",
                None,
                None,
                ALL,
                true,
            ),
            choice(
                "colour-shape",
                "Colour segmentation + shape classifier",
                "colour segmentation, contours and a shape classifier on camera images",
                "ferrobot-perception (Detector::Camera / Detector::Perception)",
                Some("mAP@0.5 1.0 overhead, 0.955 first-person; 12.6 ms per image"),
                Some("README.md § Perception (`ferrobot bench perception --scenes 100 --seed 1 --json`)"),
                MOBILE_ONLY,
                true,
            ),
            choice(
                "grasp-cnn",
                "Grasp-quality CNN",
                "a CNN ranking parallel-jaw grasps on 32 × 32 depth patches",
                "ferrobot-perception grasp model (`ferrobot ml grasp`)",
                Some("held-out accuracy 0.981, AUC 0.996"),
                Some("README.md § Perception (`ferrobot ml grasp --samples 20000 --seed 1 --json`)"),
                ALL,
                false,
            ),
        ],
        decision_frameworks: vec![
            choice(
                "tasks",
                "Plain-language tasks → behavior tree",
                "English commands parsed into a TaskSpec, grounded in the world, built into a behavior tree of skills with recovery branches",
                "ferrobot-task (parse → resolve → tree → exec)",
                Some("99.4 % of 2,000 paraphrased instructions done as intended, 0 wrong actions"),
                Some(
                    "README.md § Plain-language tasks (`ferrobot bench tasks --instructions crates/task/instructions/paraphrases.txt --json`)",
                ),
                DRIVEN,
                true,
            ),
            choice(
                "behavior-tree",
                "Behavior tree (BT.CPP v4 XML)",
                "a tree you pick or upload, checked at load with line numbers and ticked with scripted leaves",
                "ferrobot-bt (`ferrobot bt run FILE --mock SPEC`)",
                Some("40 ns per node tick, 390× faster than py_trees"),
                Some("README.md § Behavior trees and state machines (`ferrobot bench bt --json`)"),
                ALL,
                true,
            ),
            choice(
                "leader-follower",
                "Leader–follower formation protocol",
                "the leader hears the followers' positions, assigns slots, broadcasts targets, monitors, and reassigns a silent follower's slot",
                "ferrobot-swarm formation (Listening → Moving → Monitoring → Done)",
                Some("13 robots, 4 shapes, 0 collisions; a silent follower's slot is reassigned"),
                Some(SWARM_SOURCE),
                SWARM,
                true,
            ),
            choice(
                "fsm",
                "Finite-state machine",
                "states and guarded transitions; the spec's events are replayed through it",
                "ferrobot-bt StateMachine",
                None,
                None,
                ALL,
                true,
            ),
        ],
        grid_planners: vec![
            choice(
                "astar",
                "A*",
                "8-connected A* with √2 diagonals, no corner cutting; the task layer's NavigateTo plans with it",
                "ferrobot-plan grid::AStar (ferrobot-task navigate)",
                Some(
                    "100 % optimal on the shipped MovingAI maps (929/929 on dao/arena2); 4.07× the `pathfinding` crate's A*",
                ),
                Some(GRID_SOURCE),
                MOBILE,
                true,
            ),
            choice(
                "jps",
                "Jump Point Search",
                "block-based JPS, 64 cells per word",
                "ferrobot-plan grid (`ferrobot plan grid --algo jps`)",
                Some("100 % optimal; 18.0× our A* on dao/arena2 (0.031 ms per path)"),
                Some(GRID_SOURCE),
                MOBILE,
                false,
            ),
            choice(
                "dijkstra",
                "Dijkstra",
                "uniform-cost search",
                "ferrobot-plan grid (`ferrobot plan grid --algo dijkstra`)",
                Some("100 % optimal; 1,154 ms for arena2's 929 scenarios (A*: 387)"),
                Some(GRID_SOURCE),
                MOBILE,
                false,
            ),
            choice(
                "theta-star",
                "Theta* (any-angle)",
                "any-angle paths over the grid",
                "ferrobot-plan grid (`ferrobot plan grid --algo theta-star`)",
                Some("never longer than the 8-connected optimum on every shipped scenario"),
                Some(GRID_SOURCE),
                MOBILE,
                false,
            ),
            choice(
                "dstar-lite",
                "D* Lite (incremental)",
                "replans as cells turn out blocked",
                "ferrobot-plan grid (`ferrobot bench replan`)",
                Some("5.7–6.5× faster than a fresh A* per replan, 20× fewer expansions"),
                Some("README.md § Maps and grid/graph planning (`ferrobot bench replan --json`)"),
                MOBILE,
                false,
            ),
        ],
        sampling_planners: vec![
            choice(
                "rrt-connect",
                "RRT-Connect",
                "bidirectional RRT with shortcutting; the arm's motion planner (gripper and load as capsules)",
                "ferrobot-plan sampling (ferrobot-sim3d plan.rs)",
                Some(
                    "arm motion planning 100 % of 100 random poses, median 3.0–3.8 ms; OMPL env1 9.9 µs vs OMPL's 55.9 µs",
                ),
                Some(
                    "README.md § The 3-D arm world and § Motion planning (`ferrobot bench arm-tasks --json`, `ferrobot bench sample --json`)",
                ),
                ARM,
                true,
            ),
            choice(
                "rrt-star",
                "RRT*",
                "asymptotically optimal RRT",
                "ferrobot-plan sampling (`ferrobot plan sample --planner rrt-star`)",
                Some("21.83 mean within 1 s on env1 (optimum 21.78)"),
                Some("README.md § Motion planning"),
                ARM,
                false,
            ),
            choice(
                "prm",
                "PRM",
                "probabilistic roadmap",
                "ferrobot-plan sampling (`ferrobot plan sample --planner prm`, `ferrobot kin cspace-prm`)",
                Some("2-DOF arm C-space: 400 nodes, 2,175 edges, path 2.80 rad"),
                Some("README.md § Motion planning (`ferrobot kin cspace-prm --json`)"),
                ARM,
                false,
            ),
        ],
        mapf_solvers: vec![
            choice(
                "lacam",
                "LaCAM (PIBT with swap)",
                "multi-agent path finding, the default solver",
                "ferrobot-swarm mapf (`ferrobot swarm mapf --solver lacam`)",
                Some("461 agents on random-32-32-10 in 5–9 ms, 0 conflicts; warehouse 1,000 agents 5/5"),
                Some("README.md § Swarms (`ferrobot swarm mapf … --json`)"),
                SWARM,
                false,
            ),
            choice(
                "cbs",
                "Conflict-based search",
                "optimal MAPF",
                "ferrobot-swarm mapf (`ferrobot swarm mapf --solver cbs`)",
                Some("60 agents optimally in 2.6 s"),
                Some("README.md § Swarms"),
                SWARM,
                false,
            ),
            choice(
                "pp",
                "Prioritized planning",
                "agents planned one after another",
                "ferrobot-swarm mapf (`ferrobot swarm mapf --solver pp`)",
                None,
                None,
                SWARM,
                false,
            ),
        ],
        rl_algorithms: vec![
            choice(
                "q-learning",
                "Q-learning (tabular)",
                "tabular Q-learning",
                "ferrobot-learn tabular",
                None,
                None,
                ALL,
                true,
            ),
            choice("sarsa", "SARSA (tabular)", "tabular SARSA", "ferrobot-learn tabular", None, None, ALL, true),
            choice(
                "dqn",
                "DQN",
                "deep Q-network on the hand-written MLP",
                "ferrobot-learn dqn",
                Some("CartPole-v1 500 / 500 / 57.8 (seeds 0/1/2, 50 k steps); update 2.25× faster than SB3"),
                Some(RL_SOURCE),
                ALL,
                true,
            ),
            choice(
                "double-dqn",
                "Double DQN",
                "DQN with a double-Q target",
                "ferrobot-learn dqn",
                None,
                None,
                ALL,
                true,
            ),
            choice(
                "ppo",
                "PPO",
                "proximal policy optimization",
                "ferrobot-learn ppo",
                Some("CartPole-v1 500 / 500 / 500 (100 k steps)"),
                Some(RL_SOURCE),
                ALL,
                true,
            ),
            choice(
                "reinforce",
                "REINFORCE",
                "policy gradient with a learned baseline",
                "ferrobot-learn reinforce",
                Some("CartPole-v1 500.0 ± 0 (50 k steps)"),
                Some(RL_SOURCE),
                ALL,
                true,
            ),
            choice(
                "td3",
                "TD3",
                "twin delayed DDPG",
                "ferrobot-learn td3",
                Some("Pendulum-v1 −151.1 ± 81.3 (20 k steps); MountainCarContinuous 93.6–94.2 (zoo: 93.5)"),
                Some(RL_SOURCE),
                ALL,
                true,
            ),
            choice(
                "ddpg",
                "DDPG",
                "deep deterministic policy gradient",
                "ferrobot-learn td3 (DDPG settings)",
                Some("two-link-reach −4.93 ± 1.56, 5.3 cm final distance (20 k steps)"),
                Some(RL_SOURCE),
                ALL,
                true,
            ),
            choice(
                "sac",
                "SAC",
                "soft actor-critic",
                "ferrobot-learn sac",
                Some("Pendulum-v1 −148.5 ± 79.1 (20 k steps)"),
                Some(RL_SOURCE),
                ALL,
                true,
            ),
        ],
        rl_envs: vec![
            env(
                "gridworld",
                "Grid world",
                "a small grid navigation task",
                "ferrobot-env GridWorld",
                &["q-learning", "sarsa"],
            ),
            env(
                "pick-and-sort",
                "Pick-and-sort order",
                "the pick-and-sort robot's order of pick-ups (states n·2^m)",
                "ferrobot-env PickAndSort",
                &["q-learning", "sarsa"],
            ),
            env(
                "CartPole-v1",
                "CartPole-v1",
                "Gymnasium's CartPole, bit-exact",
                "ferrobot-env CartPole",
                &["dqn", "double-dqn", "ppo", "reinforce"],
            ),
            env(
                "Pendulum-v1",
                "Pendulum-v1",
                "Gymnasium's Pendulum, bit-exact",
                "ferrobot-env Pendulum",
                &["td3", "ddpg", "sac"],
            ),
            env(
                "MountainCarContinuous-v0",
                "MountainCarContinuous-v0",
                "Gymnasium's continuous mountain car, bit-exact",
                "ferrobot-env MountainCarContinuous",
                &["td3", "ddpg", "sac"],
            ),
            env(
                "two-link-reach",
                "Two-link arm reaching",
                "a 2-link arm reaching targets (Gymnasium Reacher's observation and reward)",
                "ferrobot-env TwoLinkReach",
                &["reinforce", "td3", "ddpg", "sac"],
            ),
        ],
        formation_shapes: ["line", "circle", "square", "triangle"]
            .into_iter()
            .map(|id| {
                choice(id, id, "a formation shape around the leader", "ferrobot-swarm Shape", None, None, SWARM, true)
            })
            .collect(),
        assignments: vec![
            choice(
                "hungarian",
                "Hungarian",
                "optimal slot assignment",
                "ferrobot-swarm AssignmentMethod::Hungarian",
                Some("assignment + ORCA: 20/20 formations, 0 collisions, 3.5 s"),
                Some(SWARM_SOURCE),
                SWARM,
                true,
            ),
            choice(
                "auction",
                "Auction",
                "Bertsekas' auction",
                "ferrobot-swarm AssignmentMethod::Auction",
                None,
                None,
                SWARM,
                true,
            ),
        ],
        deployments: vec![
            choice(
                "in-process",
                "In-process simulation",
                "the robot, its world and the task layer in one process",
                "ferrobot-sim / ferrobot-sim3d / ferrobot-swarm",
                Some("the simulator runs ~3,000× faster than real time"),
                Some("README.md § Simulation (`ferrobot sim run … --json`)"),
                &["mobile", "arm", "swarm"],
                true,
            ),
            choice(
                "ros2-zenoh",
                "ROS 2 over Zenoh",
                "the robot as its own process on rmw_zenoh's wire; the task layer reaches it only over ROS 2",
                "ferrobot-ros + ferrobot-fleet agent (`ferrobot fleet run --robots 1`)",
                Some("0 of 5,000 reliable messages lost; latency p50 0.14–0.27 ms"),
                Some("README.md § ROS 2 over Zenoh (`ferrobot bench ros --json`)"),
                MOBILE_ONLY,
                true,
            ),
            choice(
                "fleet",
                "Fleet of robot processes",
                "a Zenoh router, a world process and one agent process per robot; the dispatcher in this process",
                "ferrobot-fleet (`ferrobot fleet run`)",
                Some("8 robots, 40 tasks: 40/40, makespan 47.7 s"),
                Some("README.md § A fleet across processes (`ferrobot bench fleet --json`)"),
                FLEET,
                true,
            ),
        ],
        safety_limits: vec![
            limit("max_speed_mps", "largest forward speed (m/s)", 0.02, 0.22, 0.22, MOBILE),
            limit("max_yaw_rate_radps", "largest yaw rate (rad/s)", 0.1, 2.84, 1.5, MOBILE),
            limit("max_accel_mps2", "largest forward acceleration (m/s²)", 0.1, 2.5, 1.0, MOBILE),
            limit("min_clearance_m", "smallest clearance ahead (m)", 0.0, 0.3, 0.04, MOBILE),
            limit("max_grip_force_n", "largest gripper force (N)", 1.0, 20.0, 20.0, MOBILE),
            limit("task_time_limit_s", "simulated time a task may take (s)", 1.0, 3600.0, 300.0, DRIVEN),
        ],
    }
}

#[allow(clippy::too_many_arguments)]
fn sensor(
    id: &'static str,
    label: &'static str,
    summary: &'static str,
    implemented_by: &'static str,
    figure: Option<&'static str>,
    source: Option<&'static str>,
    kinds: &'static [&'static str],
    rate_hz: Option<f64>,
) -> SensorChoice {
    SensorChoice { choice: choice(id, label, summary, implemented_by, figure, source, kinds, true), rate_hz }
}

fn env(
    id: &'static str,
    label: &'static str,
    summary: &'static str,
    implemented_by: &'static str,
    algorithms: &'static [&'static str],
) -> EnvChoice {
    EnvChoice { choice: choice(id, label, summary, implemented_by, None, None, ALL, true), algorithms }
}

fn limit(
    field: &'static str,
    label: &'static str,
    min: f64,
    max: f64,
    default: f64,
    kinds: &'static [&'static str],
) -> LimitRange {
    LimitRange {
        field,
        label,
        min,
        max,
        default,
        kinds,
        implemented_by: "ferrobot-task SafetyMonitor (RunOptions::limits), checked by the independent audit",
    }
}

impl Choice {
    /// Whether the choice applies to robots of `kind`.
    pub fn applies_to(&self, kind: &str) -> bool {
        self.kinds.is_empty() || self.kinds.contains(&kind)
    }
}
