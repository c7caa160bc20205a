//! Reinforcement learning for ferrobot: environments with Gymnasium's contract (bit-exact
//! classic-control envs), vector envs and wrappers, tabular agents, and the seeds' robot-learning
//! tasks.
//!
//! * [`Env`] is the contract every environment implements (the simulator's and the swarm's too):
//!   `reset(seed)`, `step(action)` with separate `terminated` / `truncated`, and [`Space`]s.
//! * [`CartPole`], [`Pendulum`], [`MountainCarContinuous`] and [`Acrobot`] reproduce Gymnasium
//!   1.4 bit for bit, seeded resets included ([`NumpyRng`] is NumPy's PCG64 stream);
//!   [`check_golden_file`] replays golden trajectories.
//! * [`VecEnv`] (auto-reset), [`TimeLimit`], [`NormalizeObservation`], [`NormalizeReward`],
//!   [`FrameStack`], [`EpisodeStatistics`].
//! * Tabular: [`q_learning`], [`sarsa`] with ε [`Schedule`]s, [`value_iteration`] on a
//!   [`FiniteMdp`]; the terrain [`GridWorld`] and the [`PickAndSort`] robot.
//! * Deep: [`train_dqn`] (double DQN optional), [`train_td3`] (DDPG as a special case),
//!   [`train_sac`], [`train_ppo`] and [`train_reinforce`] (learned baseline optional) on a small
//!   [`Mlp`] with hand-written backpropagation and [`Adam`], each with a selectable
//!   [`LrSchedule`]; [`train_run`] / [`evaluate_run`] drive a whole run with a progress bar, a
//!   safetensors checkpoint, a CSV and a PNG [`LearningCurve`]; [`train_run_with`] adds
//!   [`TrainOptions`]: periodic checkpoints and bit-exact resuming for DQN, PPO, TD3/DDPG, SAC
//!   and REINFORCE (networks, targets, optimizers, replay, noise, generators and the env's own
//!   state in `train_state.safetensors` / `train_state.json`).
//! * [`TwoLinkReach`]: a two-link planar arm reaching a random target, Gymnasium Reacher's
//!   observation, action and reward on rigid-body dynamics written here.
//!
//! ```
//! use ferrobot_learn::{Env, Space, Step, TimeLimit};
//!
//! /// A corridor: walk right (action 1) to reach cell 3.
//! struct Corridor { cell: usize }
//! impl Env for Corridor {
//!     type Observation = usize;
//!     type Action = usize;
//!     fn reset(&mut self, _seed: Option<u64>) -> (usize, ferrobot_learn::Info) {
//!         self.cell = 0;
//!         (0, Default::default())
//!     }
//!     fn step(&mut self, action: &usize) -> Step<usize> {
//!         self.cell = if *action == 1 { self.cell + 1 } else { self.cell.saturating_sub(1) };
//!         Step { obs: self.cell, reward: -1.0, terminated: self.cell == 3, truncated: false,
//!                info: Default::default() }
//!     }
//!     fn observation_space(&self) -> Space { Space::discrete(4) }
//!     fn action_space(&self) -> Space { Space::discrete(2) }
//! }
//!
//! let mut env = TimeLimit::new(Corridor { cell: 0 }, 2);
//! env.reset(Some(0));
//! env.step(&1);
//! let last = env.step(&1);
//! assert!(last.truncated && !last.terminated); // the limit truncates; the MDP did not end
//! ```

#![deny(missing_docs)]

mod classic;
mod curve;
mod dqn;
mod env;
mod error;
mod golden;
mod gridworld;
mod numpy_random;
mod pick_and_sort;
mod ppo;
mod reach;
mod reinforce;
mod resume;
mod run;
mod sac;
mod tabular;
mod td3;
mod train_state;
mod vector;
mod wrappers;

pub use classic::{Acrobot, CartPole, MountainCarContinuous, Pendulum};
pub use curve::LearningCurve;
pub use dqn::{DqnAgent, DqnConfig, ReplayBuffer, evaluate_dqn, time_dqn_update, train_dqn};
pub use env::{Env, Info, Space, Step, evaluate_policy};
pub use error::LearnError;
pub use ferrobot_nn::{
    Adam, Cnn, CnnConfig, ConvLayer, LrSchedule, Mlp, NnError, SafetensorsContent, Tensor, TensorData, bce_with_logits,
    from_safetensors, time_mlp_step, to_safetensors,
};
pub use golden::{GoldenReport, check_golden, check_golden_file};
pub use gridworld::{GRID_MOVES, GridWorld, Terrain};
pub use numpy_random::NumpyRng;
pub use pick_and_sort::{MAX_OBJECTS, PickAndSort, ShortestPaths, SortBin, SortObject};
pub use ppo::{PpoAgent, PpoConfig, evaluate_ppo, train_ppo};
pub use reach::TwoLinkReach;
pub use reinforce::{
    PolicyAction, PolicyHead, ReinforceAgent, ReinforceConfig, ReinforceTrainer, evaluate_reinforce, train_reinforce,
};
pub use resume::TrainOptions;
pub use run::{CheckpointInfo, RUN_ALGOS, RUN_ENVS, RunSummary, TrainRequest, evaluate_run, train_run, train_run_with};
pub use sac::{SacAgent, SacConfig, evaluate_sac, train_sac};
pub use tabular::{
    FiniteMdp, QTable, Schedule, TabularAlgorithm, TabularConfig, TabularOutcome, Transition, ValueIterationOutcome,
    evaluate_greedy, q_learning, sarsa, train_tabular, value_iteration,
};
pub use td3::{ActionNoise, Td3Agent, Td3Config, evaluate_td3, time_td3_update, train_td3};
pub use vector::{VecEnv, VecStep};
pub use wrappers::{EpisodeStatistics, FrameStack, NormalizeObservation, NormalizeReward, RunningMeanStd, TimeLimit};
