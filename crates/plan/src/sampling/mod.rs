//! Sampling-based motion planning in continuous configuration spaces.
//!
//! A [`Problem`] pairs a [`ConfigSpace`] with a validity checker and a motion-check resolution;
//! [`Rrt`], [`RrtConnect`], [`RrtStar`] and [`Prm`] (PRM and PRM*) answer it with a seed, so the same seed and an
//! iteration limit give the same path. [`shortcut`] shortens a path without making any segment
//! invalid. [`OmplGridEnv`] loads OMPL's own 2-D grid test worlds and [`OmplAppProblem`]
//! omplapp's planar SE(2) rigid-body problems (`.cfg` + COLLADA meshes); [`BenchmarkLog`] writes
//! runs in OMPL's benchmark log format for `ompl_benchmark_statistics.py` and Planner Arena.
//!
//! ```
//! use ferrobot_plan::sampling::{PlannerLimits, Problem, RealVectorSpace, RrtConnect, shortcut};
//! // A 10 m square with a wall at 4 ≤ x < 6 for y < 8.
//! let space = RealVectorSpace::new(vec![0.0, 0.0], vec![10.0, 10.0])?;
//! let problem = Problem::new(space, vec![1.0, 1.0], vec![9.0, 1.0], 0.01, |s: &Vec<f64>| {
//!     !(s[0] >= 4.0 && s[0] < 6.0 && s[1] < 8.0)
//! })?;
//! let solution = RrtConnect::default().solve(&problem, &PlannerLimits::iterations(10_000), 7)?;
//! let short = shortcut(&problem, &solution.path, 100, 7);
//! assert!(problem.path_valid(&short));
//! assert_eq!(short.first(), Some(&vec![1.0, 1.0]));
//! assert_eq!(short.last(), Some(&vec![9.0, 1.0]));
//! assert!(problem.path_length(&short) <= solution.length);
//! # Ok::<(), ferrobot_plan::PlanError>(())
//! ```

use crate::PlanError;

mod benchmark_log;
mod nn;
mod ompl_env;
mod omplapp;
mod prm;
mod problem;
mod rrt;
mod rrt_connect;
mod rrt_star;
mod simplify;
mod space;

pub use benchmark_log::{BenchmarkLog, LogPlanner, LogRun, RunStatus, ompl_timestamp_utc};
pub use ompl_env::{OMPL_GRID_RESOLUTION, OmplGridEnv};
pub use omplapp::{OmplAppProblem, Triangle2};
pub use prm::Prm;
pub use problem::{DEFAULT_RESOLUTION, PlannerLimits, Problem, Solution};
pub use rrt::Rrt;
pub use rrt_connect::RrtConnect;
pub use rrt_star::RrtStar;
pub use simplify::shortcut;
pub use space::{ConfigSpace, RealVectorSpace, SE2_HEADING_WEIGHT, Se2Space};
