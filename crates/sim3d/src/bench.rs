//! `ferrobot bench arm-tasks`: the capstone's table, measured on the physics.
//!
//! - grasp success: attempts per object category (thin, medium, thick book; box; cylinder),
//!   each a fresh world with the object at a seeded random place and yaw on the table and the
//!   frictions and masses randomized; a success lifts it 15 cm and still holds it 1 s later;
//! - motion-planning success: random TCP poses with a collision-free IK solution in the shelf
//!   world, planned from home and checked along the whole timed trajectory;
//! - single-book pick-and-place, table → top board, in simulated seconds;
//! - faults: a slipping grasp (worn pads) and a book 2.5× heavier than declared, recovered or not,
//!   with the reasons;
//! - safety violations over everything, counted by the independent audit;
//! - physics speed with 40 books.

use std::time::Instant;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use serde::Serialize;

use crate::control::Arm;
use crate::error::Result;
use crate::skills;
use crate::spec::{self, ObjectKind, ObjectSpec, Placement, WorldSpec};
use crate::world::ArmWorld;

/// How much of the bench to run.
#[derive(Clone, Debug, Serialize)]
pub struct ArmBenchSettings {
    /// Grasp attempts per category.
    pub grasp_attempts: usize,
    /// Random poses for the planning figure.
    pub planning_targets: usize,
    /// Pick-and-place runs.
    pub pick_place_runs: usize,
    /// Runs per fault.
    pub fault_runs: usize,
    /// Simulated seconds of the 40-book physics-speed run.
    pub physics_seconds: f64,
    /// The seed everything draws from.
    pub seed: u64,
}

impl Default for ArmBenchSettings {
    fn default() -> Self {
        ArmBenchSettings {
            grasp_attempts: 20,
            planning_targets: 100,
            pick_place_runs: 9,
            fault_runs: 5,
            physics_seconds: 5.0,
            seed: 7,
        }
    }
}

/// One category's grasps.
#[derive(Clone, Debug, Serialize)]
pub struct GraspRow {
    /// The category.
    pub category: &'static str,
    /// Attempts made.
    pub attempts: usize,
    /// Of those, held after the lift and 1 s.
    pub successes: usize,
    /// successes / attempts.
    pub rate: f64,
    /// Grasps needed per success (1 = no regrasp).
    pub mean_tries: f64,
    /// Why the failures failed (seed: reason).
    pub failures: Vec<String>,
}

/// The planning figure.
#[derive(Clone, Debug, Serialize)]
pub struct PlanningRow {
    /// Random valid targets tried.
    pub targets: usize,
    /// Planned and checked clean (no collision, no limit violation along the trajectory).
    pub successes: usize,
    /// successes / targets.
    pub rate: f64,
    /// Median planning time (ms, wall clock).
    pub median_planning_ms: f64,
    /// Failures (target index: reason).
    pub failures: Vec<String>,
}

/// Pick-and-place runs.
#[derive(Clone, Debug, Serialize)]
pub struct PickPlaceRow {
    /// Runs.
    pub runs: usize,
    /// On the top board within 2 cm of the spot, released.
    pub successes: usize,
    /// Mean simulated time of the successful runs (s).
    pub mean_sim_s: f64,
    /// Longest successful run (s).
    pub max_sim_s: f64,
    /// Failures (run: reason).
    pub failures: Vec<String>,
}

/// One fault's runs.
#[derive(Clone, Debug, Serialize)]
pub struct FaultRow {
    /// The fault.
    pub fault: &'static str,
    /// Runs.
    pub runs: usize,
    /// Runs that ended holding the object.
    pub held: usize,
    /// Of those, runs that needed a recovery (a regrasp) to get there.
    pub recovered: usize,
    /// Every recovery's reason and every failure's, per run.
    pub reasons: Vec<String>,
}

/// The whole bench.
#[derive(Clone, Debug, Serialize)]
pub struct ArmBenchReport {
    /// The settings.
    pub settings: ArmBenchSettings,
    /// Grasps per category.
    pub grasp: Vec<GraspRow>,
    /// All categories together.
    pub grasp_rate: f64,
    /// Planning.
    pub planning: PlanningRow,
    /// Pick-and-place.
    pub pick_place: PickPlaceRow,
    /// Faults.
    pub faults: Vec<FaultRow>,
    /// Violating steps over every run, by the independent audit.
    pub safety_violations: u64,
    /// Safety stops by the monitor over every run.
    pub safety_stops: usize,
    /// Steps audited.
    pub audited_steps: u64,
    /// The 40-book world: simulated seconds per wall second on this machine (one core).
    pub physics_real_time_factor: f64,
    /// Bodies in that world.
    pub physics_bodies: usize,
    /// A 320 × 240 RGB-D frame of that world, median over the run (ms): overhead, wrist.
    pub render_median_ms: [f64; 2],
}

/// The categories: (name, kind, size).
pub const CATEGORIES: [(&str, ObjectKind, [f64; 3]); 5] = [
    ("thin book", ObjectKind::Book, [0.015, 0.11, 0.17]),
    ("medium book", ObjectKind::Book, [0.035, 0.12, 0.19]),
    ("thick book", ObjectKind::Book, [0.06, 0.13, 0.21]),
    ("box", ObjectKind::Box, [0.06, 0.08, 0.10]),
    ("cylinder", ObjectKind::Cylinder, [0.07, 0.07, 0.12]),
];

/// A world with one object of a category at a seeded place on the table.
fn single_object_world(kind: ObjectKind, size: [f64; 3], seed: u64) -> Result<ArmWorld> {
    let mut s: WorldSpec = spec::bookshelf();
    let mut rng = ferrobot_core::seeded_stream(seed, 0xB0);
    let xy = [rng.random_range(0.38..0.62), rng.random_range(-0.33..-0.08)];
    let yaw = rng.random_range(-0.6..0.6);
    s.objects = vec![ObjectSpec {
        name: "target".into(),
        kind,
        size_m: size,
        mass_kg: None,
        colour: "red".into(),
        title: None,
        friction: 0.6,
        on: Placement::Table { xy, yaw },
    }];
    s.randomize.friction = 0.1;
    s.randomize.mass = 0.1;
    ArmWorld::new(s, seed, None)
}

struct Tally {
    violations: u64,
    stops: usize,
    steps: u64,
}

impl Tally {
    fn add(&mut self, arm: &Arm) {
        self.violations += arm.audit.total();
        self.stops += usize::from(!arm.monitor.violations.is_empty());
        self.steps += arm.audit.steps;
    }
}

/// Picks the world's object 0 and holds it 1 s: the number of grasps it took, or why not.
fn pick_and_hold(arm: &mut Arm) -> std::result::Result<usize, String> {
    let report = skills::pick(arm, 0).map_err(|e| e.to_string())?;
    arm.hold(500).map_err(|e| e.to_string())?;
    if arm.world.held_object() != Some(0) {
        return Err("dropped it while holding".into());
    }
    Ok(report.attempts)
}

/// Runs the bench; `progress` hears each stage's name.
pub fn run_arm_bench(settings: &ArmBenchSettings, mut progress: impl FnMut(&str)) -> Result<ArmBenchReport> {
    let mut tally = Tally { violations: 0, stops: 0, steps: 0 };
    // Grasps.
    let mut grasp = Vec::new();
    for (c, (category, kind, size)) in CATEGORIES.iter().enumerate() {
        progress(category);
        let mut successes = 0;
        let mut tries = 0;
        let mut failures = Vec::new();
        for a in 0..settings.grasp_attempts {
            let seed = settings.seed.wrapping_mul(1000).wrapping_add((c * 100 + a) as u64);
            let mut world = single_object_world(*kind, *size, seed)?;
            let mut arm = Arm::new(&mut world);
            match pick_and_hold(&mut arm) {
                Ok(n) => {
                    successes += 1;
                    tries += n;
                }
                Err(e) => failures.push(format!("seed {seed}: {e}")),
            }
            tally.add(&arm);
        }
        grasp.push(GraspRow {
            category,
            attempts: settings.grasp_attempts,
            successes,
            rate: successes as f64 / settings.grasp_attempts.max(1) as f64,
            mean_tries: if successes > 0 { tries as f64 / successes as f64 } else { 0.0 },
            failures,
        });
    }
    let attempts: usize = grasp.iter().map(|g| g.attempts).sum();
    let grasp_rate = grasp.iter().map(|g| g.successes).sum::<usize>() as f64 / attempts.max(1) as f64;

    // Planning.
    progress("planning");
    let planning = planning_row(settings)?;

    // Pick and place: each table book onto a free spot of the top board.
    progress("pick and place");
    let books = ["red book", "green book", "blue book"];
    let spots = [0.08, 0.22, 0.36];
    let mut pp = PickPlaceRow { runs: 0, successes: 0, mean_sim_s: 0.0, max_sim_s: 0.0, failures: Vec::new() };
    let mut times = Vec::new();
    for run in 0..settings.pick_place_runs {
        let book = books[run % books.len()];
        let spot = spots[(run / books.len()) % spots.len()];
        let mut s = spec::bookshelf();
        s.randomize.position_m = 0.01;
        s.randomize.friction = 0.1;
        let mut world = ArmWorld::new(s, settings.seed.wrapping_add(run as u64), None)?;
        let index = world.object_index(book)?;
        let mut arm = Arm::new(&mut world);
        pp.runs += 1;
        let outcome = (|| -> std::result::Result<f64, String> {
            skills::pick(&mut arm, index).map_err(|e| e.to_string())?;
            skills::place_on_shelf(&mut arm, 2, spot).map_err(|e| e.to_string())?;
            let t = arm.world.time_s();
            arm.hold(250).map_err(|e| e.to_string())?;
            let p = arm.world.object_pose(index);
            let board = arm.world.spec().shelf.levels_m[2];
            let on_board = (p.translation.z - board - arm.world.objects()[index].half_extents[2]).abs() < 0.01;
            if !on_board || (p.translation.x - spot).abs() > 0.02 || arm.world.held_object().is_some() {
                return Err(format!(
                    "ended at ({:.3}, {:.3}, {:.3}), not on the top board at x = {spot}",
                    p.translation.x, p.translation.y, p.translation.z
                ));
            }
            Ok(t)
        })();
        match outcome {
            Ok(t) => {
                pp.successes += 1;
                times.push(t);
            }
            Err(e) => pp.failures.push(format!("run {run} ({book} → x {spot}): {e}")),
        }
        tally.add(&arm);
    }
    if !times.is_empty() {
        pp.mean_sim_s = times.iter().sum::<f64>() / times.len() as f64;
        pp.max_sim_s = times.iter().copied().fold(0.0, f64::max);
    }

    // Faults.
    progress("faults");
    let mut faults = Vec::new();
    for (fault, index) in [("slipping grasp (pads worn to mu 0.1)", 1usize), ("book 2.5 times as heavy as declared", 2)]
    {
        let mut row = FaultRow { fault, runs: 0, held: 0, recovered: 0, reasons: Vec::new() };
        for run in 0..settings.fault_runs {
            let (kind, size) = (CATEGORIES[index].1, CATEGORIES[index].2);
            let mut world = single_object_world(kind, size, settings.seed.wrapping_add(500 + run as u64))?;
            if index == 1 {
                world.set_pad_friction(0.1);
            } else {
                let m = world.objects()[0].mass_kg;
                world.set_object_mass(0, 2.5 * m);
            }
            let mut arm = Arm::new(&mut world);
            row.runs += 1;
            match skills::pick(&mut arm, 0) {
                Ok(r) => {
                    let held = arm.hold(500).is_ok() && arm.world.held_object() == Some(0);
                    row.held += usize::from(held);
                    if held && r.attempts > 1 {
                        row.recovered += 1;
                    }
                    row.reasons.push(format!(
                        "run {run}: {} after {} grasp(s){}",
                        if held { "held" } else { "dropped" },
                        r.attempts,
                        if r.recoveries.is_empty() { String::new() } else { format!(": {}", r.recoveries.join("; ")) }
                    ));
                }
                Err(e) => row.reasons.push(format!("run {run}: failed: {e}")),
            }
            tally.add(&arm);
        }
        faults.push(row);
    }

    // Physics speed with 40 books.
    progress("physics speed");
    let (physics_real_time_factor, physics_bodies, render_median_ms) = physics_speed(settings)?;

    Ok(ArmBenchReport {
        settings: settings.clone(),
        grasp,
        grasp_rate,
        planning,
        pick_place: pp,
        faults,
        safety_violations: tally.violations,
        safety_stops: tally.stops,
        audited_steps: tally.steps,
        physics_real_time_factor,
        physics_bodies,
        render_median_ms,
    })
}

fn planning_row(settings: &ArmBenchSettings) -> Result<PlanningRow> {
    let world = ArmWorld::bookshelf(settings.seed)?;
    let (planner, _) = crate::plan::planner(&world, None, None)?;
    let ur = ferrobot_kin::UrKinematics::from_chain(
        &crate::plan::planning_chain(world.spec().gripper.pad_length_m, None)?.0,
    )?;
    let base = world.world_from_base();
    let mut rng = ferrobot_core::seeded_stream(settings.seed, 0x91A);
    let mut row = PlanningRow { targets: 0, successes: 0, rate: 0.0, median_planning_ms: 0.0, failures: Vec::new() };
    let mut times = Vec::new();
    let mut draws = 0;
    while row.targets < settings.planning_targets && draws < 100 * settings.planning_targets.max(1) {
        draws += 1;
        // A position in front of and beside the arm, any orientation.
        let p = Vector3::new(rng.random_range(-0.2..0.8), rng.random_range(-0.6..0.7), rng.random_range(0.78..1.45));
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ));
        let tcp = Isometry3::from_parts(Translation3::from(p), q);
        let target = base.inverse() * tcp;
        // Valid: some IK solution within the limits and collision-free.
        let valid = ur.solve(&target).iter().any(|s| planner.is_valid(&s.joints));
        if !valid {
            continue;
        }
        let index = row.targets;
        row.targets += 1;
        let start = Instant::now();
        match planner.plan_to_pose(&world.spec().arm.home, &target, settings.seed.wrapping_add(index as u64)) {
            Ok(plan) if plan.check.collisions == 0 && plan.check.limit_violations == 0 => {
                row.successes += 1;
                times.push(start.elapsed().as_secs_f64() * 1000.0);
            }
            Ok(plan) => row.failures.push(format!(
                "target {index}: trajectory check found {} collisions, {} limit violations",
                plan.check.collisions, plan.check.limit_violations
            )),
            Err(e) => row.failures.push(format!("target {index}: {e}")),
        }
    }
    row.rate = row.successes as f64 / row.targets.max(1) as f64;
    row.median_planning_ms = ferrobot_core::stats::median(&times).unwrap_or(0.0);
    Ok(row)
}

/// The bookshelf with 40 books (30 more standing on the boards), stepped with the arm moving:
/// simulated seconds per wall second; then both cameras rendered every 0.1 s of a second run
/// (median ms per 320 × 240 RGB-D frame).
fn physics_speed(settings: &ArmBenchSettings) -> Result<(f64, usize, [f64; 2])> {
    let mut s = spec::bookshelf();
    let mut rng = ferrobot_core::seeded_stream(settings.seed, 0x40);
    // Free stretches of each board (x from, x to), clear of the bundled world's books.
    let stretches = [(0.25, 0.72), (0.45, 0.72), (-0.02, 0.50)];
    let mut added = 0;
    for (level, &(from, to)) in stretches.iter().enumerate() {
        let mut x = from;
        while added < 30 {
            let t: f64 = rng.random_range(0.012..0.05);
            let h: f64 = rng.random_range(0.15..0.26);
            let w = rng.random_range(0.6..0.75) * h;
            if x + t + 0.003 > to {
                break;
            }
            s.objects.push(ObjectSpec {
                name: format!("filler {added}"),
                kind: ObjectKind::Book,
                size_m: [t, w, h],
                mass_kg: None,
                colour: "grey".into(),
                title: None,
                friction: 0.6,
                on: Placement::Shelf { level, x: x + t / 2.0 + 0.003 },
            });
            x += t + 0.006;
            added += 1;
        }
    }
    let mut world = ArmWorld::new(s, settings.seed, None)?;
    let bodies = world.objects().len();
    let steps = (settings.physics_seconds / world.dt_s()).round() as u64;
    let home = world.spec().arm.home;
    // The shoulder sweeping ±0.3 rad: the arm moves, the books stand.
    let sweep = |world: &mut ArmWorld, k: u64| {
        let mut q = home;
        q[0] += 0.3 * (k as f64 * world.dt_s()).sin();
        world.command_joints(crate::JointCommand { position: q, velocity: [0.0; 6] });
        world.step();
    };
    let start = Instant::now();
    for k in 0..steps {
        sweep(&mut world, k);
    }
    let wall = start.elapsed().as_secs_f64();
    let mut cameras = crate::camera::Cameras::new(&world, 320, 240)?;
    let mut times = [Vec::new(), Vec::new()];
    for k in 0..steps {
        sweep(&mut world, k);
        if k % 50 == 0 {
            for (c, name) in
                [crate::camera::CameraName::Overhead, crate::camera::CameraName::Wrist].into_iter().enumerate()
            {
                let t = Instant::now();
                cameras.render(&world, name)?;
                times[c].push(t.elapsed().as_secs_f64() * 1000.0);
            }
        }
    }
    let median = |v: &[f64]| ferrobot_core::stats::median(v).unwrap_or(0.0);
    let render = [median(&times[0]), median(&times[1])];
    Ok((settings.physics_seconds / wall.max(1e-9), bodies, render))
}
