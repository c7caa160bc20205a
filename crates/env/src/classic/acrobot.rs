use super::{EnvRng, pow2};
use crate::env::{Env, Info, Space, Step};
use crate::wrappers::TimeLimit;
use std::f64::consts::PI;

const DT: f64 = 0.2; // s
const LINK_LENGTH_1: f64 = 1.0; // m
const LINK_MASS_1: f64 = 1.0; // kg
const LINK_MASS_2: f64 = 1.0; // kg
const LINK_COM_POS_1: f64 = 0.5; // m
const LINK_COM_POS_2: f64 = 0.5; // m
const LINK_MOI: f64 = 1.0; // kg m²
const MAX_VEL_1: f64 = 4.0 * PI; // rad/s
const MAX_VEL_2: f64 = 9.0 * PI; // rad/s
const AVAIL_TORQUE: [f64; 3] = [-1.0, 0.0, 1.0]; // N m

/// `Acrobot-v1`: swing the tip of a two-link pendulum, actuated at the elbow with torque
/// −1, 0 or +1 N m (actions 0, 1, 2), above the bar.
///
/// State `[theta1, theta2 (rad), dtheta1, dtheta2 (rad/s)]` in f64; observation
/// `[cos θ1, sin θ1, cos θ2, sin θ2, dθ1, dθ2]` as f32. One RK4 step of 0.2 s per action with
/// Sutton & Barto's ("book") dynamics; reward −1 per step, 0 on the terminating step.
#[derive(Debug, Clone)]
pub struct Acrobot {
    state: [f64; 4],
    rng: EnvRng,
}

impl Default for Acrobot {
    fn default() -> Self {
        Self::new()
    }
}

/// `_dsdt`, the equations of motion, evaluated in the same operation order as Gymnasium.
fn derivatives(s: [f64; 5]) -> [f64; 5] {
    let (m1, m2, l1) = (LINK_MASS_1, LINK_MASS_2, LINK_LENGTH_1);
    let (lc1, lc2, i1, i2) = (LINK_COM_POS_1, LINK_COM_POS_2, LINK_MOI, LINK_MOI);
    let g = 9.8;
    let a = s[4];
    let [theta1, theta2, dtheta1, dtheta2] = [s[0], s[1], s[2], s[3]];
    let d1 = m1 * pow2(lc1) + m2 * (pow2(l1) + pow2(lc2) + 2.0 * l1 * lc2 * theta2.cos()) + i1 + i2;
    let d2 = m2 * (pow2(lc2) + l1 * lc2 * theta2.cos()) + i2;
    let phi2 = m2 * lc2 * g * (theta1 + theta2 - PI / 2.0).cos();
    let phi1 = -m2 * l1 * lc2 * pow2(dtheta2) * theta2.sin() - 2.0 * m2 * l1 * lc2 * dtheta2 * dtheta1 * theta2.sin()
        + (m1 * lc1 + m2 * l1) * g * (theta1 - PI / 2.0).cos()
        + phi2;
    let ddtheta2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * pow2(dtheta1) * theta2.sin() - phi2)
        / (m2 * pow2(lc2) + i2 - pow2(d2) / d1);
    let ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
    [dtheta1, dtheta2, ddtheta1, ddtheta2, 0.0]
}

fn axpy(y: [f64; 5], a: f64, k: [f64; 5]) -> [f64; 5] {
    std::array::from_fn(|i| y[i] + a * k[i])
}

/// Gymnasium's `wrap`: shift by whole periods into `[m, M]`.
fn wrap(mut x: f64, m: f64, big_m: f64) -> f64 {
    let diff = big_m - m;
    while x > big_m {
        x -= diff;
    }
    while x < m {
        x += diff;
    }
    x
}

/// `min(max(x, m), M)` with Python's builtins (NaN passes through).
fn bound(x: f64, m: f64, big_m: f64) -> f64 {
    let x = if m > x { m } else { x };
    if big_m < x { big_m } else { x }
}

impl Acrobot {
    /// Gymnasium's id for this environment.
    pub const ID: &'static str = "Acrobot-v1";
    /// The registered `max_episode_steps`.
    pub const MAX_EPISODE_STEPS: usize = 500;

    /// The environment as `gymnasium.make("Acrobot-v1")` builds it: with its time limit.
    pub fn make() -> TimeLimit<Self> {
        TimeLimit::new(Self::new(), Self::MAX_EPISODE_STEPS)
    }

    /// An acrobot hanging at rest; call `reset` before stepping.
    pub fn new() -> Self {
        Self { state: [0.0; 4], rng: EnvRng::new() }
    }

    /// The internal f64 state.
    pub fn state(&self) -> [f64; 4] {
        self.state
    }

    /// Overwrites the internal state, as after a `reset`.
    pub fn set_state(&mut self, state: [f64; 4]) {
        self.state = state;
    }

    fn observation(&self) -> Vec<f32> {
        let s = self.state;
        [s[0].cos(), s[0].sin(), s[1].cos(), s[1].sin(), s[2], s[3]].iter().map(|&v| v as f32).collect()
    }

    fn terminal(&self) -> bool {
        let s = self.state;
        -s[0].cos() - (s[1] + s[0]).cos() > 1.0
    }
}

impl Env for Acrobot {
    type Observation = Vec<f32>;
    type Action = usize;

    fn reset(&mut self, seed: Option<u64>) -> (Vec<f32>, Info) {
        let rng = self.rng.reseed(seed);
        // Gymnasium casts the initial state to float32 (`.astype(np.float32)`).
        self.state = std::array::from_fn(|_| f64::from(rng.uniform(-0.1, 0.1) as f32));
        (self.observation(), Info::new())
    }

    fn step(&mut self, action: &usize) -> Step<Vec<f32>> {
        assert!(*action < 3, "Acrobot-v1 action {action} is not in Discrete(3)");
        let s = self.state;
        let y0 = [s[0], s[1], s[2], s[3], AVAIL_TORQUE[*action]];
        // Gymnasium's rk4 over t = [0, dt]: one classic Runge-Kutta step.
        let dt = DT - 0.0;
        let dt2 = dt / 2.0;
        let k1 = derivatives(y0);
        let k2 = derivatives(axpy(y0, dt2, k1));
        let k3 = derivatives(axpy(y0, dt2, k2));
        let k4 = derivatives(axpy(y0, dt, k3));
        let ns: [f64; 4] = std::array::from_fn(|i| y0[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        self.state = [
            wrap(ns[0], -PI, PI),
            wrap(ns[1], -PI, PI),
            bound(ns[2], -MAX_VEL_1, MAX_VEL_1),
            bound(ns[3], -MAX_VEL_2, MAX_VEL_2),
        ];
        let terminated = self.terminal();
        let reward = if terminated { 0.0 } else { -1.0 };
        Step { obs: self.observation(), reward, terminated, truncated: false, info: Info::new() }
    }

    fn observation_space(&self) -> Space {
        let high = [1.0, 1.0, 1.0, 1.0, MAX_VEL_1 as f32, MAX_VEL_2 as f32];
        Space::box1(high.iter().map(|h| -h).collect(), high.to_vec())
    }

    fn action_space(&self) -> Space {
        Space::discrete(3)
    }
}
