/// Why a trajectory could not be generated from the given input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// A limit is zero, negative, or not finite.
    #[error("{field} must be finite and positive, got {value}")]
    InvalidLimit {
        /// Which limit (e.g. `max_velocity` in m/s or rad/s).
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// An input value is not finite or out of range.
    #[error("{field} {reason} (got {value})")]
    InvalidValue {
        /// Which input.
        field: &'static str,
        /// What is wrong with it.
        reason: &'static str,
        /// The value given.
        value: f64,
    },
    /// The boundary velocities can't be met over this distance without reversing.
    #[error(
        "can't go from {from_velocity} to {to_velocity} over {distance} with acceleration {max_acceleration} without overshooting"
    )]
    Infeasible {
        /// Signed distance to travel.
        distance: f64,
        /// Start velocity.
        from_velocity: f64,
        /// End velocity.
        to_velocity: f64,
        /// Acceleration limit.
        max_acceleration: f64,
    },
    /// Requested duration is shorter than the limits allow.
    #[error("duration {requested_s} s is shorter than the minimum {minimum_s} s")]
    DurationTooShort {
        /// Requested (s).
        requested_s: f64,
        /// Minimum feasible (s).
        minimum_s: f64,
    },
    /// Inputs of different lengths, too few points, or non-increasing times.
    #[error("{reason}")]
    BadShape {
        /// What is wrong.
        reason: String,
    },
}
