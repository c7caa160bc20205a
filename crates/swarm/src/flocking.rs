//! Reynolds flocking ("Flocks, herds and schools", SIGGRAPH 1987; steering form of "Steering
//! behaviors for autonomous characters", 1999): separation, alignment, cohesion and an optional
//! goal, each a steering force `desired − velocity` clipped to a force limit, with a sensing
//! radius and a speed limit. Neighbours come from a [`SpatialHash`], so a step is O(n).

use crate::error::{Result, SwarmError};
use crate::spatial_hash::{SpatialHash, min_pair_distance};
use rand::Rng;
use serde::Serialize;
use std::time::Instant;

/// Flocking parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FlockParams {
    /// Neighbours farther than this are not seen (m).
    pub sensing_radius_m: f64,
    /// Neighbours closer than this push away (m).
    pub separation_radius_m: f64,
    /// Weight of separation.
    pub separation_weight: f64,
    /// Weight of alignment (match neighbours' mean velocity).
    pub alignment_weight: f64,
    /// Weight of cohesion (steer to neighbours' centre).
    pub cohesion_weight: f64,
    /// Weight of goal attraction (0 = no goal).
    pub goal_weight: f64,
    /// Goal point (m).
    pub goal: (f64, f64),
    /// Steering force limit per unit mass (m/s²).
    pub max_force: f64,
    /// Speed limit (m/s).
    pub max_speed_mps: f64,
    /// Side of the square arena, walls at 0 and this (m).
    pub arena_m: f64,
    /// Step (s).
    pub time_step_s: f64,
}

impl Default for FlockParams {
    fn default() -> Self {
        Self {
            sensing_radius_m: 5.0,
            separation_radius_m: 1.5,
            separation_weight: 1.5,
            alignment_weight: 1.0,
            cohesion_weight: 1.0,
            goal_weight: 0.0,
            goal: (0.0, 0.0),
            max_force: 2.0,
            max_speed_mps: 3.0,
            arena_m: 100.0,
            time_step_s: 0.1,
        }
    }
}

/// A flock of point agents.
#[derive(Clone, Debug)]
pub struct Flock {
    params: FlockParams,
    x: Vec<f64>,
    y: Vec<f64>,
    vx: Vec<f64>,
    vy: Vec<f64>,
    ax: Vec<f64>,
    ay: Vec<f64>,
    hash: SpatialHash,
}

#[inline]
fn steer(dx: f64, dy: f64, vx: f64, vy: f64, speed: f64, max_force: f64) -> (f64, f64) {
    let n = (dx * dx + dy * dy).sqrt();
    if n < 1e-12 {
        return (0.0, 0.0);
    }
    let (fx, fy) = (dx / n * speed - vx, dy / n * speed - vy);
    let f = (fx * fx + fy * fy).sqrt();
    if f > max_force { (fx * max_force / f, fy * max_force / f) } else { (fx, fy) }
}

impl Flock {
    /// `agents` agents at seeded random positions in the arena with random headings.
    pub fn new(params: FlockParams, agents: usize, seed: u64) -> Result<Self> {
        for (name, v) in [
            ("sensing_radius_m", params.sensing_radius_m),
            ("max_speed_mps", params.max_speed_mps),
            ("max_force", params.max_force),
            ("arena_m", params.arena_m),
            ("time_step_s", params.time_step_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SwarmError::Parameter { name, message: format!("must be positive, got {v}") });
            }
        }
        let mut rng = ferrobot_core::seeded_rng(seed);
        let mut flock = Self {
            params,
            x: Vec::with_capacity(agents),
            y: Vec::with_capacity(agents),
            vx: Vec::with_capacity(agents),
            vy: Vec::with_capacity(agents),
            ax: vec![0.0; agents],
            ay: vec![0.0; agents],
            hash: SpatialHash::new(params.sensing_radius_m),
        };
        for _ in 0..agents {
            flock.x.push(rng.random_range(0.0..params.arena_m));
            flock.y.push(rng.random_range(0.0..params.arena_m));
            let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            flock.vx.push(0.5 * params.max_speed_mps * a.cos());
            flock.vy.push(0.5 * params.max_speed_mps * a.sin());
        }
        Ok(flock)
    }

    /// Number of agents.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether the flock is empty.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Positions (m).
    pub fn positions(&self) -> (&[f64], &[f64]) {
        (&self.x, &self.y)
    }

    /// One step: all forces from the same snapshot, then semi-implicit Euler.
    pub fn step(&mut self) {
        let p = self.params;
        self.hash.build(&self.x, &self.y);
        let r2 = p.sensing_radius_m * p.sensing_radius_m;
        let s2 = p.separation_radius_m * p.separation_radius_m;
        let (x, y, vx, vy) = (&self.x, &self.y, &self.vx, &self.vy);
        for i in 0..x.len() {
            let (mut sx, mut sy, mut avx, mut avy, mut cx, mut cy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
            let mut count = 0usize;
            self.hash.for_each_candidate(x[i], y[i], |j| {
                if j == i {
                    return;
                }
                let (dx, dy) = (x[i] - x[j], y[i] - y[j]);
                let d2 = dx * dx + dy * dy;
                if d2 >= r2 {
                    return;
                }
                count += 1;
                avx += vx[j];
                avy += vy[j];
                cx += x[j];
                cy += y[j];
                if d2 < s2 && d2 > 1e-12 {
                    // Inverse-distance weighting: the nearer, the stronger the push.
                    sx += dx / d2;
                    sy += dy / d2;
                }
            });
            let (mut fx, mut fy) = (0.0, 0.0);
            if count > 0 {
                let inv = 1.0 / count as f64;
                let (s_x, s_y) = steer(sx, sy, vx[i], vy[i], p.max_speed_mps, p.max_force);
                let (a_x, a_y) = steer(avx * inv, avy * inv, vx[i], vy[i], p.max_speed_mps, p.max_force);
                let (c_x, c_y) = steer(cx * inv - x[i], cy * inv - y[i], vx[i], vy[i], p.max_speed_mps, p.max_force);
                fx += p.separation_weight * s_x + p.alignment_weight * a_x + p.cohesion_weight * c_x;
                fy += p.separation_weight * s_y + p.alignment_weight * a_y + p.cohesion_weight * c_y;
            }
            if p.goal_weight > 0.0 {
                let (g_x, g_y) = steer(p.goal.0 - x[i], p.goal.1 - y[i], vx[i], vy[i], p.max_speed_mps, p.max_force);
                fx += p.goal_weight * g_x;
                fy += p.goal_weight * g_y;
            }
            // Walls: steer back in within one sensing radius of the arena's edge.
            let margin = p.sensing_radius_m;
            let (mut wx, mut wy) = (0.0, 0.0);
            if x[i] < margin {
                wx = 1.0;
            } else if x[i] > p.arena_m - margin {
                wx = -1.0;
            }
            if y[i] < margin {
                wy = 1.0;
            } else if y[i] > p.arena_m - margin {
                wy = -1.0;
            }
            if wx != 0.0 || wy != 0.0 {
                let (w_x, w_y) = steer(wx, wy, vx[i], vy[i], p.max_speed_mps, p.max_force);
                fx += 2.0 * w_x;
                fy += 2.0 * w_y;
            }
            let f = (fx * fx + fy * fy).sqrt();
            let limit = 2.0 * p.max_force;
            if f > limit {
                fx *= limit / f;
                fy *= limit / f;
            }
            self.ax[i] = fx;
            self.ay[i] = fy;
        }
        let dt = p.time_step_s;
        for i in 0..self.x.len() {
            self.vx[i] += self.ax[i] * dt;
            self.vy[i] += self.ay[i] * dt;
            let s = (self.vx[i] * self.vx[i] + self.vy[i] * self.vy[i]).sqrt();
            if s > p.max_speed_mps {
                self.vx[i] *= p.max_speed_mps / s;
                self.vy[i] *= p.max_speed_mps / s;
            }
            self.x[i] = (self.x[i] + self.vx[i] * dt).clamp(0.0, p.arena_m);
            self.y[i] = (self.y[i] + self.vy[i] * dt).clamp(0.0, p.arena_m);
        }
    }

    /// Polarization: length of the mean unit heading (1 = everyone flies the same way).
    pub fn polarization(&self) -> f64 {
        let (mut sx, mut sy) = (0.0, 0.0);
        for i in 0..self.x.len() {
            let s = (self.vx[i] * self.vx[i] + self.vy[i] * self.vy[i]).sqrt();
            if s > 1e-12 {
                sx += self.vx[i] / s;
                sy += self.vy[i] / s;
            }
        }
        (sx * sx + sy * sy).sqrt() / self.x.len().max(1) as f64
    }

    /// Mean speed (m/s).
    pub fn mean_speed(&self) -> f64 {
        (0..self.x.len()).map(|i| (self.vx[i].powi(2) + self.vy[i].powi(2)).sqrt()).sum::<f64>()
            / self.x.len().max(1) as f64
    }
}

/// What a flocking run measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlockReport {
    /// Agents.
    pub agents: usize,
    /// Steps simulated.
    pub steps: usize,
    /// Mean wall-clock time per step (ms).
    pub ms_per_step: f64,
    /// Polarization at the start (random headings: near 0).
    pub initial_polarization: f64,
    /// Polarization at the end.
    pub polarization: f64,
    /// Mean speed at the end (m/s).
    pub mean_speed_mps: f64,
    /// Closest pair at the end (m).
    pub min_separation_m: f64,
}

/// Runs a flock for `steps` steps; the arena grows with the count to keep 1 agent per 10 m².
pub fn run_flock(agents: usize, steps: usize, seed: u64) -> Result<FlockReport> {
    if agents == 0 {
        return Err(SwarmError::Parameter { name: "agents", message: "need at least 1".into() });
    }
    let params = FlockParams { arena_m: (10.0 * agents as f64).sqrt().max(20.0), ..FlockParams::default() };
    let mut flock = Flock::new(params, agents, seed)?;
    let initial_polarization = flock.polarization();
    let start = Instant::now();
    for _ in 0..steps {
        flock.step();
    }
    let elapsed = start.elapsed().as_secs_f64();
    let mut hash = SpatialHash::new(params.sensing_radius_m);
    let (x, y) = flock.positions();
    Ok(FlockReport {
        agents,
        steps,
        ms_per_step: 1e3 * elapsed / steps.max(1) as f64,
        initial_polarization,
        polarization: flock.polarization(),
        mean_speed_mps: flock.mean_speed(),
        min_separation_m: min_pair_distance(&mut hash, x, y, params.sensing_radius_m).min(params.sensing_radius_m),
    })
}
