//! SAC, soft actor-critic (Haarnoja et al. 2018, with the automatic entropy temperature of
//! Haarnoja et al. 2018b): a tanh-squashed Gaussian policy trained by reparameterization
//! against the minimum of twin critics, plus the temperature α tuned towards a target entropy
//! of −dim(A). Follows Stable-Baselines3's `SAC` so the zoo's hyperparameters carry over.

use crate::checkpoint::{StateReader, StateWriter};
use crate::error::LearnError;
use crate::td3::{Replay, store_env_step, unscale};
use ferrobot_env::{Env, Space};
use ferrobot_nn::LrSchedule;
use ferrobot_nn::{Adam, Mlp, Network};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// `log_std` is clamped to this range, as SB3 does.
const LOG_STD_MIN: f32 = -20.0;
const LOG_STD_MAX: f32 = 2.0;
/// Keeps `log(1 − tanh²)` finite (SB3's epsilon).
const SQUASH_EPS: f32 = 1e-6;

/// SAC hyperparameters; the defaults are the RL-Zoo's for Pendulum-v1 (SB3 defaults with
/// learning rate 1e-3).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SacConfig {
    /// Adam learning rate of actor, critics and temperature.
    pub learning_rate: f32,
    /// How the learning rate changes over the budget.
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
    /// Polyak coefficient of the target critics.
    pub tau: f32,
    /// Initial temperature α.
    pub initial_alpha: f32,
    /// Hidden layer sizes of actor and critics.
    pub hidden: Vec<usize>,
    /// Seed of initialization, sampling, replay and the env's first reset.
    pub seed: u64,
}

impl Default for SacConfig {
    fn default() -> Self {
        Self {
            learning_rate: 1e-3,
            lr_schedule: LrSchedule::Constant,
            buffer_size: 1_000_000,
            learning_starts: 100,
            batch_size: 256,
            gamma: 0.99,
            tau: 0.005,
            initial_alpha: 1.0,
            hidden: vec![256, 256],
            seed: 0,
        }
    }
}

/// A trained SAC policy; acts by the squashed mean (deterministic).
#[derive(Debug, Clone, PartialEq)]
pub struct SacAgent {
    /// Observation → `[mean; log_std]` of the pre-squash Gaussian.
    pub actor: Mlp,
    /// Lower action bounds.
    pub low: Vec<f32>,
    /// Upper action bounds.
    pub high: Vec<f32>,
}

impl SacAgent {
    /// The deterministic action `tanh(mean)` for `obs`, in the environment's units.
    pub fn act(&self, obs: &[f32]) -> Vec<f32> {
        let out = self.actor.predict(obs);
        let squashed: Vec<f32> = out[..self.low.len()].iter().map(|m| m.tanh()).collect();
        unscale(&squashed, &self.low, &self.high)
    }
}

/// A reparameterized sample for a batch: noise, squashed action and log-probability per column.
struct PolicySample {
    noise: DMatrix<f32>,
    action: DMatrix<f32>,
    log_prob: Vec<f32>,
}

/// Samples `a = tanh(μ + σ ε)` from the actor's output `[μ; log σ]` (`2·act_dim × batch`).
fn sample_policy(output: &DMatrix<f32>, act_dim: usize, rng: &mut ChaCha8Rng) -> PolicySample {
    let batch = output.ncols();
    let noise: DMatrix<f32> = DMatrix::from_fn(act_dim, batch, |_, _| StandardNormal.sample(rng));
    let mut action = DMatrix::zeros(act_dim, batch);
    let half_log_two_pi = 0.5 * (2.0 * std::f32::consts::PI).ln();
    let log_prob = (0..batch)
        .map(|column| {
            let mut total = 0.0;
            for j in 0..act_dim {
                let log_std = output[(act_dim + j, column)].clamp(LOG_STD_MIN, LOG_STD_MAX);
                let eps = noise[(j, column)];
                let u = output[(j, column)] + log_std.exp() * eps;
                let a = u.tanh();
                action[(j, column)] = a;
                // log N(u; μ, σ) − log(1 − tanh²(u)): the change of variables through tanh.
                total += -0.5 * eps * eps - log_std - half_log_two_pi - (1.0 - a * a + SQUASH_EPS).ln();
            }
            total
        })
        .collect();
    PolicySample { noise, action, log_prob }
}

struct Learner {
    actor: Mlp,
    critics: [Mlp; 2],
    critic_targets: [Mlp; 2],
    actor_adam: Adam,
    critic_adams: [Adam; 2],
    log_alpha: f32,
    /// Adam moments of `log_alpha`.
    alpha_m: f32,
    alpha_v: f32,
    alpha_step: i32,
    obs: DMatrix<f32>,
    next_obs: DMatrix<f32>,
    critic_input: DMatrix<f32>,
    indices: Vec<usize>,
}

impl Learner {
    fn alpha_adam(&mut self, grad: f32, learning_rate: f32) {
        self.alpha_step += 1;
        let (b1, b2) = (0.9f32, 0.999f32);
        self.alpha_m = b1 * self.alpha_m + (1.0 - b1) * grad;
        self.alpha_v = b2 * self.alpha_v + (1.0 - b2) * grad * grad;
        let m_hat = self.alpha_m / (1.0 - b1.powi(self.alpha_step));
        let v_hat = self.alpha_v / (1.0 - b2.powi(self.alpha_step));
        self.log_alpha -= learning_rate * m_hat / (v_hat.sqrt() + 1e-8);
    }

    fn gradient_step(&mut self, replay: &Replay, config: &SacConfig, rate: f32, rng: &mut ChaCha8Rng) {
        let (b, d, a) = (config.batch_size, replay.obs_dim, replay.act_dim);
        self.indices.clear();
        self.indices.extend((0..b).map(|_| rng.random_range(0..replay.len)));
        for (column, &i) in self.indices.iter().enumerate() {
            self.obs.column_mut(column).copy_from_slice(&replay.obs[i * d..(i + 1) * d]);
            self.next_obs.column_mut(column).copy_from_slice(&replay.next_obs[i * d..(i + 1) * d]);
        }
        // Temperature: minimize −log α · (log π + target entropy), log π detached.
        let output = self.actor.forward(&self.obs).clone();
        let current = sample_policy(&output, a, rng);
        let target_entropy = -(a as f32);
        let mean_term = current.log_prob.iter().map(|lp| lp + target_entropy).sum::<f32>() / b as f32;
        self.alpha_adam(-mean_term, rate);
        let alpha = self.log_alpha.exp();
        // Critic target: y = r + γ (1 − terminated) (min Q'(s', a') − α log π(a'|s')), a' ~ π(s').
        let next_output = self.actor.forward(&self.next_obs).clone();
        let next = sample_policy(&next_output, a, rng);
        for column in 0..b {
            let mut input = self.critic_input.column_mut(column);
            input.rows_mut(0, d).copy_from(&self.next_obs.column(column));
            input.rows_mut(d, a).copy_from(&next.action.column(column));
        }
        let q1_next = self.critic_targets[0].forward(&self.critic_input).clone();
        let q2_next = self.critic_targets[1].forward(&self.critic_input).clone();
        let targets: Vec<f32> = self
            .indices
            .iter()
            .enumerate()
            .map(|(column, &i)| {
                let soft = q1_next[(0, column)].min(q2_next[(0, column)]) - alpha * next.log_prob[column];
                let keep = if replay.terminated[i] { 0.0 } else { 1.0 };
                replay.rewards[i] + config.gamma * keep * soft
            })
            .collect();
        for (column, &i) in self.indices.iter().enumerate() {
            let mut input = self.critic_input.column_mut(column);
            input.rows_mut(0, d).copy_from(&self.obs.column(column));
            input.rows_mut(d, a).copy_from_slice(&replay.actions[i * a..(i + 1) * a]);
        }
        // Critics: 0.5 · Σ MSE, so each critic's gradient is (Q − y) / batch.
        let mut grad_q = DMatrix::zeros(1, b);
        for (critic, adam) in self.critics.iter_mut().zip(self.critic_adams.iter_mut()) {
            let q = critic.forward(&self.critic_input);
            for column in 0..b {
                grad_q[(0, column)] = (q[(0, column)] - targets[column]) / b as f32;
            }
            critic.backward(&grad_q);
            critic.adam_step(adam);
        }
        // Actor: minimize mean(α log π(a|s) − min Q(s, a)), a = tanh(μ + σ ε) reparameterized.
        for column in 0..b {
            self.critic_input.view_mut((d, column), (a, 1)).copy_from(&current.action.column(column));
        }
        let q1 = self.critics[0].forward(&self.critic_input).clone();
        let q2 = self.critics[1].forward(&self.critic_input).clone();
        // dL/da through the smaller critic of each sample.
        let mut grad_action = DMatrix::zeros(a, b);
        for (k, critic) in self.critics.iter_mut().enumerate() {
            for column in 0..b {
                let first_is_min = q1[(0, column)] <= q2[(0, column)];
                let chosen = if k == 0 { first_is_min } else { !first_is_min };
                grad_q[(0, column)] = if chosen { -1.0 / b as f32 } else { 0.0 };
            }
            critic.forward(&self.critic_input);
            critic.backward(&grad_q);
            grad_action += critic.input_gradient().rows(d, a);
        }
        let mut grad_output = DMatrix::zeros(2 * a, b);
        for column in 0..b {
            for j in 0..a {
                let action = current.action[(j, column)];
                let one_minus = 1.0 - action * action;
                // d(−log(1 − tanh²u))/du = 2a(1 − a²)/(1 − a² + ε); da/du = 1 − a².
                let d_u = alpha / b as f32 * 2.0 * action * one_minus / (one_minus + SQUASH_EPS)
                    + grad_action[(j, column)] * one_minus;
                let raw_log_std = output[(a + j, column)];
                let log_std = raw_log_std.clamp(LOG_STD_MIN, LOG_STD_MAX);
                grad_output[(j, column)] = d_u;
                // u = μ + e^{log σ} ε and log π has −log σ: both paths, cut by the clamp.
                let d_log_std = d_u * log_std.exp() * current.noise[(j, column)] - alpha / b as f32;
                grad_output[(a + j, column)] =
                    if (LOG_STD_MIN..=LOG_STD_MAX).contains(&raw_log_std) { d_log_std } else { 0.0 };
            }
        }
        // Re-run the actor on the current batch so its caches match this gradient.
        self.actor.forward(&self.obs);
        self.actor.backward(&grad_output);
        self.actor.adam_step(&mut self.actor_adam);
        for (target, critic) in self.critic_targets.iter_mut().zip(&self.critics) {
            target.soft_update_from(critic, config.tau);
        }
    }
}

/// A SAC run between two environment steps: everything [`train_sac`] keeps in its loop (the
/// temperature and its optimizer included), so a run can stop after any step and resume bit
/// for bit.
pub(crate) struct SacTrainer {
    config: SacConfig,
    total_steps: usize,
    low: Vec<f32>,
    high: Vec<f32>,
    learner: Learner,
    replay: Replay,
    rng: ChaCha8Rng,
    obs: Vec<f32>,
    episode_return: f64,
    /// Environment steps taken.
    step: usize,
}

/// The temperature's state in `train_state.json`: f32 values as their bits, so they come back
/// exactly.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct AlphaState {
    log_alpha_bits: u32,
    exp_avg_bits: u32,
    exp_avg_sq_bits: u32,
    step: i32,
}

impl SacTrainer {
    /// A fresh run on `env` (reset here with the config's seed) for a `total_steps` budget.
    pub(crate) fn new<E: Env<Observation = Vec<f32>, Action = Vec<f32>> + ?Sized>(
        env: &mut E,
        config: &SacConfig,
        total_steps: usize,
    ) -> Result<Self, LearnError> {
        let Space::Box { low, high, .. } = env.action_space() else {
            return Err(LearnError::Parameter { name: "env", message: "SAC needs a Box action space".into() });
        };
        if low.iter().chain(&high).any(|v| !v.is_finite()) || config.batch_size == 0 {
            return Err(LearnError::Parameter {
                name: "sac",
                message: "needs finite action bounds and a positive batch_size".into(),
            });
        }
        let (obs_dim, act_dim) = (env.observation_space().flat_dim(), low.len());
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let layer_sizes = |inputs: usize, outputs: usize| {
            let mut sizes = vec![inputs];
            sizes.extend(&config.hidden);
            sizes.push(outputs);
            sizes
        };
        let actor = Mlp::new(&layer_sizes(obs_dim, 2 * act_dim), &mut rng);
        let critics = [
            Mlp::new(&layer_sizes(obs_dim + act_dim, 1), &mut rng),
            Mlp::new(&layer_sizes(obs_dim + act_dim, 1), &mut rng),
        ];
        let b = config.batch_size;
        let learner = Learner {
            actor,
            critic_targets: critics.clone(),
            critics,
            actor_adam: Adam::new(config.learning_rate),
            critic_adams: [Adam::new(config.learning_rate), Adam::new(config.learning_rate)],
            log_alpha: config.initial_alpha.max(1e-8).ln(),
            alpha_m: 0.0,
            alpha_v: 0.0,
            alpha_step: 0,
            obs: DMatrix::zeros(obs_dim, b),
            next_obs: DMatrix::zeros(obs_dim, b),
            critic_input: DMatrix::zeros(obs_dim + act_dim, b),
            indices: Vec::with_capacity(b),
        };
        let replay = Replay::new(obs_dim, act_dim, config.buffer_size.clamp(1, total_steps.max(1)));
        let (obs, _) = env.reset(Some(config.seed));
        Ok(Self {
            config: config.clone(),
            total_steps,
            low,
            high,
            learner,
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
            let scaled: Vec<f32> = if step <= config.learning_starts {
                (0..act_dim).map(|_| self.rng.random_range(-1.0f32..=1.0)).collect()
            } else {
                let output = self.learner.actor.predict(&self.obs);
                let output = DMatrix::from_column_slice(2 * act_dim, 1, &output);
                sample_policy(&output, act_dim, &mut self.rng).action.as_slice().to_vec()
            };
            let bounds = (&self.low[..], &self.high[..]);
            let (obs, episode_return) = (&mut self.obs, &mut self.episode_return);
            store_env_step(env, &mut self.replay, obs, episode_return, &scaled, bounds, step, on_episode);
            if step > config.learning_starts {
                let rate = config.lr_schedule.rate(config.learning_rate, step - 1, self.total_steps);
                self.learner.actor_adam.learning_rate = rate;
                self.learner.critic_adams.iter_mut().for_each(|adam| adam.learning_rate = rate);
                self.learner.gradient_step(&self.replay, config, rate, &mut self.rng);
            }
            self.step = step;
        }
        Ok(())
    }

    /// The deterministic agent of the current actor.
    pub(crate) fn agent(&self) -> SacAgent {
        SacAgent { actor: self.learner.actor.clone(), low: self.low.clone(), high: self.high.clone() }
    }

    /// Saves networks, targets, optimizers, temperature, replay, generator and loop state (not
    /// the env's).
    pub(crate) fn save_state(&self, state: &mut StateWriter) {
        let l = &self.learner;
        state.network("actor", &l.actor);
        for (i, (critic, target)) in l.critics.iter().zip(&l.critic_targets).enumerate() {
            state.network(&format!("critic{i}"), critic);
            state.weights(&format!("critic{i}_target"), target);
        }
        state.adam("actor_adam", &l.actor_adam);
        state.adam("critic0_adam", &l.critic_adams[0]);
        state.adam("critic1_adam", &l.critic_adams[1]);
        let alpha = AlphaState {
            log_alpha_bits: l.log_alpha.to_bits(),
            exp_avg_bits: l.alpha_m.to_bits(),
            exp_avg_sq_bits: l.alpha_v.to_bits(),
            step: l.alpha_step,
        };
        state.value("log_alpha", &alpha);
        state.value("log_alpha_value", &l.log_alpha);
        state.rng("rng", &self.rng);
        state.f32s("obs", &self.obs);
        state.value("episode_return", &self.episode_return.to_bits());
        self.replay.save_state(state);
    }

    /// Restores [`save_state`](Self::save_state) into a trainer built with the run's config.
    pub(crate) fn load_state(&mut self, state: &StateReader) -> Result<(), LearnError> {
        let l = &mut self.learner;
        state.network("actor", &mut l.actor)?;
        for (i, (critic, target)) in l.critics.iter_mut().zip(&mut l.critic_targets).enumerate() {
            state.network(&format!("critic{i}"), critic)?;
            state.weights(&format!("critic{i}_target"), target)?;
        }
        l.actor_adam = state.adam("actor_adam")?;
        l.critic_adams = [state.adam("critic0_adam")?, state.adam("critic1_adam")?];
        let alpha: AlphaState = state.value("log_alpha")?;
        l.log_alpha = f32::from_bits(alpha.log_alpha_bits);
        l.alpha_m = f32::from_bits(alpha.exp_avg_bits);
        l.alpha_v = f32::from_bits(alpha.exp_avg_sq_bits);
        l.alpha_step = alpha.step;
        self.rng = state.rng("rng")?;
        self.obs = state.f32s("obs", Some(self.replay.obs_dim))?;
        self.episode_return = f64::from_bits(state.value("episode_return")?);
        self.step = state.value("step")?;
        self.replay = Replay::load_state(state, self.replay.obs_dim, self.replay.act_dim, self.replay.capacity)?;
        Ok(())
    }
}

/// Trains SAC on `env` for `total_steps` environment steps, calling `on_episode(step, return)`
/// after each finished episode.
pub fn train_sac<E: Env<Observation = Vec<f32>, Action = Vec<f32>>>(
    env: &mut E,
    config: &SacConfig,
    total_steps: usize,
    mut on_episode: impl FnMut(usize, f64),
) -> Result<SacAgent, LearnError> {
    let mut trainer = SacTrainer::new(env, config, total_steps)?;
    trainer.advance(env, total_steps, &mut on_episode)?;
    Ok(SacAgent { actor: trainer.learner.actor, low: trainer.low, high: trainer.high })
}

/// Runs `agent` deterministically for `episodes` episodes (reset with `seed`, `seed + 1`, …)
/// and returns each episode's return. `env` must end episodes (a time limit).
pub fn evaluate_sac<E: Env<Observation = Vec<f32>, Action = Vec<f32>>>(
    env: &mut E,
    agent: &SacAgent,
    episodes: usize,
    seed: u64,
) -> Vec<f64> {
    ferrobot_env::evaluate_policy(env, |obs| agent.act(obs), episodes, seed)
}
