//! The task benchmark: every instruction of a list in N randomized worlds.
//!
//! Each world is the default room with the objects (and two distractors of kinds and colours no
//! singular instruction names) and the robot at positions drawn from the seed, so every
//! instruction has objects to act on. Every instruction runs from the same starting state of
//! its world. Worlds run in parallel; the result is the same for a seed.

use std::path::Path;

use ferrobot_core::{Pose2, seeded_stream};
use ferrobot_sim::{Object, Shape, Vec2, World};
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Result, TaskError};
use crate::exec::{Detector, RunOptions};
use crate::metrics::{TaskMetrics, aggregate};
use crate::report::NoObserver;
use crate::session::Session;
use crate::world::DEFAULT_WORLD_YAML;

/// Distractors added to randomized worlds: (colour, kind).
const DISTRACTORS: [(&str, &str); 2] = [("green", "ball"), ("yellow", "cube")];

/// A randomized version of the default world: object and robot positions (and which
/// distractors appear) drawn from `seed`.
pub fn random_world(seed: u64) -> Result<World> {
    let path = Path::new("worlds/home.yaml");
    let mut scenario = ferrobot_sim::parse_scenario(DEFAULT_WORLD_YAML, path)?;
    let mut rng = seeded_stream(seed, 0x7a5c);
    let mut bare = scenario.clone();
    bare.objects.clear();
    bare.robots.clear();
    let bare = World::new(bare, seed)?;
    let b = scenario.bounds;
    let graph = scenario.line_graph.clone();
    let keep_clear: Vec<Vec2> = scenario.bins.iter().map(|b| Vec2::new(b.pose.x, b.pose.y)).collect();
    let mut taken: Vec<Vec2> = Vec::new();
    let draw = |rng: &mut ferrobot_core::ChaCha8Rng, taken: &mut Vec<Vec2>, clearance: f64| -> Option<Vec2> {
        for _ in 0..2000 {
            let p = Vec2::new(
                b.min.x + 0.4 + (b.max.x - b.min.x - 0.8) * rng.random::<f64>(),
                b.min.y + 0.4 + (b.max.y - b.min.y - 0.8) * rng.random::<f64>(),
            );
            // Keep the floor lines drivable: the robot (0.105 m) must pass the object's edge.
            let on_line = graph.edges.iter().any(|&(i, j)| {
                segment_distance(p, graph.nodes[i].position, graph.nodes[j].position) < clearance + 0.05
            });
            let near_place = graph.nodes.iter().any(|n| n.position.distance(p) < 0.55);
            if bare.is_free(p, clearance)
                && !on_line
                && !near_place
                && keep_clear.iter().all(|c| c.distance(p) > 0.75)
                && taken.iter().all(|t| t.distance(p) > 0.6)
            {
                taken.push(p);
                return Some(p);
            }
        }
        None
    };
    let no_room =
        || TaskError::Parse { path: path.to_path_buf(), line: 0, message: "no room left for an object".into() };
    // The robot first, so objects keep their distance from it.
    let start = draw(&mut rng, &mut taken, 0.4).ok_or_else(no_room)?;
    let heading = std::f64::consts::TAU * rng.random::<f64>() - std::f64::consts::PI;
    if let Some(r) = scenario.robots.first_mut() {
        r.pose = Pose2::new(start.x, start.y, heading);
    }
    for o in &mut scenario.objects {
        let p = draw(&mut rng, &mut taken, 0.3 + o.shape.bounding_radius()).ok_or_else(no_room)?;
        o.pose = Pose2::new(p.x, p.y, std::f64::consts::PI * rng.random::<f64>());
    }
    for (colour, kind) in DISTRACTORS {
        if rng.random::<f64>() < 0.5 {
            continue;
        }
        let shape =
            if kind == "ball" { Shape::Circle { radius: 0.03 } } else { Shape::Box { width: 0.05, height: 0.05 } };
        let Some(p) = draw(&mut rng, &mut taken, 0.35) else { continue };
        scenario.objects.push(Object {
            name: format!("{colour}_{kind}"),
            kind: kind.into(),
            colour: ferrobot_sim::colour_by_name(colour).unwrap_or([128, 128, 128]),
            colour_name: Some(colour.into()),
            shape,
            pose: Pose2::new(p.x, p.y, 0.0),
            mass_kg: 0.1,
            graspable: true,
            held_by: None,
        });
    }
    scenario.name = format!("home_random_{seed}");
    Ok(World::new(scenario, seed)?)
}

/// Distance from a point to a segment (m).
fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 { ((p - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    p.distance(a + ab * t)
}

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

/// Runs every instruction in `worlds` randomized worlds (seeds `seed`, `seed + 1`, …) with the
/// given detector; returns the report and every task's metrics (world-major order).
pub fn run_bench(
    instructions: &[String],
    worlds: usize,
    seed: u64,
    detector: Detector,
) -> Result<(BenchReport, Vec<TaskMetrics>)> {
    let built: Vec<World> = (0..worlds).map(|k| random_world(seed.wrapping_add(k as u64))).collect::<Result<_>>()?;
    let options = RunOptions { measure_wall_clock: false, seed, detector, ..RunOptions::default() };
    let per_world: Vec<Vec<TaskMetrics>> = built
        .par_iter()
        .enumerate()
        .map(|(k, world)| {
            instructions
                .iter()
                .map(|text| {
                    let Ok(mut session) = Session::new(world.clone(), 0) else {
                        return TaskMetrics::parse_failure(text, k, "the world has no robot");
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
