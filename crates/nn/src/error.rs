//! The crate's one error type.

use std::path::PathBuf;

/// Why a network could not be built, run, saved or loaded. Every variant says where.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NnError {
    /// A file could not be read or written. (The cause is the error's source, so chains such as
    /// anyhow's `{:#}` print it once.)
    #[error("cannot access {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A saved network (safetensors bytes, their header or metadata) is malformed.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file (or `<input>` for in-memory bytes).
        path: PathBuf,
        /// 1-based line number (1 for binary files).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A parameter (a layer size, an input's length) is out of its valid range.
    #[error("invalid parameter `{name}`: {message}")]
    Parameter {
        /// The parameter's name.
        name: &'static str,
        /// What is wrong with it.
        message: String,
    },
}
