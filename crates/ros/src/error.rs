//! The crate's one error type.

/// What went wrong on the ROS 2 wire.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RosError {
    /// A payload is not a valid CDR encoding of the message it claims to be.
    #[error("malformed message: {reason}")]
    Malformed {
        /// What is wrong with it.
        reason: String,
    },
    /// A name (node, namespace, topic) is not a valid ROS 2 name.
    #[error("invalid ROS 2 name `{name}`: {reason}")]
    InvalidName {
        /// The name as given.
        name: String,
        /// Why it is invalid.
        reason: String,
    },
    /// The Zenoh session failed (open, declare, put).
    #[error("zenoh: {message}")]
    Zenoh {
        /// Zenoh's own message.
        message: String,
    },
    /// A Zenoh configuration file could not be read.
    #[error("zenoh config {path}: {message}")]
    Config {
        /// The file.
        path: String,
        /// What is wrong with it (Zenoh's parser names the line).
        message: String,
    },
    /// The robot behind a bridge failed.
    #[error(transparent)]
    Robot(#[from] ferrobot_core::CoreError),
    /// Nothing arrived in time.
    #[error("timed out after {seconds} s waiting for {what}")]
    Timeout {
        /// What was awaited.
        what: String,
        /// How long (s).
        seconds: f64,
    },
}

impl RosError {
    /// Wraps a Zenoh error.
    #[cfg(feature = "zenoh")]
    pub(crate) fn zenoh(error: impl std::fmt::Display) -> RosError {
        RosError::Zenoh { message: error.to_string() }
    }
}

/// `Result` with [`RosError`].
pub type Result<T, E = RosError> = std::result::Result<T, E>;
