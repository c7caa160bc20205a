//! Deep Q-learning (Mnih et al. 2015) with a target network, Huber loss, gradient clipping and
//! an optional double-DQN target (van Hasselt et al. 2016), following Stable-Baselines3's
//! `DQN` step for step so its zoo hyperparameters carry over.

use crate::checkpoint::{StateReader, StateWriter};
use crate::error::LearnError;
use ferrobot_env::Env;
use ferrobot_nn::LrSchedule;
use ferrobot_nn::{Adam, Mlp, Network};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// DQN hyperparameters; the defaults are the RL-Zoo's for CartPole-v1.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DqnConfig {
    /// Adam learning rate.
    pub learning_rate: f32,
    /// How the learning rate changes over the budget.
    #[serde(default)]
    pub lr_schedule: LrSchedule,
    /// Replay capacity (transitions).
    pub buffer_size: usize,
    /// Random actions, and no training, for this many steps.
    pub learning_starts: usize,
    /// Minibatch size.
    pub batch_size: usize,
    /// Discount γ.
    pub gamma: f32,
    /// Train every this many environment steps…
    pub train_freq: usize,
    /// …with this many gradient steps.
    pub gradient_steps: usize,
    /// Copy the online network into the target every this many environment steps.
    pub target_update_interval: usize,
    /// Share of training over which ε falls from its initial to its final value.
    pub exploration_fraction: f64,
    /// ε at the start.
    pub exploration_initial_eps: f64,
    /// ε after the decay.
    pub exploration_final_eps: f64,
    /// Hidden layer sizes.
    pub hidden: Vec<usize>,
    /// Global gradient-norm clip.
    pub max_grad_norm: f32,
    /// Double DQN: the online network picks the next action, the target network values it.
    pub double: bool,
    /// Seed of initialization, exploration, replay sampling and the env's first reset.
    pub seed: u64,
}

impl Default for DqnConfig {
    fn default() -> Self {
        // rl-baselines3-zoo hyperparams/dqn.yml, CartPole-v1.
        Self {
            learning_rate: 2.3e-3,
            lr_schedule: LrSchedule::Constant,
            buffer_size: 100_000,
            learning_starts: 1000,
            batch_size: 64,
            gamma: 0.99,
            train_freq: 256,
            gradient_steps: 128,
            target_update_interval: 10,
            exploration_fraction: 0.16,
            exploration_initial_eps: 1.0,
            exploration_final_eps: 0.04,
            hidden: vec![256, 256],
            max_grad_norm: 10.0,
            double: false,
            seed: 0,
        }
    }
}

/// A uniform experience replay of `(obs, action, reward, next_obs, terminated)`.
///
/// Only `terminated` stops bootstrapping: a time-limit truncation keeps the next state's value
/// (Stable-Baselines3's `handle_timeout_termination`).
#[derive(Debug, Clone)]
pub struct ReplayBuffer {
    obs_dim: usize,
    capacity: usize,
    len: usize,
    next: usize,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    actions: Vec<usize>,
    rewards: Vec<f32>,
    terminated: Vec<bool>,
}

impl ReplayBuffer {
    /// An empty buffer for `obs_dim`-element observations.
    pub fn new(obs_dim: usize, capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Self {
            obs_dim,
            capacity,
            len: 0,
            next: 0,
            obs: vec![0.0; obs_dim * capacity],
            next_obs: vec![0.0; obs_dim * capacity],
            actions: vec![0; capacity],
            rewards: vec![0.0; capacity],
            terminated: vec![false; capacity],
        }
    }

    /// Stored transitions.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Stores a transition, overwriting the oldest once full.
    pub fn push(&mut self, obs: &[f32], action: usize, reward: f32, next_obs: &[f32], terminated: bool) {
        let i = self.next;
        let d = self.obs_dim;
        self.obs[i * d..(i + 1) * d].copy_from_slice(obs);
        self.next_obs[i * d..(i + 1) * d].copy_from_slice(next_obs);
        self.actions[i] = action;
        self.rewards[i] = reward;
        self.terminated[i] = terminated;
        self.next = (self.next + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }
}

/// A trained Q-network; acts greedily.
#[derive(Debug, Clone, PartialEq)]
pub struct DqnAgent {
    /// The online network.
    pub q_net: Mlp,
}

impl DqnAgent {
    /// The greedy action for `obs` (ties to the lowest index).
    pub fn act(&self, obs: &[f32]) -> usize {
        argmax(&self.q_net.predict(obs))
    }
}

fn argmax(values: &[f32]) -> usize {
    let mut best = 0;
    for (i, v) in values.iter().enumerate() {
        if *v > values[best] {
            best = i;
        }
    }
    best
}

struct Learner {
    online: Mlp,
    target: Mlp,
    adam: Adam,
    batch_obs: DMatrix<f32>,
    batch_next: DMatrix<f32>,
    grad: DMatrix<f32>,
    indices: Vec<usize>,
}

impl Learner {
    fn gradient_step(&mut self, buffer: &ReplayBuffer, config: &DqnConfig, rng: &mut ChaCha8Rng) {
        let (b, d) = (config.batch_size, buffer.obs_dim);
        self.indices.clear();
        self.indices.extend((0..b).map(|_| rng.random_range(0..buffer.len)));
        for (column, &i) in self.indices.iter().enumerate() {
            self.batch_obs.column_mut(column).copy_from_slice(&buffer.obs[i * d..(i + 1) * d]);
            self.batch_next.column_mut(column).copy_from_slice(&buffer.next_obs[i * d..(i + 1) * d]);
        }
        // Targets y = r + γ (1 − terminated) Q_target(s', a*), a* = argmax of target (or online
        // for double DQN); no gradient flows through them.
        let next_actions: Option<Vec<usize>> = config
            .double
            .then(|| self.online.forward(&self.batch_next).column_iter().map(|c| argmax(c.as_slice())).collect());
        let next_q = self.target.forward(&self.batch_next);
        let targets: Vec<f32> = self
            .indices
            .iter()
            .enumerate()
            .map(|(column, &i)| {
                let q = next_q.column(column);
                let value = match &next_actions {
                    Some(actions) => q[actions[column]],
                    None => q.max(),
                };
                let keep = if buffer.terminated[i] { 0.0 } else { 1.0 };
                buffer.rewards[i] + config.gamma * keep * value
            })
            .collect();
        let q = self.online.forward(&self.batch_obs);
        self.grad.fill(0.0);
        for (column, &i) in self.indices.iter().enumerate() {
            let action = buffer.actions[i];
            // Huber (smooth L1, β = 1), averaged over the batch.
            let error = q[(action, column)] - targets[column];
            self.grad[(action, column)] = error.clamp(-1.0, 1.0) / b as f32;
        }
        self.online.backward(&self.grad);
        self.online.clip_grad_norm(config.max_grad_norm);
        self.online.adam_step(&mut self.adam);
    }
}

/// A DQN run between two environment steps: everything [`train_dqn`] keeps in its loop, so a
/// run can stop after any step and resume bit for bit.
pub(crate) struct DqnTrainer {
    config: DqnConfig,
    total_steps: usize,
    n_actions: usize,
    learner: Learner,
    buffer: ReplayBuffer,
    rng: ChaCha8Rng,
    obs: Vec<f32>,
    episode_return: f64,
    /// Environment steps taken.
    step: usize,
}

impl DqnTrainer {
    /// A fresh run on `env` (reset here with the config's seed) for a `total_steps` budget.
    pub(crate) fn new<E: Env<Observation = Vec<f32>, Action = usize> + ?Sized>(
        env: &mut E,
        config: &DqnConfig,
        total_steps: usize,
    ) -> Result<Self, LearnError> {
        let n_actions = env
            .action_space()
            .n()
            .ok_or(LearnError::Parameter { name: "env", message: "DQN needs a Discrete action space".into() })?;
        let obs_dim = env.observation_space().flat_dim();
        if config.batch_size == 0 || config.train_freq == 0 || config.target_update_interval == 0 {
            return Err(LearnError::Parameter {
                name: "dqn",
                message: "batch_size, train_freq and target_update_interval must be positive".into(),
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let mut sizes = vec![obs_dim];
        sizes.extend(&config.hidden);
        sizes.push(n_actions);
        let online = Mlp::new(&sizes, &mut rng);
        let learner = Learner {
            target: online.clone(),
            online,
            adam: Adam::new(config.learning_rate),
            batch_obs: DMatrix::zeros(obs_dim, config.batch_size),
            batch_next: DMatrix::zeros(obs_dim, config.batch_size),
            grad: DMatrix::zeros(n_actions, config.batch_size),
            indices: Vec::with_capacity(config.batch_size),
        };
        let buffer = ReplayBuffer::new(obs_dim, config.buffer_size.min(total_steps.max(1)));
        let (obs, _) = env.reset(Some(config.seed));
        Ok(Self {
            config: config.clone(),
            total_steps,
            n_actions,
            learner,
            buffer,
            rng,
            obs,
            episode_return: 0.0,
            step: 0,
        })
    }

    /// Environment steps taken.
    pub(crate) fn steps(&self) -> usize {
        self.step
    }

    /// Whether the budget is spent.
    pub(crate) fn finished(&self) -> bool {
        self.step >= self.total_steps
    }

    /// Steps `env` until `until` steps (or the budget) are done.
    pub(crate) fn advance<E: Env<Observation = Vec<f32>, Action = usize> + ?Sized>(
        &mut self,
        env: &mut E,
        until: usize,
        on_episode: &mut dyn FnMut(usize, f64),
    ) -> Result<(), LearnError> {
        let config = &self.config;
        let total_steps = self.total_steps;
        let decay_steps = config.exploration_fraction * total_steps as f64;
        while self.step < until.min(total_steps) {
            let step = self.step + 1;
            let progress = (step - 1) as f64 / decay_steps.max(1.0);
            let epsilon = if progress >= 1.0 {
                config.exploration_final_eps
            } else {
                config.exploration_initial_eps
                    + (config.exploration_final_eps - config.exploration_initial_eps) * progress
            };
            let action = if step <= config.learning_starts || self.rng.random::<f64>() < epsilon {
                self.rng.random_range(0..self.n_actions)
            } else {
                argmax(&self.learner.online.predict(&self.obs))
            };
            let transition = env.step(&action);
            self.episode_return += transition.reward;
            self.buffer.push(&self.obs, action, transition.reward as f32, &transition.obs, transition.terminated);
            if transition.done() {
                on_episode(step, self.episode_return);
                self.episode_return = 0.0;
                self.obs = env.reset(None).0;
            } else {
                self.obs = transition.obs;
            }
            if step % config.target_update_interval == 0 {
                self.learner.target.soft_update_from(&self.learner.online, 1.0);
            }
            if step > config.learning_starts && step % config.train_freq == 0 {
                self.learner.adam.learning_rate = config.lr_schedule.rate(config.learning_rate, step - 1, total_steps);
                for _ in 0..config.gradient_steps {
                    self.learner.gradient_step(&self.buffer, config, &mut self.rng);
                }
            }
            self.step = step;
        }
        Ok(())
    }

    /// The greedy agent of the online network.
    pub(crate) fn agent(&self) -> DqnAgent {
        DqnAgent { q_net: self.learner.online.clone() }
    }

    /// Saves networks, optimizer, replay, generator and loop state (not the env's).
    pub(crate) fn save_state(&self, state: &mut StateWriter) {
        state.network("q_net", &self.learner.online);
        state.weights("q_net_target", &self.learner.target);
        state.adam("adam", &self.learner.adam);
        state.rng("rng", &self.rng);
        state.value("episode_return", &self.episode_return.to_bits());
        state.f32s("obs", &self.obs);
        let b = &self.buffer;
        state.value("replay", &[b.capacity, b.len, b.next]);
        state.f32s("replay.obs", &b.obs[..b.len * b.obs_dim]);
        state.f32s("replay.next_obs", &b.next_obs[..b.len * b.obs_dim]);
        let actions: Vec<f32> = b.actions[..b.len].iter().map(|&a| a as f32).collect();
        state.f32s("replay.actions", &actions);
        state.f32s("replay.rewards", &b.rewards[..b.len]);
        state.flags("replay.terminated", &b.terminated[..b.len]);
    }

    /// Restores [`save_state`](Self::save_state) into a trainer built with the run's config.
    pub(crate) fn load_state(&mut self, state: &StateReader) -> Result<(), LearnError> {
        state.network("q_net", &mut self.learner.online)?;
        state.weights("q_net_target", &mut self.learner.target)?;
        self.learner.adam = state.adam("adam")?;
        self.rng = state.rng("rng")?;
        self.episode_return = f64::from_bits(state.value("episode_return")?);
        self.step = state.value("step")?;
        let d = self.buffer.obs_dim;
        self.obs = state.f32s("obs", Some(d))?;
        let [capacity, len, next] = state.replay_position(self.buffer.capacity)?;
        let mut buffer = ReplayBuffer::new(d, capacity);
        buffer.obs[..len * d].copy_from_slice(&state.f32s("replay.obs", Some(len * d))?);
        buffer.next_obs[..len * d].copy_from_slice(&state.f32s("replay.next_obs", Some(len * d))?);
        let actions = state.f32s("replay.actions", Some(len))?;
        for (slot, a) in buffer.actions.iter_mut().zip(actions) {
            *slot = (a as usize).min(self.n_actions - 1);
        }
        buffer.rewards[..len].copy_from_slice(&state.f32s("replay.rewards", Some(len))?);
        buffer.terminated[..len].copy_from_slice(&state.flags("replay.terminated", len)?);
        (buffer.len, buffer.next) = (len, next);
        self.buffer = buffer;
        Ok(())
    }
}

/// Trains DQN on `env` for `total_steps` environment steps, calling `on_episode(step, return)`
/// after each finished episode.
pub fn train_dqn<E: Env<Observation = Vec<f32>, Action = usize>>(
    env: &mut E,
    config: &DqnConfig,
    total_steps: usize,
    mut on_episode: impl FnMut(usize, f64),
) -> Result<DqnAgent, LearnError> {
    let mut trainer = DqnTrainer::new(env, config, total_steps)?;
    trainer.advance(env, total_steps, &mut on_episode)?;
    Ok(DqnAgent { q_net: trainer.learner.online })
}

/// Runs `agent` greedily for `episodes` episodes (reset with `seed`, `seed + 1`, …) and returns
/// each episode's return. `env` must end episodes (a time limit).
pub fn evaluate_dqn<E: Env<Observation = Vec<f32>, Action = usize>>(
    env: &mut E,
    agent: &DqnAgent,
    episodes: usize,
    seed: u64,
) -> Vec<f64> {
    ferrobot_env::evaluate_policy(env, |obs| agent.act(obs), episodes, seed)
}

/// Seconds per DQN gradient step (sample, target forward, online forward, Huber backward,
/// clipping, Adam) for `obs_dim` inputs and `n_actions` outputs with `config`'s network and
/// batch, over a replay of random transitions: the figure `ferrobot rl bench` compares with
/// Stable-Baselines3's `DQN.train`. Returns the median of `rounds` timings of `steps` steps.
pub fn time_dqn_update(config: &DqnConfig, obs_dim: usize, n_actions: usize, steps: usize, rounds: usize) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let mut sizes = vec![obs_dim];
    sizes.extend(&config.hidden);
    sizes.push(n_actions);
    let online = Mlp::new(&sizes, &mut rng);
    let mut learner = Learner {
        target: online.clone(),
        online,
        adam: Adam::new(config.learning_rate),
        batch_obs: DMatrix::zeros(obs_dim, config.batch_size),
        batch_next: DMatrix::zeros(obs_dim, config.batch_size),
        grad: DMatrix::zeros(n_actions, config.batch_size),
        indices: Vec::with_capacity(config.batch_size),
    };
    let mut buffer = ReplayBuffer::new(obs_dim, 10_000);
    for _ in 0..10_000 {
        let obs: Vec<f32> = (0..obs_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        let next: Vec<f32> = (0..obs_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        buffer.push(&obs, rng.random_range(0..n_actions), 1.0, &next, rng.random_bool(0.05));
    }
    let mut timings: Vec<f64> = (0..rounds.max(1) + 1)
        .map(|_| {
            let start = std::time::Instant::now();
            for _ in 0..steps.max(1) {
                learner.gradient_step(&buffer, config, &mut rng);
            }
            start.elapsed().as_secs_f64() / steps.max(1) as f64
        })
        .skip(1) // the first round warms caches and buffers
        .collect();
    timings.sort_by(f64::total_cmp);
    timings[timings.len() / 2]
}
