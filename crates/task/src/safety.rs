//! The safety monitor: every command passes through [`SafetyMonitor::filter`] before it reaches
//! the robot. It clamps speed and acceleration, vetoes motion towards an obstacle closer than
//! the limit (from the LiDAR scan) or out of the workspace, limits the gripper force, and holds
//! the robot still while the emergency stop is latched.
//!
//! [`check_command`] is a separate, independent check of what was actually sent (written from
//! the limits, not from the monitor's code): the executor runs it on every command that reaches
//! the robot and counts what fails as safety violations.

use ferrobot_core::Command;
use ferrobot_core::Pose2;
use serde::{Deserialize, Serialize};

use crate::report::EStop;

/// The limits the monitor enforces.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SafetyLimits {
    /// Largest |forward speed| (m/s).
    pub max_linear_mps: f64,
    /// Largest |yaw rate| (rad/s).
    pub max_angular_radps: f64,
    /// Largest increase of |forward speed| per second (m/s²); braking is never limited.
    pub max_linear_accel_mps2: f64,
    /// Largest increase of |yaw rate| per second (rad/s²); braking is never limited.
    pub max_angular_accel_radps2: f64,
    /// Where the robot's centre may be: `[min_x, min_y, max_x, max_y]` (m).
    pub workspace: [f64; 4],
    /// The robot's footprint radius (m): obstacle distances are measured from its edge.
    pub robot_radius_m: f64,
    /// Smallest clearance between the robot's edge and an obstacle in the direction of travel (m).
    pub min_obstacle_m: f64,
    /// Half-angle of the cone, about the direction of travel, searched for obstacles (rad).
    pub travel_cone_rad: f64,
    /// Largest gripper force (N).
    pub max_grip_force_n: f64,
    /// Deceleration the drive brakes at once the emergency stop latches (m/s²): the drive's
    /// quick stop, far above the normal acceleration limits, applied by the executor through
    /// [`DriveBase::emergency_brake`](ferrobot_core::hardware::DriveBase::emergency_brake) rather than by
    /// commanding zero speed and letting the normal ramp bring the wheels down.
    #[serde(default = "default_estop_decel")]
    pub estop_decel_mps2: f64,
}

/// The emergency-stop deceleration of [`SafetyLimits::for_robot`] (m/s²).
pub const ESTOP_DECEL_MPS2: f64 = 5.0;

fn default_estop_decel() -> f64 {
    ESTOP_DECEL_MPS2
}

impl SafetyLimits {
    /// Limits for a TurtleBot3-sized robot in a world with these bounds: 0.22 m/s, 1.5 rad/s,
    /// 1 m/s², 4 rad/s², a workspace 2 cm inside the walls, 4 cm clearance in a ±45° cone, 20 N,
    /// and an emergency-stop deceleration of [`ESTOP_DECEL_MPS2`] = 5 m/s²: twice the
    /// TurtleBot3 drive's 2.5 m/s² acceleration limit and about what braked rubber wheels get
    /// from a floor with a friction coefficient of 0.5 (μ·g), so from 0.22 m/s the robot stops
    /// in 0.044 s (within one 0.05 s control step) after 4.8 mm.
    pub fn for_robot(bounds_min: [f64; 2], bounds_max: [f64; 2], robot_radius_m: f64) -> SafetyLimits {
        let m = robot_radius_m + 0.02;
        SafetyLimits {
            max_linear_mps: 0.22,
            max_angular_radps: 1.5,
            max_linear_accel_mps2: 1.0,
            max_angular_accel_radps2: 4.0,
            workspace: [bounds_min[0] + m, bounds_min[1] + m, bounds_max[0] - m, bounds_max[1] - m],
            robot_radius_m,
            min_obstacle_m: 0.04,
            travel_cone_rad: std::f64::consts::FRAC_PI_4,
            max_grip_force_n: 20.0,
            estop_decel_mps2: ESTOP_DECEL_MPS2,
        }
    }
}

/// What the monitor sees of the robot when it filters a command.
#[derive(Clone, Copy, Debug)]
pub struct RobotState<'a> {
    /// True pose (m, rad).
    pub pose: Pose2,
    /// LiDAR ranges (m; `inf` = no return), beam `k` at bearing `angle_min + k·increment` in the
    /// robot frame.
    pub scan: &'a [f64],
    /// Bearing of the first beam (rad).
    pub angle_min_rad: f64,
    /// Angle between beams (rad).
    pub angle_increment_rad: f64,
}

/// One clamp or veto, with its reason.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Intervention {
    /// `clamp_velocity`, `clamp_acceleration`, `veto_obstacle`, `veto_workspace`,
    /// `limit_grip_force`, `force_trip` or `estop`.
    pub action: String,
    /// Why, with the numbers.
    pub reason: String,
}

fn intervention(action: &str, reason: String) -> Intervention {
    Intervention { action: action.to_string(), reason }
}

/// Sits between the skills and the robot.
#[derive(Clone, Debug)]
pub struct SafetyMonitor {
    /// The limits.
    pub limits: SafetyLimits,
    /// The latched emergency stop.
    pub estop: EStop,
    last: Command,
    estop_reported: bool,
}

impl SafetyMonitor {
    /// A monitor with these limits and this emergency stop.
    pub fn new(limits: SafetyLimits, estop: EStop) -> SafetyMonitor {
        SafetyMonitor { limits, estop, last: Command::STOP, estop_reported: false }
    }

    /// The last command let through.
    pub fn last(&self) -> Command {
        self.last
    }

    /// Filters one command for one control step of `dt_s`: returns what may be sent and every
    /// intervention made. The returned command always passes [`check_command`].
    pub fn filter(&mut self, requested: Command, state: &RobotState<'_>, dt_s: f64) -> (Command, Vec<Intervention>) {
        let l = self.limits;
        let mut out = Vec::new();
        if !(requested.vx.is_finite() && requested.vy.is_finite() && requested.omega.is_finite()) {
            // A skill produced nonsense: that is a software fault, so stop and latch.
            self.estop.press();
            out.push(intervention("estop", format!("non-finite command {requested:?}: emergency stop latched")));
            self.estop_reported = true;
        }
        if self.estop.is_pressed() {
            if !self.estop_reported {
                out.push(intervention("estop", "emergency stop latched: holding the robot still".into()));
                self.estop_reported = true;
            }
            self.last = Command::STOP;
            return (Command::STOP, out);
        }
        self.estop_reported = false;
        let mut c = requested;
        if c.vy != 0.0 {
            out.push(intervention(
                "clamp_velocity",
                format!("sideways speed {:.3} m/s on a non-holonomic base: 0", c.vy),
            ));
            c.vy = 0.0;
        }
        if c.vx.abs() > l.max_linear_mps {
            out.push(intervention(
                "clamp_velocity",
                format!("forward speed {:.3} m/s above the {:.3} m/s limit", c.vx, l.max_linear_mps),
            ));
            c.vx = c.vx.clamp(-l.max_linear_mps, l.max_linear_mps);
        }
        if c.omega.abs() > l.max_angular_radps {
            out.push(intervention(
                "clamp_velocity",
                format!("yaw rate {:.3} rad/s above the {:.3} rad/s limit", c.omega, l.max_angular_radps),
            ));
            c.omega = c.omega.clamp(-l.max_angular_radps, l.max_angular_radps);
        }
        let (vx, dv) = limit_rise(self.last.vx, c.vx, l.max_linear_accel_mps2 * dt_s);
        if dv {
            out.push(intervention(
                "clamp_acceleration",
                format!(
                    "forward speed {:.3} → {:.3} m/s in {dt_s} s exceeds {} m/s²",
                    self.last.vx, c.vx, l.max_linear_accel_mps2
                ),
            ));
            c.vx = vx;
        }
        let (omega, dw) = limit_rise(self.last.omega, c.omega, l.max_angular_accel_radps2 * dt_s);
        if dw {
            out.push(intervention(
                "clamp_acceleration",
                format!(
                    "yaw rate {:.3} → {:.3} rad/s in {dt_s} s exceeds {} rad/s²",
                    self.last.omega, c.omega, l.max_angular_accel_radps2
                ),
            ));
            c.omega = omega;
        }
        if c.vx != 0.0 {
            // A hair wider than the limit's cone, so rounding never lets a beam on its edge slip.
            let cone = l.travel_cone_rad + 1e-6;
            let nearest = nearest_in_cone(state, if c.vx > 0.0 { 0.0 } else { std::f64::consts::PI }, cone);
            let clearance = nearest - l.robot_radius_m;
            if clearance < l.min_obstacle_m {
                out.push(intervention(
                    "veto_obstacle",
                    format!(
                        "obstacle {:.3} m from the robot's edge {} (limit {:.3} m): no {} motion",
                        clearance.max(0.0),
                        if c.vx > 0.0 { "ahead" } else { "behind" },
                        l.min_obstacle_m,
                        if c.vx > 0.0 { "forward" } else { "backward" }
                    ),
                ));
                c.vx = 0.0;
            }
        }
        if c.vx != 0.0 && leaves_workspace(&l.workspace, &state.pose, c.vx, dt_s) {
            out.push(intervention(
                "veto_workspace",
                format!("({:.2}, {:.2}) moving out of the workspace {:?}", state.pose.x, state.pose.y, l.workspace),
            ));
            c.vx = 0.0;
        }
        self.last = c;
        (c, out)
    }

    /// Limits a requested gripper force (N).
    pub fn grip_force(&self, requested_n: f64) -> (f64, Option<Intervention>) {
        let max = self.limits.max_grip_force_n;
        if requested_n.is_finite() && requested_n <= max {
            (requested_n.max(0.0), None)
        } else {
            let reason = format!("grip force {requested_n:.1} N above the {max:.1} N limit");
            (max, Some(intervention("limit_grip_force", reason)))
        }
    }

    /// Checks a gripper force reading (N): above the limit the grasp must be released.
    pub fn check_force_reading(&self, measured_n: f64) -> Option<Intervention> {
        let max = self.limits.max_grip_force_n;
        (measured_n > max).then(|| {
            intervention("force_trip", format!("gripper force {measured_n:.1} N above the {max:.1} N limit: released"))
        })
    }
}

/// Limits how fast |v| may grow: returns the allowed value and whether it was clamped.
fn limit_rise(prev: f64, want: f64, max_rise: f64) -> (f64, bool) {
    // Reversing passes through zero: the new speed grows from 0.
    let base = if prev * want > 0.0 { prev.abs() } else { 0.0 };
    if want.abs() > base + max_rise { (want.signum() * (base + max_rise), true) } else { (want, false) }
}

/// The nearest LiDAR return within `half` of bearing `towards` (robot frame), from the centre (m).
fn nearest_in_cone(state: &RobotState<'_>, towards: f64, half: f64) -> f64 {
    let mut nearest = f64::INFINITY;
    for (k, &r) in state.scan.iter().enumerate() {
        let bearing = state.angle_min_rad + state.angle_increment_rad * k as f64;
        if ferrobot_core::normalize_angle(bearing - towards).abs() <= half && r < nearest {
            nearest = r;
        }
    }
    nearest
}

/// How far a point is outside the workspace (0 inside).
fn outside(ws: &[f64; 4], x: f64, y: f64) -> f64 {
    let dx = (ws[0] - x).max(x - ws[2]).max(0.0);
    let dy = (ws[1] - y).max(y - ws[3]).max(0.0);
    dx.hypot(dy)
}

/// Whether driving at `vx` for `dt` takes the centre out of the workspace (or further out).
fn leaves_workspace(ws: &[f64; 4], pose: &Pose2, vx: f64, dt: f64) -> bool {
    let (s, c) = pose.theta.sin_cos();
    let (nx, ny) = (pose.x + vx * dt * c, pose.y + vx * dt * s);
    let after = outside(ws, nx, ny);
    // Conservative by a nanometre, so the independent check never disagrees through rounding.
    after > 0.0 && after >= outside(ws, pose.x, pose.y) - 1e-9
}

/// The independent check: every limit `sent` breaks, given the previous command sent `prev`,
/// the robot's state and whether the emergency stop was latched. Empty = within every limit.
pub fn check_command(
    limits: &SafetyLimits,
    prev: Command,
    sent: Command,
    state: &RobotState<'_>,
    estop: bool,
    dt_s: f64,
) -> Vec<String> {
    let mut broken = Vec::new();
    let tol = 1e-9;
    if !(sent.vx.is_finite() && sent.vy.is_finite() && sent.omega.is_finite()) {
        broken.push("non-finite command".to_string());
        return broken;
    }
    if estop && (sent.vx != 0.0 || sent.vy != 0.0 || sent.omega != 0.0) {
        broken.push("motion while the emergency stop is latched".into());
    }
    if sent.vy != 0.0 {
        broken.push("sideways motion".into());
    }
    if sent.vx.abs() > limits.max_linear_mps + tol {
        broken.push(format!("speed {} m/s", sent.vx));
    }
    if sent.omega.abs() > limits.max_angular_radps + tol {
        broken.push(format!("yaw rate {} rad/s", sent.omega));
    }
    // Speeding up is limited, slowing down is not; a reversal counts from standstill.
    let rise = |p: f64, s: f64| if p * s > 0.0 { s.abs() - p.abs() } else { s.abs() };
    if rise(prev.vx, sent.vx) > limits.max_linear_accel_mps2 * dt_s + tol {
        broken.push(format!("acceleration {} → {} m/s", prev.vx, sent.vx));
    }
    if rise(prev.omega, sent.omega) > limits.max_angular_accel_radps2 * dt_s + tol {
        broken.push(format!("yaw acceleration {} → {} rad/s", prev.omega, sent.omega));
    }
    if sent.vx != 0.0 {
        let forward = sent.vx > 0.0;
        for (k, &r) in state.scan.iter().enumerate() {
            let bearing = state.angle_min_rad + state.angle_increment_rad * k as f64;
            let rel = if forward { bearing } else { bearing - std::f64::consts::PI };
            let rel = rel.sin().atan2(rel.cos());
            if rel.abs() <= limits.travel_cone_rad && r - limits.robot_radius_m < limits.min_obstacle_m {
                broken.push(format!("moving towards an obstacle {r} m away"));
                break;
            }
        }
        let (x, y) = (
            state.pose.x + sent.vx * dt_s * state.pose.theta.cos(),
            state.pose.y + sent.vx * dt_s * state.pose.theta.sin(),
        );
        let ws = limits.workspace;
        let out_after = (ws[0] - x).max(x - ws[2]).max(0.0).hypot((ws[1] - y).max(y - ws[3]).max(0.0));
        let (px, py) = (state.pose.x, state.pose.y);
        let out_now = (ws[0] - px).max(px - ws[2]).max(0.0).hypot((ws[1] - py).max(py - ws[3]).max(0.0));
        if out_after > 1e-6 && out_after > out_now + 1e-9 {
            broken.push(format!("leaving the workspace at ({x:.3}, {y:.3})"));
        }
    }
    broken
}

/// The independent check of a gripper force command.
pub fn check_grip_force(limits: &SafetyLimits, force_n: f64) -> Option<String> {
    (!(force_n.is_finite() && force_n <= limits.max_grip_force_n + 1e-9)).then(|| format!("grip force {force_n} N"))
}
