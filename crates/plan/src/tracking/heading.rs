use super::polyline;
use ferrobot_core::{Pose2, Twist2, angle_difference};

/// A PID controller with integral clamping (anti-windup) and derivative on the error.
#[derive(Clone, Debug, PartialEq)]
pub struct Pid {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain (per second).
    pub ki: f64,
    /// Derivative gain (seconds).
    pub kd: f64,
    /// Largest |integral term| contribution, so a long saturation does not wind up.
    pub integral_limit: f64,
    integral: f64,
    previous_error: Option<f64>,
}

impl Pid {
    /// A controller with gains `kp`, `ki`, `kd` and an integral-term limit of 1.
    pub fn new(kp: f64, ki: f64, kd: f64) -> Self {
        Self { kp, ki, kd, integral_limit: 1.0, integral: 0.0, previous_error: None }
    }

    /// Forgets the integral and the previous error.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.previous_error = None;
    }

    /// The control output for `error` after `dt_s` seconds since the last update.
    pub fn update(&mut self, error: f64, dt_s: f64) -> f64 {
        let dt = if dt_s.is_finite() && dt_s > 0.0 { dt_s } else { 0.0 };
        if self.ki != 0.0 {
            let bound = self.integral_limit / self.ki.abs();
            self.integral = (self.integral + error * dt).clamp(-bound, bound);
        }
        // No derivative kick on the first call: there is no previous error yet.
        let derivative = match self.previous_error {
            Some(previous) if dt > 0.0 => (error - previous) / dt,
            _ => 0.0,
        };
        self.previous_error = Some(error);
        self.kp * error + self.ki * self.integral + self.kd * derivative
    }
}

/// Steers toward a carrot point `lookahead_m` ahead (along the path) of the robot's projection,
/// with a PID on the heading error; drives at `speed` scaled by `cos(heading error)` (turning in
/// place when the carrot is more than 90° off).
#[derive(Clone, Debug, PartialEq)]
pub struct HeadingController {
    /// PID on the heading error (rad → rad/s).
    pub pid: Pid,
    /// Carrot distance along the path (m).
    pub lookahead_m: f64,
    /// Cruise speed (m/s).
    pub speed: f64,
    /// Largest |yaw rate| commanded (rad/s).
    pub max_angular: f64,
    /// Stop within this distance of the path's end (m).
    pub goal_tolerance_m: f64,
}

impl HeadingController {
    /// Gains kp = 2, ki = 0.1, kd = 0.1, a 1.5 rad/s yaw-rate limit and 0.1 m goal tolerance.
    pub fn new(lookahead_m: f64, speed: f64) -> Self {
        Self { pid: Pid::new(2.0, 0.1, 0.1), lookahead_m, speed, max_angular: 1.5, goal_tolerance_m: 0.1 }
    }

    /// The twist for the robot at `pose` following `path`, `dt_s` after the previous call.
    pub fn compute(&mut self, pose: &Pose2, path: &[Pose2], dt_s: f64) -> Twist2 {
        let Some(goal) = path.last() else { return Twist2::ZERO };
        if pose.distance(goal) <= self.goal_tolerance_m {
            self.pid.reset();
            return Twist2::ZERO;
        }
        let (s, _) = polyline::project(path, pose.x, pose.y);
        let (tx, ty) = polyline::point_at(path, s + self.lookahead_m);
        let error = angle_difference(pose.theta, (ty - pose.y).atan2(tx - pose.x));
        let angular = self.pid.update(error, dt_s).clamp(-self.max_angular, self.max_angular);
        Twist2::new(self.speed * error.cos().max(0.0), angular)
    }
}
