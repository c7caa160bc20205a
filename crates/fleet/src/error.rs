//! The crate's one error type.

/// What went wrong in a fleet.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FleetError {
    /// The ROS 2 wire failed (session, node, publish).
    #[error(transparent)]
    Ros(#[from] ferrobot_ros::RosError),
    /// The world could not be built (its file, or robots that do not fit).
    #[error(transparent)]
    Sim(#[from] ferrobot_sim::SimError),
    /// A parameter is out of its range.
    #[error("{name}: {message}")]
    Parameter {
        /// Which parameter.
        name: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// A task given to the fleet is not one it can run.
    #[error("task {index} ({text:?}): {message}")]
    Task {
        /// Its place in the list given (0-based).
        index: usize,
        /// What was given.
        text: String,
        /// Why it is refused.
        message: String,
    },
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, FleetError>;
