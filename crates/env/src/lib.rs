//! Reinforcement-learning environments for ferrobot, with Gymnasium's contract.
//!
//! * [`Env`] is the contract every environment implements (the simulator's and the swarm's too):
//!   `reset(seed)`, `step(action)` with separate `terminated` / `truncated`, and [`Space`]s;
//!   [`evaluate_policy`] runs a policy on one.
//! * [`CartPole`], [`Pendulum`], [`MountainCarContinuous`] and [`Acrobot`] reproduce Gymnasium
//!   1.4 bit for bit, seeded resets included ([`NumpyRng`] is NumPy's PCG64 stream);
//!   [`check_golden_file`] replays golden trajectories.
//! * [`VecEnv`] (auto-reset; stepped one env after the other, or in parallel with the
//!   `parallel` feature), [`TimeLimit`],
//!   [`NormalizeObservation`], [`NormalizeReward`], [`FrameStack`], [`EpisodeStatistics`].
//! * [`EnvState`]: an environment's whole state as words, so a checkpointed training run
//!   continues mid-episode bit for bit.
//! * Finite MDPs ([`FiniteMdp`], [`QTable`]): the terrain [`GridWorld`] and the [`PickAndSort`]
//!   robot; [`TwoLinkReach`], a two-link planar arm reaching a random target with Gymnasium
//!   Reacher's observation, action and reward on rigid-body dynamics written here.
//!
//! The agents that learn on these environments are in `ferrobot-learn`.
//!
//! ```
//! use ferrobot_env::{Env, Space, Step, TimeLimit};
//!
//! /// A corridor: walk right (action 1) to reach cell 3.
//! struct Corridor { cell: usize }
//! impl Env for Corridor {
//!     type Observation = usize;
//!     type Action = usize;
//!     fn reset(&mut self, _seed: Option<u64>) -> (usize, ferrobot_env::Info) {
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
mod env;
mod error;
mod golden;
mod gridworld;
mod mdp;
mod numpy_random;
mod pick_and_sort;
mod reach;
mod state;
mod vector;
mod wrappers;

pub use classic::{Acrobot, CartPole, MountainCarContinuous, Pendulum};
pub use env::{Env, Info, Space, Step, evaluate_policy};
pub use error::EnvError;
pub use golden::{GoldenReport, check_golden, check_golden_file};
pub use gridworld::{GRID_MOVES, GridWorld, Terrain};
pub use mdp::{FiniteMdp, QTable, Transition};
pub use numpy_random::NumpyRng;
pub use pick_and_sort::{MAX_OBJECTS, PickAndSort, ShortestPaths, SortBin, SortObject};
pub use reach::TwoLinkReach;
pub use state::EnvState;
pub use vector::{VecEnv, VecStep};
pub use wrappers::{EpisodeStatistics, FrameStack, NormalizeObservation, NormalizeReward, RunningMeanStd, TimeLimit};
