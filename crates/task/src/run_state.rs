//! The shared state of one run: how it is done ([`RunOptions`]), the robot behind its safety
//! monitor, the planning map, the skills' parameters and progress, why a skill failed, and the
//! one path by which commands reach the robot. Everything above it (skills, recovery, the tree,
//! the control loop) reads and writes this state.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

use ferrobot_core::robot::Robot;
use ferrobot_core::scene::Scene;
use ferrobot_core::{Command, Vec2};
use serde::{Deserialize, Serialize};

use crate::faults::{FaultState, Faults};
use crate::grounded_plan::Destination;
use crate::guarded::GuardedRobot;
use crate::planning_map::PlanningMap;
use crate::report::TaskEvent;
use crate::safety::SafetyLimits;

/// How a run is done.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunOptions {
    /// Faults to inject.
    pub faults: Faults,
    /// Simulated time after which the run stops as failed (s).
    pub time_limit_s: f64,
    /// Seed recorded with the run (the executor itself makes no random choices; the world's
    /// noise comes from the world's seed).
    pub seed: u64,
    /// Measure planning in wall-clock time (`planning_s`); off, it reads 0 so that the same
    /// seed gives the same report bytes.
    pub measure_wall_clock: bool,
    /// Safety limits; `None` = [`SafetyLimits::for_robot`] of the world and robot.
    pub limits: Option<SafetyLimits>,
    /// How Detect decides that an object is seen.
    pub detector: Detector,
}

/// How the Detect skill sees.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Detector {
    /// Line of sight within range, from the simulator's state.
    #[default]
    GroundTruth,
    /// The robot's first-person camera image, colour-segmented by ferrobot-perception: the
    /// object is seen when a blob of its colour lies at its bearing.
    Camera,
    /// The perception world model: object positions, colours and types come only from camera
    /// images (a top-down view around the robot, colour-segmented and shape-classified by
    /// ferrobot-perception, projected into the world with the robot's pose), never from the
    /// simulator's object list. Find drives between viewpoints until the object is seen; Pick
    /// and Place still act through the simulator on the simulated object nearest the detection.
    Perception,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            faults: Faults::default(),
            time_limit_s: 300.0,
            seed: 0,
            measure_wall_clock: true,
            limits: None,
            detector: Detector::GroundTruth,
        }
    }
}

/// Why a skill failed: what recovery can address it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Cause {
    /// The planner found no path.
    NoPath,
    /// Something unexpected stands in the way.
    Blocked,
    /// The robot touched something.
    Collision,
    /// No progress for too long.
    Stuck,
    /// The object was not seen.
    NotDetected,
    /// The object was out of the arm's reach.
    OutOfReach,
    /// The grasp slipped.
    GraspFailed,
    /// The gripper force sensor tripped.
    ForceLimit,
    /// No recovery applies (not graspable, not on the lines, nothing to find).
    Fatal,
}

/// A skill's parameters, built from the plan; the tree's leaves name them by index.
#[derive(Clone, Debug)]
pub(crate) enum SkillSpec {
    /// Drive to a point.
    Navigate { goal: [f64; 2], label: String },
    /// Drive along the floor lines to a node.
    FollowLine { goal: [f64; 2], label: String },
    /// Drive to where object `object` can be seen, then look for it.
    Detect { object: usize },
    /// Approach object `object` so it is within reach, then grasp it.
    Pick { object: usize },
    /// Put what the robot holds down at a destination.
    Place { to: Destination },
    /// Stand still.
    Wait { seconds: f64 },
    /// Stop all motion.
    Stop,
    /// Drive onto the dock and dock.
    Dock { at: [f64; 2] },
    /// Drive to a viewpoint of an object (before detecting it).
    Approach { object: usize },
    /// Perception mode: look through the camera from viewpoint after viewpoint (`hints`, where
    /// perception saw a match before, first) until an object matching `query` is detected.
    Search { query: crate::spec::ObjectQuery, hints: Vec<[f64; 2]> },
}

/// What recoveries have changed for one skill.
#[derive(Clone, Debug, Default)]
pub(crate) struct Progress {
    /// Which approach / viewpoint angle to use next.
    pub angle: usize,
    /// A waypoint to plan through.
    pub via: Option<Vec2>,
    /// Recoveries run for this skill.
    pub recoveries: u32,
    /// Why the skill last failed.
    pub cause: Option<Cause>,
}

/// The shared state of one run.
pub(crate) struct Exec {
    /// The robot, behind its safety monitor: the executor holds no other handle on it.
    pub robot: GuardedRobot,
    pub map: PlanningMap,
    pub skills: Vec<SkillSpec>,
    pub progress: Vec<Progress>,
    /// The command the running leaf asked for this tick.
    pub pending: Option<Command>,
    pub events: Vec<TaskEvent>,
    pub failure: Option<String>,
    pub cause: Option<Cause>,
    pub faults: FaultState,
    pub retries: u32,
    pub interventions: u32,
    pub violations: u32,
    pub detection_s: f64,
    pub planning_s: f64,
    pub measure_wall_clock: bool,
    pub grip_force_n: f64,
    pub grasps: u32,
    /// Whether the monitor vetoed motion in the last command.
    pub vetoed: bool,
    /// Distance driven (m).
    pub distance_m: f64,
    pub detector: Detector,
    /// Objects perception has seen (the perception world model's object list).
    pub perceived: Vec<crate::world_model::ObjectInfo>,
    /// A path planned since the observer last heard of one.
    pub new_path: Option<Vec<Vec2>>,
    /// Wall-clock times of the planning computations the observer has not heard of yet (s).
    pub new_plans_s: Vec<f64>,
}

/// The default gripper force (N).
pub(crate) const GRIP_FORCE_N: f64 = 12.0;

impl Exec {
    pub fn new(robot: Box<dyn Robot>, options: &RunOptions, estop: crate::report::EStop) -> Exec {
        let radius = robot.footprint_radius_m();
        let b = robot.scene().bounds();
        let limits =
            options.limits.unwrap_or_else(|| SafetyLimits::for_robot([b.min.x, b.min.y], [b.max.x, b.max.y], radius));
        let map = PlanningMap::new(robot.scene(), radius, 0.02, 0.09);
        Exec {
            robot: GuardedRobot::new(robot, limits, estop),
            map,
            skills: Vec::new(),
            progress: Vec::new(),
            pending: None,
            events: Vec::new(),
            failure: None,
            cause: None,
            faults: FaultState::new(&options.faults),
            retries: 0,
            interventions: 0,
            violations: 0,
            detection_s: 0.0,
            planning_s: 0.0,
            measure_wall_clock: options.measure_wall_clock,
            grip_force_n: GRIP_FORCE_N,
            grasps: 0,
            vetoed: false,
            distance_m: 0.0,
            detector: options.detector,
            perceived: Vec::new(),
            new_path: None,
            new_plans_s: Vec::new(),
        }
    }

    /// The robot's clock (s): simulated time in a simulator.
    pub fn now(&self) -> f64 {
        self.robot.robot().time_s()
    }

    /// The control period (s).
    pub fn step_s(&self) -> f64 {
        self.robot.robot().step_s()
    }

    /// What the robot knows of the world.
    pub fn scene(&self) -> &dyn Scene {
        self.robot.scene()
    }

    /// The robot's footprint radius (m).
    pub fn radius_m(&self) -> f64 {
        self.robot.robot().footprint_radius_m()
    }

    /// The object the gripper holds.
    pub fn held(&self) -> Option<usize> {
        self.robot.holding()
    }

    pub fn log(&mut self, message: String) {
        let t_s = self.now();
        self.events.push(TaskEvent::Log { t_s, message });
    }

    /// Records a failure and its cause (what recovery may address).
    pub fn fail(&mut self, cause: Cause, message: String) {
        self.log(format!("failed: {message}"));
        self.cause = Some(cause);
        self.failure = Some(message);
    }

    pub fn intervene(&mut self, action: String, reason: String) {
        let t_s = self.now();
        self.interventions += 1;
        self.events.push(TaskEvent::Intervention { t_s, action, reason });
    }

    /// Starts timing a planning computation.
    pub fn plan_timer(&self) -> Option<Instant> {
        self.measure_wall_clock.then(Instant::now)
    }

    pub fn add_planning(&mut self, started: Option<Instant>) {
        if let Some(t) = started {
            let seconds = t.elapsed().as_secs_f64();
            self.planning_s += seconds;
            self.new_plans_s.push(seconds);
        }
    }

    /// The robot's pose.
    pub fn pose(&self) -> ferrobot_core::Pose2 {
        self.robot.pose()
    }

    /// Asks for a command this tick (the safety monitor filters it before it is sent). The
    /// request is first ramped to 90 % of the monitor's acceleration limits, as a motion
    /// profile would, so the monitor only has to step in when something is really wrong.
    pub fn command(&mut self, c: Command) {
        let l = self.robot.limits();
        let dt = self.step_s();
        let last = self.robot.monitor().last();
        let ramp = |prev: f64, want: f64, rise: f64| {
            let base = if prev * want > 0.0 { prev.abs() } else { 0.0 };
            if want.abs() > base + rise { want.signum() * (base + rise) } else { want }
        };
        let vx = ramp(last.vx, c.vx, 0.9 * l.max_linear_accel_mps2 * dt);
        let omega = ramp(last.omega, c.omega, 0.9 * l.max_angular_accel_radps2 * dt);
        self.pending = Some(Command { vx, vy: c.vy, omega });
    }

    /// Asks for a gripper force: limited by the monitor, checked independently. Returns the
    /// force that was applied (N).
    pub fn apply_grip_force(&mut self, requested_n: f64) -> f64 {
        let (force, intervention, violation) = self.robot.grip_force(requested_n);
        if let Some(i) = intervention {
            self.intervene(i.action, i.reason);
        }
        if let Some(v) = violation {
            self.violations += 1;
            self.log(format!("safety violation: {v}"));
        }
        force
    }

    /// The only way a motion command reaches the robot: through the monitor, then checked
    /// independently against the limits; what fails the check counts as a violation.
    pub fn send(&mut self) {
        let requested = self.pending.take().unwrap_or(Command::STOP);
        let outcome = self.robot.send(requested);
        self.vetoed = outcome.vetoed;
        for i in outcome.interventions {
            self.intervene(i.action, i.reason);
        }
        if !outcome.violations.is_empty() {
            self.violations += 1;
            let message = format!("safety violation: {}", outcome.violations.join("; "));
            self.log(message);
        }
        if let Some(e) = outcome.drive_error {
            self.log(format!("drive: {e}"));
        }
    }
}

/// Node transitions (name, from, to) collected during a tick, stamped by the control loop.
pub(crate) type TransitionBuffer = Arc<Mutex<Vec<(String, String, String)>>>;

/// The shared state, as the tree's leaves hold it.
pub(crate) type Shared = Arc<Mutex<Exec>>;

/// Locks the shared state; a poisoned lock (a panicking leaf) still gives the state back.
pub(crate) fn lock(shared: &Shared) -> MutexGuard<'_, Exec> {
    shared.lock().unwrap_or_else(|e| e.into_inner())
}
