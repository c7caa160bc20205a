use super::polyline;
use ferrobot_core::{Pose2, Twist2};

/// Pure pursuit (Coulter, CMU-RI-TR-92-01): drive the arc through the point `lookahead_m` ahead
/// along the path, curvature `κ = 2·y / ℓ²` with `y` the point's lateral offset in the robot
/// frame and `ℓ` its distance.
#[derive(Clone, Debug, PartialEq)]
pub struct PurePursuit {
    /// Lookahead distance along the path (m).
    pub lookahead_m: f64,
    /// Forward speed (m/s).
    pub speed: f64,
    /// Largest |yaw rate| commanded (rad/s).
    pub max_angular: f64,
    /// Stop within this distance of the path's end (m).
    pub goal_tolerance_m: f64,
}

impl PurePursuit {
    /// A controller with a 2 rad/s yaw-rate limit and a 0.1 m goal tolerance.
    pub fn new(lookahead_m: f64, speed: f64) -> Self {
        Self { lookahead_m, speed, max_angular: 2.0, goal_tolerance_m: 0.1 }
    }

    /// The twist for the robot at `pose` following `path`.
    pub fn compute(&self, pose: &Pose2, path: &[Pose2]) -> Twist2 {
        let Some(goal) = path.last() else { return Twist2::ZERO };
        if pose.distance(goal) <= self.goal_tolerance_m {
            return Twist2::ZERO;
        }
        let (s, _) = polyline::project(path, pose.x, pose.y);
        let (tx, ty) = polyline::point_at(path, s + self.lookahead_m);
        let (local_x, local_y) = {
            let (dx, dy) = (tx - pose.x, ty - pose.y);
            let (sin, cos) = pose.theta.sin_cos();
            (cos * dx + sin * dy, -sin * dx + cos * dy)
        };
        if local_x <= 0.0 {
            // The target is beside or behind: an arc would loop; turn toward it on the spot.
            let turn = if local_y >= 0.0 { self.max_angular } else { -self.max_angular };
            return Twist2::new(0.0, turn);
        }
        let distance2 = local_x * local_x + local_y * local_y;
        let curvature = 2.0 * local_y / distance2;
        let mut linear = self.speed;
        let mut angular = curvature * linear;
        if angular.abs() > self.max_angular {
            // Keep the arc, slow down: the curvature is what keeps the robot on the path.
            linear *= self.max_angular / angular.abs();
            angular = angular.signum() * self.max_angular;
        }
        Twist2::new(linear, angular)
    }
}
