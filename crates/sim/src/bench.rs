//! The throughput benchmark behind `ferrobot sim bench`: R wandering robots with B-beam LiDARs
//! in a cluttered, walled room.

use crate::control::{Controller, Wander};
use crate::geometry::{Shape, Vec2};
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
        scenario.obstacles.push(Obstacle { shape, pose: Pose2::new(x, y, angle), colour: [90, 90, 100] });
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

/// What one benchmark run measured.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// World steps per second of wall time.
    pub steps_per_s: f64,
    /// LiDAR beams cast per second (robots × beams × steps / wall time).
    pub rays_per_s: f64,
    /// Robot-steps per second (robots × steps / wall time).
    pub robot_steps_per_s: f64,
    /// Robots in the world.
    pub robots: usize,
    /// Beams per LiDAR.
    pub beams: usize,
    /// Steps run.
    pub steps: u64,
    /// Wall time of the timed part (s).
    pub wall_s: f64,
    /// Static primitives in the BVH.
    pub static_primitives: usize,
    /// Contact events during the run.
    pub collisions: u64,
    /// Trajectory hash, so a benchmark run is also a determinism check.
    pub trajectory_hash: String,
    /// Independent single rays per second through [`World::cast_ray`] (each walks the BVHs from
    /// the root), from the robots' final poses; scans use the faster swept cast instead.
    pub single_rays_per_s: f64,
}

/// Runs `steps` steps of [`cluttered_world`] on the calling thread and times them.
pub fn run_benchmark(robots: usize, beams: usize, steps: u64, seed: u64) -> BenchReport {
    let mut world = cluttered_world(robots, beams, seed);
    let robots = world.robots.len();
    world.run(steps.min(10)); // warm caches
    let start = Instant::now();
    world.run(steps);
    let wall_s = start.elapsed().as_secs_f64().max(1e-9);
    let steps_per_s = steps as f64 / wall_s;
    let rays = 200_000usize;
    let origins: Vec<Vec2> = world.robots.iter().map(|r| Vec2::new(r.pose.x, r.pose.y)).collect();
    let start = Instant::now();
    let mut hits = 0usize;
    if !origins.is_empty() {
        for k in 0..rays {
            let angle = k as f64 * 2.399_963_229_728_653; // golden angle: spread bearings evenly
            let me = Some(crate::bvh::Owner::new(crate::bvh::Owner::ROBOT, k % origins.len()));
            hits += usize::from(world.cast_ray(origins[k % origins.len()], angle, 3.5, me).is_some());
        }
    }
    let single_wall = start.elapsed().as_secs_f64().max(1e-9);
    std::hint::black_box(hits);
    BenchReport {
        single_rays_per_s: if origins.is_empty() { 0.0 } else { rays as f64 / single_wall },
        steps_per_s,
        rays_per_s: steps_per_s * (robots * beams) as f64,
        robot_steps_per_s: steps_per_s * robots as f64,
        robots,
        beams,
        steps,
        wall_s,
        static_primitives: world.static_primitive_count(),
        collisions: world.collisions(),
        trajectory_hash: format!("{:016x}", world.trajectory_hash()),
    }
}
