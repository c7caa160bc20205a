use std::path::PathBuf;

/// Everything that can go wrong in the arm world.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Sim3dError {
    /// A file could not be read.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        reason: std::io::Error,
    },
    /// A world-file field is missing, mistyped or out of range.
    #[error("{path}:{line}:{column}: {field}: {message}")]
    World {
        /// The world file (or `<string>`).
        path: PathBuf,
        /// 1-based line (0 when the problem is not tied to a line).
        line: usize,
        /// 1-based column (0 when unknown).
        column: usize,
        /// Dotted path of the field, e.g. `objects[2].size_m`.
        field: String,
        /// What is wrong, in a sentence.
        message: String,
    },
    /// The arm's kinematics or planner refused.
    #[error("arm: {0}")]
    Kin(#[from] ferrobot_kin::KinError),
    /// A call named an object the world does not have.
    #[error("no object `{name}` in this world{hint}")]
    UnknownObject {
        /// What was asked for.
        name: String,
        /// ", did you mean `…`?" or empty.
        hint: String,
    },
    /// A command was refused before it moved anything (out of reach, a limit, a bad value).
    #[error("{what}: {reason}")]
    Refused {
        /// The command.
        what: String,
        /// Why, in a sentence.
        reason: String,
    },
    /// A skill ran and did not reach its goal.
    #[error("{skill} failed: {reason}")]
    SkillFailed {
        /// The skill (`pick`, `place`, `guarded move`, …).
        skill: String,
        /// What went wrong, with the measured values.
        reason: String,
    },
    /// The safety monitor stopped the arm.
    #[error("safety stop: {0}")]
    SafetyStop(String),
}

/// The crate's result type.
pub type Result<T, E = Sim3dError> = std::result::Result<T, E>;
