use super::{EnvRng, pow2};
use crate::env::{Env, Info, Space, Step};
use crate::state::EnvState;
use crate::wrappers::TimeLimit;

const MIN_ACTION: f64 = -1.0;
const MAX_ACTION: f64 = 1.0;
const MIN_POSITION: f64 = -1.2; // m
const MAX_POSITION: f64 = 0.6; // m
const MAX_SPEED: f64 = 0.07; // m per step
const GOAL_POSITION: f64 = 0.45; // m
const POWER: f64 = 0.0015;

/// A Python number as NumPy 2 sees it: the dtype decides the precision of every operation.
///
/// Gymnasium's MountainCarContinuous mixes `np.float32` (the action, the state after a step),
/// `np.float64` (the state after reset) and Python floats (constants, clipped values); NEP 50's
/// promotion rules pick the precision: float32 with a Python float stays float32 (the Python
/// float rounded first), float32 with float64 is float64.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Num {
    F32(f32),
    F64(f64),
    Python(f64),
}

impl Num {
    fn wide(self) -> f64 {
        match self {
            Num::F32(v) => f64::from(v),
            Num::F64(v) | Num::Python(v) => v,
        }
    }

    /// Applies `op` in the precision NEP 50 promotes the pair to.
    fn binary(self, other: Num, op: impl Fn(f64, f64) -> f64, op32: impl Fn(f32, f32) -> f32) -> Num {
        use Num::*;
        match (self, other) {
            (Python(a), Python(b)) => Python(op(a, b)),
            (F32(a), F32(b)) => F32(op32(a, b)),
            (F32(a), Python(b)) => F32(op32(a, b as f32)),
            (Python(a), F32(b)) => F32(op32(a as f32, b)),
            _ => F64(op(self.wide(), other.wide())),
        }
    }

    fn add(self, other: Num) -> Num {
        self.binary(other, |a, b| a + b, |a, b| a + b)
    }

    fn sub(self, other: Num) -> Num {
        self.binary(other, |a, b| a - b, |a, b| a - b)
    }

    fn mul(self, other: Num) -> Num {
        self.binary(other, |a, b| a * b, |a, b| a * b)
    }

    /// `self > other` compared in the promoted precision.
    fn gt(self, other: Num) -> bool {
        self.compare(other, |a, b| a > b, |a, b| a > b)
    }

    fn lt(self, other: Num) -> bool {
        self.compare(other, |a, b| a < b, |a, b| a < b)
    }

    fn ge(self, other: Num) -> bool {
        self.compare(other, |a, b| a >= b, |a, b| a >= b)
    }

    fn eq(self, other: Num) -> bool {
        self.compare(other, |a, b| a == b, |a, b| a == b)
    }

    fn compare(self, other: Num, op: impl Fn(f64, f64) -> bool, op32: impl Fn(f32, f32) -> bool) -> bool {
        use Num::*;
        match (self, other) {
            (F32(a), F32(b)) => op32(a, b),
            (F32(a), Python(b)) => op32(a, b as f32),
            (Python(a), F32(b)) => op32(a as f32, b),
            _ => op(self.wide(), other.wide()),
        }
    }
}

/// `MountainCarContinuous-v0`: drive an under-powered car up the right hill with a force in
/// `[-1, 1]` (clipped).
///
/// State `[position (m), velocity (m/step)]`, float64 after reset and float32 after every step,
/// as in Gymnasium. Reward `100` on reaching `position >= 0.45` minus `0.1 a²` per step (on the
/// unclipped action).
#[derive(Debug, Clone)]
pub struct MountainCarContinuous {
    position: Num,
    velocity: Num,
    rng: EnvRng,
}

impl Default for MountainCarContinuous {
    fn default() -> Self {
        Self::new()
    }
}

impl MountainCarContinuous {
    /// Gymnasium's id for this environment.
    pub const ID: &'static str = "MountainCarContinuous-v0";
    /// The registered `max_episode_steps`.
    pub const MAX_EPISODE_STEPS: usize = 999;

    /// The environment as `gymnasium.make("MountainCarContinuous-v0")` builds it: with its time limit.
    pub fn make() -> TimeLimit<Self> {
        TimeLimit::new(Self::new(), Self::MAX_EPISODE_STEPS)
    }

    /// A car at rest in the valley; call `reset` before stepping.
    pub fn new() -> Self {
        Self { position: Num::F64(-0.5), velocity: Num::F64(0.0), rng: EnvRng::new() }
    }

    /// The internal state, widened to f64.
    pub fn state(&self) -> [f64; 2] {
        [self.position.wide(), self.velocity.wide()]
    }

    /// Overwrites the internal state with a float64 state, as after a `reset`.
    pub fn set_state(&mut self, state: [f64; 2]) {
        self.position = Num::F64(state[0]);
        self.velocity = Num::F64(state[1]);
    }

    fn observation(&self) -> Vec<f32> {
        vec![self.position.wide() as f32, self.velocity.wide() as f32]
    }
}

impl Env for MountainCarContinuous {
    type Observation = Vec<f32>;
    type Action = Vec<f32>;

    fn reset(&mut self, seed: Option<u64>) -> (Vec<f32>, Info) {
        let rng = self.rng.reseed(seed);
        let position = rng.uniform(-0.6, -0.4);
        self.set_state([position, 0.0]);
        (self.observation(), Info::new())
    }

    fn step(&mut self, action: &Vec<f32>) -> Step<Vec<f32>> {
        assert_eq!(action.len(), 1, "MountainCarContinuous-v0 actions have shape (1,)");
        let a = Num::F32(action[0]);
        // `min(max(action[0], -1.0), 1.0)` with Python's builtins: the result is whichever object
        // wins, so a clipped force is a Python float and an unclipped one stays float32.
        let lower = Num::Python(MIN_ACTION);
        let upper = Num::Python(MAX_ACTION);
        let force = if lower.gt(a) { lower } else { a };
        let force = if upper.lt(force) { upper } else { force };
        // `math.cos(3 * position)` returns a Python float whatever the position's dtype.
        let three_position = Num::Python(3.0).mul(self.position);
        let slope = Num::Python(0.0025 * three_position.wide().cos());
        let mut velocity = self.velocity.add(force.mul(Num::Python(POWER)).sub(slope));
        if velocity.gt(Num::Python(MAX_SPEED)) {
            velocity = Num::Python(MAX_SPEED);
        }
        if velocity.lt(Num::Python(-MAX_SPEED)) {
            velocity = Num::Python(-MAX_SPEED);
        }
        let mut position = self.position.add(velocity);
        if position.gt(Num::Python(MAX_POSITION)) {
            position = Num::Python(MAX_POSITION);
        }
        if position.lt(Num::Python(MIN_POSITION)) {
            position = Num::Python(MIN_POSITION);
        }
        if position.eq(Num::Python(MIN_POSITION)) && velocity.lt(Num::Python(0.0)) {
            velocity = Num::Python(0.0);
        }
        let terminated = position.ge(Num::Python(GOAL_POSITION)) && velocity.ge(Num::Python(0.0));
        let mut reward = if terminated { 100.0 } else { 0.0 };
        // `math.pow(action[0], 2) * 0.1`: libm pow in double on the unclipped action.
        reward -= pow2(f64::from(action[0])) * 0.1;
        self.position = Num::F32(position.wide() as f32);
        self.velocity = Num::F32(velocity.wide() as f32);
        Step { obs: self.observation(), reward, terminated, truncated: false, info: Info::new() }
    }

    fn observation_space(&self) -> Space {
        Space::box1(vec![MIN_POSITION as f32, -MAX_SPEED as f32], vec![MAX_POSITION as f32, MAX_SPEED as f32])
    }

    fn action_space(&self) -> Space {
        Space::box1(vec![MIN_ACTION as f32], vec![MAX_ACTION as f32])
    }
}

impl Num {
    /// `[dtype tag, bits]`: 0 float32 (its bits), 1 float64, 2 Python float.
    fn to_words(self) -> [u64; 2] {
        match self {
            Num::F32(v) => [0, u64::from(v.to_bits())],
            Num::F64(v) => [1, v.to_bits()],
            Num::Python(v) => [2, v.to_bits()],
        }
    }

    fn from_words(tag: u64, bits: u64) -> Option<Self> {
        match tag {
            0 => u32::try_from(bits).ok().map(|b| Num::F32(f32::from_bits(b))),
            1 => Some(Num::F64(f64::from_bits(bits))),
            2 => Some(Num::Python(f64::from_bits(bits))),
            _ => None,
        }
    }
}

/// Position and velocity with their NumPy dtypes (the precision of the next step depends on
/// them), then the generator's five words.
impl EnvState for MountainCarContinuous {
    fn save_state(&self) -> Vec<u64> {
        let mut words = self.position.to_words().to_vec();
        words.extend(self.velocity.to_words());
        words.extend(self.rng.to_words());
        words
    }

    fn load_state(&mut self, words: &[u64]) -> bool {
        let [p_tag, p_bits, v_tag, v_bits, ref rest @ ..] = *words else { return false };
        let (Some(position), Some(velocity), Some(rng)) =
            (Num::from_words(p_tag, p_bits), Num::from_words(v_tag, v_bits), EnvRng::from_words(rest))
        else {
            return false;
        };
        (self.position, self.velocity, self.rng) = (position, velocity, rng);
        true
    }
}
