//! What a training run is asked to do, and the `checkpoint.json` that records it.

use crate::dqn::DqnConfig;
use crate::error::LearnError;
use crate::ppo::PpoConfig;
use crate::reinforce::ReinforceConfig;
use crate::sac::SacConfig;
use crate::tabular::{Schedule, TabularConfig};
use crate::td3::{ActionNoise, Td3Config};
use ferrobot_env::TwoLinkReach;

/// Environments [`train_run`](crate::train_run) knows, by the names the CLI accepts.
pub const RUN_ENVS: &[&str] =
    &["gridworld", "pick-and-sort", "CartPole-v1", "Pendulum-v1", "MountainCarContinuous-v0", "two-link-reach"];

/// Algorithms [`train_run`](crate::train_run) knows.
pub const RUN_ALGOS: &[&str] = &["q-learning", "sarsa", "dqn", "double-dqn", "ppo", "td3", "ddpg", "sac", "reinforce"];

/// An algorithm of a training run, with its hyperparameters.
#[derive(Debug, Clone, PartialEq)]
pub enum Algorithm {
    /// Tabular Q-learning (`q-learning`).
    QLearning(TabularConfig),
    /// Tabular SARSA (`sarsa`).
    Sarsa(TabularConfig),
    /// DQN (`dqn`), or double DQN (`double-dqn`) when the config's `double` is set.
    Dqn(DqnConfig),
    /// PPO (`ppo`).
    Ppo(PpoConfig),
    /// TD3 (`td3`).
    Td3(Td3Config),
    /// DDPG (`ddpg`): TD3's trainer with one critic, no policy delay and no target smoothing.
    Ddpg(Td3Config),
    /// SAC (`sac`).
    Sac(SacConfig),
    /// REINFORCE (`reinforce`).
    Reinforce(ReinforceConfig),
}

impl Algorithm {
    /// The algorithm called `name` (one of [`RUN_ALGOS`]) with ferrobot's settings for a run of
    /// `steps` environment steps on `env`, seeded `seed`: the crate's defaults, the RL-Zoo's
    /// per-env settings where they differ (TD3/DDPG on MountainCarContinuous-v0), exact tabular
    /// updates on pick-and-sort and a wider, gentler REINFORCE on the arm.
    pub fn defaults(name: &str, env: &str, steps: usize, seed: u64) -> Result<Self, LearnError> {
        Ok(match name {
            "q-learning" => Self::QLearning(tabular_defaults(env, steps, seed)),
            "sarsa" => Self::Sarsa(tabular_defaults(env, steps, seed)),
            "dqn" | "double-dqn" => Self::Dqn(DqnConfig { double: name == "double-dqn", seed, ..DqnConfig::default() }),
            "ppo" => Self::Ppo(PpoConfig { seed, ..PpoConfig::default() }),
            "td3" => Self::Td3(continuous_config(env, false, seed)),
            "ddpg" => Self::Ddpg(continuous_config(env, true, seed)),
            "sac" => Self::Sac(SacConfig { seed, ..SacConfig::default() }),
            "reinforce" => Self::Reinforce(reinforce_defaults(env, seed)),
            _ => return Err(unknown("algo", name, RUN_ALGOS)),
        })
    }

    /// The algorithm's name, one of [`RUN_ALGOS`].
    pub fn name(&self) -> &'static str {
        match self {
            Self::QLearning(_) => "q-learning",
            Self::Sarsa(_) => "sarsa",
            Self::Dqn(config) if config.double => "double-dqn",
            Self::Dqn(_) => "dqn",
            Self::Ppo(_) => "ppo",
            Self::Td3(_) => "td3",
            Self::Ddpg(_) => "ddpg",
            Self::Sac(_) => "sac",
            Self::Reinforce(_) => "reinforce",
        }
    }

    /// The seed of the training (its networks, exploration and environment resets).
    pub fn seed(&self) -> u64 {
        match self {
            Self::QLearning(config) | Self::Sarsa(config) => config.seed,
            Self::Dqn(config) => config.seed,
            Self::Ppo(config) => config.seed,
            Self::Td3(config) | Self::Ddpg(config) => config.seed,
            Self::Sac(config) => config.seed,
            Self::Reinforce(config) => config.seed,
        }
    }
}

/// What to train.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainRequest {
    /// Environment name (one of [`RUN_ENVS`]).
    pub env: String,
    /// The algorithm and its hyperparameters (a resumed run continues with its checkpoint's).
    pub algorithm: Algorithm,
    /// Environment steps of training.
    pub steps: usize,
    /// Seed of the run: the training's (through [`Algorithm::defaults`]) and, offset, the
    /// evaluation's.
    pub seed: u64,
    /// Episodes of the deterministic evaluation after training (at least 1).
    pub eval_episodes: usize,
}

impl TrainRequest {
    /// A run of the algorithm called `algo` with its [`defaults`](Algorithm::defaults) for `env`.
    pub fn new(env: &str, algo: &str, steps: usize, seed: u64, eval_episodes: usize) -> Result<Self, LearnError> {
        let algorithm = Algorithm::defaults(algo, env, steps, seed)?;
        Ok(Self { env: env.to_string(), algorithm, steps, seed, eval_episodes })
    }
}

/// The hyperparameter file written next to the checkpoint (`checkpoint.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(into = "CheckpointFile", try_from = "CheckpointFile")]
pub struct CheckpointInfo {
    /// What was trained, with the hyperparameters it was trained with.
    pub request: TrainRequest,
    /// Episode time limit used in training and evaluation.
    pub max_episode_steps: usize,
}

/// `checkpoint.json` as it is written: the request by name, then one optional field per family
/// of hyperparameters, of which the algorithm's is set.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct CheckpointFile {
    pub(crate) request: RequestFile,
    #[serde(default)]
    tabular: Option<TabularConfig>,
    #[serde(default)]
    dqn: Option<DqnConfig>,
    #[serde(default)]
    td3: Option<Td3Config>,
    #[serde(default)]
    ppo: Option<PpoConfig>,
    #[serde(default)]
    sac: Option<SacConfig>,
    #[serde(default)]
    reinforce: Option<ReinforceConfig>,
    max_episode_steps: usize,
}

/// The request in `checkpoint.json`: the algorithm by name.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct RequestFile {
    pub(crate) env: String,
    pub(crate) algo: String,
    steps: usize,
    seed: u64,
    eval_episodes: usize,
}

impl From<CheckpointInfo> for CheckpointFile {
    fn from(info: CheckpointInfo) -> Self {
        let request = info.request;
        let mut file = CheckpointFile {
            request: RequestFile {
                env: request.env,
                algo: request.algorithm.name().to_string(),
                steps: request.steps,
                seed: request.seed,
                eval_episodes: request.eval_episodes,
            },
            tabular: None,
            dqn: None,
            td3: None,
            ppo: None,
            sac: None,
            reinforce: None,
            max_episode_steps: info.max_episode_steps,
        };
        match request.algorithm {
            Algorithm::QLearning(config) | Algorithm::Sarsa(config) => file.tabular = Some(config),
            Algorithm::Dqn(config) => file.dqn = Some(config),
            Algorithm::Ppo(config) => file.ppo = Some(config),
            Algorithm::Td3(config) | Algorithm::Ddpg(config) => file.td3 = Some(config),
            Algorithm::Sac(config) => file.sac = Some(config),
            Algorithm::Reinforce(config) => file.reinforce = Some(config),
        }
        file
    }
}

impl TryFrom<CheckpointFile> for CheckpointInfo {
    type Error = String;

    /// The algorithm named in the file with its hyperparameters, which the file must hold.
    fn try_from(file: CheckpointFile) -> Result<Self, String> {
        let missing = |family: &str| format!("no `{family}` hyperparameters");
        let name = file.request.algo.as_str();
        let algorithm = match name {
            "q-learning" => Algorithm::QLearning(file.tabular.ok_or_else(|| missing("tabular"))?),
            "sarsa" => Algorithm::Sarsa(file.tabular.ok_or_else(|| missing("tabular"))?),
            "dqn" | "double-dqn" => {
                let config = file.dqn.ok_or_else(|| missing("dqn"))?;
                if config.double != (name == "double-dqn") {
                    return Err(format!("`dqn.double` is {} for a {name} run", config.double));
                }
                Algorithm::Dqn(config)
            }
            "ppo" => Algorithm::Ppo(file.ppo.ok_or_else(|| missing("ppo"))?),
            "td3" => Algorithm::Td3(file.td3.ok_or_else(|| missing("td3"))?),
            "ddpg" => Algorithm::Ddpg(file.td3.ok_or_else(|| missing("td3"))?),
            "sac" => Algorithm::Sac(file.sac.ok_or_else(|| missing("sac"))?),
            "reinforce" => Algorithm::Reinforce(file.reinforce.ok_or_else(|| missing("reinforce"))?),
            _ => return Err(format!("algo `{name}` is not one of {}", RUN_ALGOS.join(", "))),
        };
        let r = file.request;
        Ok(Self {
            request: TrainRequest {
                env: r.env,
                algorithm,
                steps: r.steps,
                seed: r.seed,
                eval_episodes: r.eval_episodes,
            },
            max_episode_steps: file.max_episode_steps,
        })
    }
}

pub(crate) fn unknown(kind: &'static str, name: &str, known: &[&str]) -> LearnError {
    LearnError::Parameter { name: kind, message: format!("`{name}` is not one of {}", known.join(", ")) }
}

/// The tabular settings per task (the episode limits are the run's: 100 steps on the grid, 64 on
/// pick-and-sort).
fn tabular_defaults(env: &str, steps: usize, seed: u64) -> TabularConfig {
    match env {
        // Undiscounted, so the greedy policy minimizes total terrain cost exactly.
        "gridworld" => TabularConfig {
            total_steps: steps,
            alpha: Schedule::Constant(0.2),
            gamma: 1.0,
            epsilon: Schedule::Linear { start: 0.5, end: 0.01, fraction: 0.8 },
            seed,
        },
        // Deterministic transitions: alpha = 1 makes every update exact.
        _ => TabularConfig {
            total_steps: steps,
            alpha: Schedule::Constant(1.0),
            gamma: 1.0,
            epsilon: Schedule::Linear { start: 1.0, end: 0.05, fraction: 0.8 },
            seed,
        },
    }
}

/// The RL-Zoo's settings per env: Pendulum-v1 with Gaussian noise σ = 0.1 after 10 k random
/// steps; MountainCarContinuous-v0 as the zoo's td3.yml and ddpg.yml give it (Ornstein–Uhlenbeck
/// noise σ = 0.5, the exploration that finds the goal; learning rate 1e-3, batch 256, net
/// [400, 300], one gradient step per env step) with SB3's defaults for the rest (buffer 1 M,
/// learning starts 100, γ = 0.99, τ = 0.005; TD3's delay 2 and smoothing 0.2 clipped at 0.5).
fn continuous_config(env: &str, ddpg: bool, seed: u64) -> Td3Config {
    let base = match env {
        "MountainCarContinuous-v0" => Td3Config {
            learning_rate: 1e-3,
            batch_size: 256,
            hidden: vec![400, 300],
            gamma: 0.99,
            tau: 0.005,
            learning_starts: 100,
            buffer_size: 1_000_000,
            action_noise: ActionNoise::ornstein_uhlenbeck(0.5),
            ..Td3Config::default()
        },
        _ => Td3Config::default(),
    };
    let mut config = Td3Config { seed, ..base };
    if ddpg {
        // As Td3Config::ddpg: one critic, no delay, no target smoothing.
        config.twin_critics = false;
        config.policy_delay = 1;
        config.target_policy_noise = 0.0;
    }
    config
}

/// REINFORCE's defaults per environment: the crate's CartPole settings, and for the arm a wider
/// network, more episodes per step and a smaller rate (continuous actions are noisier).
///
/// The arm's torques (200 N m per unit action on about 1 kg m² with 1 N m s/rad damping) make
/// a unit action spin it at up to 200 rad/s, so useful actions are a few hundredths: the mean
/// starts near 0 (gain 0.01) and stays inside the bounds (tanh), the noise starts at σ = 0.22
/// (log −1.5; at −0.5 the draws spin the arm for whole episodes), and γ = 0.97 shortens the
/// noisy returns to the ~1 s the arm coasts. It needs millions of steps (3 M take 30–45 s).
fn reinforce_defaults(env: &str, seed: u64) -> ReinforceConfig {
    match env {
        TwoLinkReach::ID => ReinforceConfig {
            learning_rate: 1e-3,
            baseline_learning_rate: 3e-3,
            gamma: 0.97,
            episodes_per_update: 16,
            hidden: vec![64, 64],
            initial_log_std: -1.5,
            squash_mean: true,
            mean_init_gain: 0.01,
            seed,
            ..ReinforceConfig::default()
        },
        _ => ReinforceConfig { seed, ..ReinforceConfig::default() },
    }
}
