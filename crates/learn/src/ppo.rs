//! PPO, proximal policy optimization with a clipped surrogate (Schulman et al. 2017), for
//! discrete actions: vector-env rollouts, GAE(λ) advantages (Schulman et al. 2016), minibatch
//! epochs, advantage normalization, gradient-norm clipping and linear learning-rate and clip
//! schedules. Follows Stable-Baselines3's `PPO` (separate tanh actor and critic networks,
//! time-limit bootstrapping) so the zoo's hyperparameters carry over.

use crate::checkpoint::{StateReader, StateWriter};
use crate::error::LearnError;
use ferrobot_env::Env;
use ferrobot_env::VecEnv;
use ferrobot_nn::LrSchedule;
use ferrobot_nn::{Adam, Mlp, Network};
use nalgebra::DMatrix;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// PPO hyperparameters; the defaults are the RL-Zoo's for CartPole-v1.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PpoConfig {
    /// Parallel environments.
    pub n_envs: usize,
    /// Steps per environment per rollout.
    pub n_steps: usize,
    /// Minibatch size.
    pub batch_size: usize,
    /// Passes over each rollout.
    pub n_epochs: usize,
    /// Discount γ.
    pub gamma: f32,
    /// GAE λ.
    pub gae_lambda: f32,
    /// Initial learning rate.
    pub learning_rate: f32,
    /// How the learning rate changes over training (the zoo's CartPole setting: linear to 0).
    #[serde(default = "linear")]
    pub lr_schedule: LrSchedule,
    /// Initial clip range ε, decayed linearly to 0 over training.
    pub clip_range: f32,
    /// Entropy bonus coefficient.
    pub ent_coef: f32,
    /// Value-loss coefficient.
    pub vf_coef: f32,
    /// Global gradient-norm clip over actor and critic together.
    pub max_grad_norm: f32,
    /// Hidden layer sizes of actor and critic.
    pub hidden: Vec<usize>,
    /// Seed of initialization, sampling, shuffling and the envs' first resets.
    pub seed: u64,
}

fn linear() -> LrSchedule {
    LrSchedule::Linear
}

impl Default for PpoConfig {
    fn default() -> Self {
        // rl-baselines3-zoo hyperparams/ppo.yml, CartPole-v1 (lin_0.001, lin_0.2).
        Self {
            n_envs: 8,
            n_steps: 32,
            batch_size: 256,
            n_epochs: 20,
            gamma: 0.98,
            gae_lambda: 0.8,
            learning_rate: 1e-3,
            lr_schedule: LrSchedule::Linear,
            clip_range: 0.2,
            ent_coef: 0.0,
            vf_coef: 0.5,
            max_grad_norm: 0.5,
            hidden: vec![64, 64],
            seed: 0,
        }
    }
}

/// A trained categorical policy; acts by its most probable action.
#[derive(Debug, Clone, PartialEq)]
pub struct PpoAgent {
    /// Observation → action logits (tanh hidden layers).
    pub actor: Mlp,
    /// Observation → state value (tanh hidden layers).
    pub critic: Mlp,
}

impl PpoAgent {
    /// The deterministic (most probable) action for `obs`.
    pub fn act(&self, obs: &[f32]) -> usize {
        let logits = self.actor.predict(obs);
        let mut best = 0;
        for (i, v) in logits.iter().enumerate() {
            if *v > logits[best] {
                best = i;
            }
        }
        best
    }
}

/// Softmax probabilities of one column of logits, computed stably.
pub(crate) fn softmax(logits: &[f32], out: &mut Vec<f32>) {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    out.clear();
    out.extend(logits.iter().map(|l| (l - max).exp()));
    let sum: f32 = out.iter().sum();
    out.iter_mut().for_each(|p| *p /= sum);
}

pub(crate) fn sample(probabilities: &[f32], rng: &mut ChaCha8Rng) -> usize {
    let u: f32 = rng.random();
    let mut acc = 0.0;
    for (i, p) in probabilities.iter().enumerate() {
        acc += p;
        if u < acc {
            return i;
        }
    }
    probabilities.len() - 1
}

/// A PPO run between two rollouts: the vector env, networks, optimizers, generator and
/// counters (the rollout storage is refilled every iteration), so a run can stop after any
/// update and resume bit for bit.
pub(crate) struct PpoTrainer<E: Env> {
    config: PpoConfig,
    pub(crate) envs: VecEnv<E>,
    n_actions: usize,
    obs_dim: usize,
    actor: Mlp,
    critic: Mlp,
    actor_adam: Adam,
    critic_adam: Adam,
    rng: ChaCha8Rng,
    obs: Vec<Vec<f32>>,
    episode_returns: Vec<f64>,
    iterations: usize,
    /// Rollouts done.
    iteration: usize,
    /// Environment steps taken.
    step: usize,
}

impl<E: Env<Observation = Vec<f32>, Action = usize>> PpoTrainer<E> {
    /// A fresh run on `n_envs` copies made by `make_env` (reset here with the config's seed)
    /// for about `total_steps` steps (whole rollouts).
    pub(crate) fn new(make_env: impl FnMut() -> E, config: &PpoConfig, total_steps: usize) -> Result<Self, LearnError> {
        if config.n_envs == 0 || config.n_steps == 0 || config.batch_size == 0 || config.n_epochs == 0 {
            return Err(LearnError::Parameter {
                name: "ppo",
                message: "n_envs, n_steps, batch_size and n_epochs must be positive".into(),
            });
        }
        let mut envs = VecEnv::from_fn(config.n_envs, make_env);
        let n_actions = envs
            .single_action_space()
            .n()
            .ok_or(LearnError::Parameter { name: "env", message: "this PPO needs a Discrete action space".into() })?;
        let obs_dim = envs.single_observation_space().flat_dim();
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let sizes = |outputs: usize| {
            let mut sizes = vec![obs_dim];
            sizes.extend(&config.hidden);
            sizes.push(outputs);
            sizes
        };
        let actor = Mlp::new(&sizes(n_actions), &mut rng).with_tanh_hidden();
        let critic = Mlp::new(&sizes(1), &mut rng).with_tanh_hidden();
        let rollout = config.n_envs * config.n_steps;
        let obs = envs.reset(Some(config.seed));
        Ok(Self {
            config: config.clone(),
            envs,
            n_actions,
            obs_dim,
            actor,
            critic,
            actor_adam: Adam::new(config.learning_rate),
            critic_adam: Adam::new(config.learning_rate),
            rng,
            obs,
            episode_returns: vec![0.0; config.n_envs],
            iterations: total_steps.div_ceil(rollout).max(1),
            iteration: 0,
            step: 0,
        })
    }

    /// Environment steps taken.
    pub(crate) fn steps(&self) -> usize {
        self.step
    }

    /// Whether every rollout of the budget is done.
    pub(crate) fn finished(&self) -> bool {
        self.iteration >= self.iterations
    }

    /// The current policy.
    pub(crate) fn agent(&self) -> PpoAgent {
        PpoAgent { actor: self.actor.clone(), critic: self.critic.clone() }
    }

    /// Runs rollouts and updates until `until` steps are reached or the budget is spent.
    pub(crate) fn advance(&mut self, until: usize, on_episode: &mut dyn FnMut(usize, f64)) {
        while self.step < until && !self.finished() {
            self.iterate(on_episode);
        }
    }

    /// One rollout of `n_steps` on every env, GAE, then `n_epochs` of minibatch updates.
    fn iterate(&mut self, on_episode: &mut dyn FnMut(usize, f64)) {
        let Self { config, envs, actor, critic, actor_adam, critic_adam, rng, obs, episode_returns, .. } = self;
        let (n_actions, obs_dim, iterations, iteration) =
            (self.n_actions, self.obs_dim, self.iterations, self.iteration);
        let (n, t_max) = (config.n_envs, config.n_steps);
        let rollout = n * t_max;
        // Rollout storage, index t * n + env.
        let mut states = vec![0.0f32; rollout * obs_dim];
        let mut actions = vec![0usize; rollout];
        let mut rewards = vec![0.0f32; rollout];
        let mut dones = vec![false; rollout];
        let mut values = vec![0.0f32; rollout];
        let mut log_probs = vec![0.0f32; rollout];
        let mut advantages = vec![0.0f32; rollout];
        let mut probabilities = Vec::new();
        let remaining = 1.0 - iteration as f32 / iterations as f32;
        // Linear in f32 exactly as before the schedules existed, so published runs reproduce.
        let rate = match config.lr_schedule {
            LrSchedule::Linear => config.learning_rate * remaining,
            other => other.rate(config.learning_rate, iteration, iterations),
        };
        actor_adam.learning_rate = rate;
        critic_adam.learning_rate = rate;
        let clip = config.clip_range * remaining;
        for t in 0..t_max {
            let mut chosen = Vec::with_capacity(n);
            for (e, o) in obs.iter().enumerate() {
                let i = t * n + e;
                states[i * obs_dim..(i + 1) * obs_dim].copy_from_slice(o);
                softmax(&actor.predict(o), &mut probabilities);
                let a = sample(&probabilities, rng);
                actions[i] = a;
                log_probs[i] = probabilities[a].max(1e-30).ln();
                values[i] = critic.predict(o)[0];
                chosen.push(a);
            }
            let out = envs.step(&chosen);
            self.step += n;
            for (e, episode_return) in episode_returns.iter_mut().enumerate() {
                let i = t * n + e;
                let mut reward = out.rewards[e] as f32;
                *episode_return += out.rewards[e];
                // A time-limit cut is not a terminal state: bootstrap from the final observation
                // (Stable-Baselines3 adds γ V(s_final) to the reward).
                if out.truncated[e] && !out.terminated[e] {
                    if let Some(final_obs) = &out.final_obs[e] {
                        reward += config.gamma * critic.predict(final_obs)[0];
                    }
                }
                rewards[i] = reward;
                dones[i] = out.terminated[e] || out.truncated[e];
                if dones[i] {
                    on_episode(self.step, *episode_return);
                    *episode_return = 0.0;
                }
            }
            *obs = out.obs;
        }
        // GAE(λ) backwards through the rollout.
        let mut last_advantage = vec![0.0f32; n];
        for t in (0..t_max).rev() {
            for e in 0..n {
                let i = t * n + e;
                let next_value = if t + 1 == t_max { critic.predict(&obs[e])[0] } else { values[i + n] };
                let keep = if dones[i] { 0.0 } else { 1.0 };
                let delta = rewards[i] + config.gamma * next_value * keep - values[i];
                last_advantage[e] = delta + config.gamma * config.gae_lambda * keep * last_advantage[e];
                advantages[i] = last_advantage[e];
            }
        }
        let returns: Vec<f32> = advantages.iter().zip(&values).map(|(a, v)| a + v).collect();
        let mut order: Vec<usize> = (0..rollout).collect();
        let batch = config.batch_size.min(rollout);
        let mut x = DMatrix::zeros(obs_dim, batch);
        let mut grad_logits = DMatrix::zeros(n_actions, batch);
        let mut grad_value = DMatrix::zeros(1, batch);
        for _ in 0..config.n_epochs {
            order.shuffle(rng);
            for minibatch in order.chunks(batch) {
                let m = minibatch.len();
                if x.ncols() != m {
                    x = DMatrix::zeros(obs_dim, m);
                    grad_logits = DMatrix::zeros(n_actions, m);
                    grad_value = DMatrix::zeros(1, m);
                }
                for (column, &i) in minibatch.iter().enumerate() {
                    x.column_mut(column).copy_from_slice(&states[i * obs_dim..(i + 1) * obs_dim]);
                }
                // Advantages normalized per minibatch (SB3: mean 0, std 1 with 1e-8).
                let batch_adv: Vec<f32> = minibatch.iter().map(|&i| advantages[i]).collect();
                let mean = batch_adv.iter().sum::<f32>() / m as f32;
                let std = if m > 1 {
                    (batch_adv.iter().map(|a| (a - mean) * (a - mean)).sum::<f32>() / (m - 1) as f32).sqrt()
                } else {
                    0.0
                };
                let logits = actor.forward(&x);
                for (column, &i) in minibatch.iter().enumerate() {
                    softmax(logits.column(column).as_slice(), &mut probabilities);
                    let a = actions[i];
                    let advantage = (batch_adv[column] - mean) / (std + 1e-8);
                    let ratio = (probabilities[a].max(1e-30).ln() - log_probs[i]).exp();
                    // d/dlogπ of −min(r A, clip(r) A): −r A where the unclipped term is the
                    // minimum, 0 where the clipped one is (its gradient vanishes).
                    let clipped = (advantage >= 0.0 && ratio > 1.0 + clip) || (advantage < 0.0 && ratio < 1.0 - clip);
                    let d_log_prob = if clipped { 0.0 } else { -ratio * advantage / m as f32 };
                    let entropy: f32 = probabilities.iter().map(|p| if *p > 0.0 { -p * p.ln() } else { 0.0 }).sum();
                    for k in 0..n_actions {
                        let p = probabilities[k];
                        let one_hot = if k == a { 1.0 } else { 0.0 };
                        // dlogπ_a/dl_k = 1[k=a] − p_k; d(−H)/dl_k = p_k (log p_k + H).
                        let d_entropy = p * (p.max(1e-30).ln() + entropy);
                        grad_logits[(k, column)] = d_log_prob * (one_hot - p) + config.ent_coef * d_entropy / m as f32;
                    }
                }
                let predicted = critic.forward(&x);
                for (column, &i) in minibatch.iter().enumerate() {
                    grad_value[(0, column)] = config.vf_coef * 2.0 * (predicted[(0, column)] - returns[i]) / m as f32;
                }
                actor.backward(&grad_logits);
                critic.backward(&grad_value);
                let norm = (actor.grad_norm_squared() + critic.grad_norm_squared()).sqrt();
                let scale = config.max_grad_norm / (norm + 1e-6);
                if scale < 1.0 {
                    actor.scale_grads(scale);
                    critic.scale_grads(scale);
                }
                actor.adam_step(actor_adam);
                critic.adam_step(critic_adam);
            }
        }
        self.iteration += 1;
    }

    /// Saves networks, optimizers, generator, observations, returns and counters (not the
    /// envs').
    pub(crate) fn save_state(&self, state: &mut StateWriter) {
        state.network("actor", &self.actor);
        state.network("critic", &self.critic);
        state.adam("actor_adam", &self.actor_adam);
        state.adam("critic_adam", &self.critic_adam);
        state.rng("rng", &self.rng);
        state.value("iteration", &self.iteration);
        let obs: Vec<f32> = self.obs.concat();
        state.f32s("obs", &obs);
        let returns: Vec<u64> = self.episode_returns.iter().map(|r| r.to_bits()).collect();
        state.value("episode_returns", &returns);
    }

    /// Restores [`save_state`](Self::save_state) into a trainer built with the run's config.
    pub(crate) fn load_state(&mut self, state: &StateReader) -> Result<(), LearnError> {
        state.network("actor", &mut self.actor)?;
        state.network("critic", &mut self.critic)?;
        self.actor_adam = state.adam("actor_adam")?;
        self.critic_adam = state.adam("critic_adam")?;
        self.rng = state.rng("rng")?;
        self.iteration = state.value("iteration")?;
        self.step = state.value("step")?;
        let n = self.config.n_envs;
        let obs = state.f32s("obs", Some(n * self.obs_dim))?;
        self.obs = obs.chunks(self.obs_dim).map(<[f32]>::to_vec).collect();
        let returns: Vec<u64> = state.value("episode_returns")?;
        if returns.len() != n {
            return Err(LearnError::Parse {
                path: state.json_path().to_path_buf(),
                line: 1,
                message: format!("`episode_returns` has {} values; the run has {n} envs", returns.len()),
            });
        }
        self.episode_returns = returns.into_iter().map(f64::from_bits).collect();
        Ok(())
    }
}

/// Trains PPO on `n_envs` copies made by `make_env` for about `total_steps` environment steps
/// (whole rollouts), calling `on_episode(step, return)` after each finished episode.
pub fn train_ppo<E: Env<Observation = Vec<f32>, Action = usize>>(
    make_env: impl FnMut() -> E,
    config: &PpoConfig,
    total_steps: usize,
    mut on_episode: impl FnMut(usize, f64),
) -> Result<PpoAgent, LearnError> {
    let mut trainer = PpoTrainer::new(make_env, config, total_steps)?;
    trainer.advance(usize::MAX, &mut on_episode);
    Ok(PpoAgent { actor: trainer.actor, critic: trainer.critic })
}

/// Runs `agent` deterministically for `episodes` episodes (reset with `seed`, `seed + 1`, …)
/// and returns each episode's return. `env` must end episodes (a time limit).
pub fn evaluate_ppo<E: Env<Observation = Vec<f32>, Action = usize>>(
    env: &mut E,
    agent: &PpoAgent,
    episodes: usize,
    seed: u64,
) -> Vec<f64> {
    ferrobot_env::evaluate_policy(env, |obs| agent.act(obs), episodes, seed)
}
