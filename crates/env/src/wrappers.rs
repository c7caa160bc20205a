//! Wrappers that change an environment's episodes or signals without touching its dynamics.

use crate::env::{Env, Info, Space, Step};
use crate::state::EnvState;

/// Ends episodes after `max_episode_steps` steps by setting `truncated` (never `terminated`),
/// as `gymnasium.make(id)` does with the registered limit.
#[derive(Debug, Clone)]
pub struct TimeLimit<E> {
    env: E,
    max_episode_steps: usize,
    elapsed: usize,
}

impl<E> TimeLimit<E> {
    /// Wraps `env` with a limit of `max_episode_steps` steps per episode.
    pub fn new(env: E, max_episode_steps: usize) -> Self {
        Self { env, max_episode_steps, elapsed: 0 }
    }

    /// The wrapped environment.
    pub fn inner(&self) -> &E {
        &self.env
    }

    /// The wrapped environment, mutably.
    pub fn inner_mut(&mut self) -> &mut E {
        &mut self.env
    }

    /// Steps taken in the current episode.
    pub fn elapsed_steps(&self) -> usize {
        self.elapsed
    }

    /// The step limit.
    pub fn max_episode_steps(&self) -> usize {
        self.max_episode_steps
    }
}

/// The elapsed steps of the episode, then the wrapped env's words.
impl<E: EnvState> EnvState for TimeLimit<E> {
    fn save_state(&self) -> Vec<u64> {
        let mut words = vec![self.elapsed as u64];
        words.extend(self.env.save_state());
        words
    }

    fn load_state(&mut self, words: &[u64]) -> bool {
        match words.split_first() {
            Some((&elapsed, rest)) if self.env.load_state(rest) => {
                self.elapsed = elapsed as usize;
                true
            }
            _ => false,
        }
    }
}

impl<E: Env> Env for TimeLimit<E> {
    type Observation = E::Observation;
    type Action = E::Action;

    fn reset(&mut self, seed: Option<u64>) -> (Self::Observation, Info) {
        self.elapsed = 0;
        self.env.reset(seed)
    }

    fn step(&mut self, action: &Self::Action) -> Step<Self::Observation> {
        let mut step = self.env.step(action);
        self.elapsed += 1;
        // Gymnasium: `truncated = elapsed >= max_episode_steps`, independent of `terminated`.
        if self.elapsed >= self.max_episode_steps {
            step.truncated = true;
        }
        step
    }

    fn observation_space(&self) -> Space {
        self.env.observation_space()
    }

    fn action_space(&self) -> Space {
        self.env.action_space()
    }
}

/// Records each episode's undiscounted return and length, and reports them in the `info` of the
/// step that ends the episode as `episode_return` and `episode_length` (Gymnasium's
/// `RecordEpisodeStatistics`, flattened to scalar keys).
#[derive(Debug, Clone)]
pub struct EpisodeStatistics<E> {
    env: E,
    episode_return: f64,
    episode_length: usize,
    returns: Vec<f64>,
    lengths: Vec<usize>,
}

impl<E> EpisodeStatistics<E> {
    /// Wraps `env`.
    pub fn new(env: E) -> Self {
        Self { env, episode_return: 0.0, episode_length: 0, returns: Vec::new(), lengths: Vec::new() }
    }

    /// Returns of all finished episodes, oldest first.
    pub fn returns(&self) -> &[f64] {
        &self.returns
    }

    /// Lengths of all finished episodes, oldest first.
    pub fn lengths(&self) -> &[usize] {
        &self.lengths
    }

    /// The wrapped environment.
    pub fn inner(&self) -> &E {
        &self.env
    }
}

impl<E: Env> Env for EpisodeStatistics<E> {
    type Observation = E::Observation;
    type Action = E::Action;

    fn reset(&mut self, seed: Option<u64>) -> (Self::Observation, Info) {
        self.episode_return = 0.0;
        self.episode_length = 0;
        self.env.reset(seed)
    }

    fn step(&mut self, action: &Self::Action) -> Step<Self::Observation> {
        let mut step = self.env.step(action);
        self.episode_return += step.reward;
        self.episode_length += 1;
        if step.done() {
            step.info.insert("episode_return".into(), self.episode_return);
            step.info.insert("episode_length".into(), self.episode_length as f64);
            self.returns.push(self.episode_return);
            self.lengths.push(self.episode_length);
        }
        step
    }

    fn observation_space(&self) -> Space {
        self.env.observation_space()
    }

    fn action_space(&self) -> Space {
        self.env.action_space()
    }
}

/// Running mean and variance of a stream of vectors (Chan et al.'s parallel update, as in
/// Gymnasium's and Stable-Baselines3's `RunningMeanStd`, which start from a count of 1e-4).
#[derive(Debug, Clone, PartialEq)]
pub struct RunningMeanStd {
    /// Mean per element.
    pub mean: Vec<f64>,
    /// Variance per element.
    pub var: Vec<f64>,
    /// Number of samples seen (fractional: it starts at 1e-4 to avoid dividing by zero).
    pub count: f64,
}

impl RunningMeanStd {
    /// Statistics of `dim`-element vectors, mean 0 and variance 1 before any sample.
    pub fn new(dim: usize) -> Self {
        Self { mean: vec![0.0; dim], var: vec![1.0; dim], count: 1e-4 }
    }

    /// Adds one sample.
    pub fn update(&mut self, x: &[f64]) {
        let total = self.count + 1.0;
        for ((mean, var), &value) in self.mean.iter_mut().zip(self.var.iter_mut()).zip(x) {
            let delta = value - *mean;
            let new_mean = *mean + delta / total;
            // Merge the old moments (count samples) with one sample of variance 0.
            let m2 = *var * self.count + delta * delta * self.count / total;
            *mean = new_mean;
            *var = m2 / total;
        }
        self.count = total;
    }
}

/// Normalizes observations to zero mean and unit variance with running statistics
/// (Gymnasium's `NormalizeObservation`): `(obs - mean) / sqrt(var + 1e-8)`.
#[derive(Debug, Clone)]
pub struct NormalizeObservation<E> {
    env: E,
    stats: RunningMeanStd,
    update: bool,
}

impl<E: Env<Observation = Vec<f32>>> NormalizeObservation<E> {
    /// Wraps `env`; the statistics update on every observation until [`freeze`](Self::freeze).
    pub fn new(env: E) -> Self {
        let dim = env.observation_space().flat_dim();
        Self { env, stats: RunningMeanStd::new(dim), update: true }
    }

    /// Stops updating the statistics (for evaluation).
    pub fn freeze(&mut self) {
        self.update = false;
    }

    /// The current statistics.
    pub fn stats(&self) -> &RunningMeanStd {
        &self.stats
    }

    fn normalize(&mut self, obs: Vec<f32>) -> Vec<f32> {
        let wide: Vec<f64> = obs.iter().map(|&v| f64::from(v)).collect();
        if self.update {
            self.stats.update(&wide);
        }
        wide.iter()
            .zip(self.stats.mean.iter().zip(&self.stats.var))
            .map(|(v, (m, var))| ((v - m) / (var + 1e-8).sqrt()) as f32)
            .collect()
    }
}

impl<E: Env<Observation = Vec<f32>>> Env for NormalizeObservation<E> {
    type Observation = Vec<f32>;
    type Action = E::Action;

    fn reset(&mut self, seed: Option<u64>) -> (Vec<f32>, Info) {
        let (obs, info) = self.env.reset(seed);
        (self.normalize(obs), info)
    }

    fn step(&mut self, action: &Self::Action) -> Step<Vec<f32>> {
        let step = self.env.step(action);
        let obs = self.normalize(step.obs);
        Step { obs, ..step }
    }

    fn observation_space(&self) -> Space {
        let dim = self.env.observation_space().flat_dim();
        Space::box1(vec![f32::NEG_INFINITY; dim], vec![f32::INFINITY; dim])
    }

    fn action_space(&self) -> Space {
        self.env.action_space()
    }
}

/// Scales rewards so the discounted return has roughly unit variance (Gymnasium's
/// `NormalizeReward`): `reward / sqrt(var(G) + 1e-8)` with `G ← γ G (1 − terminated) + r`.
#[derive(Debug, Clone)]
pub struct NormalizeReward<E> {
    env: E,
    gamma: f64,
    discounted_return: f64,
    stats: RunningMeanStd,
}

impl<E: Env> NormalizeReward<E> {
    /// Wraps `env` with discount `gamma`.
    pub fn new(env: E, gamma: f64) -> Self {
        Self { env, gamma, discounted_return: 0.0, stats: RunningMeanStd::new(1) }
    }

    /// The statistics of the discounted return.
    pub fn stats(&self) -> &RunningMeanStd {
        &self.stats
    }
}

impl<E: Env> Env for NormalizeReward<E> {
    type Observation = E::Observation;
    type Action = E::Action;

    fn reset(&mut self, seed: Option<u64>) -> (Self::Observation, Info) {
        self.env.reset(seed)
    }

    fn step(&mut self, action: &Self::Action) -> Step<Self::Observation> {
        let mut step = self.env.step(action);
        let keep = if step.terminated { 0.0 } else { 1.0 };
        self.discounted_return = self.discounted_return * self.gamma * keep + step.reward;
        self.stats.update(&[self.discounted_return]);
        step.reward /= (self.stats.var[0] + 1e-8).sqrt();
        step
    }

    fn observation_space(&self) -> Space {
        self.env.observation_space()
    }

    fn action_space(&self) -> Space {
        self.env.action_space()
    }
}

/// Stacks the last `k` observations into one, oldest first (Gymnasium's
/// `FrameStackObservation` with `padding_type="reset"`: after a reset every slot holds the first
/// observation).
#[derive(Debug, Clone)]
pub struct FrameStack<E> {
    env: E,
    k: usize,
    frames: std::collections::VecDeque<Vec<f32>>,
}

impl<E: Env<Observation = Vec<f32>>> FrameStack<E> {
    /// Wraps `env`, stacking `k >= 1` frames.
    pub fn new(env: E, k: usize) -> Self {
        Self { env, k: k.max(1), frames: std::collections::VecDeque::new() }
    }

    fn stacked(&self) -> Vec<f32> {
        self.frames.iter().flatten().copied().collect()
    }
}

impl<E: Env<Observation = Vec<f32>>> Env for FrameStack<E> {
    type Observation = Vec<f32>;
    type Action = E::Action;

    fn reset(&mut self, seed: Option<u64>) -> (Vec<f32>, Info) {
        let (obs, info) = self.env.reset(seed);
        self.frames = std::iter::repeat_n(obs, self.k).collect();
        (self.stacked(), info)
    }

    fn step(&mut self, action: &Self::Action) -> Step<Vec<f32>> {
        let step = self.env.step(action);
        self.frames.pop_front();
        self.frames.push_back(step.obs);
        Step {
            obs: self.stacked(),
            reward: step.reward,
            terminated: step.terminated,
            truncated: step.truncated,
            info: step.info,
        }
    }

    fn observation_space(&self) -> Space {
        match self.env.observation_space() {
            Space::Box { low, high, shape } => {
                let mut stacked_shape = vec![self.k];
                stacked_shape.extend(shape);
                Space::Box { low: low.repeat(self.k), high: high.repeat(self.k), shape: stacked_shape }
            }
            other => other,
        }
    }

    fn action_space(&self) -> Space {
        self.env.action_space()
    }
}
