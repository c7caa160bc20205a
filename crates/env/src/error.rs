//! The crate's one error type.

use std::path::PathBuf;

/// Why an environment could not be built or a golden file replayed. Every variant says where.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvError {
    /// A file could not be read. (The cause is the error's source, so chains such as anyhow's
    /// `{:#}` print it once.)
    #[error("cannot access {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A line of a text input (golden trajectories, grid, instance) is malformed.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file (or `<input>` for in-memory text).
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A parameter is out of its valid range.
    #[error("invalid parameter `{name}`: {message}")]
    Parameter {
        /// The parameter's name.
        name: &'static str,
        /// What is wrong with it.
        message: String,
    },
}
