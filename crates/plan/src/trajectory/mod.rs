//! Time-parameterized trajectories: trapezoidal and jerk-limited (S-curve) velocity profiles,
//! multi-joint synchronization, cubic and quintic splines, and time parameterization of a
//! piecewise-linear joint-space path under per-joint velocity and acceleration limits.
//!
//! Every profile returns the exact requested endpoint at `t >= duration` and never exceeds its
//! limits (up to floating-point rounding); the property tests in `tests/trajectory.rs` check both.
//!
//! ```
//! use ferrobot_plan::trajectory::{Limits, MotionProfile, ProfileShape};
//! // 1 m with 2 m/s and 1 m/s²: too short to reach 2 m/s, so the profile is a triangle.
//! let profile = MotionProfile::trapezoidal(0.0, 1.0, Limits::new(2.0, 1.0))?;
//! assert_eq!(profile.shape(), ProfileShape::Triangular);
//! assert!((profile.duration() - 2.0).abs() < 1e-12); // 2·√(d/a)
//! assert_eq!(profile.sample(profile.duration()).position, 1.0);
//! # Ok::<(), ferrobot_plan::PlanError>(())
//! ```

use crate::PlanError;

mod path;
mod profile;
mod spline;

pub use path::{JointState, JointTrajectory, time_parameterize_path};
pub use profile::{Limits, MotionProfile, ProfileShape, State1, SynchronizedProfile};
pub use spline::{CubicSpline, QuinticPolynomial};
