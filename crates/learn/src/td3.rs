//! TD3, twin delayed deep deterministic policy gradient (Fujimoto, van Hoof & Meger 2018):
//! two critics whose minimum forms the target, target-policy smoothing noise, delayed actor and
//! target updates. Follows Stable-Baselines3's `TD3` (actions scaled to [-1, 1], Gaussian or
//! Ornstein–Uhlenbeck exploration noise, Polyak-averaged targets) so the zoo's hyperparameters
//! carry over. DDPG (Lillicrap et al. 2016) is the special case of one critic, no delay and no
//! smoothing ([`Td3Config::ddpg`]), exactly as Stable-Baselines3 defines it.

use crate::checkpoint::{StateReader, StateWriter};
use crate::error::LearnError;
use ferrobot_env::{Env, Space};
use ferrobot_nn::LrSchedule;
use ferrobot_nn::{Adam, Mlp, Network};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// TD3 hyperparameters; the defaults are the RL-Zoo's for Pendulum-v1.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Td3Config {
    /// Adam learning rate of the critics, and of the actor unless `actor_learning_rate` is set.
    pub learning_rate: f32,
    /// Adam learning rate of the actor when it differs from the critics' (DDPG's paper uses a
    /// tenth of the critic's rate: the actor follows the critic's gradient, so it should move
    /// slower than the critic can correct itself). `None`: `learning_rate`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actor_learning_rate: Option<f32>,
    /// L2 penalty on the critics' parameters (PyTorch's Adam `weight_decay`; DDPG's paper uses
    /// 1e-2 on its critic). 0: none.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub critic_weight_decay: f32,
    /// How the learning rates change over the budget.
    #[serde(default)]
    pub lr_schedule: LrSchedule,
    /// Replay capacity (transitions).
    pub buffer_size: usize,
    /// Uniformly random actions, and no training, for this many steps.
    pub learning_starts: usize,
    /// Minibatch size.
    pub batch_size: usize,
    /// Discount γ.
    pub gamma: f32,
    /// Polyak coefficient of the target networks.
    pub tau: f32,
    /// Actor and target updates every this many critic updates.
    pub policy_delay: usize,
    /// Standard deviation of the target-policy smoothing noise (scaled action units).
    pub target_policy_noise: f32,
    /// Clip of that noise.
    pub target_noise_clip: f32,
    /// Exploration noise added to the actor's scaled action.
    #[serde(default = "default_noise")]
    pub action_noise: ActionNoise,
    /// Two critics with the minimum as target (TD3); one critic (DDPG) when false.
    #[serde(default = "default_twin")]
    pub twin_critics: bool,
    /// Hidden layer sizes of actor and critics.
    pub hidden: Vec<usize>,
    /// Seed of initialization, noise, replay sampling and the env's first reset.
    pub seed: u64,
}

impl Default for Td3Config {
    fn default() -> Self {
        // rl-baselines3-zoo hyperparams/td3.yml, Pendulum-v1 (train_freq one episode with as many
        // gradient steps as env steps is, on average, one gradient step per env step).
        Self {
            learning_rate: 1e-3,
            actor_learning_rate: None,
            critic_weight_decay: 0.0,
            lr_schedule: LrSchedule::Constant,
            buffer_size: 200_000,
            learning_starts: 10_000,
            batch_size: 256,
            gamma: 0.98,
            tau: 0.005,
            policy_delay: 2,
            target_policy_noise: 0.2,
            target_noise_clip: 0.5,
            action_noise: default_noise(),
            twin_critics: default_twin(),
            hidden: vec![400, 300],
            seed: 0,
        }
    }
}

fn default_noise() -> ActionNoise {
    ActionNoise::Gaussian { std: 0.1 }
}

fn default_twin() -> bool {
    true
}

fn is_zero(value: &f32) -> bool {
    *value == 0.0
}

impl Td3Config {
    /// DDPG: one critic, actor and targets updated every step, no target smoothing; `noise` as
    /// given (the zoo uses Ornstein–Uhlenbeck with σ = 0.5 on MountainCarContinuous).
    pub fn ddpg(noise: ActionNoise) -> Self {
        Self { twin_critics: false, policy_delay: 1, target_policy_noise: 0.0, action_noise: noise, ..Self::default() }
    }

    /// The actor's base learning rate: `actor_learning_rate`, else `learning_rate`.
    pub fn actor_rate(&self) -> f32 {
        self.actor_learning_rate.unwrap_or(self.learning_rate)
    }
}

/// Exploration noise in scaled action units (Stable-Baselines3's `NormalActionNoise` and
/// `OrnsteinUhlenbeckActionNoise`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ActionNoise {
    /// Independent N(0, std²) each step.
    Gaussian {
        /// Standard deviation.
        std: f32,
    },
    /// Temporally correlated: `x ← x + θ (0 − x) dt + σ √dt N(0, 1)`, reset to 0 at every episode
    /// start (Uhlenbeck & Ornstein 1930; SB3's θ = 0.15, dt = 0.01).
    OrnsteinUhlenbeck {
        /// σ.
        sigma: f32,
        /// Mean reversion rate θ.
        theta: f32,
        /// Time step dt.
        dt: f32,
    },
}

impl ActionNoise {
    /// Ornstein–Uhlenbeck noise with SB3's θ = 0.15 and dt = 0.01.
    pub fn ornstein_uhlenbeck(sigma: f32) -> Self {
        ActionNoise::OrnsteinUhlenbeck { sigma, theta: 0.15, dt: 1e-2 }
    }

    /// The next noise vector; `state` carries the OU process between calls.
    fn sample(&self, state: &mut [f32], rng: &mut ChaCha8Rng) -> Result<(), LearnError> {
        let bad = |e: rand_distr::NormalError| LearnError::Parameter { name: "action_noise", message: e.to_string() };
        match *self {
            ActionNoise::Gaussian { std } => {
                let normal = Normal::new(0.0, std).map_err(bad)?;
                state.iter_mut().for_each(|x| *x = normal.sample(rng));
            }
            ActionNoise::OrnsteinUhlenbeck { sigma, theta, dt } => {
                let normal = Normal::new(0.0, 1.0f32).map_err(bad)?;
                for x in state.iter_mut() {
                    *x += theta * (0.0 - *x) * dt + sigma * dt.sqrt() * normal.sample(rng);
                }
            }
        }
        Ok(())
    }
}

/// A trained deterministic policy for a `Box` action space.
#[derive(Debug, Clone, PartialEq)]
pub struct Td3Agent {
    /// The actor: observation → action in [-1, 1] (tanh output).
    pub actor: Mlp,
    /// Lower action bounds.
    pub low: Vec<f32>,
    /// Upper action bounds.
    pub high: Vec<f32>,
}

impl Td3Agent {
    /// The deterministic action for `obs`, in the environment's units.
    pub fn act(&self, obs: &[f32]) -> Vec<f32> {
        unscale(&self.actor.predict(obs), &self.low, &self.high)
    }
}

/// One off-policy env step (TD3/DDPG and SAC): acts with the scaled action `scaled`, stores the
/// transition, adds its reward to `episode_return` and, when the episode ends, reports it and
/// resets `env` into `obs`. Returns whether the episode ended.
#[allow(clippy::too_many_arguments)]
pub(crate) fn store_env_step<E: Env<Observation = Vec<f32>, Action = Vec<f32>> + ?Sized>(
    env: &mut E,
    replay: &mut Replay,
    obs: &mut Vec<f32>,
    episode_return: &mut f64,
    scaled: &[f32],
    (low, high): (&[f32], &[f32]),
    step: usize,
    on_episode: &mut dyn FnMut(usize, f64),
) -> bool {
    let transition = env.step(&unscale(scaled, low, high));
    *episode_return += transition.reward;
    replay.push(obs, scaled, transition.reward as f32, &transition.obs, transition.terminated);
    if transition.done() {
        on_episode(step, *episode_return);
        *episode_return = 0.0;
        *obs = env.reset(None).0;
        true
    } else {
        *obs = transition.obs;
        false
    }
}

/// `[-1, 1]` → `[low, high]`, as SB3's `unscale_action`.
pub(crate) fn unscale(action: &[f32], low: &[f32], high: &[f32]) -> Vec<f32> {
    action.iter().zip(low.iter().zip(high)).map(|(a, (l, h))| l + 0.5 * (a + 1.0) * (h - l)).collect()
}

/// A uniform replay of continuous-action transitions (actions stored scaled to [-1, 1]).
pub(crate) struct Replay {
    pub(crate) obs_dim: usize,
    pub(crate) act_dim: usize,
    pub(crate) capacity: usize,
    pub(crate) len: usize,
    pub(crate) next: usize,
    pub(crate) obs: Vec<f32>,
    pub(crate) actions: Vec<f32>,
    pub(crate) rewards: Vec<f32>,
    pub(crate) next_obs: Vec<f32>,
    pub(crate) terminated: Vec<bool>,
}

impl Replay {
    pub(crate) fn new(obs_dim: usize, act_dim: usize, capacity: usize) -> Self {
        Self {
            obs_dim,
            act_dim,
            capacity,
            len: 0,
            next: 0,
            obs: vec![0.0; capacity * obs_dim],
            actions: vec![0.0; capacity * act_dim],
            rewards: vec![0.0; capacity],
            next_obs: vec![0.0; capacity * obs_dim],
            terminated: vec![false; capacity],
        }
    }

    pub(crate) fn push(&mut self, obs: &[f32], action: &[f32], reward: f32, next_obs: &[f32], terminated: bool) {
        let (i, d, a) = (self.next, self.obs_dim, self.act_dim);
        self.obs[i * d..(i + 1) * d].copy_from_slice(obs);
        self.actions[i * a..(i + 1) * a].copy_from_slice(action);
        self.rewards[i] = reward;
        self.next_obs[i * d..(i + 1) * d].copy_from_slice(next_obs);
        self.terminated[i] = terminated;
        self.next = (self.next + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }
}

impl Replay {
    /// Saves the stored transitions (not the unused capacity) and the write position.
    pub(crate) fn save_state(&self, state: &mut StateWriter) {
        let (n, d, a) = (self.len, self.obs_dim, self.act_dim);
        state.value("replay", &[self.capacity, self.len, self.next]);
        state.f32s("replay.obs", &self.obs[..n * d]);
        state.f32s("replay.actions", &self.actions[..n * a]);
        state.f32s("replay.rewards", &self.rewards[..n]);
        state.f32s("replay.next_obs", &self.next_obs[..n * d]);
        state.flags("replay.terminated", &self.terminated[..n]);
    }

    /// The replay [`save_state`](Self::save_state) wrote, for `obs_dim`/`act_dim` transitions.
    /// `max_capacity` is the capacity of the resumed run's own buffer: a larger one in the file
    /// is refused before the buffer is allocated.
    pub(crate) fn load_state(
        state: &StateReader,
        obs_dim: usize,
        act_dim: usize,
        max_capacity: usize,
    ) -> Result<Self, LearnError> {
        let [capacity, len, next] = state.replay_position(max_capacity)?;
        let (d, a) = (obs_dim, act_dim);
        let mut replay = Replay::new(d, a, capacity);
        replay.obs[..len * d].copy_from_slice(&state.f32s("replay.obs", Some(len * d))?);
        replay.actions[..len * a].copy_from_slice(&state.f32s("replay.actions", Some(len * a))?);
        replay.rewards[..len].copy_from_slice(&state.f32s("replay.rewards", Some(len))?);
        replay.next_obs[..len * d].copy_from_slice(&state.f32s("replay.next_obs", Some(len * d))?);
        replay.terminated[..len].copy_from_slice(&state.flags("replay.terminated", len)?);
        (replay.len, replay.next) = (len, next);
        Ok(replay)
    }
}

struct Learner {
    actor: Mlp,
    actor_target: Mlp,
    critics: [Mlp; 2],
    critic_targets: [Mlp; 2],
    actor_adam: Adam,
    critic_adams: [Adam; 2],
    /// `obs_dim × batch` observations, `(obs_dim + act_dim) × batch` critic inputs.
    obs: DMatrix<f32>,
    next_obs: DMatrix<f32>,
    critic_input: DMatrix<f32>,
    target_input: DMatrix<f32>,
    grad_q: DMatrix<f32>,
    grad_action: DMatrix<f32>,
    indices: Vec<usize>,
    updates: usize,
}

impl Learner {
    /// Actor, twin critics (drawn from `rng` in that order), their targets and optimizers, and
    /// batch buffers sized for `config.batch_size`.
    fn new(config: &Td3Config, obs_dim: usize, act_dim: usize, rng: &mut ChaCha8Rng) -> Self {
        let layer_sizes = |inputs: usize, outputs: usize| {
            let mut sizes = vec![inputs];
            sizes.extend(&config.hidden);
            sizes.push(outputs);
            sizes
        };
        let actor = Mlp::new(&layer_sizes(obs_dim, act_dim), rng).with_tanh_output();
        let critics =
            [Mlp::new(&layer_sizes(obs_dim + act_dim, 1), rng), Mlp::new(&layer_sizes(obs_dim + act_dim, 1), rng)];
        let b = config.batch_size.max(1);
        let critic_adam = || Adam::new(config.learning_rate).with_weight_decay(config.critic_weight_decay);
        Learner {
            actor_target: actor.clone(),
            actor,
            critic_targets: critics.clone(),
            critics,
            actor_adam: Adam::new(config.actor_rate()),
            critic_adams: [critic_adam(), critic_adam()],
            obs: DMatrix::zeros(obs_dim, b),
            next_obs: DMatrix::zeros(obs_dim, b),
            critic_input: DMatrix::zeros(obs_dim + act_dim, b),
            target_input: DMatrix::zeros(obs_dim + act_dim, b),
            grad_q: DMatrix::zeros(1, b),
            grad_action: DMatrix::zeros(act_dim, b),
            indices: Vec::with_capacity(b),
            updates: 0,
        }
    }

    fn gradient_step(&mut self, replay: &Replay, config: &Td3Config, rng: &mut ChaCha8Rng, noise: &Normal<f32>) {
        let (b, d, a) = (config.batch_size, replay.obs_dim, replay.act_dim);
        self.indices.clear();
        self.indices.extend((0..b).map(|_| rng.random_range(0..replay.len)));
        for (column, &i) in self.indices.iter().enumerate() {
            self.obs.column_mut(column).copy_from_slice(&replay.obs[i * d..(i + 1) * d]);
            self.next_obs.column_mut(column).copy_from_slice(&replay.next_obs[i * d..(i + 1) * d]);
            let mut input = self.critic_input.column_mut(column);
            input.rows_mut(0, d).copy_from_slice(&replay.obs[i * d..(i + 1) * d]);
            input.rows_mut(d, a).copy_from_slice(&replay.actions[i * a..(i + 1) * a]);
        }
        // Target: y = r + γ (1 − terminated) min_i Q'_i(s', clip(π'(s') + clip(ε, −c, c), −1, 1)).
        let next_actions = self.actor_target.forward(&self.next_obs);
        for column in 0..b {
            let mut input = self.target_input.column_mut(column);
            input.rows_mut(0, d).copy_from(&self.next_obs.column(column));
            for j in 0..a {
                let smoothing = noise.sample(rng).clamp(-config.target_noise_clip, config.target_noise_clip);
                input[d + j] = (next_actions[(j, column)] + smoothing).clamp(-1.0, 1.0);
            }
        }
        let q1_next = self.critic_targets[0].forward(&self.target_input).clone();
        let q2_next = if config.twin_critics {
            self.critic_targets[1].forward(&self.target_input).clone()
        } else {
            q1_next.clone()
        };
        let targets: Vec<f32> = self
            .indices
            .iter()
            .enumerate()
            .map(|(column, &i)| {
                let next = q1_next[(0, column)].min(q2_next[(0, column)]);
                let keep = if replay.terminated[i] { 0.0 } else { 1.0 };
                replay.rewards[i] + config.gamma * keep * next
            })
            .collect();
        // Critics: the sum of their MSE losses, each averaged over the batch.
        let n_critics = if config.twin_critics { 2 } else { 1 };
        for (critic, adam) in self.critics.iter_mut().zip(self.critic_adams.iter_mut()).take(n_critics) {
            let q = critic.forward(&self.critic_input);
            for column in 0..b {
                self.grad_q[(0, column)] = 2.0 * (q[(0, column)] - targets[column]) / b as f32;
            }
            critic.backward(&self.grad_q);
            critic.adam_step(adam);
        }
        self.updates += 1;
        if self.updates % config.policy_delay != 0 {
            return;
        }
        // Actor: maximize Q1(s, π(s)); its gradient flows through the critic's action input.
        let actions = self.actor.forward(&self.obs);
        for column in 0..b {
            self.critic_input.view_mut((d, column), (a, 1)).copy_from(&actions.column(column));
        }
        self.critics[0].forward(&self.critic_input);
        self.grad_q.fill(-1.0 / b as f32);
        self.critics[0].backward(&self.grad_q);
        let input_grad = self.critics[0].input_gradient();
        self.grad_action.copy_from(&input_grad.rows(d, a));
        self.actor.backward(&self.grad_action);
        self.actor.adam_step(&mut self.actor_adam);
        self.actor_target.soft_update_from(&self.actor, config.tau);
        for (target, critic) in self.critic_targets.iter_mut().zip(&self.critics).take(n_critics) {
            target.soft_update_from(critic, config.tau);
        }
    }
}

/// A TD3 run between two environment steps: everything [`train_td3`] keeps in its loop (the
/// Ornstein–Uhlenbeck state included), so a run can stop after any step and resume bit for bit.
pub(crate) struct Td3Trainer {
    config: Td3Config,
    total_steps: usize,
    low: Vec<f32>,
    high: Vec<f32>,
    learner: Learner,
    smoothing: Normal<f32>,
    noise: Vec<f32>,
    replay: Replay,
    rng: ChaCha8Rng,
    obs: Vec<f32>,
    episode_return: f64,
    /// Environment steps taken.
    step: usize,
}

impl Td3Trainer {
    /// A fresh run on `env` (reset here with the config's seed) for a `total_steps` budget.
    pub(crate) fn new<E: Env<Observation = Vec<f32>, Action = Vec<f32>> + ?Sized>(
        env: &mut E,
        config: &Td3Config,
        total_steps: usize,
    ) -> Result<Self, LearnError> {
        let Space::Box { low, high, .. } = env.action_space() else {
            return Err(LearnError::Parameter { name: "env", message: "TD3 needs a Box action space".into() });
        };
        if low.iter().chain(&high).any(|v| !v.is_finite()) || config.batch_size == 0 || config.policy_delay == 0 {
            return Err(LearnError::Parameter {
                name: "td3",
                message: "needs finite action bounds and positive batch_size and policy_delay".into(),
            });
        }
        let (obs_dim, act_dim) = (env.observation_space().flat_dim(), low.len());
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let learner = Learner::new(config, obs_dim, act_dim, &mut rng);
        let smoothing = Normal::new(0.0, config.target_policy_noise.max(0.0))
            .map_err(|e| LearnError::Parameter { name: "target_policy_noise", message: e.to_string() })?;
        let replay = Replay::new(obs_dim, act_dim, config.buffer_size.clamp(1, total_steps.max(1)));
        let (obs, _) = env.reset(Some(config.seed));
        Ok(Self {
            config: config.clone(),
            total_steps,
            low,
            high,
            learner,
            smoothing,
            noise: vec![0.0f32; act_dim],
            replay,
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
    pub(crate) fn advance<E: Env<Observation = Vec<f32>, Action = Vec<f32>> + ?Sized>(
        &mut self,
        env: &mut E,
        until: usize,
        on_episode: &mut dyn FnMut(usize, f64),
    ) -> Result<(), LearnError> {
        let config = &self.config;
        let act_dim = self.low.len();
        while self.step < until.min(self.total_steps) {
            let step = self.step + 1;
            // Scaled action in [-1, 1]: uniform before learning starts, then actor + noise.
            let scaled: Vec<f32> = if step <= config.learning_starts {
                (0..act_dim).map(|_| self.rng.random_range(-1.0f32..=1.0)).collect()
            } else {
                config.action_noise.sample(&mut self.noise, &mut self.rng)?;
                let action = self.learner.actor.predict(&self.obs);
                action.iter().zip(&self.noise).map(|(a, n)| (a + n).clamp(-1.0, 1.0)).collect()
            };
            let bounds = (&self.low[..], &self.high[..]);
            let (obs, episode_return) = (&mut self.obs, &mut self.episode_return);
            if store_env_step(env, &mut self.replay, obs, episode_return, &scaled, bounds, step, on_episode) {
                self.noise.fill(0.0);
            }
            if step > config.learning_starts {
                let rate = config.lr_schedule.rate(config.learning_rate, step - 1, self.total_steps);
                self.learner.actor_adam.learning_rate =
                    config.lr_schedule.rate(config.actor_rate(), step - 1, self.total_steps);
                self.learner.critic_adams.iter_mut().for_each(|adam| adam.learning_rate = rate);
                self.learner.gradient_step(&self.replay, config, &mut self.rng, &self.smoothing);
            }
            self.step = step;
        }
        Ok(())
    }

    /// The deterministic agent of the current actor.
    pub(crate) fn agent(&self) -> Td3Agent {
        Td3Agent { actor: self.learner.actor.clone(), low: self.low.clone(), high: self.high.clone() }
    }

    /// Saves networks, targets, optimizers, replay, noise, generator and loop state (not the
    /// env's).
    pub(crate) fn save_state(&self, state: &mut StateWriter) {
        let l = &self.learner;
        state.network("actor", &l.actor);
        state.weights("actor_target", &l.actor_target);
        for (i, (critic, target)) in l.critics.iter().zip(&l.critic_targets).enumerate() {
            state.network(&format!("critic{i}"), critic);
            state.weights(&format!("critic{i}_target"), target);
        }
        state.adam("actor_adam", &l.actor_adam);
        state.adam("critic0_adam", &l.critic_adams[0]);
        state.adam("critic1_adam", &l.critic_adams[1]);
        state.value("critic_updates", &l.updates);
        state.rng("rng", &self.rng);
        state.f32s("noise", &self.noise);
        state.f32s("obs", &self.obs);
        state.value("episode_return", &self.episode_return.to_bits());
        self.replay.save_state(state);
    }

    /// Restores [`save_state`](Self::save_state) into a trainer built with the run's config.
    pub(crate) fn load_state(&mut self, state: &StateReader) -> Result<(), LearnError> {
        let l = &mut self.learner;
        state.network("actor", &mut l.actor)?;
        state.weights("actor_target", &mut l.actor_target)?;
        for (i, (critic, target)) in l.critics.iter_mut().zip(&mut l.critic_targets).enumerate() {
            state.network(&format!("critic{i}"), critic)?;
            state.weights(&format!("critic{i}_target"), target)?;
        }
        l.actor_adam = state.adam("actor_adam")?;
        l.critic_adams = [state.adam("critic0_adam")?, state.adam("critic1_adam")?];
        l.updates = state.value("critic_updates")?;
        self.rng = state.rng("rng")?;
        self.noise = state.f32s("noise", Some(self.low.len()))?;
        self.obs = state.f32s("obs", Some(self.replay.obs_dim))?;
        self.episode_return = f64::from_bits(state.value("episode_return")?);
        self.step = state.value("step")?;
        self.replay = Replay::load_state(state, self.replay.obs_dim, self.replay.act_dim, self.replay.capacity)?;
        Ok(())
    }
}

/// Trains TD3 on `env` for `total_steps` environment steps, calling `on_episode(step, return)`
/// after each finished episode.
pub fn train_td3<E: Env<Observation = Vec<f32>, Action = Vec<f32>>>(
    env: &mut E,
    config: &Td3Config,
    total_steps: usize,
    mut on_episode: impl FnMut(usize, f64),
) -> Result<Td3Agent, LearnError> {
    let mut trainer = Td3Trainer::new(env, config, total_steps)?;
    trainer.advance(env, total_steps, &mut on_episode)?;
    Ok(Td3Agent { actor: trainer.learner.actor, low: trainer.low, high: trainer.high })
}

/// Runs `agent` deterministically for `episodes` episodes (reset with `seed`, `seed + 1`, …)
/// and returns each episode's return. `env` must end episodes (a time limit).
pub fn evaluate_td3<E: Env<Observation = Vec<f32>, Action = Vec<f32>>>(
    env: &mut E,
    agent: &Td3Agent,
    episodes: usize,
    seed: u64,
) -> Vec<f64> {
    ferrobot_env::evaluate_policy(env, |obs| agent.act(obs), episodes, seed)
}

/// Seconds per TD3 gradient step (critic update every step, actor and targets every
/// `policy_delay`) for `obs_dim` observations and `act_dim` actions with `config`'s networks and
/// batch, over a replay of random transitions: the figure `ferrobot rl bench` compares with
/// Stable-Baselines3's `TD3.train`. Returns the median of `rounds` timings of `steps` steps.
pub fn time_td3_update(config: &Td3Config, obs_dim: usize, act_dim: usize, steps: usize, rounds: usize) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let mut learner = Learner::new(config, obs_dim, act_dim, &mut rng);
    let mut replay = Replay::new(obs_dim, act_dim, 10_000);
    for _ in 0..10_000 {
        let obs: Vec<f32> = (0..obs_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        let action: Vec<f32> = (0..act_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        let next: Vec<f32> = (0..obs_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        replay.push(&obs, &action, -1.0, &next, false);
    }
    let noise = Normal::new(0.0, 0.2).unwrap_or_else(|_| unreachable!("0.2 is a valid deviation"));
    let mut timings: Vec<f64> = (0..rounds.max(1) + 1)
        .map(|_| {
            let start = std::time::Instant::now();
            for _ in 0..steps.max(1) {
                learner.gradient_step(&replay, config, &mut rng, &noise);
            }
            start.elapsed().as_secs_f64() / steps.max(1) as f64
        })
        .skip(1)
        .collect();
    timings.sort_by(f64::total_cmp);
    timings[timings.len() / 2]
}
