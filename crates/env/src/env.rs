//! The environment contract, after Gymnasium's `Env` API (gymnasium 1.x).
//!
//! The trait is deliberately small: `reset`, `step` and the two spaces. Everything else — time
//! limits, auto-reset, normalization, statistics — is a wrapper or a vector env built on top, so a
//! new environment (a simulator task, a swarm formation) implements four methods and gets the rest.

use std::collections::BTreeMap;

/// Extra per-step or per-reset data, like Gymnasium's `info` dict: named scalars.
///
/// An empty map does not allocate, so environments that report nothing pay nothing. Wrappers add
/// their own keys (for example [`EpisodeStatistics`](crate::EpisodeStatistics) adds
/// `episode_return` and `episode_length` on the step that ends an episode).
pub type Info = BTreeMap<String, f64>;

/// What one call of [`Env::step`] returns: Gymnasium's `(obs, reward, terminated, truncated, info)`.
///
/// `terminated` means the MDP reached a terminal state (the pole fell, the goal was reached): the
/// value of the next state is zero. `truncated` means the episode was cut for a reason outside the
/// MDP, normally a time limit: the next state still has value and learners must bootstrap from it.
/// Both may be true on the same step.
#[derive(Debug, Clone, PartialEq)]
pub struct Step<O> {
    /// The observation after the action.
    pub obs: O,
    /// The reward for the transition.
    pub reward: f64,
    /// The episode reached a terminal state of the MDP.
    pub terminated: bool,
    /// The episode was cut short (time limit), not by the MDP.
    pub truncated: bool,
    /// Extra data about the step.
    pub info: Info,
}

impl<O> Step<O> {
    /// Whether the episode is over for either reason (`terminated || truncated`).
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// The set of valid observations or actions, after Gymnasium's `spaces`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Space {
    /// Integers `start, start + 1, …, start + n - 1` (Gymnasium `Discrete(n, start)`).
    Discrete {
        /// Number of values.
        n: usize,
        /// Smallest value (0 for almost every environment).
        start: i64,
    },
    /// A box of `f32` vectors `low[i] <= x[i] <= high[i]` (Gymnasium `Box`, dtype float32).
    /// `low` and `high` are flattened in row-major order; an unbounded side is `±inf`.
    Box {
        /// Lower bound per element.
        low: Vec<f32>,
        /// Upper bound per element.
        high: Vec<f32>,
        /// The array shape; its product equals `low.len()`.
        shape: Vec<usize>,
    },
    /// A vector of independent discrete values, element `i` in `0..nvec[i]`.
    MultiDiscrete {
        /// Number of values per element.
        nvec: Vec<usize>,
    },
}

impl Space {
    /// A `Discrete(n)` space starting at 0.
    pub fn discrete(n: usize) -> Self {
        Space::Discrete { n, start: 0 }
    }

    /// A one-dimensional box with the given bounds.
    pub fn box1(low: Vec<f32>, high: Vec<f32>) -> Self {
        let shape = vec![low.len()];
        Space::Box { low, high, shape }
    }

    /// Number of scalar elements in one value of the space (1 for `Discrete`).
    pub fn flat_dim(&self) -> usize {
        match self {
            Space::Discrete { .. } => 1,
            Space::Box { low, .. } => low.len(),
            Space::MultiDiscrete { nvec } => nvec.len(),
        }
    }

    /// Number of values of a `Discrete` space, `None` for the others.
    pub fn n(&self) -> Option<usize> {
        match self {
            Space::Discrete { n, .. } => Some(*n),
            _ => None,
        }
    }

    /// Whether a discrete value lies in a `Discrete` space.
    pub fn contains_discrete(&self, value: i64) -> bool {
        match self {
            Space::Discrete { n, start } => value >= *start && value - *start < *n as i64,
            _ => false,
        }
    }

    /// Whether a vector lies in a `Box` space (right length, within bounds, no NaN).
    pub fn contains_box(&self, value: &[f32]) -> bool {
        match self {
            Space::Box { low, high, .. } => {
                value.len() == low.len()
                    && value.iter().zip(low.iter().zip(high)).all(|(v, (lo, hi))| *v >= *lo && *v <= *hi)
            }
            _ => false,
        }
    }
}

/// A reinforcement-learning environment with Gymnasium's contract.
///
/// * [`reset`](Env::reset) starts an episode. `Some(seed)` reseeds the environment's random
///   generator (the same seed gives the same episode, byte for byte); `None` continues the current
///   random stream. Call it before the first `step` and after every episode end.
/// * [`step`](Env::step) applies one action. After a step with `terminated` or `truncated`, the
///   caller must `reset` before stepping again (vector envs do this for you).
/// * The spaces describe valid observations and actions; they do not change during an episode.
///
/// Discrete-action environments use `Action = usize`; continuous ones `Action = Vec<f32>` (a
/// `Box` space). Observations are `Vec<f32>` for vector observations (every classic-control env)
/// or `usize` for tabular environments. An action outside `action_space()` is a programming error
/// in the agent, and an environment may panic on it, as Gymnasium's asserts do.
///
/// Time limits are not part of an environment: wrap it in [`TimeLimit`](crate::TimeLimit), which
/// sets `truncated` only, as `gymnasium.make` does.
pub trait Env {
    /// One observation.
    type Observation: Clone;
    /// One action.
    type Action: Clone;

    /// Starts a new episode and returns its first observation.
    fn reset(&mut self, seed: Option<u64>) -> (Self::Observation, Info);

    /// Applies `action` and returns the transition.
    fn step(&mut self, action: &Self::Action) -> Step<Self::Observation>;

    /// The space observations lie in.
    fn observation_space(&self) -> Space;

    /// The space actions must lie in.
    fn action_space(&self) -> Space;
}

/// Runs `policy` for `episodes` episodes, resetting with `seed`, `seed + 1`, …, and returns each
/// episode's undiscounted return: the deterministic evaluation every agent's `evaluate_*` is.
/// `env` must end episodes — wrap it in a [`TimeLimit`](crate::TimeLimit), since a greedy
/// policy can loop forever.
pub fn evaluate_policy<E: Env + ?Sized>(
    env: &mut E,
    mut policy: impl FnMut(&E::Observation) -> E::Action,
    episodes: usize,
    seed: u64,
) -> Vec<f64> {
    (0..episodes)
        .map(|episode| {
            let (mut obs, _) = env.reset(Some(seed.wrapping_add(episode as u64)));
            let mut total = 0.0;
            loop {
                let step = env.step(&policy(&obs));
                total += step.reward;
                if step.done() {
                    break total;
                }
                obs = step.obs;
            }
        })
        .collect()
}

impl<E: Env + ?Sized> Env for Box<E> {
    type Observation = E::Observation;
    type Action = E::Action;

    fn reset(&mut self, seed: Option<u64>) -> (Self::Observation, Info) {
        (**self).reset(seed)
    }

    fn step(&mut self, action: &Self::Action) -> Step<Self::Observation> {
        (**self).step(action)
    }

    fn observation_space(&self) -> Space {
        (**self).observation_space()
    }

    fn action_space(&self) -> Space {
        (**self).action_space()
    }
}
