use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

/// Everything that can go wrong in ferrobot-plan: grid and graph search, sampling-based
/// planning (problem files, spaces, planners) and trajectory generation.
///
/// "No path" and "limit reached" are distinct on purpose: the first is a fact about the map, the
/// second only about the budget. Input errors name what is wrong and where (file and line, field).
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    // Grid and graph search.
    /// The search space was exhausted: start and goal are not connected.
    #[error("no path from ({}, {}) to ({}, {}) after {expansions} expansions", start.0, start.1, goal.0, goal.1)]
    NoPath {
        /// Start cell (column, row) or node.
        start: (usize, usize),
        /// Goal cell (column, row) or node.
        goal: (usize, usize),
        /// Nodes expanded before giving up.
        expansions: usize,
    },
    /// The expansion budget or the deadline ran out before the search finished.
    #[error("search limit reached after {expansions} expansions and {:.3} ms", elapsed.as_secs_f64() * 1e3)]
    LimitReached {
        /// Nodes expanded.
        expansions: usize,
        /// Time spent.
        elapsed: Duration,
    },
    /// The start or goal is outside the map or not traversable.
    #[error("{which} ({x}, {y}) {reason}")]
    InvalidEndpoint {
        /// `start` or `goal`.
        which: &'static str,
        /// Column.
        x: usize,
        /// Row.
        y: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// The planner can't work on this input (e.g. JPS on a map with terrain costs).
    #[error("{planner}: {reason}")]
    Unsupported {
        /// The planner's name.
        planner: &'static str,
        /// Why, and what to use instead.
        reason: String,
    },
    /// A graph query named a node the graph does not have.
    #[error("node {node} is not in the graph ({nodes} nodes)")]
    UnknownNode {
        /// The index asked for.
        node: usize,
        /// Number of nodes in the graph.
        nodes: usize,
    },

    // Sampling-based planning.
    /// A problem file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error (shared, so the error stays `Clone`).
        source: Arc<std::io::Error>,
    },
    /// A problem file is malformed.
    #[error("{}:{line}: {reason}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number (0 when the whole file is at fault).
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A parameter of a space, problem or planner is out of range.
    #[error("{field}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The start or goal state is outside the space or fails the validity checker.
    #[error("{which} state {state} is invalid: {reason}")]
    InvalidState {
        /// `start` or `goal`.
        which: &'static str,
        /// The state, formatted.
        state: String,
        /// Why.
        reason: &'static str,
    },
    /// The planner used its iteration or time budget without finding a path.
    #[error("{planner}: no solution after {iterations} iterations and {:.3} s", elapsed.as_secs_f64())]
    NotSolved {
        /// The planner's name.
        planner: &'static str,
        /// Iterations run.
        iterations: usize,
        /// Time spent.
        elapsed: Duration,
    },

    // Trajectories.
    /// A limit is zero, negative, or not finite.
    #[error("{field} must be finite and positive, got {value}")]
    InvalidLimit {
        /// Which limit (e.g. `max_velocity` in m/s or rad/s).
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// An input value is not finite or out of range.
    #[error("{field} {reason} (got {value})")]
    InvalidValue {
        /// Which input.
        field: &'static str,
        /// What is wrong with it.
        reason: &'static str,
        /// The value given.
        value: f64,
    },
    /// The boundary velocities can't be met over this distance without reversing.
    #[error(
        "can't go from {from_velocity} to {to_velocity} over {distance} with acceleration {max_acceleration} without overshooting"
    )]
    Infeasible {
        /// Signed distance to travel.
        distance: f64,
        /// Start velocity.
        from_velocity: f64,
        /// End velocity.
        to_velocity: f64,
        /// Acceleration limit.
        max_acceleration: f64,
    },
    /// Requested duration is shorter than the limits allow.
    #[error("duration {requested_s} s is shorter than the minimum {minimum_s} s")]
    DurationTooShort {
        /// Requested (s).
        requested_s: f64,
        /// Minimum feasible (s).
        minimum_s: f64,
    },
    /// Inputs of different lengths, too few points, or non-increasing times.
    #[error("{reason}")]
    BadShape {
        /// What is wrong.
        reason: String,
    },

    // Baselines of the benchmarks (`bench::ompl`).
    /// A baseline cannot be built on this machine (a tool or library is missing, or it does
    /// not compile); the reason says what to install.
    #[error("{reason}")]
    BaselineUnavailable {
        /// What is missing and how to get it.
        reason: String,
    },
    /// A built baseline ran but failed or printed something unreadable.
    #[error("{message}")]
    BaselineFailed {
        /// What went wrong.
        message: String,
    },
}
