//! REINFORCE, the Monte-Carlo policy gradient (Williams 1992), with an optional learned
//! state-value baseline (Sutton & Barto 2018, §13.4): collect whole episodes, weight each
//! action's log-probability gradient by its discounted return-to-go minus the baseline, take one
//! Adam step per batch of episodes.
//!
//! Discrete actions use a categorical policy over the actor's logits; `Box` actions a Gaussian
//! whose mean the actor outputs and whose log standard deviations are free parameters (they do
//! not depend on the state), with the draw clipped to the bounds only when it reaches the env.
//!
//! Every episode is reset with a seed derived from the run's seed and the episode's index, so a
//! run's whole state between two updates is the networks, the optimizers, one random generator
//! and three counters: [`ReinforceTrainer`] can stop after any update and resume bit for bit.

use crate::error::LearnError;
use crate::ppo::{sample, softmax};
use crate::td3::unscale;
use ferrobot_env::{Env, Space};
use ferrobot_nn::LrSchedule;
use ferrobot_nn::{Adam, Mlp, Network, ParamVector};
use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// REINFORCE hyperparameters; the defaults learn CartPole-v1.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReinforceConfig {
    /// Adam learning rate of the policy (network and log standard deviations).
    pub learning_rate: f32,
    /// How both learning rates change over the budget.
    #[serde(default)]
    pub lr_schedule: LrSchedule,
    /// Discount γ of the returns-to-go.
    pub gamma: f32,
    /// Whole episodes per gradient step.
    pub episodes_per_update: usize,
    /// Subtract a learned state value V(s) from the return (trained by MSE on the returns).
    pub baseline: bool,
    /// Adam learning rate of the baseline network.
    pub baseline_learning_rate: f32,
    /// Scale the batch's advantages to mean 0 and standard deviation 1.
    pub normalize_advantages: bool,
    /// Global gradient-norm clip of each network's step.
    pub max_grad_norm: f32,
    /// Initial log standard deviation of a Gaussian policy (scaled action units).
    pub initial_log_std: f32,
    /// Hidden layer sizes (tanh) of policy and baseline.
    pub hidden: Vec<usize>,
    /// Squash a Gaussian policy's mean with tanh into the scaled bounds `[-1, 1]`. Without it
    /// the mean can drift past a bound where every draw clips to the same action, and the
    /// gradient no longer pulls it back.
    #[serde(default)]
    pub squash_mean: bool,
    /// Factor on a Gaussian policy's initial output-layer weights (its bias starts at 0): a
    /// small gain starts the mean near 0 for every state (Stable-Baselines3 uses 0.01), so the
    /// first episodes explore by the noise instead of by one arbitrary push.
    #[serde(default = "unit_gain")]
    pub mean_init_gain: f32,
    /// Seed of initialization, sampling and every episode's reset.
    pub seed: u64,
}

impl Default for ReinforceConfig {
    fn default() -> Self {
        Self {
            learning_rate: 1e-2,
            lr_schedule: LrSchedule::Constant,
            gamma: 0.99,
            episodes_per_update: 4,
            baseline: true,
            baseline_learning_rate: 1e-2,
            normalize_advantages: true,
            max_grad_norm: 1.0,
            initial_log_std: -0.5,
            hidden: vec![64],
            squash_mean: false,
            mean_init_gain: 1.0,
            seed: 0,
        }
    }
}

fn unit_gain() -> f32 {
    1.0
}

/// The distribution a REINFORCE policy outputs.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum PolicyHead {
    /// Softmax over `n` logits (a `Discrete(n)` action space).
    Categorical {
        /// Number of actions.
        n: usize,
    },
    /// A Gaussian in scaled units `[-1, 1]`, mapped to `[low, high]` (a `Box` action space).
    Gaussian {
        /// Lower action bounds.
        low: Vec<f32>,
        /// Upper action bounds.
        high: Vec<f32>,
    },
}

impl PolicyHead {
    /// Outputs of the actor network for this head.
    pub fn outputs(&self) -> usize {
        match self {
            Self::Categorical { n } => *n,
            Self::Gaussian { low, .. } => low.len(),
        }
    }
}

/// An action type REINFORCE can act with: `usize` (discrete) or `Vec<f32>` (box).
pub trait PolicyAction: Clone {
    /// The policy head for an action space, or an error if this action type cannot use it.
    fn head(space: &Space) -> Result<PolicyHead, LearnError>;
    /// The environment's action for a policy sample (the index as `f32`, or the Gaussian draw in
    /// scaled units, clipped here to the bounds).
    fn from_sample(sample: &[f32], head: &PolicyHead) -> Self;
}

impl PolicyAction for usize {
    fn head(space: &Space) -> Result<PolicyHead, LearnError> {
        match space.n() {
            Some(n) if n > 0 => Ok(PolicyHead::Categorical { n }),
            _ => Err(LearnError::Parameter { name: "env", message: "usize actions need a Discrete space".into() }),
        }
    }

    fn from_sample(sample: &[f32], _head: &PolicyHead) -> Self {
        sample.first().map_or(0, |&i| i as usize)
    }
}

impl PolicyAction for Vec<f32> {
    fn head(space: &Space) -> Result<PolicyHead, LearnError> {
        match space {
            Space::Box { low, high, .. } if low.iter().chain(high).all(|v| v.is_finite()) && !low.is_empty() => {
                Ok(PolicyHead::Gaussian { low: low.clone(), high: high.clone() })
            }
            _ => Err(LearnError::Parameter {
                name: "env",
                message: "Vec<f32> actions need a Box space with finite bounds".into(),
            }),
        }
    }

    fn from_sample(sample: &[f32], head: &PolicyHead) -> Self {
        match head {
            PolicyHead::Gaussian { low, high } => {
                let clipped: Vec<f32> = sample.iter().map(|a| a.clamp(-1.0, 1.0)).collect();
                unscale(&clipped, low, high)
            }
            PolicyHead::Categorical { .. } => sample.to_vec(),
        }
    }
}

/// A trained REINFORCE policy; acts by its mode (most probable action, or the Gaussian mean).
#[derive(Debug, Clone, PartialEq)]
pub struct ReinforceAgent {
    /// Observation → logits or Gaussian mean (tanh hidden layers).
    pub actor: Mlp,
    /// The learned state-value baseline, if the run used one.
    pub baseline: Option<Mlp>,
    /// Log standard deviations of a Gaussian policy (empty for a categorical one).
    pub log_std: Vec<f32>,
    /// The output distribution.
    pub head: PolicyHead,
}

impl ReinforceAgent {
    /// The deterministic action for `obs`.
    pub fn act<A: PolicyAction>(&self, obs: &[f32]) -> A {
        let out = self.actor.predict(obs);
        match &self.head {
            PolicyHead::Categorical { .. } => {
                let mut best = 0;
                for (i, v) in out.iter().enumerate() {
                    if *v > out[best] {
                        best = i;
                    }
                }
                A::from_sample(&[best as f32], &self.head)
            }
            PolicyHead::Gaussian { .. } => A::from_sample(&out, &self.head),
        }
    }
}

/// A REINFORCE run that advances one update at a time and can be checkpointed between updates.
#[derive(Debug, Clone, PartialEq)]
pub struct ReinforceTrainer {
    pub(crate) config: ReinforceConfig,
    pub(crate) head: PolicyHead,
    pub(crate) actor: Mlp,
    pub(crate) baseline: Option<Mlp>,
    pub(crate) log_std: ParamVector,
    pub(crate) actor_adam: Adam,
    pub(crate) baseline_adam: Adam,
    pub(crate) log_std_adam: Adam,
    pub(crate) rng: ChaCha8Rng,
    /// Environment steps taken.
    pub(crate) step: usize,
    /// Episodes started (the next episode's index).
    pub(crate) episode: u64,
    /// Gradient steps taken.
    pub(crate) updates: usize,
}

/// SplitMix64 (Steele et al. 2014): the reset seed of episode `index` of a run seeded `seed`.
pub(crate) fn episode_seed(seed: u64, index: u64) -> u64 {
    let mut z = seed ^ index.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One collected episode: where its steps lie in the batch and how its return ends.
struct EpisodeSpan {
    start: usize,
    end: usize,
    /// The observation after a time-limit cut, whose value the baseline bootstraps.
    bootstrap: Option<Vec<f32>>,
}

impl ReinforceTrainer {
    /// A fresh run for `env`'s spaces.
    pub fn new<E>(env: &E, config: &ReinforceConfig) -> Result<Self, LearnError>
    where
        E: Env<Observation = Vec<f32>>,
        E::Action: PolicyAction,
    {
        let positive = |rate: f32| rate > 0.0; // false for NaN too
        if config.episodes_per_update == 0
            || !positive(config.learning_rate)
            || !positive(config.baseline_learning_rate)
        {
            return Err(LearnError::Parameter {
                name: "reinforce",
                message: "episodes_per_update and both learning rates must be positive".into(),
            });
        }
        let head = E::Action::head(&env.action_space())?;
        let obs_dim = env.observation_space().flat_dim();
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let sizes = |outputs: usize| {
            let mut sizes = vec![obs_dim];
            sizes.extend(&config.hidden);
            sizes.push(outputs);
            sizes
        };
        let mut actor = Mlp::new(&sizes(head.outputs()), &mut rng);
        let gaussian = matches!(head, PolicyHead::Gaussian { .. });
        if gaussian && config.mean_init_gain != 1.0 {
            let mut parameters = actor.parameters();
            if let Some((_, weight, bias)) = parameters.last_mut() {
                weight.iter_mut().for_each(|w| *w *= config.mean_init_gain);
                bias.fill(0.0);
            }
            actor = Mlp::from_parameters(&parameters).unwrap_or(actor);
        }
        actor = actor.with_tanh_hidden();
        if gaussian && config.squash_mean {
            actor = actor.with_tanh_output();
        }
        let baseline = config.baseline.then(|| Mlp::new(&sizes(1), &mut rng).with_tanh_hidden());
        let log_std = match &head {
            PolicyHead::Gaussian { low, .. } => vec![config.initial_log_std; low.len()],
            PolicyHead::Categorical { .. } => Vec::new(),
        };
        Ok(Self {
            config: config.clone(),
            head,
            actor,
            baseline,
            log_std: ParamVector::new(log_std),
            actor_adam: Adam::new(config.learning_rate),
            baseline_adam: Adam::new(config.baseline_learning_rate),
            log_std_adam: Adam::new(config.learning_rate),
            rng,
            step: 0,
            episode: 0,
            updates: 0,
        })
    }

    /// Environment steps taken so far.
    pub fn steps(&self) -> usize {
        self.step
    }

    /// Gradient steps taken so far.
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// The hyperparameters.
    pub fn config(&self) -> &ReinforceConfig {
        &self.config
    }

    /// The current policy.
    pub fn agent(&self) -> ReinforceAgent {
        ReinforceAgent {
            actor: self.actor.clone(),
            baseline: self.baseline.clone(),
            log_std: self.log_std.value.clone(),
            head: self.head.clone(),
        }
    }

    /// Collects `episodes_per_update` episodes on `env` and takes one gradient step, with the
    /// learning rate the schedule gives at this point of a `total_steps` budget. Calls
    /// `on_episode(step, return)` after each episode. `env` must end its episodes (a time
    /// limit); an episode still running after `total_steps` steps is cut there.
    pub fn update<E>(
        &mut self,
        env: &mut E,
        total_steps: usize,
        mut on_episode: impl FnMut(usize, f64),
    ) -> Result<(), LearnError>
    where
        E: Env<Observation = Vec<f32>>,
        E::Action: PolicyAction,
    {
        let obs_dim = env.observation_space().flat_dim();
        let schedule = self.config.lr_schedule;
        let policy_rate = schedule.rate(self.config.learning_rate, self.step, total_steps);
        self.actor_adam.learning_rate = policy_rate;
        self.log_std_adam.learning_rate = policy_rate;
        self.baseline_adam.learning_rate = schedule.rate(self.config.baseline_learning_rate, self.step, total_steps);
        let k = self.head.outputs();
        // Values stored per step: the action index, or the Gaussian draw.
        let width = if matches!(self.head, PolicyHead::Categorical { .. }) { 1 } else { k };
        let (mut states, mut samples, mut rewards) = (Vec::new(), Vec::new(), Vec::new());
        let mut spans = Vec::with_capacity(self.config.episodes_per_update);
        let mut probabilities = Vec::new();
        for _ in 0..self.config.episodes_per_update {
            let (mut obs, _) = env.reset(Some(episode_seed(self.config.seed, self.episode)));
            self.episode += 1;
            let start = rewards.len();
            let mut episode_return = 0.0;
            let mut length = 0;
            let bootstrap = loop {
                if obs.len() != obs_dim {
                    return Err(LearnError::Parameter {
                        name: "env",
                        message: format!("observation has {} values; the space says {obs_dim}", obs.len()),
                    });
                }
                let out = self.actor.predict(&obs);
                let drawn: Vec<f32> = match &self.head {
                    PolicyHead::Categorical { .. } => {
                        softmax(&out, &mut probabilities);
                        vec![sample(&probabilities, &mut self.rng) as f32]
                    }
                    PolicyHead::Gaussian { .. } => out
                        .iter()
                        .zip(&self.log_std.value)
                        .map(|(mean, log_std)| {
                            let eps: f32 = StandardNormal.sample(&mut self.rng);
                            mean + log_std.exp() * eps
                        })
                        .collect(),
                };
                let step = env.step(&E::Action::from_sample(&drawn, &self.head));
                states.extend_from_slice(&obs);
                samples.extend_from_slice(&drawn);
                rewards.push(step.reward as f32);
                episode_return += step.reward;
                self.step += 1;
                length += 1;
                let cut = length >= total_steps.max(1);
                if step.terminated {
                    break None;
                }
                if step.truncated || cut {
                    break Some(step.obs);
                }
                obs = step.obs;
            };
            on_episode(self.step, episode_return);
            spans.push(EpisodeSpan { start, end: rewards.len(), bootstrap });
        }
        let n = rewards.len();
        let x = DMatrix::from_column_slice(obs_dim, n, &states);
        // Returns-to-go, bootstrapped from V(s_final) after a time-limit cut when there is a
        // baseline (without one the cut is treated as the episode's end).
        let values: Vec<f32> = match &mut self.baseline {
            Some(baseline) => baseline.forward(&x).as_slice().to_vec(),
            None => vec![0.0; n],
        };
        let mut returns = vec![0.0f32; n];
        for span in &spans {
            let mut g = match (&span.bootstrap, &self.baseline) {
                (Some(obs), Some(baseline)) => baseline.predict(obs)[0],
                _ => 0.0,
            };
            for t in (span.start..span.end).rev() {
                g = rewards[t] + self.config.gamma * g;
                returns[t] = g;
            }
        }
        let mut advantages: Vec<f32> = returns.iter().zip(&values).map(|(g, v)| g - v).collect();
        if self.config.normalize_advantages && n > 1 {
            let mean = advantages.iter().sum::<f32>() / n as f32;
            let var = advantages.iter().map(|a| (a - mean) * (a - mean)).sum::<f32>() / (n - 1) as f32;
            let scale = 1.0 / (var.sqrt() + 1e-8);
            advantages.iter_mut().for_each(|a| *a = (*a - mean) * scale);
        }
        // Policy: minimize −mean(A · log π(a|s)).
        let out = self.actor.forward(&x);
        let mut grad = DMatrix::zeros(k, n);
        self.log_std.grad.iter_mut().for_each(|g| *g = 0.0);
        for column in 0..n {
            let weight = -advantages[column] / n as f32;
            let drawn = &samples[column * width..(column + 1) * width];
            match &self.head {
                PolicyHead::Categorical { .. } => {
                    softmax(out.column(column).as_slice(), &mut probabilities);
                    let a = drawn[0] as usize;
                    // d log π_a / d l_j = 1[j = a] − p_j.
                    for (j, p) in probabilities.iter().enumerate() {
                        grad[(j, column)] = weight * (if j == a { 1.0 } else { 0.0 } - p);
                    }
                }
                PolicyHead::Gaussian { .. } => {
                    for j in 0..k {
                        let log_std = self.log_std.value[j];
                        let z = (drawn[j] - out[(j, column)]) / log_std.exp();
                        // d log N(a; μ, σ)/dμ = z/σ; d/d log σ = z² − 1.
                        grad[(j, column)] = weight * z / log_std.exp();
                        self.log_std.grad[j] += weight * (z * z - 1.0);
                    }
                }
            }
        }
        self.actor.backward(&grad);
        let norm = (self.actor.grad_norm_squared() + self.log_std.grad.iter().map(|g| g * g).sum::<f32>()).sqrt();
        let scale = self.config.max_grad_norm / (norm + 1e-6);
        if scale < 1.0 {
            self.actor.scale_grads(scale);
            self.log_std.grad.iter_mut().for_each(|g| *g *= scale);
        }
        self.actor.adam_step(&mut self.actor_adam);
        if !self.log_std.value.is_empty() {
            self.log_std.adam_step(&mut self.log_std_adam);
        }
        if let Some(baseline) = &mut self.baseline {
            let grad = DMatrix::from_fn(1, n, |_, c| 2.0 * (values[c] - returns[c]) / n as f32);
            baseline.backward(&grad);
            baseline.clip_grad_norm(self.config.max_grad_norm);
            baseline.adam_step(&mut self.baseline_adam);
        }
        self.updates += 1;
        Ok(())
    }
}

/// Trains REINFORCE on `env` until at least `total_steps` environment steps (whole batches of
/// episodes), calling `on_episode(step, return)` after each episode.
pub fn train_reinforce<E>(
    env: &mut E,
    config: &ReinforceConfig,
    total_steps: usize,
    mut on_episode: impl FnMut(usize, f64),
) -> Result<ReinforceAgent, LearnError>
where
    E: Env<Observation = Vec<f32>>,
    E::Action: PolicyAction,
{
    let mut trainer = ReinforceTrainer::new(env, config)?;
    while trainer.steps() < total_steps {
        trainer.update(env, total_steps, &mut on_episode)?;
    }
    Ok(trainer.agent())
}

/// Runs `agent` deterministically for `episodes` episodes (reset with `seed`, `seed + 1`, …)
/// and returns each episode's return. `env` must end episodes (a time limit).
pub fn evaluate_reinforce<E>(env: &mut E, agent: &ReinforceAgent, episodes: usize, seed: u64) -> Vec<f64>
where
    E: Env<Observation = Vec<f32>>,
    E::Action: PolicyAction,
{
    ferrobot_env::evaluate_policy(env, |obs| agent.act::<E::Action>(obs), episodes, seed)
}
