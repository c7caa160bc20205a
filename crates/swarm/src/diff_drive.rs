//! Turning an ORCA velocity into commands a differential-drive robot can follow.

use ferrobot_core::{Twist2, normalize_angle};

/// Limits of a differential-drive base.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiffDriveLimits {
    /// Largest forward speed (m/s).
    pub max_linear_mps: f64,
    /// Largest turn rate (rad/s).
    pub max_angular_radps: f64,
    /// Distance between the wheels (m).
    pub wheel_base_m: f64,
    /// Heading correction gain (1/s): the turn rate asked per radian of heading error.
    pub heading_gain: f64,
}

impl Default for DiffDriveLimits {
    /// A TurtleBot3 Burger: 0.22 m/s, 2.84 rad/s, 0.16 m wheel base.
    fn default() -> Self {
        Self { max_linear_mps: 0.22, max_angular_radps: 2.84, wheel_base_m: 0.16, heading_gain: 4.0 }
    }
}

/// The twist that best follows the planar velocity `(vx, vy)` (m/s, world frame) from heading
/// `theta` (rad): turn toward the velocity at `heading_gain` × error, and drive forward by the
/// velocity's projection on the heading (never backwards, so a robot facing away turns in place
/// first). Both parts are clipped to the limits. A pure function: no state, no randomness.
///
/// ```
/// use ferrobot_swarm::{DiffDriveLimits, diff_drive_command};
/// let limits = DiffDriveLimits::default();
/// let ahead = diff_drive_command(0.1, 0.0, 0.0, &limits);
/// assert!((ahead.linear - 0.1).abs() < 1e-12 && ahead.angular == 0.0);
/// let behind = diff_drive_command(-0.1, 0.0, 0.0, &limits);
/// assert_eq!(behind.linear, 0.0); // turns in place first
/// assert!(behind.angular.abs() > 0.0);
/// ```
pub fn diff_drive_command(vx: f64, vy: f64, theta: f64, limits: &DiffDriveLimits) -> Twist2 {
    let speed = (vx * vx + vy * vy).sqrt();
    if speed < 1e-9 {
        return Twist2::new(0.0, 0.0);
    }
    let error = normalize_angle(vy.atan2(vx) - theta);
    let linear = (speed * error.cos()).clamp(0.0, limits.max_linear_mps);
    let angular = (limits.heading_gain * error).clamp(-limits.max_angular_radps, limits.max_angular_radps);
    Twist2::new(linear, angular)
}

/// Left and right wheel rim speeds (m/s) for a twist on a base with the given wheel base.
pub fn wheel_speeds(twist: &Twist2, wheel_base_m: f64) -> (f64, f64) {
    let half = 0.5 * wheel_base_m * twist.angular;
    (twist.linear - half, twist.linear + half)
}
