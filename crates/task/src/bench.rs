//! The task benchmark: every instruction of a list in N randomized worlds.
//!
//! Each world is the default room with the objects (and two distractors of kinds and colours no
//! singular instruction names) and the robot at positions drawn from the seed, so every
//! instruction has objects to act on. Every instruction runs from the same starting state of
//! its world. Worlds run in parallel; the result is the same for a seed.

use std::path::Path;

use ferrobot_core::robot::Robot;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Result, TaskError};
use crate::metrics::{TaskMetrics, aggregate};
use crate::report::NoObserver;
use crate::run_state::{Detector, RunOptions};
use crate::session::Session;

/// Builds the robot of bench world `seed` in its starting state: called once per world to check
/// it, then once per instruction, so that every instruction starts from the same state.
pub type RobotFactory<'a> = dyn Fn(u64) -> std::result::Result<Box<dyn Robot>, String> + Sync + 'a;

/// Reads an instruction list: one per line; blank lines and `#` comments are skipped.
pub fn read_instructions(path: &Path) -> Result<Vec<String>> {
    let text =
        std::fs::read_to_string(path).map_err(|e| TaskError::Io { path: path.to_path_buf(), reason: e.to_string() })?;
    Ok(text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')).map(str::to_string).collect())
}

/// The benchmark's result (`ferrobot bench tasks --json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchReport {
    /// Instructions in the list.
    pub instructions: usize,
    /// Worlds.
    pub worlds: usize,
    /// Seed of the first world (world k uses seed + k).
    pub seed: u64,
    /// instructions × worlds.
    pub runs: usize,
    /// Runs that succeeded.
    pub completed: usize,
    /// completed / runs.
    pub completion_rate: f64,
    /// Commands that reached a robot over a limit, over all runs.
    pub safety_violations: u64,
    /// Clamps and vetoes over all runs.
    pub safety_interventions: u64,
    /// Recoveries over all runs.
    pub retries: u64,
    /// Mean simulated time of the runs that were understood (s).
    pub mean_task_s: f64,
    /// Their 95th percentile (s).
    pub p95_task_s: f64,
    /// Runs whose instruction was not understood (or was ambiguous) in that world.
    pub parse_failures: usize,
    /// How objects were detected.
    pub detector: Detector,
    /// Up to 20 failures: world, instruction, reason.
    pub failures: Vec<(usize, String, String)>,
}

/// Runs every instruction in `worlds` worlds (seeds `seed`, `seed + 1`, …, each built by
/// `make_robot`: for `ferrobot bench tasks`, randomized versions of the default world) with the
/// given detector; returns the report and every task's metrics (world-major order).
pub fn run_bench(
    instructions: &[String],
    worlds: usize,
    seed: u64,
    detector: Detector,
    make_robot: &RobotFactory<'_>,
) -> Result<(BenchReport, Vec<TaskMetrics>)> {
    let seeds: Vec<u64> = (0..worlds).map(|k| seed.wrapping_add(k as u64)).collect();
    for &s in &seeds {
        make_robot(s).map_err(|message| TaskError::BenchWorld { seed: s, message })?;
    }
    let options = RunOptions { measure_wall_clock: false, seed, detector, ..RunOptions::default() };
    let per_world: Vec<Vec<TaskMetrics>> = seeds
        .par_iter()
        .enumerate()
        .map(|(k, &world_seed)| {
            instructions
                .iter()
                .map(|text| {
                    let mut session = match make_robot(world_seed) {
                        Ok(robot) => Session::new(robot),
                        Err(e) => return TaskMetrics::parse_failure(text, k, &e),
                    };
                    match session.execute(text, &options, &mut NoObserver) {
                        Ok(report) => TaskMetrics::from_report(&report, k),
                        Err(c) => TaskMetrics::parse_failure(text, k, &c.error),
                    }
                })
                .collect()
        })
        .collect();
    let tasks: Vec<TaskMetrics> = per_world.into_iter().flatten().collect();
    let a = aggregate(&tasks);
    let failures = tasks
        .iter()
        .filter(|t| !t.success)
        .take(20)
        .map(|t| (t.world, t.command.clone(), t.failure_reason.clone().unwrap_or_default()))
        .collect();
    let report = BenchReport {
        instructions: instructions.len(),
        worlds,
        seed,
        runs: a.runs,
        completed: a.completed,
        completion_rate: a.completion_rate,
        safety_violations: a.safety_violations,
        safety_interventions: a.safety_interventions,
        retries: a.retries,
        mean_task_s: a.mean_task_s,
        p95_task_s: a.p95_task_s,
        parse_failures: a.parse_failures,
        detector,
        failures,
    };
    Ok((report, tasks))
}
