use super::polyline;
use ferrobot_core::{Pose2, Twist2};

/// Limits, sampling and cost weights of the dynamic window approach.
#[derive(Clone, Debug, PartialEq)]
pub struct DwaConfig {
    /// Largest forward speed (m/s).
    pub max_linear: f64,
    /// Smallest forward speed (m/s); 0 forbids reversing.
    pub min_linear: f64,
    /// Largest |yaw rate| (rad/s).
    pub max_angular: f64,
    /// Largest |forward acceleration| (m/s²).
    pub linear_acceleration: f64,
    /// Largest |yaw acceleration| (rad/s²).
    pub angular_acceleration: f64,
    /// Time until the next command (s): the window is what the accelerations reach in it.
    pub control_period_s: f64,
    /// How far ahead each candidate is simulated (s).
    pub horizon_s: f64,
    /// Simulation step along the horizon (s).
    pub sim_step_s: f64,
    /// Forward-speed samples across the window (≥ 2).
    pub linear_samples: usize,
    /// Yaw-rate samples across the window (≥ 2).
    pub angular_samples: usize,
    /// Robot radius (m): a trajectory passing closer than this to an obstacle point collides.
    pub robot_radius_m: f64,
    /// The target point is this far along the path ahead of the robot's projection (m); keep it
    /// beyond `max_linear · horizon_s`, or the target term asks for less than full speed.
    pub lookahead_m: f64,
    /// Stop within this distance of the path's end (m).
    pub goal_tolerance_m: f64,
    /// Weight of the endpoint's distance to the target point (per m).
    pub target_weight: f64,
    /// Weight of the endpoint's distance to the path (per m).
    pub path_weight: f64,
    /// Weight of the clearance penalty `max(0, 1 − clearance / obstacle_influence_m)`; bounded,
    /// so that passing close beats stopping short (an unbounded `1/clearance` term parks the
    /// robot in front of the obstacle).
    pub obstacle_weight: f64,
    /// Clearance beyond which an obstacle costs nothing (m).
    pub obstacle_influence_m: f64,
    /// Weight of the speed deficit `max_linear − v` (per m/s).
    pub speed_weight: f64,
}

impl Default for DwaConfig {
    /// A small differential-drive robot: 0.8 m/s, 2 rad/s, 1.5 m/s², 4 rad/s², 0.25 m radius.
    fn default() -> Self {
        Self {
            max_linear: 0.8,
            min_linear: 0.0,
            max_angular: 2.0,
            linear_acceleration: 1.5,
            angular_acceleration: 4.0,
            control_period_s: 0.1,
            horizon_s: 2.0,
            sim_step_s: 0.1,
            linear_samples: 9,
            angular_samples: 21,
            robot_radius_m: 0.25,
            lookahead_m: 3.0,
            goal_tolerance_m: 0.1,
            target_weight: 1.0,
            path_weight: 0.5,
            obstacle_weight: 1.0,
            obstacle_influence_m: 1.0,
            speed_weight: 0.3,
        }
    }
}

/// Dynamic window approach (Fox, Burgard & Thrun 1997): sample the twists reachable within one
/// control period under the acceleration limits, simulate each as a constant arc over the
/// horizon, drop those that touch an obstacle point within it, and pick the cheapest.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicWindow {
    /// Limits, sampling and weights.
    pub config: DwaConfig,
}

impl DynamicWindow {
    /// A planner with `config`.
    pub fn new(config: DwaConfig) -> Self {
        Self { config }
    }

    /// The twist to command now, given the robot's `pose`, its current `velocity`, the `path`
    /// and obstacle points `(x, y)` in metres. When no sampled twist is admissible it brakes as
    /// hard as the limits allow.
    pub fn compute(&self, pose: &Pose2, velocity: &Twist2, path: &[Pose2], obstacles: &[(f64, f64)]) -> Twist2 {
        let c = &self.config;
        let Some(goal) = path.last() else { return self.brake(velocity) };
        if pose.distance(goal) <= c.goal_tolerance_m {
            return self.brake(velocity);
        }
        let dv = c.linear_acceleration * c.control_period_s;
        let dw = c.angular_acceleration * c.control_period_s;
        let (v_low, v_high) = ((velocity.linear - dv).max(c.min_linear), (velocity.linear + dv).min(c.max_linear));
        let (w_low, w_high) = ((velocity.angular - dw).max(-c.max_angular), (velocity.angular + dw).min(c.max_angular));
        if v_low > v_high || w_low > w_high {
            return self.brake(velocity);
        }
        let (s, _) = polyline::project(path, pose.x, pose.y);
        let remaining = polyline::length(path) - s;
        let target = polyline::point_at(path, s + c.lookahead_m);
        let steps = (c.horizon_s / c.sim_step_s).ceil().max(1.0) as usize;
        let mut best: Option<(f64, Twist2)> = None;
        let (nv, nw) = (c.linear_samples.max(2), c.angular_samples.max(2));
        for i in 0..nv {
            let v = v_low + (v_high - v_low) * i as f64 / (nv - 1) as f64;
            for k in 0..nw {
                let w = w_low + (w_high - w_low) * k as f64 / (nw - 1) as f64;
                let twist = Twist2::new(v, w);
                let Some(cost) = self.score(pose, &twist, steps, path, target, remaining, obstacles) else { continue };
                if best.is_none_or(|(b, _)| cost < b) {
                    best = Some((cost, twist));
                }
            }
        }
        best.map_or_else(|| self.brake(velocity), |(_, twist)| twist)
    }

    /// Cost of holding `twist` over the horizon, or `None` if it collides before it could stop.
    #[allow(clippy::too_many_arguments)]
    fn score(
        &self,
        pose: &Pose2,
        twist: &Twist2,
        steps: usize,
        path: &[Pose2],
        target: (f64, f64),
        remaining_m: f64,
        obstacles: &[(f64, f64)],
    ) -> Option<f64> {
        let c = &self.config;
        let mut clearance = f64::INFINITY;
        let mut end = *pose;
        let mut travelled = 0.0;
        let margin = twist.linear.abs() * c.sim_step_s / 2.0;
        // Stop simulating once the arc has covered what is left of the path, so that the
        // robot is not pushed past the goal.
        for _ in 0..steps {
            end = end.integrate(twist, c.sim_step_s);
            travelled += twist.linear.abs() * c.sim_step_s;
            let nearest =
                obstacles.iter().map(|&(ox, oy)| (ox - end.x).hypot(oy - end.y)).fold(f64::INFINITY, f64::min);
            // Samples are |v|·step apart along the arc, so every point between two of them is
            // within half that of one: the margin makes the check hold between samples too.
            let gap = nearest - c.robot_radius_m - margin;
            if gap <= 0.0 {
                // Any contact within the horizon rejects the arc. Fox et al. keep arcs that can
                // still brake before the contact (v ≤ √(2·d·a)); with a horizon longer than the
                // stopping time this stricter rule costs little and never steers into a point.
                return None;
            }
            clearance = clearance.min(gap);
            if travelled >= remaining_m {
                break;
            }
        }
        let (_, off_path) = polyline::project(path, end.x, end.y);
        let to_target = (target.0 - end.x).hypot(target.1 - end.y);
        Some(
            c.target_weight * to_target
                + c.path_weight * off_path
                + c.obstacle_weight * (1.0 - clearance / c.obstacle_influence_m).max(0.0)
                + c.speed_weight * (c.max_linear - twist.linear),
        )
    }

    fn brake(&self, velocity: &Twist2) -> Twist2 {
        let c = &self.config;
        let dv = c.linear_acceleration * c.control_period_s;
        let dw = c.angular_acceleration * c.control_period_s;
        let toward_zero = |x: f64, step: f64| if x.abs() <= step { 0.0 } else { x - step * x.signum() };
        Twist2::new(toward_zero(velocity.linear, dv), toward_zero(velocity.angular, dw))
    }
}
