use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Wraps an angle into `(-π, π]` (radians).
///
/// ```
/// use ferrobot_core::normalize_angle;
/// assert!((normalize_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
/// ```
pub fn normalize_angle(angle_rad: f64) -> f64 {
    if angle_rad > -PI && angle_rad <= PI {
        return angle_rad;
    }
    let wrapped = (angle_rad + PI).rem_euclid(2.0 * PI) - PI;
    // rem_euclid maps +π to -π; REP-103 code conventionally keeps +π.
    if wrapped <= -PI { wrapped + 2.0 * PI } else { wrapped }
}

/// Smallest signed difference `to - from` between two angles, in `(-π, π]` (radians).
pub fn angle_difference(from_rad: f64, to_rad: f64) -> f64 {
    normalize_angle(to_rad - from_rad)
}

/// A pose in the plane: position in metres, heading in radians (REP-103: x forward, y left,
/// yaw counter-clockwise from +x).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose2 {
    /// x position (m).
    pub x: f64,
    /// y position (m).
    pub y: f64,
    /// Heading (rad), counter-clockwise from +x.
    pub theta: f64,
}

impl Pose2 {
    /// A pose from position (m) and heading (rad); the heading is normalized.
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta: normalize_angle(theta) }
    }

    /// Euclidean distance between positions (m).
    pub fn distance(&self, other: &Pose2) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }

    /// Composes `self ⊕ other`: `other` expressed in `self`'s frame, returned in the parent frame.
    pub fn compose(&self, other: &Pose2) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(self.x + c * other.x - s * other.y, self.y + s * other.x + c * other.y, self.theta + other.theta)
    }

    /// The inverse transform, so that `p.compose(&p.inverse())` is the identity.
    pub fn inverse(&self) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(-c * self.x - s * self.y, s * self.x - c * self.y, -self.theta)
    }

    /// A point given in this pose's frame, expressed in the parent frame (m).
    pub fn transform_point(&self, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = self.theta.sin_cos();
        (self.x + c * x - s * y, self.y + s * x + c * y)
    }

    /// Integrates a body-frame twist for `dt_s` seconds with the exact arc (unicycle) model.
    pub fn integrate(&self, twist: &Twist2, dt_s: f64) -> Pose2 {
        let dtheta = twist.angular * dt_s;
        let distance = twist.linear * dt_s;
        if dtheta.abs() < 1e-12 {
            let (s, c) = self.theta.sin_cos();
            return Pose2::new(self.x + distance * c, self.y + distance * s, self.theta);
        }
        // Exact integration along the circular arc of radius v/ω.
        let radius = twist.linear / twist.angular;
        let theta_end = self.theta + dtheta;
        Pose2::new(
            self.x + radius * (theta_end.sin() - self.theta.sin()),
            self.y - radius * (theta_end.cos() - self.theta.cos()),
            theta_end,
        )
    }
}

/// A planar body-frame velocity: forward speed (m/s) and yaw rate (rad/s).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist2 {
    /// Forward speed along the body x axis (m/s).
    pub linear: f64,
    /// Yaw rate, counter-clockwise positive (rad/s).
    pub angular: f64,
}

impl Twist2 {
    /// A twist from forward speed (m/s) and yaw rate (rad/s).
    pub fn new(linear: f64, angular: f64) -> Self {
        Self { linear, angular }
    }

    /// The zero twist: stand still.
    pub const ZERO: Twist2 = Twist2 { linear: 0.0, angular: 0.0 };
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn normalized_angles_stay_in_range_and_keep_direction(a in -1e4f64..1e4) {
            let n = normalize_angle(a);
            prop_assert!(n > -PI && n <= PI);
            prop_assert!((n.sin() - a.sin()).abs() < 1e-8 && (n.cos() - a.cos()).abs() < 1e-8);
        }

        #[test]
        fn compose_with_inverse_is_identity(x in -10.0f64..10.0, y in -10.0f64..10.0, t in -4.0f64..4.0) {
            let p = Pose2::new(x, y, t);
            let id = p.compose(&p.inverse());
            prop_assert!(id.x.abs() < 1e-9 && id.y.abs() < 1e-9 && id.theta.abs() < 1e-9);
        }
    }

    #[test]
    fn integrating_a_quarter_circle_lands_on_the_arc() {
        let p = Pose2::default().integrate(&Twist2::new(PI / 2.0, PI / 2.0), 1.0);
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 1.0).abs() < 1e-12);
        assert!((p.theta - PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn pi_stays_pi() {
        assert_eq!(normalize_angle(PI), PI);
        assert_eq!(normalize_angle(-PI), PI);
    }
}
