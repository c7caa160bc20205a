use super::{EnvRng, pow2, pow2_f32};
use crate::env::{Env, Info, Space, Step};
use crate::state::EnvState;
use crate::wrappers::TimeLimit;
use std::f64::consts::PI;

const MAX_SPEED: f64 = 8.0; // rad/s
const MAX_TORQUE: f32 = 2.0; // N m
const DT: f64 = 0.05; // s
const G: f64 = 10.0; // m/s²
const M: f64 = 1.0; // kg
const L: f64 = 1.0; // m

/// `Pendulum-v1`: swing a pendulum up and keep it upright with a torque in `[-2, 2]` N m.
///
/// State `[theta (rad), theta_dot (rad/s)]` in f64 (theta 0 is upright); observation
/// `[cos theta, sin theta, theta_dot]` as f32. Reward
/// `-(normalize(theta)² + 0.1 theta_dot² + 0.001 u²)`; never terminates.
#[derive(Debug, Clone)]
pub struct Pendulum {
    state: [f64; 2],
    rng: EnvRng,
}

impl Default for Pendulum {
    fn default() -> Self {
        Self::new()
    }
}

/// `((x + pi) mod 2 pi) - pi` with Python's floor modulo (the result has the divisor's sign).
fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Pendulum {
    /// Gymnasium's id for this environment.
    pub const ID: &'static str = "Pendulum-v1";
    /// The registered `max_episode_steps`.
    pub const MAX_EPISODE_STEPS: usize = 200;

    /// The environment as `gymnasium.make("Pendulum-v1")` builds it: with its time limit.
    pub fn make() -> TimeLimit<Self> {
        TimeLimit::new(Self::new(), Self::MAX_EPISODE_STEPS)
    }

    /// A pendulum hanging at rest; call `reset` before stepping.
    pub fn new() -> Self {
        Self { state: [PI, 0.0], rng: EnvRng::new() }
    }

    /// The internal f64 state.
    pub fn state(&self) -> [f64; 2] {
        self.state
    }

    /// Overwrites the internal state, as after a `reset`.
    pub fn set_state(&mut self, state: [f64; 2]) {
        self.state = state;
    }

    fn observation(&self) -> Vec<f32> {
        let [theta, theta_dot] = self.state;
        vec![theta.cos() as f32, theta.sin() as f32, theta_dot as f32]
    }
}

impl Env for Pendulum {
    type Observation = Vec<f32>;
    type Action = Vec<f32>;

    fn reset(&mut self, seed: Option<u64>) -> (Vec<f32>, Info) {
        let rng = self.rng.reseed(seed);
        let theta = rng.uniform(-PI, PI);
        let theta_dot = rng.uniform(-1.0, 1.0);
        self.state = [theta, theta_dot];
        (self.observation(), Info::new())
    }

    fn step(&mut self, action: &Vec<f32>) -> Step<Vec<f32>> {
        assert_eq!(action.len(), 1, "Pendulum-v1 actions have shape (1,)");
        let [th, th_dot] = self.state;
        // np.clip on a float32 array stays float32; NaN propagates like minimum/maximum.
        let u = if action[0].is_nan() { action[0] } else { action[0].clamp(-MAX_TORQUE, MAX_TORQUE) };
        // `0.001 * (u**2)` is float32 arithmetic (NEP 50), widened when added to the f64 terms.
        let torque_cost = 0.001f32 * pow2_f32(u);
        let costs = pow2(angle_normalize(th)) + 0.1 * pow2(th_dot) + f64::from(torque_cost);
        // `3.0 / (m * l**2) * u` is float32 too.
        let torque_term = (3.0 / (M * pow2(L))) as f32 * u;
        let new_th_dot = th_dot + (3.0 * G / (2.0 * L) * th.sin() + f64::from(torque_term)) * DT;
        let new_th_dot = new_th_dot.clamp(-MAX_SPEED, MAX_SPEED);
        // Semi-implicit Euler: the angle advances with the new velocity.
        let new_th = th + new_th_dot * DT;
        self.state = [new_th, new_th_dot];
        Step { obs: self.observation(), reward: -costs, terminated: false, truncated: false, info: Info::new() }
    }

    fn observation_space(&self) -> Space {
        Space::box1(vec![-1.0, -1.0, -MAX_SPEED as f32], vec![1.0, 1.0, MAX_SPEED as f32])
    }

    fn action_space(&self) -> Space {
        Space::box1(vec![-MAX_TORQUE], vec![MAX_TORQUE])
    }
}

/// `[theta, theta_dot]` as f64 bits, then the generator's five words.
impl EnvState for Pendulum {
    fn save_state(&self) -> Vec<u64> {
        let mut words: Vec<u64> = self.state.iter().map(|v| v.to_bits()).collect();
        words.extend(self.rng.to_words());
        words
    }

    fn load_state(&mut self, words: &[u64]) -> bool {
        let (Some(state), Some(rng)) = (words.get(..2), words.get(2..).and_then(EnvRng::from_words)) else {
            return false;
        };
        self.state = [f64::from_bits(state[0]), f64::from_bits(state[1])];
        self.rng = rng;
        true
    }
}
