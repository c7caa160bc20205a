use super::EnvRng;
use crate::env::{Env, Info, Space, Step};
use crate::state::EnvState;
use crate::wrappers::TimeLimit;

const GRAVITY: f64 = 9.8;
const MASS_CART: f64 = 1.0;
const MASS_POLE: f64 = 0.1;
const TOTAL_MASS: f64 = MASS_POLE + MASS_CART;
const LENGTH: f64 = 0.5; // half the pole's length (m)
const POLE_MASS_LENGTH: f64 = MASS_POLE * LENGTH;
const FORCE_MAG: f64 = 10.0;
const TAU: f64 = 0.02; // s between state updates
const THETA_THRESHOLD: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;
const X_THRESHOLD: f64 = 2.4;

/// `CartPole-v1`: balance a pole on a cart by pushing it left (action 0) or right (action 1).
///
/// State `[x (m), x_dot (m/s), theta (rad), theta_dot (rad/s)]` in f64, observed as f32.
/// Reward 1 per step, including the step that terminates (|x| > 2.4 m or |theta| > 12°).
#[derive(Debug, Clone)]
pub struct CartPole {
    state: [f64; 4],
    steps_beyond_terminated: Option<usize>,
    rng: EnvRng,
}

impl Default for CartPole {
    fn default() -> Self {
        Self::new()
    }
}

impl CartPole {
    /// Gymnasium's id for this environment.
    pub const ID: &'static str = "CartPole-v1";
    /// The registered `max_episode_steps`.
    pub const MAX_EPISODE_STEPS: usize = 500;

    /// The environment as `gymnasium.make("CartPole-v1")` builds it: with its time limit.
    pub fn make() -> TimeLimit<Self> {
        TimeLimit::new(Self::new(), Self::MAX_EPISODE_STEPS)
    }

    /// A cart-pole at rest at the origin; call `reset` before stepping.
    pub fn new() -> Self {
        Self { state: [0.0; 4], steps_beyond_terminated: None, rng: EnvRng::new() }
    }

    /// The internal f64 state.
    pub fn state(&self) -> [f64; 4] {
        self.state
    }

    /// Overwrites the internal state, as after a `reset`.
    pub fn set_state(&mut self, state: [f64; 4]) {
        self.state = state;
        self.steps_beyond_terminated = None;
    }

    fn observation(&self) -> Vec<f32> {
        self.state.iter().map(|&v| v as f32).collect()
    }
}

impl Env for CartPole {
    type Observation = Vec<f32>;
    type Action = usize;

    fn reset(&mut self, seed: Option<u64>) -> (Vec<f32>, Info) {
        let rng = self.rng.reseed(seed);
        let mut state = [0.0; 4];
        for value in &mut state {
            *value = rng.uniform(-0.05, 0.05);
        }
        self.set_state(state);
        (self.observation(), Info::new())
    }

    fn step(&mut self, action: &usize) -> Step<Vec<f32>> {
        assert!(*action < 2, "CartPole-v1 action {action} is not in Discrete(2)");
        let [x, x_dot, theta, theta_dot] = self.state;
        let force = if *action == 1 { FORCE_MAG } else { -FORCE_MAG };
        let cos_theta = theta.cos();
        let sin_theta = theta.sin();
        // np.square: a plain multiplication, not pow.
        let temp = (force + POLE_MASS_LENGTH * (theta_dot * theta_dot) * sin_theta) / TOTAL_MASS;
        let theta_acc = (GRAVITY * sin_theta - cos_theta * temp)
            / (LENGTH * (4.0 / 3.0 - MASS_POLE * (cos_theta * cos_theta) / TOTAL_MASS));
        let x_acc = temp - POLE_MASS_LENGTH * theta_acc * cos_theta / TOTAL_MASS;
        // Explicit Euler: positions advance with the old velocities.
        self.state = [x + TAU * x_dot, x_dot + TAU * x_acc, theta + TAU * theta_dot, theta_dot + TAU * theta_acc];
        let [x, _, theta, _] = self.state;
        // Gymnasium's comparisons, kept as written: a NaN state does not terminate there either.
        #[allow(clippy::manual_range_contains)]
        let terminated = x < -X_THRESHOLD || x > X_THRESHOLD || theta < -THETA_THRESHOLD || theta > THETA_THRESHOLD;
        let reward = if !terminated {
            1.0
        } else if self.steps_beyond_terminated.is_none() {
            self.steps_beyond_terminated = Some(0);
            1.0
        } else {
            // Stepping after termination is undefined behaviour in Gymnasium (it warns); it
            // pays 0 from then on.
            if let Some(n) = self.steps_beyond_terminated.as_mut() {
                *n += 1;
            }
            0.0
        };
        Step { obs: self.observation(), reward, terminated, truncated: false, info: Info::new() }
    }

    fn observation_space(&self) -> Space {
        let high = [X_THRESHOLD * 2.0, f64::from(f32::MAX), THETA_THRESHOLD * 2.0, f64::from(f32::MAX)];
        Space::box1(high.iter().map(|&h| -h as f32).collect(), high.iter().map(|&h| h as f32).collect())
    }

    fn action_space(&self) -> Space {
        Space::discrete(2)
    }
}

/// `[x, x_dot, theta, theta_dot]` as f64 bits, steps beyond termination (`u64::MAX` for none),
/// the generator's five words.
impl EnvState for CartPole {
    fn save_state(&self) -> Vec<u64> {
        let mut words: Vec<u64> = self.state.iter().map(|v| v.to_bits()).collect();
        words.push(self.steps_beyond_terminated.map_or(u64::MAX, |n| n as u64));
        words.extend(self.rng.to_words());
        words
    }

    fn load_state(&mut self, words: &[u64]) -> bool {
        let (Some(state), Some(&beyond), Some(rng)) =
            (words.get(..4), words.get(4), words.get(5..).and_then(EnvRng::from_words))
        else {
            return false;
        };
        for (value, bits) in self.state.iter_mut().zip(state) {
            *value = f64::from_bits(*bits);
        }
        self.steps_beyond_terminated = (beyond != u64::MAX).then_some(beyond as usize);
        self.rng = rng;
        true
    }
}
