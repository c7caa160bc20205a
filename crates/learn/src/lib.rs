//! Reinforcement learning for ferrobot: the agents, and training runs that checkpoint, resume
//! and draw their learning curves. The environments are `ferrobot-env`'s and the networks
//! `ferrobot-nn`'s; this crate re-exports what its users need of both.
//!
//! * Tabular: [`q_learning`], [`sarsa`] with ε [`Schedule`]s, [`value_iteration`] on a
//!   [`FiniteMdp`] such as the terrain [`GridWorld`] and the [`PickAndSort`] robot.
//! * Deep: [`train_dqn`] (double DQN optional), [`train_td3`] (DDPG as a special case),
//!   [`train_sac`], [`train_ppo`] and [`train_reinforce`] (learned baseline optional) on a small
//!   [`Mlp`] with hand-written backpropagation and [`Adam`], each with a selectable
//!   [`LrSchedule`].
//! * Runs: [`train_run`] / [`evaluate_run`] drive a whole run — a [`TrainRequest`] names the
//!   environment and carries the [`Algorithm`] with its typed hyperparameters — with a progress
//!   bar, a safetensors checkpoint, a CSV and a PNG [`LearningCurve`]; [`train_run_with`] adds
//!   [`TrainOptions`]: periodic checkpoints and bit-exact resuming for DQN, PPO, TD3/DDPG, SAC
//!   and REINFORCE (networks, targets, optimizers, replay, noise, generators and the env's own
//!   state in `train_state.safetensors` / `train_state.json`).
//!
//! ```
//! use ferrobot_learn::{GridWorld, Schedule, TabularConfig, evaluate_greedy, q_learning, value_iteration};
//!
//! // Q-learning finds the cheapest path over the terrain grid: the one value iteration computes.
//! let world = GridWorld::exercise();
//! let mut env = world.clone().with_time_limit(100);
//! let config = TabularConfig { total_steps: 60_000, alpha: Schedule::Constant(0.2), gamma: 1.0, ..Default::default() };
//! let outcome = q_learning(&mut env, &config)?;
//! let optimum = value_iteration(&world, 1.0, 1e-12, 10_000).values[world.index(world.start())];
//! assert_eq!(evaluate_greedy(&mut env, &outcome.q, 1, 0), vec![optimum]);
//! # Ok::<(), ferrobot_learn::LearnError>(())
//! ```

#![deny(missing_docs)]

mod checkpoint;
mod curve;
mod dqn;
mod error;
mod ppo;
mod progress;
mod reinforce;
mod request;
mod run;
mod sac;
mod tabular;
mod td3;
mod train_state;

pub use curve::LearningCurve;
pub use dqn::{DqnAgent, DqnConfig, ReplayBuffer, evaluate_dqn, time_dqn_update, train_dqn};
pub use error::LearnError;
pub use ferrobot_env::{
    Acrobot, CartPole, EnvError, EnvState, EpisodeStatistics, FiniteMdp, FrameStack, GRID_MOVES, GoldenReport,
    GridWorld, MAX_OBJECTS, MountainCarContinuous, NormalizeObservation, NormalizeReward, NumpyRng, Pendulum,
    PickAndSort, QTable, RunningMeanStd, ShortestPaths, SortBin, SortObject, Terrain, TimeLimit, Transition,
    TwoLinkReach, VecEnv, VecStep, check_golden, check_golden_file, evaluate_policy,
};
pub use ferrobot_env::{Env, Info, Space, Step};
pub use ferrobot_nn::{
    Adam, Cnn, CnnConfig, ConvLayer, LrSchedule, Mlp, NnError, SafetensorsContent, Tensor, TensorData, bce_with_logits,
    from_safetensors, time_mlp_step, to_safetensors,
};
pub use ppo::{PpoAgent, PpoConfig, evaluate_ppo, train_ppo};
pub use progress::{NoProgress, Progress};
pub use reinforce::{
    PolicyAction, PolicyHead, ReinforceAgent, ReinforceConfig, ReinforceTrainer, evaluate_reinforce, train_reinforce,
};
pub use request::{Algorithm, CheckpointInfo, RUN_ALGOS, RUN_ENVS, TrainRequest};
pub use run::{RunSummary, evaluate_run, train_run, train_run_with};
pub use sac::{SacAgent, SacConfig, evaluate_sac, train_sac};
pub use tabular::{
    Schedule, TabularAlgorithm, TabularConfig, TabularOutcome, ValueIterationOutcome, evaluate_greedy, q_learning,
    sarsa, train_tabular, value_iteration,
};
pub use td3::{ActionNoise, Td3Agent, Td3Config, evaluate_td3, time_td3_update, train_td3};
pub use train_state::TrainOptions;
