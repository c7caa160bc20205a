//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong in `ferrobot-swarm`. Every variant says where.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SwarmError {
    /// A map, scenario or image could not be read (the core loader's reason, with its location).
    #[error(transparent)]
    Core(#[from] ferrobot_core::CoreError),
    /// A file could not be opened or read.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason (shown in the message, not chained, so it prints once).
        error: std::io::Error,
    },
    /// A line of a text input did not hold what the format requires.
    #[error("{path}:{line}: expected {expected}, found `{found}`")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What the format requires here.
        expected: String,
        /// What was there instead.
        found: String,
    },
    /// A parameter is out of its allowed range.
    #[error("invalid {name}: {message}")]
    Parameter {
        /// The parameter's name (as the CLI or struct field spells it).
        name: &'static str,
        /// What is wrong, in a sentence.
        message: String,
    },
    /// A MAPF instance is malformed (agents on walls, shared starts or goals, too few agents in the file).
    #[error("{source_name}: {message}")]
    Instance {
        /// Where the instance came from (scenario file or `<instance>`).
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// A policy file could be read but does not hold a usable formation policy.
    #[error("{path}: {message}")]
    Checkpoint {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// Training a policy failed (ferrobot-learn's reason).
    #[error("training failed: {message}")]
    Learning {
        /// The learner's reason.
        message: String,
    },
    /// A picture could not be encoded.
    #[error("cannot encode the {format}: {message}")]
    Render {
        /// `PNG` or `GIF`.
        format: &'static str,
        /// The encoder's reason.
        message: String,
    },
}

/// Shorthand for results in this crate.
pub type Result<T> = std::result::Result<T, SwarmError>;
