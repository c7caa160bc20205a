//! The throughput benchmark behind `ferrobot sim bench`: R wandering robots with B-beam LiDARs
//! in a cluttered, walled room.

use crate::control::{Controller, Wander};
use crate::geometry::{Primitive, Shape, Vec2};
use crate::robot::{LidarSpec, RobotSpec};
use crate::world::{Obstacle, Scenario, World};
use ferrobot_core::{Pose2, seeded_rng};
use rand::Rng;
use serde::Serialize;
use std::time::Instant;

/// A 10 m × 10 m room with 60 boxes, discs and triangles and `robots` TurtleBot3s, each with a
/// `beams`-beam 360° LiDAR, wandering. Placement is drawn from `seed`.
pub fn cluttered_world(robots: usize, beams: usize, seed: u64) -> World {
    let mut rng = seeded_rng(seed);
    let mut scenario = Scenario::empty(Vec2::new(0.0, 0.0), Vec2::new(10.0, 10.0));
    scenario.name = "cluttered".into();
    for i in 0..60 {
        let (x, y) = (rng.random_range(0.5..9.5), rng.random_range(0.5..9.5));
        let angle = rng.random_range(-3.0..3.0);
        let shape = match i % 3 {
            0 => Shape::Box { width: rng.random_range(0.2..0.8), height: rng.random_range(0.2..0.8) },
            1 => Shape::Circle { radius: rng.random_range(0.1..0.35) },
            _ => Shape::Polygon { points: vec![Vec2::new(-0.3, -0.2), Vec2::new(0.35, -0.15), Vec2::new(0.0, 0.3)] },
        };
        scenario.obstacles.push(Obstacle { name: None, shape, pose: Pose2::new(x, y, angle), colour: [90, 90, 100] });
    }
    let lidar = LidarSpec { beams: beams.max(1), ..LidarSpec::LDS01 };
    let mut placed: Vec<Vec2> = Vec::new();
    let mut attempts = 0;
    while placed.len() < robots && attempts < 100_000 {
        attempts += 1;
        let p = Vec2::new(rng.random_range(0.3..9.7), rng.random_range(0.3..9.7));
        let clear_of_robots = placed.iter().all(|q| q.distance(p) > 0.25);
        let clear_of_obstacles = scenario.obstacles.iter().all(|o| o.shape.distance_to(&o.pose, p) > 0.12);
        if clear_of_robots && clear_of_obstacles {
            placed.push(p);
        }
    }
    for (i, p) in placed.iter().enumerate() {
        let mut spec =
            RobotSpec::turtlebot3_burger(&format!("tb{i}"), Pose2::new(p.x, p.y, rng.random_range(-3.0..3.0)));
        spec.lidar = Some(lidar);
        spec.controller = Controller::Wander(Wander { speed_mps: 0.2, clearance_m: 0.35 });
        scenario.robots.push(spec);
    }
    // Placement keeps every robot 0.12 m from obstacles and 0.25 m apart, clear of the 0.105 m
    // footprint, so construction cannot fail; fall back to an empty room if it ever did.
    World::new(scenario, seed).unwrap_or_else(|_| {
        World::new(Scenario::empty(Vec2::new(0.0, 0.0), Vec2::new(10.0, 10.0)), seed).unwrap_or_else(|_| unreachable!())
    })
}

/// What one benchmark run measured. Timings are medians of five interleaved rounds (world steps,
/// single BVH rays, brute-force rays, in turn), so load from other processes hits all alike.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// World steps per second of wall time.
    pub steps_per_s: f64,
    /// LiDAR beams cast per second inside those steps (robots × beams × steps / wall time).
    pub rays_per_s: f64,
    /// Robot-steps per second (robots × steps / wall time).
    pub robot_steps_per_s: f64,
    /// Independent single rays per second through [`World::cast_ray`], each walking the BVHs
    /// from the root (scans of ≥ 64 beams use the faster swept cast instead).
    pub single_rays_per_s: f64,
    /// The baseline: single rays per second tested against every primitive in a loop.
    pub brute_force_rays_per_s: f64,
    /// `single_rays_per_s / brute_force_rays_per_s`.
    pub bvh_speedup: f64,
    /// Beams checked against the brute-force answer before timing.
    pub verified_beams: usize,
    /// Beams whose range differed from brute force by more than 1e-9 m (must be 0).
    pub mismatched_beams: usize,
    /// Robots in the world.
    pub robots: usize,
    /// Beams per LiDAR.
    pub beams: usize,
    /// Steps run (over all rounds).
    pub steps: u64,
    /// Wall time of all timed steps (s).
    pub wall_s: f64,
    /// Static primitives in the BVH.
    pub static_primitives: usize,
    /// Contact events during the run.
    pub collisions: u64,
    /// Trajectory hash, so a benchmark run is also a determinism check.
    pub trajectory_hash: String,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs [`cluttered_world`] on the calling thread: checks every robot's scan against a
/// brute-force cast, then times `steps` steps in five rounds interleaved with single-ray rounds.
pub fn run_benchmark(robots: usize, beams: usize, steps: u64, seed: u64) -> BenchReport {
    let mut world = cluttered_world(robots, beams, seed);
    let robots = world.robots.len();
    world.run(10);
    // Correctness first: every beam of every scan equals the brute-force nearest hit.
    let everything = world.all_primitives();
    let (mut verified, mut mismatched) = (0, 0);
    for (i, r) in world.robots.iter().enumerate() {
        let Some(lidar) = r.spec.lidar else { continue };
        let origin = lidar.offset.transformed(&r.pose);
        for (k, &range) in r.scan.iter().enumerate() {
            let angle = r.pose.theta + lidar.angle_min_rad() + lidar.angle_increment_rad() * k as f64;
            let me = crate::bvh::Owner::new(crate::bvh::Owner::ROBOT, i);
            let brute = brute_force(&everything, origin, Vec2::from_angle(angle), lidar.range_max_m, me);
            let expected = brute.map_or(f64::INFINITY, |d| d.clamp(lidar.range_min_m, lidar.range_max_m));
            verified += 1;
            if !(range == expected || (range - expected).abs() <= 1e-9) {
                mismatched += 1;
            }
        }
    }
    let rounds = 5u64;
    let per_round = (steps / rounds).max(1);
    let rays = 40_000usize;
    let (mut step_rates, mut single_rates, mut brute_rates) = (Vec::new(), Vec::new(), Vec::new());
    let mut wall_s = 0.0;
    let mut hits = 0usize;
    for _ in 0..rounds {
        let start = Instant::now();
        world.run(per_round);
        let t = start.elapsed().as_secs_f64().max(1e-9);
        wall_s += t;
        step_rates.push(per_round as f64 / t);
        let origins: Vec<Vec2> = world.robots.iter().map(|r| Vec2::new(r.pose.x, r.pose.y)).collect();
        if origins.is_empty() {
            continue;
        }
        let everything = world.all_primitives();
        for brute in [false, true] {
            let start = Instant::now();
            for k in 0..rays {
                let angle = k as f64 * 2.399_963_229_728_653; // golden angle: bearings spread evenly
                let me = crate::bvh::Owner::new(crate::bvh::Owner::ROBOT, k % origins.len());
                let origin = origins[k % origins.len()];
                hits += usize::from(if brute {
                    brute_force(&everything, origin, Vec2::from_angle(angle), 3.5, me).is_some()
                } else {
                    world.cast_ray(origin, angle, 3.5, Some(me)).is_some()
                });
            }
            let rate = rays as f64 / start.elapsed().as_secs_f64().max(1e-9);
            if brute { brute_rates.push(rate) } else { single_rates.push(rate) }
        }
    }
    std::hint::black_box(hits);
    let steps_per_s = median(step_rates);
    let single = if single_rates.is_empty() { 0.0 } else { median(single_rates) };
    let brute = if brute_rates.is_empty() { 0.0 } else { median(brute_rates) };
    BenchReport {
        steps_per_s,
        rays_per_s: steps_per_s * (robots * beams) as f64,
        robot_steps_per_s: steps_per_s * robots as f64,
        single_rays_per_s: single,
        brute_force_rays_per_s: brute,
        bvh_speedup: if brute > 0.0 { single / brute } else { 0.0 },
        verified_beams: verified,
        mismatched_beams: mismatched,
        robots,
        beams,
        steps: per_round * rounds,
        wall_s,
        static_primitives: world.static_primitive_count(),
        collisions: world.collisions(),
        trajectory_hash: format!("{:016x}", world.trajectory_hash()),
    }
}

/// The nearest hit among all primitives, tested one by one: the baseline and the reference.
fn brute_force(
    all: &[(Primitive, crate::bvh::Owner)],
    origin: Vec2,
    dir: Vec2,
    range: f64,
    me: crate::bvh::Owner,
) -> Option<f64> {
    let mut best: Option<f64> = None;
    for (p, o) in all {
        if *o != me
            && let Some(t) = p.ray_cast(origin, dir, best.unwrap_or(range))
        {
            best = Some(t);
        }
    }
    best
}
