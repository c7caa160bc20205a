use std::path::PathBuf;

/// Everything that can go wrong in `ferrobot-sim`. Scenario errors name the file, line and field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A file could not be read or written.
    // The reason is part of the message and deliberately not a `#[source]`: error chains
    // printed with `{:#}` would otherwise say it twice ("not valid UTF-8: not valid UTF-8").
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        reason: std::io::Error,
    },
    /// A scenario field is missing, mistyped or out of range.
    #[error("{path}:{line}:{column}: {field}: {message}")]
    Scenario {
        /// The scenario file (or `<string>`).
        path: PathBuf,
        /// 1-based line (0 when the problem is not tied to a line).
        line: usize,
        /// 1-based column (0 when unknown).
        column: usize,
        /// Dotted path of the field, e.g. `robots[0].lidar.beams`.
        field: String,
        /// What is wrong, in a sentence.
        message: String,
    },
    /// The static map named by a scenario could not be loaded.
    #[error("{path}:{line}: map: {source}")]
    Map {
        /// The scenario file.
        path: PathBuf,
        /// Line of the `map` field.
        line: usize,
        /// The map loader's reason.
        source: ferrobot_core::CoreError,
    },
    /// A call referred to a robot, object or node that does not exist.
    #[error("no {kind} `{name}` in this world")]
    NotFound {
        /// What was looked for (`robot`, `object`, `node`).
        kind: &'static str,
        /// Its name or index.
        name: String,
    },
    /// A grasp or place was refused because the geometry does not allow it.
    #[error("grasp: {0}")]
    Grasp(#[from] crate::arm::GraspFailure),
    /// A picture could not be drawn or encoded.
    #[error("render: {message}")]
    Render {
        /// The reason.
        message: String,
    },
}

/// `Result` with [`SimError`].
pub type Result<T> = std::result::Result<T, SimError>;
