//! The crate's one error type.

/// Everything that can go wrong in `ferrobot-task`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TaskError {
    /// The command was not understood, is ambiguous or impossible; the clarification says why.
    #[error("{0}")]
    Clarify(crate::spec::Clarification),
    /// The robot refused something or failed.
    #[error("robot: {0}")]
    Robot(#[from] ferrobot_core::CoreError),
    /// A behavior tree could not be built or ticked.
    #[error("behavior tree: {0}")]
    Bt(#[from] ferrobot_bt::BtError),
    /// A file could not be read or written.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The operating system's reason.
        reason: String,
    },
    /// A file's content is wrong at a line.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: std::path::PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The language-model planner failed or answered something that is not a valid TaskSpec.
    #[error("llm planner: {0}")]
    Llm(String),
    /// A fault spec (`--fault`) is not one the executor knows.
    #[error("fault `{spec}`: {message}")]
    BadFault {
        /// The spec as given.
        spec: String,
        /// What is wrong.
        message: String,
    },
    /// A benchmark world could not be built.
    #[error("bench world {seed}: {message}")]
    BenchWorld {
        /// The world's seed.
        seed: u64,
        /// Why not.
        message: String,
    },
    /// A written `TaskSpec` (from a language model or a request) does not fit the world.
    #[error("step {step}: {message}")]
    InvalidSpec {
        /// 1-based step number (0: the spec as a whole).
        step: usize,
        /// What is wrong.
        message: String,
    },
    // (error variants: helpers add theirs above this line)
}

/// `Result` with [`TaskError`].
pub type Result<T> = std::result::Result<T, TaskError>;
