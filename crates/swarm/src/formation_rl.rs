//! Training the formation thesis's follower policy on [`FormationEnv`] with ferrobot-learn's
//! DDPG, TD3 or SAC, and measuring it: goals reached in the environment over seeded episodes,
//! and whole formations driven by the learned policy next to assignment + ORCA.
//!
//! What the learner sees is the thesis's observation mapped from [0, 1] to [−1, 1] (`2x − 1`,
//! a fixed map, so a policy needs no statistics saved beside it), and the environment's reward
//! times [`FormationTrainConfig::reward_scale`] (a uniform scale changes no optimal policy; it
//! keeps the critic's targets near unit size, where Adam's default step suits them).

use crate::error::{Result, SwarmError};
use crate::formation_env::{FORMATION_OBS_DIM, FormationEnv, FormationEnvConfig};
use ferrobot_env::{Env, Info, Space, Step, TimeLimit};
use ferrobot_learn::{ActionNoise, LrSchedule, SacAgent, SacConfig, Td3Agent, Td3Config, Tensor, TensorData};
use serde::Serialize;

/// The learner.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FormationAlgorithm {
    /// DDPG (the thesis's): one critic, Ornstein–Uhlenbeck exploration, the actor at a tenth of
    /// the critic's rate and an L2 penalty on the critic (Lillicrap et al. 2016).
    Ddpg,
    /// TD3: twin critics, delayed actor, target smoothing, Gaussian exploration.
    Td3,
    /// SAC: twin critics, a squashed Gaussian policy with automatic entropy.
    Sac,
}

impl FormationAlgorithm {
    /// Parses `ddpg`, `td3` or `sac`.
    pub fn parse(text: &str) -> Result<Self> {
        match text {
            "ddpg" => Ok(Self::Ddpg),
            "td3" => Ok(Self::Td3),
            "sac" => Ok(Self::Sac),
            other => Err(SwarmError::Parameter {
                name: "algo",
                message: format!("unknown learner `{other}` (choose ddpg, td3 or sac)"),
            }),
        }
    }

    /// The name [`parse`](Self::parse) reads.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ddpg => "ddpg",
            Self::Td3 => "td3",
            Self::Sac => "sac",
        }
    }
}

/// A training run's set-up.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FormationTrainConfig {
    /// The learner.
    pub algorithm: FormationAlgorithm,
    /// Environment steps (one gradient step each after `learning_starts`).
    pub steps: usize,
    /// Seed of the networks, the noise, the replay sampling and the episodes.
    pub seed: u64,
    /// Hidden layer sizes of actor and critics.
    pub hidden: Vec<usize>,
    /// Minibatch size (the thesis's 128).
    pub batch_size: usize,
    /// Adam learning rate of the critics, and of the actor for TD3 and SAC (DDPG's actor has
    /// [`DdpgSettings::actor_learning_rate`]).
    pub learning_rate: f32,
    /// How the learning rate changes over the budget.
    pub lr_schedule: LrSchedule,
    /// Discount γ.
    pub gamma: f32,
    /// Uniformly random actions, and no training, for this many steps.
    pub learning_starts: usize,
    /// The environment's reward is multiplied by this before the learner sees it.
    pub reward_scale: f64,
    /// The curriculum (goals from near to anywhere) spans this share of `steps`.
    pub curriculum_fraction: f64,
    /// Episodes are truncated after this many steps.
    pub episode_steps: usize,
    /// The environment (its `curriculum_steps` is set from `curriculum_fraction`).
    pub env: FormationEnvConfig,
    /// DDPG's own settings (TD3 and SAC ignore them).
    pub ddpg: DdpgSettings,
}

/// What DDPG sets apart from TD3 here (one critic, actor and targets updated every step, no
/// target smoothing are DDPG itself). See [`train_formation_policy`] for the measurements.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DdpgSettings {
    /// Exploration noise on the actor's scaled action.
    pub noise: ActionNoise,
    /// Polyak coefficient of the target networks.
    pub tau: f32,
    /// The actor's Adam rate (the critic's is [`FormationTrainConfig::learning_rate`]).
    pub actor_learning_rate: f32,
    /// L2 penalty on the critic's parameters (Adam's `weight_decay`).
    pub critic_weight_decay: f32,
}

impl FormationTrainConfig {
    /// The tuned set-up for `algorithm` (arrival bonus 100, progress weight 3, reward scale
    /// 0.01, hidden layers 64-64; DDPG's actor rate 1e-4 and critic penalty 1e-4): see
    /// [`train_formation_policy`] for the why of each choice.
    pub fn new(algorithm: FormationAlgorithm, steps: usize, seed: u64) -> Self {
        Self {
            algorithm,
            steps,
            seed,
            hidden: vec![64, 64],
            batch_size: 128,
            learning_rate: 1e-3,
            lr_schedule: LrSchedule::Constant,
            gamma: 0.99,
            learning_starts: 2000.min(steps / 5),
            reward_scale: 0.01,
            curriculum_fraction: 0.4,
            episode_steps: FORMATION_EPISODE_STEPS,
            env: FormationEnvConfig { arrival_bonus: 100.0, progress_weight: 3.0, ..FormationEnvConfig::default() },
            // Lillicrap et al. (2016): the actor at a tenth of the critic's rate (the thesis's
            // rates keep the same ratio) and an L2 penalty of 1e-2 on the critic, here times
            // `reward_scale` (0.01), since the penalty's pull must be weighed against a loss
            // gradient that shrinks with the rewards. σ = 0.2 (stationary spread ≈ 0.37 of the
            // half range): the zoo's 0.5 spreads ≈ 0.9, saturating ω most of the time, and the
            // robot spins into walls.
            ddpg: DdpgSettings {
                noise: ActionNoise::ornstein_uhlenbeck(0.2),
                tau: 0.005,
                actor_learning_rate: 1e-4,
                critic_weight_decay: 1e-4,
            },
        }
    }

    fn validate(&self) -> Result<()> {
        let bad = |name: &'static str, message: String| Err(SwarmError::Parameter { name, message });
        if self.steps == 0 || self.episode_steps == 0 || self.batch_size == 0 {
            return bad("steps", "steps, episode_steps and batch_size must be positive".into());
        }
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return bad("hidden", format!("need at least one non-empty hidden layer, got {:?}", self.hidden));
        }
        if !(self.reward_scale.is_finite() && self.reward_scale > 0.0) {
            return bad("reward_scale", format!("must be positive, got {}", self.reward_scale));
        }
        if !(0.0..=1.0).contains(&self.curriculum_fraction) {
            return bad("curriculum_fraction", format!("must be in [0, 1], got {}", self.curriculum_fraction));
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0 && (0.0..=1.0).contains(&self.gamma)) {
            return bad("learning_rate", "learning_rate must be positive and gamma in [0, 1]".into());
        }
        Ok(())
    }
}

/// Episodes are cut after this many steps (40 s).
pub const FORMATION_EPISODE_STEPS: usize = 400;

/// A trained follower policy; acts deterministically on the environment's observation.
#[derive(Clone, Debug, PartialEq)]
pub enum FormationPolicy {
    /// A DDPG or TD3 actor.
    Deterministic(Td3Agent),
    /// A SAC actor (its squashed mean).
    Sac(SacAgent),
}

impl FormationPolicy {
    /// The action `[v, ω]` for an observation of [`FormationEnv`].
    pub fn act(&self, obs: &[f32]) -> Vec<f32> {
        let x = features(obs);
        match self {
            Self::Deterministic(agent) => agent.act(&x),
            Self::Sac(agent) => agent.act(&x),
        }
    }
}

/// The `format` a formation policy file's metadata names.
pub const FORMATION_POLICY_FORMAT: &str = "ferrobot-formation-policy/1";

/// A formation policy read back from its file, with what the file says of its training.
#[derive(Clone, Debug, PartialEq)]
pub struct SavedFormationPolicy {
    /// The policy.
    pub policy: FormationPolicy,
    /// The learner that trained it (`ddpg`, `td3` or `sac`).
    pub algorithm: String,
    /// Its training steps.
    pub steps: usize,
    /// Its training seed.
    pub seed: u64,
    /// Half the side of its training arena (m): the observation's distance is a share of that
    /// arena's diagonal, so a follower running it normalises by the same.
    pub half_side_m: f64,
}

impl FormationPolicy {
    /// Writes the policy to `path` (safetensors: the actor under Stable-Baselines3's names
    /// `actor.{2i}.weight` / `.bias`, and metadata naming the format, the learner, the action
    /// bounds and the training arena). A 64-64 actor is about 24 KB.
    pub fn save(&self, path: &std::path::Path, config: &FormationTrainConfig) -> Result<()> {
        let (actor, low, high) = match self {
            Self::Deterministic(a) => (&a.actor, &a.low, &a.high),
            Self::Sac(a) => (&a.actor, &a.low, &a.high),
        };
        let mut tensors = std::collections::BTreeMap::new();
        for (i, (shape, weight, bias)) in actor.parameters().into_iter().enumerate() {
            let name = format!("actor.{}", 2 * i);
            tensors.insert(format!("{name}.bias"), Tensor { shape: vec![shape[0]], data: TensorData::F32(bias) });
            tensors.insert(format!("{name}.weight"), Tensor { shape, data: TensorData::F32(weight) });
        }
        let list = |v: &[f32]| v.iter().map(f32::to_string).collect::<Vec<_>>().join(",");
        let metadata: std::collections::BTreeMap<String, String> = [
            ("format", FORMATION_POLICY_FORMAT.to_string()),
            ("algorithm", config.algorithm.name().to_string()),
            ("steps", config.steps.to_string()),
            ("seed", config.seed.to_string()),
            ("half_side_m", config.env.half_side_m.to_string()),
            ("action_low", list(low)),
            ("action_high", list(high)),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        std::fs::write(path, ferrobot_learn::to_safetensors(&tensors, &metadata))
            .map_err(|error| SwarmError::Io { path: path.to_path_buf(), error })
    }

    /// Reads a policy [`save`](Self::save) wrote. A file that is missing, is not safetensors,
    /// is not a formation policy, or whose actor does not map the 24-value observation to the
    /// learner's outputs is an error naming the file and what is wrong.
    pub fn load(path: &std::path::Path) -> Result<SavedFormationPolicy> {
        let bytes = std::fs::read(path).map_err(|error| SwarmError::Io { path: path.to_path_buf(), error })?;
        let bad = |message: String| SwarmError::Checkpoint { path: path.to_path_buf(), message };
        let (tensors, metadata) = ferrobot_learn::from_safetensors(&bytes, path).map_err(|e| match e {
            ferrobot_learn::NnError::Parse { message, .. } => bad(format!("not a safetensors file: {message}")),
            other => bad(other.to_string()),
        })?;
        let meta = |key: &str| {
            metadata.get(key).ok_or_else(|| bad(format!("no `{key}` in its metadata: not a formation policy")))
        };
        let format = meta("format")?;
        if format != FORMATION_POLICY_FORMAT {
            return Err(bad(format!("format `{format}`, expected `{FORMATION_POLICY_FORMAT}`")));
        }
        let number = |key: &str| -> Result<f64> {
            let text = meta(key)?;
            text.parse().map_err(|_| bad(format!("metadata `{key}` is `{text}`, not a number")))
        };
        let list = |key: &str| -> Result<Vec<f32>> {
            let text = meta(key)?;
            text.split(',')
                .map(|v| v.parse::<f32>())
                .collect::<std::result::Result<_, _>>()
                .map_err(|_| bad(format!("metadata `{key}` is `{text}`, not a comma-separated list of numbers")))
        };
        let algorithm = FormationAlgorithm::parse(meta("algorithm")?).map_err(|e| bad(e.to_string()))?;
        let (low, high) = (list("action_low")?, list("action_high")?);
        if low.len() != 2 || high.len() != 2 {
            return Err(bad(format!(
                "action bounds of {} and {} values; the policy acts [v, ω]",
                low.len(),
                high.len()
            )));
        }
        let mut parameters = Vec::new();
        for i in 0.. {
            let name = format!("actor.{}", 2 * i);
            let (Some(w), Some(b)) = (tensors.get(&format!("{name}.weight")), tensors.get(&format!("{name}.bias")))
            else {
                break;
            };
            let (TensorData::F32(wv), TensorData::F32(bv)) = (&w.data, &b.data) else {
                return Err(bad(format!("tensor `{name}` is not F32")));
            };
            parameters.push((w.shape.clone(), wv.clone(), bv.clone()));
        }
        if parameters.is_empty() {
            return Err(bad("no actor tensors (`actor.0.weight`, …)".into()));
        }
        let actor = ferrobot_learn::Mlp::from_parameters(&parameters)
            .ok_or_else(|| bad("the actor tensors do not form a network (layer shapes do not chain)".into()))?;
        let outputs = if algorithm == FormationAlgorithm::Sac { 4 } else { 2 };
        let sizes = actor.sizes();
        if sizes.first() != Some(&FORMATION_OBS_DIM) || sizes.last() != Some(&outputs) {
            return Err(bad(format!(
                "the actor has layer sizes {sizes:?}; a {} formation policy maps {FORMATION_OBS_DIM} observations to {outputs} outputs",
                algorithm.name()
            )));
        }
        let half_side_m = number("half_side_m")?;
        if !(half_side_m.is_finite() && half_side_m > 0.0) {
            return Err(bad(format!("metadata `half_side_m` is {half_side_m}, not a positive length")));
        }
        let policy = match algorithm {
            FormationAlgorithm::Sac => Self::Sac(SacAgent { actor, low, high }),
            // A DDPG/TD3 actor squashes its output with tanh (the file holds the layers only).
            _ => Self::Deterministic(Td3Agent { actor: actor.with_tanh_output(), low, high }),
        };
        Ok(SavedFormationPolicy {
            policy,
            algorithm: algorithm.name().to_string(),
            steps: number("steps")? as usize,
            seed: number("seed")? as u64,
            half_side_m,
        })
    }
}

/// The learner's input: the thesis's [0, 1] observation centred on 0.
fn features(obs: &[f32]) -> Vec<f32> {
    obs.iter().map(|v| 2.0 * v - 1.0).collect()
}

/// A training run's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FormationTrainingReport {
    /// Environment steps trained.
    pub steps: usize,
    /// `ddpg`, `td3` or `sac`.
    pub algorithm: &'static str,
    /// Episodes finished during training.
    pub episodes: usize,
    /// Mean (unscaled) return of the last 50 training episodes.
    pub final_mean_return: f64,
    /// Share of the last 50 training episodes that reached the goal.
    pub final_success_rate: f64,
    /// Share of the last 50 training episodes that crashed.
    pub final_crash_rate: f64,
}

/// One finished training episode.
#[derive(Clone, Copy, Debug)]
struct Outcome {
    ret: f64,
    arrived: bool,
    crash: bool,
}

/// The learner's view of the environment: centred observations, scaled rewards, and a log of
/// episode outcomes in the environment's own units.
struct Training {
    env: TimeLimit<FormationEnv>,
    reward_scale: f64,
    episode_return: f64,
    outcomes: Vec<Outcome>,
}

impl Env for Training {
    type Observation = Vec<f32>;
    type Action = Vec<f32>;

    fn reset(&mut self, seed: Option<u64>) -> (Vec<f32>, Info) {
        self.episode_return = 0.0;
        let (obs, info) = self.env.reset(seed);
        (features(&obs), info)
    }

    fn step(&mut self, action: &Vec<f32>) -> Step<Vec<f32>> {
        let mut step = self.env.step(action);
        self.episode_return += step.reward;
        if step.done() {
            let flag = |k: &str| step.info.get(k).is_some_and(|&v| v > 0.5);
            self.outcomes.push(Outcome { ret: self.episode_return, arrived: flag("arrived"), crash: flag("crash") });
        }
        step.reward *= self.reward_scale;
        step.obs = features(&step.obs);
        step
    }

    fn observation_space(&self) -> Space {
        Space::box1(vec![-1.0; FORMATION_OBS_DIM], vec![1.0; FORMATION_OBS_DIM])
    }

    fn action_space(&self) -> Space {
        self.env.action_space()
    }
}

/// Trains a follower policy on [`FormationEnv`] and returns it with the training figures.
///
/// Why the set-up differs from the thesis's. Measured at 30,000 TD3 steps, seed 0 (success =
/// goals reached in 100 seeded env episodes with goals anywhere): the thesis's reward alone
/// reached 3 %, with the arrival bonus 4 %, with bonus and progress weight 1 34 %, with bonus
/// and progress weight 3 88 %, progress 3 without the bonus 50 %. With everything below, 100,000
/// TD3 steps (about 2 minutes on one core) reach 100 %, 98 % and 93 % of 200 such goals for
/// seeds 0, 1 and 2 (SAC: 99 %, 100 %, 100 %, two to three times slower; DDPG: see below).
/// * `env.progress_weight` rewards the speed of approach each step. The thesis's `−distance`
///   says how far the robot is, but one step changes it by at most 0.05 m while the crash costs
///   500: the critic cannot resolve which action helped. The approach speed is the thesis's
///   stated intent ("more reward when it approaches the goal") said per step.
/// * the episode ends on arrival with `env.arrival_bonus` (the thesis resets only when the
///   whole team has formed), so reaching the goal beats circling just outside the tolerance;
/// * rewards are scaled by `reward_scale` and observations centred (see the module docs);
/// * TD3 by default; SAC is as good but slower per step; DDPG (the thesis's) learns with the
///   DDPG paper's actor rate and critic penalty ([`DdpgSettings`]), less reliably than TD3.
///
/// Why DDPG did not learn, and what fixed it (`examples/ddpg_ablation.rs`; goals reached in 100
/// such episodes after 100,000 steps, seeds 0 / 1 / 2 / 3). With the actor at the critic's
/// rate (1e-3) and no penalty: 54 / 71 / 37 / 23 %. Its one critic overestimates: at 30,000
/// steps the mean Q(s, π(s)) of its replay batches climbs to 3–5 (TD3's stays between −0.3
/// and 0; an approach from the arena's farthest corner earns at most about 4.4 undiscounted),
/// and a temporary twin-critic switch alone lifted 1 % to 36 % there. Changing only the noise
/// did not help (30,000 steps, seed 0: OU 1 %, Gaussian σ 0.2 7 %, OU with the paper's per-step
/// θ (dt = 1) 0 %; 100,000 steps with the slow actor: Gaussian 78 / 18 / 87 %), nor did the
/// target rate (τ 0.001, the paper's, 0 % at 100,000 steps: too slow for the budget; τ 0.01,
/// the thesis's, 76 / 94 / 31 %) or a larger batch (256: 5 % on seed 1). The thesis's rates
/// (critic 1e-2, actor 1e-3, τ 0.01) reach 0 %. What the paper prescribes against a critic
/// that the actor exploits:
///   * the actor at a tenth of the critic's rate (1e-4; the thesis keeps the same ratio):
///     99 / 57 / 99 / 16 % (seed 4: 64 %); 3e-4: 13 / 75 / 90 %;
///   * with it, the paper's L2 penalty on the critic, 1e-2 times the reward scale (1e-4): 85 /
///     97 / 77 / 98 %. The paper's 1e-2 itself, on rewards scaled by 0.01, flattens the critic
///     (0 %; 7 % with the slow actor).
/// * two small hidden layers (64, 64) instead of the 400-300-128-128 actor with dropout and
///   batch normalization: the task is a steering law plus obstacle reflexes, and the smaller
///   network trains several times more steps in the same minutes.
pub fn train_formation_policy(config: &FormationTrainConfig) -> Result<(FormationPolicy, FormationTrainingReport)> {
    config.validate()?;
    let env_config = FormationEnvConfig {
        curriculum_steps: ((config.steps as f64 * config.curriculum_fraction) as usize).max(1),
        ..config.env.clone()
    };
    let mut env = Training {
        env: TimeLimit::new(FormationEnv::new(env_config)?, config.episode_steps),
        reward_scale: config.reward_scale,
        episode_return: 0.0,
        outcomes: Vec::new(),
    };
    let learning = |e: ferrobot_learn::LearnError| SwarmError::Learning { message: e.to_string() };
    let policy = match config.algorithm {
        FormationAlgorithm::Ddpg | FormationAlgorithm::Td3 => {
            let base = if config.algorithm == FormationAlgorithm::Td3 {
                Td3Config { action_noise: ActionNoise::Gaussian { std: 0.2 }, ..Td3Config::default() }
            } else {
                let d = &config.ddpg;
                Td3Config {
                    tau: d.tau,
                    actor_learning_rate: Some(d.actor_learning_rate),
                    critic_weight_decay: d.critic_weight_decay,
                    ..Td3Config::ddpg(d.noise)
                }
            };
            let td3 = Td3Config {
                learning_rate: config.learning_rate,
                lr_schedule: config.lr_schedule,
                buffer_size: config.steps,
                learning_starts: config.learning_starts,
                batch_size: config.batch_size,
                gamma: config.gamma,
                hidden: config.hidden.clone(),
                seed: config.seed,
                ..base
            };
            FormationPolicy::Deterministic(
                ferrobot_learn::train_td3(&mut env, &td3, config.steps, |_, _| {}).map_err(learning)?,
            )
        }
        FormationAlgorithm::Sac => {
            let sac = SacConfig {
                learning_rate: config.learning_rate,
                lr_schedule: config.lr_schedule,
                buffer_size: config.steps,
                learning_starts: config.learning_starts,
                batch_size: config.batch_size,
                gamma: config.gamma,
                hidden: config.hidden.clone(),
                seed: config.seed,
                // SB3's initial α = 1 is sized for unscaled rewards; with rewards scaled by
                // `reward_scale` it would make entropy outweigh the task for most of a short run.
                initial_alpha: (config.reward_scale * 10.0) as f32,
                ..SacConfig::default()
            };
            FormationPolicy::Sac(ferrobot_learn::train_sac(&mut env, &sac, config.steps, |_, _| {}).map_err(learning)?)
        }
    };
    let log = &env.outcomes;
    let tail = &log[log.len().saturating_sub(50)..];
    let share = |f: &dyn Fn(&Outcome) -> bool| {
        if tail.is_empty() { 0.0 } else { tail.iter().filter(|o| f(o)).count() as f64 / tail.len() as f64 }
    };
    let report = FormationTrainingReport {
        steps: config.steps,
        algorithm: config.algorithm.name(),
        episodes: log.len(),
        final_mean_return: if tail.is_empty() {
            0.0
        } else {
            tail.iter().map(|o| o.ret).sum::<f64>() / tail.len() as f64
        },
        final_success_rate: share(&|o| o.arrived),
        final_crash_rate: share(&|o| o.crash),
    };
    Ok((policy, report))
}

/// How a policy does in [`FormationEnv`] itself, goals anywhere (no curriculum).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FormationEnvEvaluation {
    /// Episodes run (reset with seeds `seed`, `seed + 1`, …).
    pub episodes: usize,
    /// Share that reached the goal.
    pub success_rate: f64,
    /// Share that crashed into a wall or a robot.
    pub crash_rate: f64,
    /// Share cut by the step limit.
    pub timeout_rate: f64,
    /// Mean time to the goal over the successful episodes (s; 0 when none).
    pub mean_time_to_goal_s: f64,
    /// Mean distance to the goal when the episode ended (m): 0.1 m or less for an arrival.
    pub mean_final_distance_m: f64,
    /// Mean return (the environment's reward, unscaled).
    pub mean_return: f64,
}

/// Runs `policy` for `episodes` seeded episodes of `config`'s environment with goals anywhere,
/// each cut after `episode_steps` steps.
pub fn evaluate_formation_env(
    policy: &dyn Fn(&[f32]) -> Vec<f32>,
    config: &FormationEnvConfig,
    episodes: usize,
    seed: u64,
    episode_steps: usize,
) -> Result<FormationEnvEvaluation> {
    let mut env = FormationEnv::new(FormationEnvConfig { curriculum_steps: 0, ..config.clone() })?;
    let (mut arrived, mut crashed, mut time, mut total, mut remaining) = (0usize, 0usize, 0.0, 0.0, 0.0);
    for episode in 0..episodes {
        let (mut obs, _) = env.reset(Some(seed.wrapping_add(episode as u64)));
        for k in 1..=episode_steps.max(1) {
            let step = env.step(&policy(&obs));
            total += step.reward;
            if step.info.get("arrived").is_some_and(|&v| v > 0.5) {
                arrived += 1;
                time += k as f64 * config.time_step_s;
            }
            crashed += usize::from(step.info.get("crash").is_some_and(|&v| v > 0.5));
            if step.terminated || k == episode_steps.max(1) {
                remaining += step.info.get("distance_m").copied().unwrap_or(0.0);
                break;
            }
            obs = step.obs;
        }
    }
    let n = episodes.max(1) as f64;
    Ok(FormationEnvEvaluation {
        episodes,
        success_rate: arrived as f64 / n,
        crash_rate: crashed as f64 / n,
        timeout_rate: (episodes - arrived - crashed) as f64 / n,
        mean_time_to_goal_s: if arrived == 0 { 0.0 } else { time / arrived as f64 },
        mean_final_distance_m: remaining / n,
        mean_return: total / n,
    })
}
