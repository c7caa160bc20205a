//! Grid, graph and sampling-based planning.
//!
//! Grid search follows MovingAI's rules (8-connected, diagonal √2, no corner cutting) and is
//! verified against the benchmark's known optima. Every planner reuses its buffers between
//! queries; start one planner per map and ask it many times.
//!
//! ```
//! use ferrobot_plan::grid::{AStar, Connectivity, GridPlanner, JumpPointSearch, SearchGrid, SearchLimits};
//! let map = ferrobot_core::GridMap::from_ascii("....\n.@@.\n....")?;
//! let grid = SearchGrid::new(&map, Connectivity::Eight);
//! let astar = AStar::new(&grid).plan((0, 0), (3, 2), &SearchLimits::NONE)?;
//! let jps = JumpPointSearch::new(&grid)?.plan((0, 0), (3, 2), &SearchLimits::NONE)?;
//! assert_eq!(astar.length, jps.length); // around the wall: diagonals may not cut its corners
//! assert_eq!(astar.length, 5.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod bench;
mod error;
pub mod graph;
pub mod grid;
pub mod sampling;
pub mod tracking;
pub mod trajectory;

pub use error::PlanError;
