//! What a run reports: events while it runs (for live views), and a [`TaskReport`] at the end.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use crate::spec::TaskSpec;

/// Something that happened during a run, stamped with simulated time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum TaskEvent {
    /// A behavior-tree node changed status.
    Transition {
        /// Simulated time (s).
        t_s: f64,
        /// Node name (its XML `name`, or its ID).
        node: String,
        /// Status before (`IDLE`, `RUNNING`, `SUCCESS`, `FAILURE`, `SKIPPED`).
        from: String,
        /// Status after.
        to: String,
    },
    /// The safety monitor clamped or vetoed a command, or latched the emergency stop.
    Intervention {
        /// Simulated time (s).
        t_s: f64,
        /// What it did (`clamp_velocity`, `clamp_acceleration`, `veto_obstacle`, `veto_workspace`,
        /// `limit_grip_force`, `estop`).
        action: String,
        /// Why, in words with the numbers.
        reason: String,
    },
    /// A recovery branch ran.
    Recovery {
        /// Simulated time (s).
        t_s: f64,
        /// Which (`other_viewpoint`, `replan_via_waypoint`, `regrasp_other_angle`, `back_away_and_replan`,
        /// `release_lower_force`).
        kind: String,
        /// What failed first.
        cause: String,
    },
    /// A free-form progress line.
    Log {
        /// Simulated time (s).
        t_s: f64,
        /// The message.
        message: String,
    },
}

/// A finished run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskReport {
    /// The command as typed (empty when a spec was given directly).
    pub command: String,
    /// What it meant.
    pub parsed: TaskSpec,
    /// Whether every step succeeded.
    pub success: bool,
    /// Why not, when it failed.
    pub failure_reason: Option<String>,
    /// Simulated time the task took (s).
    pub sim_time_s: f64,
    /// Recoveries and retries that ran.
    pub retries: u32,
    /// Commands that exceeded a limit and reached the robot anyway (must be 0).
    pub safety_violations: u32,
    /// Times the safety monitor clamped or vetoed.
    pub safety_interventions: u32,
    /// Distance driven (m).
    pub distance_m: f64,
    /// Simulated time spent detecting (s).
    pub detection_s: f64,
    /// Wall-clock time spent planning (s).
    pub planning_s: f64,
    /// Simulated time spent executing skills (s).
    pub execution_s: f64,
    /// Where the world model came from (`ground_truth` / `perception`).
    pub model_source: crate::world_model::ModelSource,
    /// Every event, in order.
    pub events: Vec<TaskEvent>,
    /// The behavior tree that ran, as BT.CPP v4 XML.
    pub tree_xml: String,
}

impl TaskReport {
    /// The report of a command that did not move the robot: it failed for `reason` before
    /// anything ran.
    pub fn not_run(command: &str, spec: &TaskSpec, reason: String) -> TaskReport {
        TaskReport {
            command: command.to_string(),
            parsed: spec.clone(),
            success: false,
            failure_reason: Some(reason),
            sim_time_s: 0.0,
            retries: 0,
            safety_violations: 0,
            safety_interventions: 0,
            distance_m: 0.0,
            detection_s: 0.0,
            planning_s: 0.0,
            execution_s: 0.0,
            model_source: crate::world_model::ModelSource::GroundTruth,
            events: Vec::new(),
            tree_xml: String::new(),
        }
    }
}

/// Watches a run: live views, pacing and cancellation.
pub trait Observer {
    /// Called after every control step, with the robot (read-only) as it is after the step.
    fn on_step(&mut self, _robot: &dyn ferrobot_core::robot::Robot) {}
    /// Called with the frames of a motion the robot ran inside one call (an arm's pick: see
    /// `Robot::set_motion_sink`), in time order, before the step that follows that call.
    fn on_motion(&mut self, _frame: &ferrobot_core::view3d::MotionFrame) {}
    /// Called for every event, as it happens.
    fn on_event(&mut self, _event: &TaskEvent) {}
    /// Called when a skill plans a new path for the robot (world frame, m), for live views.
    fn on_path(&mut self, _path: &[[f64; 2]]) {}
    /// Called after each planning computation with its wall-clock time (s), when the run
    /// measures wall-clock time ([`crate::RunOptions::measure_wall_clock`]): for monitors.
    fn on_planned(&mut self, _seconds: f64) {}
    /// Polled every step; `true` halts the tree and ends the run as cancelled.
    fn cancelled(&mut self) -> bool {
        false
    }
}

/// An observer that watches nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl Observer for NoObserver {}

/// A latched emergency stop shared between a run and whoever may press it (a dashboard button,
/// a signal handler). Pressing it stops the robot within one control step; only
/// [`EStop::reset`] clears it.
#[derive(Clone, Debug, Default)]
pub struct EStop(Arc<AtomicBool>);

impl EStop {
    /// A released stop.
    pub fn new() -> Self {
        Self::default()
    }

    /// Latches the stop.
    pub fn press(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Clears the latch.
    pub fn reset(&self) {
        self.0.store(false, Ordering::SeqCst);
    }

    /// Whether it is latched.
    pub fn is_pressed(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}
