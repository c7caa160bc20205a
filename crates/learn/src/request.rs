//! What a training run is asked to do, and the `checkpoint.json` that records it.

use crate::dqn::DqnConfig;
use crate::error::LearnError;
use crate::ppo::PpoConfig;
use crate::reinforce::ReinforceConfig;
use crate::sac::SacConfig;
use crate::tabular::TabularConfig;
use crate::td3::Td3Config;

/// Environments [`train_run`] knows, by the names the CLI accepts.
pub const RUN_ENVS: &[&str] =
    &["gridworld", "pick-and-sort", "CartPole-v1", "Pendulum-v1", "MountainCarContinuous-v0", "two-link-reach"];

/// Algorithms [`train_run`] knows.
pub const RUN_ALGOS: &[&str] = &["q-learning", "sarsa", "dqn", "double-dqn", "ppo", "td3", "ddpg", "sac", "reinforce"];

/// What to train.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrainRequest {
    /// Environment name (one of [`RUN_ENVS`]).
    pub env: String,
    /// Algorithm name (one of [`RUN_ALGOS`]).
    pub algo: String,
    /// Environment steps of training.
    pub steps: usize,
    /// Seed of everything random in the run.
    pub seed: u64,
    /// Episodes of the deterministic evaluation after training (at least 1).
    pub eval_episodes: usize,
}

/// The hyperparameter file written next to the checkpoint (`checkpoint.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CheckpointInfo {
    /// What was trained.
    pub request: TrainRequest,
    /// Tabular hyperparameters, for tabular algorithms.
    #[serde(default)]
    pub tabular: Option<TabularConfig>,
    /// DQN hyperparameters, for `dqn` and `double-dqn`.
    #[serde(default)]
    pub dqn: Option<DqnConfig>,
    /// TD3 hyperparameters, for `td3` and `ddpg`.
    #[serde(default)]
    pub td3: Option<Td3Config>,
    /// PPO hyperparameters, for `ppo`.
    #[serde(default)]
    pub ppo: Option<PpoConfig>,
    /// SAC hyperparameters, for `sac`.
    #[serde(default)]
    pub sac: Option<SacConfig>,
    /// REINFORCE hyperparameters, for `reinforce`.
    #[serde(default)]
    pub reinforce: Option<ReinforceConfig>,
    /// Episode time limit used in training and evaluation.
    pub max_episode_steps: usize,
}

impl CheckpointInfo {
    /// The info of `request` with no algorithm's hyperparameters set yet (each run fills in its own).
    pub(crate) fn for_request(request: TrainRequest, max_episode_steps: usize) -> Self {
        Self { request, tabular: None, dqn: None, td3: None, ppo: None, sac: None, reinforce: None, max_episode_steps }
    }
}

pub(crate) fn unknown(kind: &'static str, name: &str, known: &[&str]) -> LearnError {
    LearnError::Parameter { name: kind, message: format!("`{name}` is not one of {}", known.join(", ")) }
}
