//! The world: static geometry in a BVH, movable objects, bins, floor lines and robots, stepped at
//! a fixed period from a seed.

use crate::arm::{ArmState, GraspFailure};
use crate::bvh::{Bvh, Owner};
use crate::control::Controller;
use crate::error::{Result, SimError};
use crate::geometry::{Aabb, Primitive, Vec2};
use crate::robot::{Command, DriveModel, ImuReading, RobotSpec};
pub use ferrobot_core::scene::{Bin, LineGraph, LineNode, Object, Obstacle};
use ferrobot_core::{Cell, ChaCha8Rng, GridMap, Pose2, seeded_stream};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::path::PathBuf;

/// Domain-randomization knobs: each is drawn once per world from the world's seed.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Randomization {
    /// Per-wheel slip standard deviation range (fraction); drawn uniformly per robot.
    pub slip_std: Option<(f64, f64)>,
    /// LiDAR range-noise standard deviation range (m); drawn uniformly per robot.
    pub lidar_noise_std_m: Option<(f64, f64)>,
    /// Odometry relative-noise range (fraction); drawn uniformly per robot.
    pub odometry_noise: Option<(f64, f64)>,
    /// Object mass scale range; each object's mass is multiplied by a uniform draw.
    pub mass_scale: Option<(f64, f64)>,
    /// Actuation latency range (steps, inclusive); drawn uniformly per robot.
    pub latency_steps: Option<(usize, usize)>,
}

/// A complete world description: what a YAML scenario is parsed into, or what code builds.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Name for pictures and logs.
    pub name: String,
    /// Fixed step (s).
    pub step_s: f64,
    /// World bounds (m).
    pub bounds: Aabb,
    /// Whether the bounds are walls.
    pub walls: bool,
    /// A static occupancy map; its lethal cells are walls.
    pub map: Option<GridMap>,
    /// Static obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Movable objects.
    pub objects: Vec<Object>,
    /// Drop zones.
    pub bins: Vec<Bin>,
    /// Floor lines.
    pub line_graph: LineGraph,
    /// Robots.
    pub robots: Vec<RobotSpec>,
    /// Domain randomization.
    pub randomization: Randomization,
}

impl Scenario {
    /// An empty walled world of the given bounds (m) stepped at 20 Hz.
    pub fn empty(min: Vec2, max: Vec2) -> Self {
        Self {
            name: "world".into(),
            step_s: 0.05,
            bounds: Aabb { min, max },
            walls: true,
            map: None,
            obstacles: Vec::new(),
            objects: Vec::new(),
            bins: Vec::new(),
            line_graph: LineGraph { width_m: 0.03, ..Default::default() },
            robots: Vec::new(),
            randomization: Randomization::default(),
        }
    }
}

/// A robot blocked by something this step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Step number (1-based: the step that produced it).
    pub step: u64,
    /// The robot that was stopped.
    pub robot: usize,
    /// What it touched.
    pub other: Owner,
    /// Where the robot's centre stopped (m).
    pub position: Vec2,
}

/// A robot's live state.
#[derive(Clone, Debug)]
pub struct Robot {
    /// Its description.
    pub spec: RobotSpec,
    /// True pose (m, rad).
    pub pose: Pose2,
    /// Pose estimated by odometry (m, rad), starting at the true starting pose.
    pub odometry: Pose2,
    /// Velocity actually achieved in the last step (body frame).
    pub velocity: Command,
    /// The command in force after limits (what the wheels were asked for).
    pub commanded: Command,
    /// A command sent from outside (hardware traits, envs); overrides the controller.
    pub external: Option<Command>,
    /// The controller used when there is no external command.
    pub controller: Controller,
    /// Last LiDAR ranges (m; `inf` = no return).
    pub scan: Vec<f64>,
    /// Last IMU reading.
    pub imu: ImuReading,
    /// Arm state, if the robot has an arm.
    pub arm: Option<ArmState>,
    /// Whether the robot was blocked in the last step.
    pub in_contact: bool,
    /// Contact events so far (a blocked robot counts once until it moves freely again).
    pub collisions: u64,
    /// Positions at every step, when trails are recorded (m).
    pub trail: Vec<Vec2>,
    /// The emergency brake's deceleration while it is engaged (m/s²), `None` when released: see
    /// [`World::emergency_brake`].
    pub emergency_brake_mps2: Option<f64>,
    beam_dirs: Vec<Vec2>,
    latency: VecDeque<Command>,
    rng: ChaCha8Rng,
}

/// A simulated world.
///
/// `step` advances every robot by one fixed period: controllers, latency, velocity and
/// acceleration limits, wheel slip, motion in sub-steps short enough that a robot can never
/// jump over a wall, contacts, then sensors. Robots are processed in index order and every
/// random draw comes from a per-robot ChaCha8 stream, so the same seed gives the same bits.
#[derive(Clone, Debug)]
pub struct World {
    /// Name.
    pub name: String,
    /// Fixed step (s).
    pub step_s: f64,
    /// Bounds (m).
    pub bounds: Aabb,
    /// Static map, if any.
    pub map: Option<GridMap>,
    /// Static obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Movable objects (call [`World::refresh_objects`] after moving one by hand).
    pub objects: Vec<Object>,
    /// Drop zones.
    pub bins: Vec<Bin>,
    /// Floor lines.
    pub line_graph: LineGraph,
    /// Robots.
    pub robots: Vec<Robot>,
    /// Contacts of the last step.
    pub contacts: Vec<Contact>,
    /// Whether robots record their trail every step (for pictures).
    pub record_trails: bool,
    statics: Bvh,
    object_bvh: Bvh,
    robot_bvh: Bvh,
    scratch: Vec<Primitive>,
    max_travel: f64,
    time_s: f64,
    steps: u64,
    collisions: u64,
    hash: u64,
    seed: u64,
}

/// Scans with at least this many beams are swept (see `sweep_scan`); smaller ones cast per beam.
const SWEEP_MIN_BEAMS: usize = 64;

/// Longest static segment put in the BVH (m).
const MAX_PIECE_M: f64 = 0.5;

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

fn fnv1a(mut hash: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(FNV_PRIME);
    }
    hash
}

fn invalid(field: String, message: String) -> SimError {
    SimError::Scenario { path: PathBuf::from("<world>"), line: 0, column: 0, field, message }
}

impl World {
    /// Builds a world from a scenario; `seed` drives every random process in it.
    ///
    /// Fails when a robot or object starts overlapping something solid.
    pub fn new(scenario: Scenario, seed: u64) -> Result<World> {
        let mut world_rng = seeded_stream(seed, u64::from(u32::MAX) + 1);
        let mut uniform = |range: Option<(f64, f64)>| range.map(|(lo, hi)| lo + (hi - lo) * world_rng.random::<f64>());
        let randomization = scenario.randomization.clone();
        let mut robots = Vec::with_capacity(scenario.robots.len());
        for (i, spec) in scenario.robots.into_iter().enumerate() {
            let mut spec = spec;
            if let Some(s) = uniform(randomization.slip_std) {
                spec.slip_std = s;
            }
            if let (Some(n), Some(lidar)) = (uniform(randomization.lidar_noise_std_m), spec.lidar.as_mut()) {
                lidar.noise_std_m = n;
            }
            if let Some(n) = uniform(randomization.odometry_noise) {
                spec.odometry.linear_noise = n;
                spec.odometry.angular_noise = n;
            }
            if let Some((lo, hi)) = randomization.latency_steps {
                let draw = uniform(Some((0.0, 1.0))).unwrap_or(0.0);
                spec.latency_steps = lo + ((hi.saturating_sub(lo) + 1) as f64 * draw).floor() as usize;
                spec.latency_steps = spec.latency_steps.min(hi.max(lo));
            }
            let beams = spec.lidar.map_or(0, |l| l.beams);
            robots.push(Robot {
                pose: spec.pose,
                odometry: spec.pose,
                velocity: Command::STOP,
                commanded: Command::STOP,
                external: None,
                controller: spec.controller.clone(),
                scan: vec![f64::INFINITY; beams],
                imu: ImuReading::default(),
                arm: spec.arm.map(|a| ArmState {
                    joints: [0.0, 0.0],
                    gripper_width_m: a.gripper_max_width_m,
                    held: None,
                }),
                in_contact: false,
                collisions: 0,
                trail: Vec::new(),
                emergency_brake_mps2: None,
                beam_dirs: Vec::new(),
                latency: VecDeque::new(),
                rng: seeded_stream(seed, i as u64),
                spec,
            });
        }
        let mut objects = scenario.objects;
        for object in &mut objects {
            if let Some(scale) = uniform(randomization.mass_scale) {
                object.mass_kg *= scale;
            }
        }

        let mut items = Vec::new();
        let b = scenario.bounds;
        if scenario.walls {
            let corners = [b.min, Vec2::new(b.max.x, b.min.y), b.max, Vec2::new(b.min.x, b.max.y)];
            for k in 0..4 {
                items.push((Primitive::Segment { a: corners[k], b: corners[(k + 1) % 4] }, Owner::new(Owner::WALL, k)));
            }
        }
        for (i, o) in scenario.obstacles.iter().enumerate() {
            for p in o.shape.primitives(&o.pose) {
                items.push((p, Owner::new(Owner::OBSTACLE, i)));
            }
        }
        if let Some(map) = &scenario.map {
            for p in map_boundary(map) {
                items.push((p, Owner::new(Owner::MAP, 0)));
            }
        }
        // Long segments (the boundary walls, map faces) would give the BVH huge boxes that every
        // ray enters; pieces of at most half a metre keep the boxes tight. The pieces lie on the
        // original line, so ranges stay exact.
        let items: Vec<(Primitive, Owner)> = items
            .into_iter()
            .flat_map(|(p, o)| match p {
                Primitive::Segment { a, b } if a.distance(b) > MAX_PIECE_M => {
                    let n = (a.distance(b) / MAX_PIECE_M).ceil() as usize;
                    let e = b - a;
                    (0..n)
                        .map(|k| {
                            let (s0, s1) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
                            let end = if k + 1 == n { b } else { a + e * s1 };
                            (Primitive::Segment { a: a + e * s0, b: end }, o)
                        })
                        .collect::<Vec<_>>()
                }
                _ => vec![(p, o)],
            })
            .collect();
        let mut world = World {
            name: scenario.name,
            step_s: scenario.step_s,
            bounds: scenario.bounds,
            map: scenario.map,
            obstacles: scenario.obstacles,
            objects,
            bins: scenario.bins,
            line_graph: scenario.line_graph,
            robots,
            contacts: Vec::new(),
            record_trails: false,
            statics: Bvh::build(items),
            object_bvh: Bvh::default(),
            robot_bvh: Bvh::default(),
            scratch: Vec::new(),
            max_travel: 0.0,
            time_s: 0.0,
            steps: 0,
            collisions: 0,
            hash: FNV_OFFSET,
            seed,
        };
        world.rebuild_objects();
        world.rebuild_robots();
        for i in 0..world.robots.len() {
            let pose = world.robots[i].pose;
            if let Some(other) = world.blocked(i, &pose, false) {
                return Err(invalid(
                    format!("robots[{i}].pose"),
                    format!(
                        "robot `{}` at ({}, {}) starts overlapping {}",
                        world.robots[i].spec.name,
                        pose.x,
                        pose.y,
                        world.describe(other)
                    ),
                ));
            }
        }
        for (i, o) in world.objects.iter().enumerate() {
            let c = Vec2::new(o.pose.x, o.pose.y);
            if world.statics.disc_overlap(c, 1e-9, None).is_some() || world.point_in_static(c) {
                return Err(invalid(
                    format!("objects[{i}].center"),
                    format!("object `{}` at ({}, {}) is inside an obstacle", o.name, c.x, c.y),
                ));
            }
        }
        world.sense();
        Ok(world)
    }

    /// A human-readable name for an owner (`wall`, `obstacle 3`, `robot burger`, …).
    pub fn describe(&self, owner: Owner) -> String {
        match owner.kind() {
            Owner::WALL => "the boundary wall".into(),
            Owner::OBSTACLE => format!("obstacle {}", owner.index()),
            Owner::MAP => "a wall of the map".into(),
            Owner::OBJECT => format!("object `{}`", self.objects.get(owner.index()).map_or("?", |o| &o.name)),
            Owner::ROBOT => format!("robot `{}`", self.robots.get(owner.index()).map_or("?", |r| &r.spec.name)),
            _ => "something".into(),
        }
    }

    /// The seed the world was built with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Contact events so far, over all robots.
    pub fn collisions(&self) -> u64 {
        self.collisions
    }

    /// FNV-1a over the bits of every robot's `(x, y, θ)` after every step: equal hashes mean
    /// equal trajectories.
    pub fn trajectory_hash(&self) -> u64 {
        self.hash
    }

    /// Number of primitives in the static BVH (walls, obstacle edges, map boundary segments).
    pub fn static_primitive_count(&self) -> usize {
        self.statics.len()
    }

    /// The robot called `name`.
    pub fn robot_index(&self, name: &str) -> Result<usize> {
        self.robots
            .iter()
            .position(|r| r.spec.name == name)
            .ok_or_else(|| SimError::NotFound { kind: "robot", name: name.into() })
    }

    /// The object called `name`.
    pub fn object_index(&self, name: &str) -> Result<usize> {
        self.objects
            .iter()
            .position(|o| o.name == name)
            .ok_or_else(|| SimError::NotFound { kind: "object", name: name.into() })
    }

    /// Sends a command to robot `robot`; it holds until the next command or [`World::release`].
    pub fn set_command(&mut self, robot: usize, command: Command) {
        if let Some(r) = self.robots.get_mut(robot) {
            r.external = Some(command);
        }
    }

    /// Engages robot `robot`'s emergency brake, as a drive's quick stop does: from the next step
    /// its wheels ignore every command (external, controller, and what is still queued by
    /// latency) and each wheel's ground speed falls to zero at `decel_mps2` (m/s²), which may be
    /// far above the drive's normal acceleration limit. Motion within a step is integrated
    /// exactly for constant deceleration, so a robot driving straight at `v` stops after
    /// `v²/(2·decel)`. A non-positive or non-finite deceleration stops the wheels at once. Only
    /// [`DriveModel::DifferentialDrive`] brakes gradually; the ideal bases have no inertia and
    /// stop within the step. Held until [`World::release_emergency_brake`].
    pub fn emergency_brake(&mut self, robot: usize, decel_mps2: f64) {
        if let Some(r) = self.robots.get_mut(robot) {
            r.emergency_brake_mps2 = Some(decel_mps2);
        }
    }

    /// Releases robot `robot`'s emergency brake; it obeys commands again from the next step.
    pub fn release_emergency_brake(&mut self, robot: usize) {
        if let Some(r) = self.robots.get_mut(robot) {
            r.emergency_brake_mps2 = None;
        }
    }

    /// Hands robot `robot` back to its controller.
    pub fn release(&mut self, robot: usize) {
        if let Some(r) = self.robots.get_mut(robot) {
            r.external = None;
        }
    }

    /// Advances the world by `n` steps.
    pub fn run(&mut self, n: u64) {
        for _ in 0..n {
            self.step();
        }
    }

    /// Advances the world by one fixed step.
    pub fn step(&mut self) {
        self.contacts.clear();
        self.steps += 1;
        let dt = self.step_s;
        // Farthest any robot can move this step: the margin of the robot-robot broad phase.
        self.max_travel = self.robots.iter().map(|r| r.spec.drive.max_speed_mps()).fold(0.0, f64::max) * dt + 1e-9;
        for i in 0..self.robots.len() {
            if let Some(decel) = self.robots[i].emergency_brake_mps2 {
                // The brake bypasses the command path: nothing queued may move the robot later.
                self.robots[i].latency.clear();
                self.brake_robot(i, decel);
                continue;
            }
            let desired = {
                let graph = &self.line_graph;
                let r = &mut self.robots[i];
                let max_angular = r.spec.drive.max_angular_radps();
                match r.external {
                    Some(c) => c,
                    None => match &mut r.controller {
                        Controller::Idle => Command::STOP,
                        Controller::Constant(c) => *c,
                        Controller::PurePursuit(p) => p.command(&r.pose, max_angular),
                        Controller::LineFollower(f) => f.command(&r.pose, graph, dt, max_angular),
                        Controller::Wander(w) => w.command(&r.scan, r.spec.lidar.as_ref(), max_angular),
                    },
                }
            };
            let r = &mut self.robots[i];
            r.latency.push_back(desired);
            let effective = if r.latency.len() > r.spec.latency_steps {
                r.latency.pop_front().unwrap_or(Command::STOP)
            } else {
                Command::STOP
            };
            self.move_robot(i, effective);
        }
        self.carry_held_objects();
        self.rebuild_robots();
        self.sense();
        self.time_s = self.steps as f64 * dt;
        let mut hash = self.hash;
        for r in &mut self.robots {
            for v in [r.pose.x, r.pose.y, r.pose.theta] {
                hash = fnv1a(hash, &v.to_bits().to_le_bytes());
            }
            if self.record_trails {
                r.trail.push(Vec2::new(r.pose.x, r.pose.y));
            }
        }
        self.hash = hash;
    }

    fn move_robot(&mut self, i: usize, desired: Command) {
        let dt = self.step_s;
        let r = &mut self.robots[i];
        let previous = r.velocity;
        // 1. Limits: speeds, then accelerations relative to the last command.
        let limited = match r.spec.drive {
            DriveModel::DifferentialDrive {
                max_linear_mps,
                max_angular_radps,
                max_linear_accel_mps2,
                max_angular_accel_radps2,
                ..
            } => {
                let v = desired.vx.clamp(-max_linear_mps, max_linear_mps);
                let w = desired.omega.clamp(-max_angular_radps, max_angular_radps);
                let dv = max_linear_accel_mps2 * dt;
                let dw = max_angular_accel_radps2 * dt;
                Command::new(
                    v.clamp(r.commanded.vx - dv, r.commanded.vx + dv),
                    w.clamp(r.commanded.omega - dw, r.commanded.omega + dw),
                )
            }
            DriveModel::Unicycle { max_linear_mps, max_angular_radps } => Command::new(
                desired.vx.clamp(-max_linear_mps, max_linear_mps),
                desired.omega.clamp(-max_angular_radps, max_angular_radps),
            ),
            DriveModel::Holonomic { max_speed_mps, max_angular_radps } => {
                let speed = desired.vx.hypot(desired.vy);
                let scale = if speed > max_speed_mps { max_speed_mps / speed } else { 1.0 };
                Command {
                    vx: desired.vx * scale,
                    vy: desired.vy * scale,
                    omega: desired.omega.clamp(-max_angular_radps, max_angular_radps),
                }
            }
            DriveModel::Fixed => Command::STOP,
        };
        r.commanded = limited;
        // 2. Slip: each wheel loses a random fraction of its ground speed; the encoders (and so
        // odometry) still see the commanded wheel rotation.
        let mut actual = limited;
        if r.spec.slip_std > 0.0 && limited != Command::STOP {
            let sl: f64 = r.rng.sample::<f64, _>(StandardNormal).abs() * r.spec.slip_std;
            let sr: f64 = r.rng.sample::<f64, _>(StandardNormal).abs() * r.spec.slip_std;
            match r.spec.drive {
                DriveModel::DifferentialDrive { track_m, .. } => {
                    let half = track_m / 2.0;
                    let left = (limited.vx - limited.omega * half) * (1.0 - sl.min(1.0));
                    let right = (limited.vx + limited.omega * half) * (1.0 - sr.min(1.0));
                    actual = Command::new((left + right) / 2.0, (right - left) / track_m);
                }
                _ => {
                    let k = 1.0 - sl.min(1.0);
                    actual =
                        Command { vx: limited.vx * k, vy: limited.vy * k, omega: limited.omega * (1.0 - sr.min(1.0)) };
                }
            }
        }
        // 3. Odometry integrates the commanded motion with relative noise (drift).
        let mut measured = limited;
        if r.spec.odometry.linear_noise > 0.0 || r.spec.odometry.angular_noise > 0.0 {
            let nl: f64 = r.rng.sample(StandardNormal);
            let na: f64 = r.rng.sample(StandardNormal);
            measured.vx *= 1.0 + nl * r.spec.odometry.linear_noise;
            measured.vy *= 1.0 + nl * r.spec.odometry.linear_noise;
            measured.omega *= 1.0 + na * r.spec.odometry.angular_noise;
        }
        r.odometry = integrate_body(&r.odometry, &measured, dt);
        self.advance(i, actual, actual, previous);
    }

    /// One step of robot `i` under its emergency brake (see [`World::emergency_brake`]): each
    /// wheel's ground speed falls by `decel·dt` (not below zero); the robot moves by the exact
    /// distance each wheel covers while decelerating, with no slip (the wheels are braked) and
    /// odometry following the same motion.
    fn brake_robot(&mut self, i: usize, decel: f64) {
        let dt = self.step_s;
        let r = &mut self.robots[i];
        let previous = r.velocity;
        let DriveModel::DifferentialDrive { track_m, .. } = r.spec.drive else {
            r.commanded = Command::STOP;
            self.advance(i, Command::STOP, Command::STOP, previous);
            return;
        };
        let half = track_m / 2.0;
        let v = r.velocity;
        let wheels = [v.vx - v.omega * half, v.vx + v.omega * half];
        let finite = decel > 0.0 && decel.is_finite();
        // A wheel at ground speed u covers ∫ max(|u| − a·t, 0) dt over the step.
        let end = wheels.map(|u| if finite { u.signum() * (u.abs() - decel * dt).max(0.0) } else { 0.0 });
        let mean = wheels.map(|u| {
            if !finite {
                return 0.0;
            }
            let t = (u.abs() / decel).min(dt);
            u.signum() * (u.abs() * t - 0.5 * decel * t * t) / dt
        });
        let body = |w: [f64; 2]| Command::new((w[0] + w[1]) / 2.0, (w[1] - w[0]) / track_m);
        let (mean, end) = (body(mean), body(end));
        r.commanded = end;
        r.odometry = integrate_body(&r.odometry, &mean, dt);
        self.advance(i, mean, end, previous);
    }

    /// Moves robot `i` at body velocity `actual` for one step, stopping at the first contact;
    /// `end` is its velocity at the end of the step when nothing was hit.
    fn advance(&mut self, i: usize, actual: Command, end: Command, previous: Command) {
        let dt = self.step_s;
        let r = &mut self.robots[i];
        // 4. Move in sub-steps no longer than a quarter radius, so no wall is ever jumped over;
        // on contact, bisect back to the last free pose and stop.
        if actual == Command::STOP {
            r.velocity = Command::STOP;
            r.in_contact = false;
            self.imu_update(i, previous);
            return;
        }
        let start = r.pose;
        let travel = actual.vx.hypot(actual.vy) * dt;
        let substeps = ((travel / (0.25 * r.spec.radius_m)).ceil() as usize).max(1);
        let mut free_fraction = 0.0;
        let mut contact = None;
        for k in 1..=substeps {
            let f = k as f64 / substeps as f64;
            let pose = integrate_body(&start, &actual, dt * f);
            if let Some(other) = self.blocked(i, &pose, true) {
                contact = Some((other, f));
                break;
            }
            free_fraction = f;
        }
        let r_pose = match contact {
            None => integrate_body(&start, &actual, dt),
            Some((other, mut blocked_fraction)) => {
                for _ in 0..12 {
                    let mid = 0.5 * (free_fraction + blocked_fraction);
                    if self.blocked(i, &integrate_body(&start, &actual, dt * mid), true).is_some() {
                        blocked_fraction = mid;
                    } else {
                        free_fraction = mid;
                    }
                }
                let pose = integrate_body(&start, &actual, dt * free_fraction);
                self.contacts.push(Contact { step: self.steps, robot: i, other, position: Vec2::new(pose.x, pose.y) });
                pose
            }
        };
        let r = &mut self.robots[i];
        r.pose = r_pose;
        match contact {
            None => {
                r.velocity = end;
                r.in_contact = false;
            }
            Some(_) => {
                r.velocity = Command::STOP;
                r.commanded = Command::STOP;
                if !r.in_contact {
                    r.collisions += 1;
                    self.collisions += 1;
                }
                r.in_contact = true;
            }
        }
        self.imu_update(i, previous);
    }

    fn imu_update(&mut self, i: usize, previous: Command) {
        let dt = self.step_s;
        let r = &mut self.robots[i];
        let Some(imu) = r.spec.imu else { return };
        let mut noise = |std: f64| if std > 0.0 { std * r.rng.sample::<f64, _>(StandardNormal) } else { 0.0 };
        r.imu = ImuReading {
            gyro_z_radps: r.velocity.omega + imu.gyro_bias + noise(imu.gyro_noise_std),
            accel_x_mps2: (r.velocity.vx - previous.vx) / dt + noise(imu.accel_noise_std),
            accel_y_mps2: r.velocity.vx * r.velocity.omega + noise(imu.accel_noise_std),
        };
    }

    /// What robot `i` would touch standing at `pose`, if anything. `moving` adds a margin to the
    /// robot-robot broad phase, whose tree holds positions from the start of the step.
    fn blocked(&self, i: usize, pose: &Pose2, moving: bool) -> Option<Owner> {
        let robot = &self.robots[i];
        let c = Vec2::new(pose.x, pose.y);
        let radius = robot.spec.radius_m;
        if let Some(o) = self.statics.disc_overlap(c, radius, None) {
            return Some(o);
        }
        // A moving disc cannot get inside a solid without first touching its boundary (sub-steps
        // are shorter than the radius), so containment only needs checking for a placed robot.
        if !moving && let Some(o) = self.static_containing(c) {
            return Some(o);
        }
        if let Some(o) = self.object_bvh.disc_overlap(c, radius, None) {
            return Some(o);
        }
        let margin = if moving { self.max_travel } else { 0.0 };
        let mut found = None;
        let me = Owner::new(Owner::ROBOT, i);
        self.robot_bvh.for_each_overlapping(&Aabb::around_disc(c, radius + margin), |_, o| {
            if found.is_none() && o != me {
                let other = &self.robots[o.index()];
                let d = c.distance(Vec2::new(other.pose.x, other.pose.y));
                if d < radius + other.spec.radius_m {
                    found = Some(o);
                }
            }
        });
        found
    }

    /// Every primitive in the world's trees (static, free objects, robots) with its owner.
    pub fn all_primitives(&self) -> Vec<(Primitive, Owner)> {
        [&self.statics, &self.object_bvh, &self.robot_bvh]
            .iter()
            .flat_map(|t| t.items().map(|(p, o)| (*p, o)))
            .collect()
    }

    /// Whether a disc of `radius` (m) at `p` would touch no wall, obstacle, map cell or free
    /// object (robots are not considered).
    pub fn is_free(&self, p: Vec2, radius: f64) -> bool {
        self.statics.disc_overlap(p, radius, None).is_none()
            && self.object_bvh.disc_overlap(p, radius, None).is_none()
            && !self.point_in_static(p)
    }

    /// [`World::is_free`] against the static geometry alone (walls, obstacles, map cells): what
    /// the world would answer with every object and robot taken out.
    pub fn is_free_of_statics(&self, p: Vec2, radius: f64) -> bool {
        self.statics.disc_overlap(p, radius, None).is_none() && !self.point_in_static(p)
    }

    /// Whether `p` is inside a lethal map cell or a solid obstacle (boundary segments alone do
    /// not say that a point is inside).
    fn point_in_static(&self, p: Vec2) -> bool {
        self.static_containing(p).is_some()
    }

    fn static_containing(&self, p: Vec2) -> Option<Owner> {
        if let Some(map) = &self.map
            && let Some((x, y)) = map.world_to_cell(p.x, p.y)
            && map.get(x, y) == Some(Cell::Lethal)
        {
            return Some(Owner::new(Owner::MAP, 0));
        }
        self.obstacles.iter().position(|o| o.shape.contains(&o.pose, p)).map(|i| Owner::new(Owner::OBSTACLE, i))
    }

    /// Rebuilds the objects' tree and the scans after objects were edited directly.
    pub fn refresh_objects(&mut self) {
        self.rebuild_objects();
        self.sense();
    }

    fn rebuild_objects(&mut self) {
        let mut items = Vec::new();
        for (i, o) in self.objects.iter().enumerate() {
            if o.held_by.is_none() {
                for p in o.shape.primitives(&o.pose) {
                    items.push((p, Owner::new(Owner::OBJECT, i)));
                }
            }
        }
        self.object_bvh = Bvh::build(items);
    }

    fn rebuild_robots(&mut self) {
        let items = self
            .robots
            .iter()
            .enumerate()
            .map(|(i, r)| {
                (
                    Primitive::Circle { center: Vec2::new(r.pose.x, r.pose.y), radius: r.spec.radius_m },
                    Owner::new(Owner::ROBOT, i),
                )
            })
            .collect();
        self.robot_bvh = Bvh::build(items);
    }

    fn carry_held_objects(&mut self) {
        for r in &self.robots {
            if let (Some(spec), Some(state)) = (r.spec.arm, r.arm)
                && let Some(held) = state.held
            {
                let tip = spec.forward_kinematics(state.joints).1;
                let world = tip.transformed(&spec.shoulder(&r.pose));
                self.objects[held].pose = Pose2::new(world.x, world.y, r.pose.theta);
            }
        }
    }

    /// The nearest hit along a ray from `origin` in direction `angle` (rad) within `range_m`,
    /// against everything solid, ignoring `ignore` (a robot's own body).
    pub fn cast_ray(
        &self,
        origin: Vec2,
        angle: f64,
        range_m: f64,
        ignore: Option<Owner>,
    ) -> Option<crate::bvh::RayHit> {
        self.cast_dir(origin, Vec2::from_angle(angle), range_m, ignore)
    }

    /// [`World::cast_ray`] along a unit direction vector `dir`.
    pub fn cast_dir(&self, origin: Vec2, dir: Vec2, range_m: f64, ignore: Option<Owner>) -> Option<crate::bvh::RayHit> {
        let mut best = self.statics.cast_ray(origin, dir, range_m, None);
        let mut limit = best.map_or(range_m, |h| h.distance_m);
        if let Some(h) = self.object_bvh.cast_ray(origin, dir, limit, None) {
            limit = h.distance_m;
            best = Some(h);
        }
        if let Some(h) = self.robot_bvh.cast_ray(origin, dir, limit, ignore) {
            best = Some(h);
        }
        best
    }

    /// Recomputes every robot's LiDAR scan from the current poses.
    fn sense(&mut self) {
        let mut robots = std::mem::take(&mut self.robots);
        let mut scratch = std::mem::take(&mut self.scratch);
        for (i, r) in robots.iter_mut().enumerate() {
            let Some(lidar) = r.spec.lidar else { continue };
            if r.beam_dirs.len() != lidar.beams {
                let (a0, inc) = (lidar.angle_min_rad(), lidar.angle_increment_rad());
                r.beam_dirs = (0..lidar.beams).map(|k| Vec2::from_angle(a0 + inc * k as f64)).collect();
            }
            let origin = lidar.offset.transformed(&r.pose);
            r.scan.resize(lidar.beams, f64::INFINITY);
            if lidar.beams >= SWEEP_MIN_BEAMS {
                self.sweep_scan(i, origin, r.pose.theta, &lidar, &r.beam_dirs, &mut r.scan, &mut scratch);
            } else {
                // Few beams: gathering and binning every primitive in range costs more than
                // walking the trees once per beam.
                let (sin_h, cos_h) = r.pose.theta.sin_cos();
                let me = Some(Owner::new(Owner::ROBOT, i));
                for (range, d) in r.scan.iter_mut().zip(&r.beam_dirs) {
                    let dir = Vec2::new(cos_h * d.x - sin_h * d.y, sin_h * d.x + cos_h * d.y);
                    *range = self.cast_dir(origin, dir, lidar.range_max_m, me).map_or(f64::INFINITY, |h| h.distance_m);
                }
            }
            for range in r.scan.iter_mut() {
                if range.is_finite() {
                    let mut d = *range;
                    if lidar.noise_std_m > 0.0 {
                        d += lidar.noise_std_m * r.rng.sample::<f64, _>(StandardNormal);
                    }
                    *range = d.clamp(lidar.range_min_m, lidar.range_max_m);
                }
            }
        }
        self.robots = robots;
        self.scratch = scratch;
    }

    /// One exact scan, swept rather than cast beam by beam: the BVH yields the primitives within
    /// range, each primitive is tested only against the beams inside its angular extent (plus one
    /// beam of margin either side), and every beam keeps its nearest hit. Each test is the same
    /// closed-form ray cast as [`World::cast_ray`], so the ranges are identical; the saving is
    /// that no beam walks the tree from the root.
    #[allow(clippy::too_many_arguments)]
    fn sweep_scan(
        &self,
        me: usize,
        origin: Vec2,
        heading: f64,
        lidar: &crate::robot::LidarSpec,
        local_dirs: &[Vec2],
        out: &mut [f64],
        scratch: &mut Vec<Primitive>,
    ) {
        use std::f64::consts::TAU;
        let n = local_dirs.len();
        let (sin_h, cos_h) = heading.sin_cos();
        scratch.clear();
        let query = Aabb::around_disc(origin, lidar.range_max_m);
        let range = lidar.range_max_m;
        let mut gather = |p: &Primitive, _o: Owner| {
            if p.distance_to(origin) <= range {
                scratch.push(*p);
            }
        };
        self.statics.for_each_overlapping(&query, &mut gather);
        self.object_bvh.for_each_overlapping(&query, &mut gather);
        let me = Owner::new(Owner::ROBOT, me);
        self.robot_bvh.for_each_overlapping(&query, |p, o| {
            if o != me && p.distance_to(origin) <= range {
                scratch.push(*p);
            }
        });
        out.fill(f64::INFINITY);
        let full = (lidar.fov_rad - TAU).abs() < 1e-12;
        let start = heading + lidar.angle_min_rad();
        let inc = lidar.angle_increment_rad();
        let world_dir = |k: usize| {
            let d = local_dirs[k];
            Vec2::new(cos_h * d.x - sin_h * d.y, sin_h * d.x + cos_h * d.y)
        };
        for p in scratch.iter() {
            let (lo, span) = match *p {
                Primitive::Segment { a, b } => {
                    let (a1, a2) = ((a.y - origin.y).atan2(a.x - origin.x), (b.y - origin.y).atan2(b.x - origin.x));
                    let d = ferrobot_core::normalize_angle(a2 - a1);
                    if d >= 0.0 { (a1, d) } else { (a2, -d) }
                }
                Primitive::Circle { center, radius } => {
                    let d = center.distance(origin);
                    if d <= radius {
                        (start, TAU)
                    } else {
                        let half = (radius / d).asin();
                        ((center.y - origin.y).atan2(center.x - origin.x) - half, 2.0 * half)
                    }
                }
            };
            let rel = (lo - start).rem_euclid(TAU);
            let count = ((span / inc).ceil() as i64 + 3).min(n as i64);
            let k0 = (rel / inc).floor() as i64 - 1;
            let mut test = |k: usize| {
                let limit = if out[k].is_finite() { out[k] } else { range };
                if let Some(t) = p.ray_cast(origin, world_dir(k), limit) {
                    out[k] = t;
                }
            };
            if full {
                for j in 0..count {
                    test((k0 + j).rem_euclid(n as i64) as usize);
                }
            } else {
                // A partial field of view: the interval may sit at rel or one turn either side.
                let turn = (TAU / inc).round() as i64;
                for shift in [-turn, 0, turn] {
                    for j in 0..count {
                        let k = k0 + shift + j;
                        if k >= 0 && (k as usize) < n {
                            test(k as usize);
                        }
                    }
                }
            }
        }
    }

    /// Robot `robot`'s last scan in ROS form.
    pub fn laser_scan(&self, robot: usize) -> Option<ferrobot_core::hardware::LaserScan> {
        let r = self.robots.get(robot)?;
        let lidar = r.spec.lidar?;
        Some(ferrobot_core::hardware::LaserScan {
            angle_min_rad: lidar.angle_min_rad(),
            angle_increment_rad: lidar.angle_increment_rad(),
            range_min_m: lidar.range_min_m,
            range_max_m: lidar.range_max_m,
            ranges_m: r.scan.clone(),
            stamp_s: self.time_s,
        })
    }

    /// Picks object `object` with robot `robot`'s arm. Succeeds only when the object is graspable,
    /// within the arm's reach, no wider than the gripper opens and within the payload.
    pub fn pick(&mut self, robot: usize, object: usize) -> Result<()> {
        let r = self.robots.get(robot).ok_or_else(|| SimError::NotFound { kind: "robot", name: robot.to_string() })?;
        let o =
            self.objects.get(object).ok_or_else(|| SimError::NotFound { kind: "object", name: object.to_string() })?;
        let (Some(spec), Some(state)) = (r.spec.arm, r.arm) else {
            return Err(GraspFailure::NoArm { robot: r.spec.name.clone() }.into());
        };
        if let Some(h) = state.held {
            return Err(GraspFailure::AlreadyHolding { object: self.objects[h].name.clone() }.into());
        }
        if o.held_by.is_some() {
            return Err(GraspFailure::HeldElsewhere { object: o.name.clone() }.into());
        }
        if !o.graspable {
            return Err(GraspFailure::NotGraspable { object: o.name.clone() }.into());
        }
        let width = o.shape.grasp_width();
        if width > spec.gripper_max_width_m {
            return Err(GraspFailure::TooWide {
                object: o.name.clone(),
                width_m: width,
                max_m: spec.gripper_max_width_m,
            }
            .into());
        }
        if o.mass_kg > spec.payload_kg {
            return Err(GraspFailure::TooHeavy {
                object: o.name.clone(),
                mass_kg: o.mass_kg,
                payload_kg: spec.payload_kg,
            }
            .into());
        }
        let local = shoulder_local(&spec.shoulder(&r.pose), Vec2::new(o.pose.x, o.pose.y));
        let joints = spec.inverse_kinematics(local).ok_or_else(|| {
            let (min_m, max_m) = spec.reach_m();
            GraspFailure::OutOfReach { distance_m: local.length(), min_m, max_m }
        })?;
        let r = &mut self.robots[robot];
        r.arm = Some(ArmState { joints, gripper_width_m: width, held: Some(object) });
        self.objects[object].held_by = Some(robot);
        self.rebuild_objects();
        Ok(())
    }

    /// Places the object held by robot `robot` at `target` (m). Returns the bin it landed in.
    pub fn place(&mut self, robot: usize, target: Vec2) -> Result<Option<usize>> {
        let r = self.robots.get(robot).ok_or_else(|| SimError::NotFound { kind: "robot", name: robot.to_string() })?;
        let (Some(spec), Some(state)) = (r.spec.arm, r.arm) else {
            return Err(GraspFailure::NoArm { robot: r.spec.name.clone() }.into());
        };
        let held = state.held.ok_or(GraspFailure::NotHolding)?;
        let local = shoulder_local(&spec.shoulder(&r.pose), target);
        let joints = spec.inverse_kinematics(local).ok_or_else(|| {
            let (min_m, max_m) = spec.reach_m();
            GraspFailure::OutOfReach { distance_m: local.length(), min_m, max_m }
        })?;
        let pose = Pose2::new(target.x, target.y, r.pose.theta);
        let shape = self.objects[held].shape.clone();
        let clear = shape.primitives(&pose).iter().all(|p| {
            let b = p.aabb();
            let mut hit = false;
            for tree in [&self.statics, &self.object_bvh] {
                tree.for_each_overlapping(&b, |q, _| hit |= primitives_touch(p, q));
            }
            !hit
        }) && !self.point_in_static(target);
        if !clear {
            return Err(GraspFailure::Occupied { x: target.x, y: target.y }.into());
        }
        let r = &mut self.robots[robot];
        r.arm = Some(ArmState { joints, gripper_width_m: spec.gripper_max_width_m, held: None });
        let object = &mut self.objects[held];
        object.pose = pose;
        object.held_by = None;
        self.rebuild_objects();
        Ok(self.bin_of(held))
    }

    /// The bin whose zone holds object `object`'s centre, if any.
    pub fn bin_of(&self, object: usize) -> Option<usize> {
        let o = self.objects.get(object)?;
        if o.held_by.is_some() {
            return None;
        }
        let c = Vec2::new(o.pose.x, o.pose.y);
        self.bins.iter().position(|b| b.shape.contains(&b.pose, c))
    }

    /// Objects lying in a bin of their own colour.
    pub fn sorted_count(&self) -> usize {
        (0..self.objects.len())
            .filter(|&i| self.bin_of(i).is_some_and(|b| self.bins[b].colour == self.objects[i].colour))
            .count()
    }
}

/// Target point in the shoulder frame.
fn shoulder_local(shoulder: &Pose2, p: Vec2) -> Vec2 {
    let (x, y) = shoulder.inverse().transform_point(p.x, p.y);
    Vec2::new(x, y)
}

/// Whether two primitives intersect or touch (used for place clearance).
fn primitives_touch(a: &Primitive, b: &Primitive) -> bool {
    match (*a, *b) {
        (Primitive::Circle { center, radius }, other) | (other, Primitive::Circle { center, radius }) => {
            other.distance_to(center) <= radius
        }
        (Primitive::Segment { a: p, b: q }, Primitive::Segment { a: r, b: s }) => {
            let d = |u: Vec2, v: Vec2, w: Vec2| (v - u).cross(w - u);
            let (d1, d2, d3, d4) = (d(r, s, p), d(r, s, q), d(p, q, r), d(p, q, s));
            ((d1 > 0.0) != (d2 > 0.0) && (d3 > 0.0) != (d4 > 0.0))
                || crate::geometry::point_segment_distance(p, r, s) == 0.0
                || crate::geometry::point_segment_distance(q, r, s) == 0.0
        }
    }
}

/// Integrates a constant body-frame velocity for `t` seconds exactly (the body turns at a
/// constant rate, so the world-frame velocity rotates: ∫R(θ₀+ωτ)dτ in closed form).
pub fn integrate_body(pose: &Pose2, c: &Command, t: f64) -> Pose2 {
    let dtheta = c.omega * t;
    let (s, cc) = if dtheta.abs() < 1e-12 {
        let (sin0, cos0) = pose.theta.sin_cos();
        (t * cos0, t * sin0)
    } else {
        let theta1 = pose.theta + dtheta;
        ((theta1.sin() - pose.theta.sin()) / c.omega, -(theta1.cos() - pose.theta.cos()) / c.omega)
    };
    Pose2::new(pose.x + c.vx * s - c.vy * cc, pose.y + c.vx * cc + c.vy * s, pose.theta + dtheta)
}

/// The boundary of a map's lethal cells as maximal segments: an edge between two cells (or a
/// cell and the outside) is a wall face when exactly one side is lethal; collinear faces merge.
fn map_boundary(map: &GridMap) -> Vec<Primitive> {
    let (w, h) = (map.width(), map.height());
    let res = map.resolution();
    let origin = map.origin();
    let lethal = |x: i64, y: i64| -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < w
            && (y as usize) < h
            && map.get(x as usize, y as usize) == Some(Cell::Lethal)
    };
    let to_world = |lx: f64, ly: f64| -> Vec2 {
        let (x, y) = origin.transform_point(lx, ly);
        Vec2::new(x, y)
    };
    let mut out = Vec::new();
    // Horizontal faces: line k lies between row k-1 (above) and row k (below), at local
    // y = (h - k)·res (row 0 is the top row).
    for k in 0..=h as i64 {
        let mut run: Option<usize> = None;
        for x in 0..=w {
            let face = x < w && lethal(x as i64, k - 1) != lethal(x as i64, k);
            match (face, run) {
                (true, None) => run = Some(x),
                (false, Some(start)) => {
                    let ly = (h as i64 - k) as f64 * res;
                    out.push(Primitive::Segment {
                        a: to_world(start as f64 * res, ly),
                        b: to_world(x as f64 * res, ly),
                    });
                    run = None;
                }
                _ => {}
            }
        }
    }
    // Vertical faces: line k lies between column k-1 and column k, at local x = k·res.
    for k in 0..=w as i64 {
        let mut run: Option<usize> = None;
        for y in 0..=h {
            let face = y < h && lethal(k - 1, y as i64) != lethal(k, y as i64);
            match (face, run) {
                (true, None) => run = Some(y),
                (false, Some(start)) => {
                    let lx = k as f64 * res;
                    let top = (h - start) as f64 * res;
                    let bottom = (h - y) as f64 * res;
                    out.push(Primitive::Segment { a: to_world(lx, top), b: to_world(lx, bottom) });
                    run = None;
                }
                _ => {}
            }
        }
    }
    out
}
