//! A two-link planar arm reaching for a target: Gymnasium's `Reacher` task (observation, action,
//! reward and reset as its documentation gives them) on rigid-body dynamics written here from the
//! manipulator equations, not MuJoCo — returns are comparable in kind, not bit for bit.

use crate::env::{Env, Info, Space, Step};
use crate::state::{EnvState, chacha_from_words, chacha_words};
use crate::wrappers::TimeLimit;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Link 1 (shoulder to elbow), m.
const L1: f64 = 0.1;
/// Elbow to fingertip, m.
const L2: f64 = 0.11;
/// Each link as a uniform rod of 0.1 m: a 0.01 m-radius capsule of density 1000 kg/m³, kg.
const MASS: f64 = 0.0356;
const ROD: f64 = 0.1;
/// Rotor inertia added to each joint (MuJoCo's `armature` in Reacher's model), kg m².
const ARMATURE: f64 = 1.0;
/// Viscous joint damping, N m s/rad.
const DAMPING: f64 = 1.0;
/// Torque per unit action (the actuators' gear), N m.
const GEAR: f64 = 200.0;
/// The elbow's range, rad (the shoulder turns freely).
const ELBOW_LIMIT: f64 = 3.0;
/// Integration step, s, and sub-steps per env step (Reacher's timestep and frame skip).
const DT: f64 = 0.01;
const FRAME_SKIP: usize = 2;
/// Targets are drawn uniformly in the disc of this radius, m.
const TARGET_RADIUS: f64 = 0.2;

/// `two-link-reach`: a planar two-joint arm (links 0.1 m and 0.11 m to the fingertip, no
/// gravity) driven by two joint torques `a ∈ [-1, 1]²` × 200 N m, reaching a random target.
///
/// * Dynamics: `M(q) q̈ + C(q, q̇) q̇ + b q̇ = τ` for two uniform rods plus 1 kg m² rotor inertia
///   per joint, semi-implicit Euler with implicit damping, two 0.01 s sub-steps per step; the
///   elbow stops inelastically at ±3 rad.
/// * Observation (10): `cos q1, cos q2, sin q1, sin q2, target x, target y, q̇1, q̇2,
///   fingertip − target (x, y)` (`q2` relative to link 1), as Gymnasium's Reacher-v5.
/// * Reward after the step: `−|fingertip − target| · dist_weight − Σ a² · ctrl_weight`
///   (both weights 1); never terminates; [`make`](Self::make) truncates at 50 steps.
/// * Reset: joint angles uniform in ±0.1 rad, velocities in ±0.005 rad/s, target uniform in
///   the disc of radius 0.2 m (by rejection).
#[derive(Debug, Clone)]
pub struct TwoLinkReach {
    /// `[q1, q2, q̇1, q̇2]`.
    state: [f64; 4],
    target: [f64; 2],
    rng: ChaCha8Rng,
    /// Joint damping (N m s/rad); tests set 0 to check energy conservation.
    damping: f64,
    /// Weight of the distance term.
    pub dist_weight: f64,
    /// Weight of the control term.
    pub ctrl_weight: f64,
}

impl Default for TwoLinkReach {
    fn default() -> Self {
        Self::new()
    }
}

impl TwoLinkReach {
    /// The name `rl train --env` takes.
    pub const ID: &'static str = "two-link-reach";
    /// Steps per episode (Reacher's registered limit).
    pub const MAX_EPISODE_STEPS: usize = 50;
    /// The farthest the fingertip reaches from the shoulder, m.
    pub const REACH: f64 = L1 + L2;

    /// The environment with its 50-step time limit.
    pub fn make() -> TimeLimit<Self> {
        TimeLimit::new(Self::new(), Self::MAX_EPISODE_STEPS)
    }

    /// An arm at rest, stretched along x, target at the origin; call `reset` before stepping.
    pub fn new() -> Self {
        Self {
            state: [0.0; 4],
            target: [0.0; 2],
            rng: ChaCha8Rng::seed_from_u64(0),
            damping: DAMPING,
            dist_weight: 1.0,
            ctrl_weight: 1.0,
        }
    }

    /// The same arm with joint damping `damping` (N m s/rad) instead of 1.
    pub fn with_damping(mut self, damping: f64) -> Self {
        self.damping = damping;
        self
    }

    /// `[q1, q2, q̇1, q̇2]` (rad, rad/s).
    pub fn state(&self) -> [f64; 4] {
        self.state
    }

    /// Overwrites the joint state and the target, as after a `reset`.
    pub fn set_state(&mut self, state: [f64; 4], target: [f64; 2]) {
        self.state = state;
        self.target = target;
    }

    /// The target, m.
    pub fn target(&self) -> [f64; 2] {
        self.target
    }

    /// Forward kinematics: the fingertip for joint angles `q1`, `q2` (relative), m.
    pub fn fingertip_at(q1: f64, q2: f64) -> [f64; 2] {
        [L1 * q1.cos() + L2 * (q1 + q2).cos(), L1 * q1.sin() + L2 * (q1 + q2).sin()]
    }

    /// The fingertip now, m.
    pub fn fingertip(&self) -> [f64; 2] {
        Self::fingertip_at(self.state[0], self.state[1])
    }

    /// The fingertip's distance to the target now, m.
    pub fn distance(&self) -> f64 {
        let [x, y] = self.fingertip();
        (x - self.target[0]).hypot(y - self.target[1])
    }

    /// The distance the inverse-kinematics solution leaves to `target`: 0 inside the annulus
    /// `L1 − L2 ≤ r ≤ L1 + L2` the fingertip sweeps, the gap to it outside (m).
    pub fn ik_distance(target: [f64; 2]) -> f64 {
        let r = target[0].hypot(target[1]);
        (r - (L1 + L2)).max((L2 - L1) - r).max(0.0)
    }

    /// Kinetic energy `½ q̇ᵀ M(q) q̇`, J.
    pub fn kinetic_energy(&self) -> f64 {
        let [_, q2, w1, w2] = self.state;
        let m = mass_matrix(q2);
        0.5 * (m[0][0] * w1 * w1 + 2.0 * m[0][1] * w1 * w2 + m[1][1] * w2 * w2)
    }

    fn observation(&self) -> Vec<f32> {
        let [q1, q2, w1, w2] = self.state;
        let [x, y] = self.fingertip();
        [
            q1.cos(),
            q2.cos(),
            q1.sin(),
            q2.sin(),
            self.target[0],
            self.target[1],
            w1,
            w2,
            x - self.target[0],
            y - self.target[1],
        ]
        .iter()
        .map(|v| *v as f32)
        .collect()
    }

    fn substep(&mut self, torque: [f64; 2]) {
        let [q1, q2, w1, w2] = self.state;
        let m = mass_matrix(q2);
        // Coriolis and centrifugal terms of the two-link arm, h = m2 l1 c2 sin q2.
        let h = MASS * L1 * (ROD / 2.0) * q2.sin();
        let bias = [-h * (2.0 * w1 * w2 + w2 * w2), h * w1 * w1];
        // (M + dt·b) q̈ = τ − C q̇ − b q̇: damping taken implicitly, as MuJoCo's Euler does, so it
        // never destabilizes the step.
        let a = [[m[0][0] + DT * self.damping, m[0][1]], [m[1][0], m[1][1] + DT * self.damping]];
        let rhs = [torque[0] - bias[0] - self.damping * w1, torque[1] - bias[1] - self.damping * w2];
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        let acc = [(rhs[0] * a[1][1] - a[0][1] * rhs[1]) / det, (a[0][0] * rhs[1] - a[1][0] * rhs[0]) / det];
        let (w1, mut w2) = (w1 + DT * acc[0], w2 + DT * acc[1]);
        let q1 = q1 + DT * w1;
        let mut q2 = q2 + DT * w2;
        // The elbow's stop: inelastic, it removes the velocity into the limit.
        if q2.abs() > ELBOW_LIMIT {
            q2 = q2.clamp(-ELBOW_LIMIT, ELBOW_LIMIT);
            if w2 * q2 > 0.0 {
                w2 = 0.0;
            }
        }
        self.state = [q1, q2, w1, w2];
    }
}

/// The joint-space inertia of two uniform rods (mass `MASS`, length `ROD`, centres at the
/// middle) plus each joint's armature; `q2` is the elbow angle.
fn mass_matrix(q2: f64) -> [[f64; 2]; 2] {
    let c = ROD / 2.0;
    let inertia = MASS * ROD * ROD / 12.0;
    let coupling = MASS * L1 * c * q2.cos();
    let m22 = inertia + MASS * c * c;
    let m11 = inertia + MASS * c * c + m22 + MASS * L1 * L1 + 2.0 * coupling;
    let m12 = m22 + coupling;
    [[m11 + ARMATURE, m12], [m12, m22 + ARMATURE]]
}

impl Env for TwoLinkReach {
    type Observation = Vec<f32>;
    type Action = Vec<f32>;

    fn reset(&mut self, seed: Option<u64>) -> (Vec<f32>, Info) {
        if let Some(seed) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(seed);
        }
        let q1 = self.rng.random_range(-0.1..=0.1);
        let q2 = self.rng.random_range(-0.1..=0.1);
        let w1 = self.rng.random_range(-0.005..=0.005);
        let w2 = self.rng.random_range(-0.005..=0.005);
        self.target = loop {
            let t: [f64; 2] = [
                self.rng.random_range(-TARGET_RADIUS..=TARGET_RADIUS),
                self.rng.random_range(-TARGET_RADIUS..=TARGET_RADIUS),
            ];
            if t[0].hypot(t[1]) < TARGET_RADIUS {
                break t;
            }
        };
        self.state = [q1, q2, w1, w2];
        (self.observation(), Info::new())
    }

    fn step(&mut self, action: &Vec<f32>) -> Step<Vec<f32>> {
        assert_eq!(action.len(), 2, "two-link-reach actions have shape (2,)");
        let a = [f64::from(action[0].clamp(-1.0, 1.0)), f64::from(action[1].clamp(-1.0, 1.0))];
        for _ in 0..FRAME_SKIP {
            self.substep([GEAR * a[0], GEAR * a[1]]);
        }
        let distance = self.distance();
        let reward_dist = -distance * self.dist_weight;
        let reward_ctrl = -(a[0] * a[0] + a[1] * a[1]) * self.ctrl_weight;
        let info = Info::from([
            ("distance".to_string(), distance),
            ("reward_dist".to_string(), reward_dist),
            ("reward_ctrl".to_string(), reward_ctrl),
        ]);
        Step { obs: self.observation(), reward: reward_dist + reward_ctrl, terminated: false, truncated: false, info }
    }

    fn observation_space(&self) -> Space {
        Space::box1(vec![f32::NEG_INFINITY; 10], vec![f32::INFINITY; 10])
    }

    fn action_space(&self) -> Space {
        Space::box1(vec![-1.0; 2], vec![1.0; 2])
    }
}

/// Joint state, target, damping and reward weights as f64 bits, then the generator's seven
/// words.
impl EnvState for TwoLinkReach {
    fn save_state(&self) -> Vec<u64> {
        let mut words: Vec<u64> = self.state.iter().chain(&self.target).map(|v| v.to_bits()).collect();
        words.extend([self.damping, self.dist_weight, self.ctrl_weight].map(f64::to_bits));
        words.extend(chacha_words(&self.rng));
        words
    }

    fn load_state(&mut self, words: &[u64]) -> bool {
        let (Some(values), Some(rng)) = (words.get(..9), words.get(9..).and_then(chacha_from_words)) else {
            return false;
        };
        let v: Vec<f64> = values.iter().map(|b| f64::from_bits(*b)).collect();
        self.state = [v[0], v[1], v[2], v[3]];
        self.target = [v[4], v[5]];
        (self.damping, self.dist_weight, self.ctrl_weight) = (v[6], v[7], v[8]);
        self.rng = rng;
        true
    }
}
