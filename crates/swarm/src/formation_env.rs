//! The formation thesis's learning set-up: one follower (a TurtleBot-like unicycle) drives to
//! the slot its leader broadcast, seeing the world through 20 front LiDAR beams, as a
//! Gymnasium-style [`Env`]; and a harness that runs a whole formation with a learned (or any)
//! per-robot policy, to compare with assignment + ORCA on the same starts.
//!
//! Observation (24 values, all in [0, 1], normalized as the thesis does): distance to the goal
//! over the arena's diagonal, angle to the goal `(θ + π) / 2π`, linear velocity
//! `(v − 0.2) / 0.3`, angular velocity `(ω + π) / 2π`, then 20 beams `range / 3.5 m` covering the
//! front half (−85.5° … +85.5°, 9° apart: the front 20 of 40 beams around the robot).
//!
//! Action: `[v, ω]` with `v ∈ [0.2, 0.5] m/s` and `ω ∈ [−π, π] rad/s` (the thesis's ranges; the
//! robot never stops while it drives, so reaching the goal ends the episode).
//!
//! Reward (the thesis's terms): `w · (−distance − |angle| − 10 when the nearest beam reads
//! < 0.6 m)` and `−500` on a crash (the episode then terminates), with the per-step weight
//! `w` = [`FormationEnvConfig::step_weight`] (0.1; the thesis has 1, see there why not). Two
//! optional terms, both 0 by default so the default reward is the thesis's:
//! [`arrival_bonus`](FormationEnvConfig::arrival_bonus) once on reaching the goal (which ends
//! the episode), and [`progress_weight`](FormationEnvConfig::progress_weight) times the speed of
//! approach. A curriculum draws goals near the start first and anywhere in the arena after
//! `curriculum_steps` steps.

use crate::assignment::{CostMatrix, hungarian};
use crate::error::{Result, SwarmError};
use crate::formation::{FormationConfig, plan_offsets, run_formation_traced, start_positions};
use ferrobot_env::{Env, Info, Space, Step};
use rand::Rng;
use serde::Serialize;
use std::f64::consts::PI;

/// Number of LiDAR beams in the observation.
pub const FORMATION_BEAMS: usize = 20;
/// Length of one observation.
pub const FORMATION_OBS_DIM: usize = 4 + FORMATION_BEAMS;
/// The LiDAR's range (m), as a TurtleBot3's LDS.
pub const LIDAR_RANGE_M: f64 = 3.5;
const V_MIN: f64 = FORMATION_V_RANGE.0;
const V_MAX: f64 = FORMATION_V_RANGE.1;
/// The action's linear velocity range (m/s): the thesis's, the robot never stops while it drives.
pub const FORMATION_V_RANGE: (f64, f64) = (0.2, 0.5);
const NEAR_M: f64 = 0.6;

/// The training environment's set-up.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FormationEnvConfig {
    /// Half the side of the square arena (m); walls stand at `±half_side_m`.
    pub half_side_m: f64,
    /// Robot radius (m).
    pub radius_m: f64,
    /// Control step (s).
    pub time_step_s: f64,
    /// The goal is reached within this distance (m).
    pub goal_tolerance_m: f64,
    /// Other robots in the arena (standing robots of the team), at most this many.
    pub max_others: usize,
    /// Goals are drawn within 1 m of the start at first, anywhere after this many steps (0: no
    /// curriculum, goals anywhere from the first episode, as an evaluation wants).
    pub curriculum_steps: usize,
    /// Weight of the per-step terms (−distance − |angle| − 10 near obstacles); the crash's −500
    /// is not weighted. The thesis's 1 makes a crash (−500) cheaper than a few hundred steps
    /// of −distance, and the learner then learns to crash; 0.1 (the terms per second at the
    /// 0.1 s step) keeps the thesis's shape and ordering without that shortcut.
    pub step_weight: f64,
    /// Added once when the robot reaches its goal (the episode then terminates). Not in the
    /// thesis, whose episodes end only when the whole team has formed: without it reaching a
    /// goal is worth no more than hovering next to it, and the learner never finds the last
    /// 0.1 m. 0 gives the thesis's reward exactly.
    pub arrival_bonus: f64,
    /// Weight of a progress term `(previous distance − distance) / time step` (m/s): the
    /// thesis's stated intent, "more reward when it approaches the goal and less when it does
    /// not", as a per-step difference the critic can see at once. Not in the thesis's formula;
    /// 0 gives it exactly.
    pub progress_weight: f64,
}

impl Default for FormationEnvConfig {
    fn default() -> Self {
        Self {
            half_side_m: 4.0,
            radius_m: 0.15,
            time_step_s: 0.1,
            goal_tolerance_m: 0.1,
            max_others: 6,
            curriculum_steps: 20_000,
            step_weight: 0.1,
            arrival_bonus: 0.0,
            progress_weight: 0.0,
        }
    }
}

/// A unicycle robot.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Body {
    x: f64,
    y: f64,
    yaw: f64,
    v: f64,
    w: f64,
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// Distance along the ray from `(x, y)` at `angle` to the first disc of `others` (centre,
/// radius) or the arena wall, capped at the LiDAR's range.
fn cast(x: f64, y: f64, angle: f64, others: &[(f64, f64)], radius: f64, half: f64) -> f64 {
    let (dy, dx) = angle.sin_cos();
    let mut best = LIDAR_RANGE_M;
    // Walls: the ray leaves the box [−half, half]² at the smallest positive crossing.
    for (p, d) in [(x, dx), (y, dy)] {
        if d > 1e-12 {
            best = best.min((half - p) / d);
        } else if d < -1e-12 {
            best = best.min((-half - p) / d);
        }
    }
    for &(cx, cy) in others {
        let (ox, oy) = (cx - x, cy - y);
        let along = ox * dx + oy * dy;
        if along <= 0.0 {
            continue;
        }
        let perp_sq = ox * ox + oy * oy - along * along;
        let r_sq = radius * radius;
        if perp_sq < r_sq {
            let t = along - (r_sq - perp_sq).sqrt();
            best = best.min(t.max(0.0));
        }
    }
    best.max(0.0)
}

/// Bearing of observation beam `k` (0 … [`FORMATION_BEAMS`] − 1) from the robot's heading (rad):
/// −85.5° … +85.5°, 9° apart, the front 20 of 40 beams around the robot.
pub fn formation_beam_angle(k: usize) -> f64 {
    (-85.5 + 9.0 * k as f64).to_radians()
}

/// What one follower knows when it builds its observation: the inputs of
/// [`formation_observation`], in the environment's units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FollowerView {
    /// Its position (m).
    pub position: (f64, f64),
    /// Its heading (rad).
    pub yaw: f64,
    /// Its linear velocity (m/s, in the action's range [0.2, 0.5]).
    pub v: f64,
    /// Its angular velocity (rad/s, in [−π, π]).
    pub w: f64,
    /// Its slot (m).
    pub goal: (f64, f64),
    /// Half the side of the arena the distance is normalised by (m): the training arena's.
    pub half_side_m: f64,
}

/// The 24-value observation (see the module docs for each value's normalisation) of a
/// follower in `view` whose [`formation_beam_angle`] beams read `ranges` (m; capped at
/// [`LIDAR_RANGE_M`] by the caller). The training environment builds its observation with this
/// function, and so does a follower process from its own odometry and scan.
pub fn formation_observation(view: &FollowerView, ranges: &[f64; FORMATION_BEAMS]) -> Vec<f32> {
    let (gx, gy) = (view.goal.0 - view.position.0, view.goal.1 - view.position.1);
    let distance = (gx * gx + gy * gy).sqrt();
    let angle = wrap(gy.atan2(gx) - view.yaw);
    let diagonal = 2.0 * view.half_side_m * std::f64::consts::SQRT_2;
    let mut obs = Vec::with_capacity(FORMATION_OBS_DIM);
    obs.push((distance / diagonal).min(1.0) as f32);
    obs.push(((angle + PI) / (2.0 * PI)) as f32);
    obs.push(((view.v - V_MIN) / (V_MAX - V_MIN)).clamp(0.0, 1.0) as f32);
    obs.push(((view.w + PI) / (2.0 * PI)).clamp(0.0, 1.0) as f32);
    obs.extend(ranges.iter().map(|range| (range / LIDAR_RANGE_M) as f32));
    obs
}

/// The 24-value observation of `body` heading for `goal` among `others` (and the smallest beam).
fn observe(body: &Body, goal: (f64, f64), others: &[(f64, f64)], radius: f64, half: f64) -> (Vec<f32>, f64) {
    let mut ranges = [0.0; FORMATION_BEAMS];
    let mut nearest = LIDAR_RANGE_M;
    for (k, range) in ranges.iter_mut().enumerate() {
        *range = cast(body.x, body.y, body.yaw + formation_beam_angle(k), others, radius, half);
        nearest = nearest.min(*range);
    }
    let view =
        FollowerView { position: (body.x, body.y), yaw: body.yaw, v: body.v, w: body.w, goal, half_side_m: half };
    (formation_observation(&view, &ranges), nearest)
}

/// The action's `[v, ω]` as the environment drives it: clamped to the thesis's ranges
/// (`v ∈ [0.2, 0.5] m/s`, `ω ∈ [−π, π] rad/s`), a non-finite value read as `v = 0.2`, `ω = 0`.
pub fn formation_action(action: &[f32]) -> (f64, f64) {
    let v = f64::from(action.first().copied().unwrap_or(0.0)).clamp(V_MIN, V_MAX);
    let w = f64::from(action.get(1).copied().unwrap_or(0.0)).clamp(-PI, PI);
    (if v.is_finite() { v } else { V_MIN }, if w.is_finite() { w } else { 0.0 })
}

/// Moves a unicycle one step with `action = [v, ω]` clamped to the thesis's ranges.
fn drive(body: &mut Body, action: &[f32], dt: f64) {
    (body.v, body.w) = formation_action(action);
    body.yaw = wrap(body.yaw + body.w * dt);
    body.x += body.v * body.yaw.cos() * dt;
    body.y += body.v * body.yaw.sin() * dt;
}

/// Whether a robot at `(x, y)` touches a wall or one of `others`.
fn crashed(x: f64, y: f64, others: &[(f64, f64)], radius: f64, half: f64) -> bool {
    x.abs() > half - radius
        || y.abs() > half - radius
        || others.iter().any(|&(ox, oy)| (ox - x).powi(2) + (oy - y).powi(2) < 4.0 * radius * radius)
}

/// One follower driving to its slot among standing team mates, inside a walled arena.
///
/// ```
/// use ferrobot_env::{Env, Space};
/// use ferrobot_swarm::{FormationEnv, FormationEnvConfig, FORMATION_OBS_DIM};
/// let mut env = FormationEnv::new(FormationEnvConfig::default())?;
/// let (obs, _) = env.reset(Some(3));
/// assert_eq!(obs.len(), FORMATION_OBS_DIM);
/// let step = env.step(&vec![0.3, 0.0]);
/// assert!(step.reward < 0.0); // −distance − |angle| is never positive
/// assert!(matches!(env.action_space(), Space::Box { .. }));
/// # Ok::<(), ferrobot_swarm::SwarmError>(())
/// ```
#[derive(Clone, Debug)]
pub struct FormationEnv {
    config: FormationEnvConfig,
    rng: ferrobot_core::ChaCha8Rng,
    body: Body,
    goal: (f64, f64),
    others: Vec<(f64, f64)>,
    total_steps: usize,
}

impl FormationEnv {
    /// A new environment (call [`Env::reset`] before stepping).
    pub fn new(config: FormationEnvConfig) -> Result<Self> {
        for (name, v) in [
            ("half_side_m", config.half_side_m),
            ("radius_m", config.radius_m),
            ("time_step_s", config.time_step_s),
            ("goal_tolerance_m", config.goal_tolerance_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SwarmError::Parameter { name, message: format!("must be positive, got {v}") });
            }
        }
        for (name, v) in [
            ("step_weight", config.step_weight),
            ("arrival_bonus", config.arrival_bonus),
            ("progress_weight", config.progress_weight),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SwarmError::Parameter { name, message: format!("must be finite and ≥ 0, got {v}") });
            }
        }
        if config.half_side_m < 4.0 * config.radius_m + 1.0 {
            return Err(SwarmError::Parameter {
                name: "half_side_m",
                message: format!("{} m leaves no room for robots of radius {} m", config.half_side_m, config.radius_m),
            });
        }
        Ok(Self {
            config,
            rng: ferrobot_core::seeded_rng(0),
            body: Body { x: 0.0, y: 0.0, yaw: 0.0, v: V_MIN, w: 0.0 },
            goal: (1.0, 0.0),
            others: Vec::new(),
            total_steps: 0,
        })
    }

    /// The goal of the current episode (m).
    pub fn goal(&self) -> (f64, f64) {
        self.goal
    }

    /// What the current observation is built from: the follower's view and its beams' ranges
    /// (m), so that `formation_observation(&view, &ranges)` is the observation the last
    /// `reset` or `step` returned. A follower process builds the same from its odometry and
    /// scan; this lets a test compare the two.
    pub fn follower_view(&self) -> (FollowerView, [f64; FORMATION_BEAMS]) {
        let (b, r, half) = (&self.body, self.config.radius_m, self.config.half_side_m);
        let mut ranges = [0.0; FORMATION_BEAMS];
        for (k, range) in ranges.iter_mut().enumerate() {
            *range = cast(b.x, b.y, b.yaw + formation_beam_angle(k), &self.others, r, half);
        }
        let view =
            FollowerView { position: (b.x, b.y), yaw: b.yaw, v: b.v, w: b.w, goal: self.goal, half_side_m: half };
        (view, ranges)
    }

    fn free_point(&mut self, clearance: f64, taken: &[(f64, f64)]) -> (f64, f64) {
        let edge = self.config.half_side_m - self.config.radius_m - 0.35;
        // Rejection sampling; the arena is large enough that this ends quickly, and the last
        // draw is kept after many tries so a crowded set-up cannot loop forever.
        let mut p = (0.0, 0.0);
        for _ in 0..1000 {
            p = (self.rng.random_range(-edge..edge), self.rng.random_range(-edge..edge));
            if taken.iter().all(|q| (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2) >= clearance * clearance) {
                break;
            }
        }
        p
    }
}

impl Env for FormationEnv {
    type Observation = Vec<f32>;
    type Action = Vec<f32>;

    fn reset(&mut self, seed: Option<u64>) -> (Vec<f32>, Info) {
        if let Some(s) = seed {
            self.rng = ferrobot_core::seeded_rng(s);
        }
        let r = self.config.radius_m;
        let count = self.rng.random_range(0..=self.config.max_others);
        let mut placed: Vec<(f64, f64)> = Vec::new();
        for _ in 0..count {
            let p = self.free_point(4.0 * r + 0.2, &placed);
            placed.push(p);
        }
        let start = self.free_point(2.0 * r + 0.4, &placed);
        // Curriculum: goals within `reach` of the start, growing from 1 m to the whole arena.
        let progress = if self.config.curriculum_steps == 0 {
            1.0
        } else {
            (self.total_steps as f64 / self.config.curriculum_steps as f64).min(1.0)
        };
        let reach = 1.0 + progress * 4.0 * self.config.half_side_m;
        let mut goal = start;
        for _ in 0..1000 {
            goal = self.free_point(2.0 * r + 0.3, &placed);
            let d = ((goal.0 - start.0).powi(2) + (goal.1 - start.1).powi(2)).sqrt();
            if d <= reach && d > 2.0 * self.config.goal_tolerance_m {
                break;
            }
        }
        self.others = placed;
        self.goal = goal;
        let yaw = self.rng.random_range(-PI..PI);
        self.body = Body { x: start.0, y: start.1, yaw, v: V_MIN, w: 0.0 };
        let (obs, _) = observe(&self.body, self.goal, &self.others, r, self.config.half_side_m);
        (obs, Info::new())
    }

    fn step(&mut self, action: &Vec<f32>) -> Step<Vec<f32>> {
        self.total_steps += 1;
        let (r, half) = (self.config.radius_m, self.config.half_side_m);
        let before = ((self.goal.0 - self.body.x).powi(2) + (self.goal.1 - self.body.y).powi(2)).sqrt();
        drive(&mut self.body, action, self.config.time_step_s);
        let (obs, nearest) = observe(&self.body, self.goal, &self.others, r, half);
        let distance = ((self.goal.0 - self.body.x).powi(2) + (self.goal.1 - self.body.y).powi(2)).sqrt();
        let angle = wrap((self.goal.1 - self.body.y).atan2(self.goal.0 - self.body.x) - self.body.yaw);
        let crash = crashed(self.body.x, self.body.y, &self.others, r, half);
        let near = if nearest < NEAR_M { 10.0 } else { 0.0 };
        let mut reward = -self.config.step_weight * (distance + angle.abs() + near)
            + self.config.progress_weight * (before - distance) / self.config.time_step_s;
        let arrived = distance <= self.config.goal_tolerance_m && !crash;
        if crash {
            reward -= 500.0;
        } else if arrived {
            reward += self.config.arrival_bonus;
        }
        let mut info = Info::new();
        info.insert("distance_m".into(), distance);
        info.insert("crash".into(), f64::from(u8::from(crash)));
        info.insert("arrived".into(), f64::from(u8::from(arrived)));
        Step { obs, reward, terminated: crash || arrived, truncated: false, info }
    }

    fn observation_space(&self) -> Space {
        Space::box1(vec![0.0; FORMATION_OBS_DIM], vec![1.0; FORMATION_OBS_DIM])
    }

    fn action_space(&self) -> Space {
        Space::box1(vec![V_MIN as f32, -PI as f32], vec![V_MAX as f32, PI as f32])
    }
}

/// A simple analytic policy on the same observation: turn toward the goal (ω = 2·angle),
/// drive fast when facing it, slowly otherwise. Used as a sanity reference in tests and
/// reports.
pub fn heading_policy(obs: &[f32]) -> Vec<f32> {
    let angle = f64::from(obs.get(1).copied().unwrap_or(0.5)) * 2.0 * PI - PI;
    let v = if angle.abs() < 0.3 { V_MAX } else { V_MIN };
    vec![v as f32, (2.0 * angle).clamp(-PI, PI) as f32]
}

/// What a formation driven by per-robot policies measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PolicyFormationReport {
    /// Robots including the leader.
    pub robots: usize,
    /// Every follower arrived (within the tolerance) before the time limit, with no collision.
    pub converged: bool,
    /// Followers that arrived.
    pub arrived: usize,
    /// Time from the leader's broadcast until the last follower arrived, or the limit (s).
    pub time_to_form_s: f64,
    /// Largest distance of a follower from its slot at the end (m).
    pub formation_error_m: f64,
    /// Robot–robot contacts (counted once per contact episode) plus wall hits.
    pub collisions: usize,
}

/// Runs `config`'s formation with every follower driven by `policy` on its own observation:
/// the same starts as [`run_formation`](crate::run_formation), the leader standing at the
/// team's centroid, slots planned and assigned (Hungarian) as the leader does, then each
/// follower drives until it is within `config.tolerance_m` of its slot and stops there.
pub fn run_formation_with_policy(
    config: &FormationConfig,
    policy: &dyn Fn(&[f32]) -> Vec<f32>,
) -> Result<PolicyFormationReport> {
    let n = config.robots;
    if n < 2 {
        return Err(SwarmError::Parameter {
            name: "robots",
            message: format!("need a leader and a follower, got {n}"),
        });
    }
    let starts = start_positions(config);
    let centroid =
        (starts.iter().map(|p| p.0).sum::<f64>() / n as f64, starts.iter().map(|p| p.1).sum::<f64>() / n as f64);
    let offsets = plan_offsets(config, n - 1, centroid, &[]);
    let slots: Vec<(f64, f64)> = offsets.iter().map(|o| (centroid.0 + o.0, centroid.1 + o.1)).collect();
    let followers: Vec<(f64, f64)> = starts[1..].to_vec();
    let slot_of = hungarian(&CostMatrix::from_distances(&followers, &slots, true)?);
    // A walled arena around everything, as in training, and no smaller than the training
    // arena: the observation's distance is a share of the arena's diagonal, so the same
    // arena gives the policy the same scale it learned on.
    let extent =
        starts.iter().chain(&slots).map(|p| (p.0 - centroid.0).abs().max((p.1 - centroid.1).abs())).fold(0.0, f64::max);
    let half = (extent + 1.5).max(FormationEnvConfig::default().half_side_m);
    let mut rng = ferrobot_core::seeded_rng(config.seed ^ 0x5eed);
    let mut bodies: Vec<Body> = starts
        .iter()
        .map(|p| Body { x: p.0 - centroid.0, y: p.1 - centroid.1, yaw: rng.random_range(-PI..PI), v: V_MIN, w: 0.0 })
        .collect();
    bodies[0].x = 0.0;
    bodies[0].y = 0.0;
    let goal = |r: usize| {
        let s = slots[slot_of[r - 1]];
        (s.0 - centroid.0, s.1 - centroid.1)
    };
    let r = config.radius_m;
    let dt = config.time_step_s;
    let max_steps = (config.time_limit_s.min(120.0) / dt).ceil() as usize;
    let mut arrived = vec![false; n];
    arrived[0] = true;
    let mut in_contact = vec![false; n * n];
    let mut wall = vec![false; n];
    let mut collisions = 0;
    let mut step = 0;
    while step < max_steps && !arrived.iter().all(|&a| a) {
        let positions: Vec<(f64, f64)> = bodies.iter().map(|b| (b.x, b.y)).collect();
        for i in 1..n {
            if arrived[i] {
                continue;
            }
            let others: Vec<(f64, f64)> =
                positions.iter().enumerate().filter(|&(j, _)| j != i).map(|(_, &p)| p).collect();
            let (obs, _) = observe(&bodies[i], goal(i), &others, r, half);
            drive(&mut bodies[i], &policy(&obs), dt);
            let g = goal(i);
            if ((bodies[i].x - g.0).powi(2) + (bodies[i].y - g.1).powi(2)).sqrt() <= config.tolerance_m {
                arrived[i] = true;
            }
        }
        step += 1;
        for i in 0..n {
            let b = bodies[i];
            let hit = b.x.abs() > half - r || b.y.abs() > half - r;
            if hit && !wall[i] {
                collisions += 1;
            }
            wall[i] = hit;
            for j in i + 1..n {
                let touching = (b.x - bodies[j].x).powi(2) + (b.y - bodies[j].y).powi(2) < 4.0 * r * r;
                if touching && !in_contact[i * n + j] {
                    collisions += 1;
                }
                in_contact[i * n + j] = touching;
            }
        }
    }
    let error = (1..n)
        .map(|i| {
            let g = goal(i);
            ((bodies[i].x - g.0).powi(2) + (bodies[i].y - g.1).powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    let count = arrived.iter().skip(1).filter(|&&a| a).count();
    Ok(PolicyFormationReport {
        robots: n,
        converged: count == n - 1 && collisions == 0,
        arrived: count,
        time_to_form_s: (step as f64 * dt * 1e6).round() / 1e6,
        formation_error_m: error,
        collisions,
    })
}

/// The analytic controller's figures on the same footing: the leader protocol with assignment
/// and ORCA ([`run_formation`](crate::run_formation)), its time counted from the leader's
/// broadcast (the first moment slots exist) to completion.
pub fn analytic_formation_report(config: &FormationConfig) -> Result<PolicyFormationReport> {
    let (report, trace) = run_formation_traced(config, 1)?;
    let broadcast = trace.frames.iter().find(|f| f.slots.iter().any(Option::is_some)).map_or(0.0, |f| f.time_s);
    let last = trace.frames.last();
    let arrived = last.map_or(0, |f| {
        f.positions
            .iter()
            .zip(&f.slots)
            .filter(|(p, s)| {
                s.is_some_and(|s| ((p.0 - s.0).powi(2) + (p.1 - s.1).powi(2)).sqrt() <= config.tolerance_m)
            })
            .count()
    });
    Ok(PolicyFormationReport {
        robots: report.robots,
        converged: report.converged && report.collisions == 0,
        arrived,
        time_to_form_s: ((report.time_s - broadcast) * 1e6).round() / 1e6,
        formation_error_m: report.formation_error_m,
        collisions: report.collisions,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beams_hit_walls_and_discs_where_geometry_says() {
        // Facing +x from the centre of an 8 m arena: the wall is 4 m away, past the range.
        assert_eq!(cast(0.0, 0.0, 0.0, &[], 0.15, 4.0), LIDAR_RANGE_M);
        assert!((cast(2.0, 0.0, 0.0, &[], 0.15, 4.0) - 2.0).abs() < 1e-12);
        assert!((cast(0.0, 1.0, PI / 2.0, &[], 0.15, 4.0) - 3.0).abs() < 1e-12);
        // A disc straight ahead, and one 0.1 m off the beam: the chord's near end.
        assert!((cast(0.0, 0.0, 0.0, &[(1.5, 0.0)], 0.15, 4.0) - 1.35).abs() < 1e-12);
        let off = 1.5 - (0.15f64 * 0.15 - 0.01).sqrt();
        assert!((cast(0.0, 0.0, 0.0, &[(1.5, 0.1)], 0.15, 4.0) - off).abs() < 1e-12);
        // Behind the robot or beside the beam: unseen.
        assert_eq!(cast(0.0, 0.0, 0.0, &[(-1.0, 0.0), (1.0, 0.2)], 0.15, 4.0), LIDAR_RANGE_M);
    }
}
