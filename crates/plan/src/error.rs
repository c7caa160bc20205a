use std::time::Duration;

/// Why a planner returned no path. "No path" and "limit reached" are distinct on purpose: the
/// first is a fact about the map, the second only about the budget.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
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
}
