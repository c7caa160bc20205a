use std::path::PathBuf;
use std::time::Duration;

/// Why a sampling-based query could not be set up or answered.
///
/// Kept apart from [`crate::PlanError`] because its variants name continuous states and problem
/// files rather than grid cells.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SamplingError {
    /// A problem file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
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
    InvalidEndpoint {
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
}
