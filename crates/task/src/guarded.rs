//! The robot as the executor holds it: a [`Robot`] behind the [`SafetyMonitor`]. The executor
//! has no other handle on the robot, so every motion command passes the monitor and the
//! independent check ([`check_command`]); reads (pose, scene, scan) are open.

use ferrobot_core::hardware::{CameraSpec, ColorImage, LaserScan, Manipulator};
use ferrobot_core::robot::{Capability, Robot};
use ferrobot_core::scene::{Object, Scene};
use ferrobot_core::{Command, Pose2, Vec2};

use crate::report::EStop;
use crate::safety::{Intervention, RobotState, SafetyLimits, SafetyMonitor, check_command, check_grip_force};

/// What one [`GuardedRobot::send`] did.
#[derive(Clone, Debug, Default)]
pub struct SendOutcome {
    /// The command that reached the drive.
    pub sent: Command,
    /// The monitor's clamps and vetoes.
    pub interventions: Vec<Intervention>,
    /// What the independent check found wrong with the sent command (empty: nothing).
    pub violations: Vec<String>,
    /// Whether the monitor vetoed motion.
    pub vetoed: bool,
    /// The drive's refusal, if it refused.
    pub drive_error: Option<String>,
}

/// A robot that only moves through its safety monitor.
pub struct GuardedRobot {
    robot: Box<dyn Robot>,
    monitor: SafetyMonitor,
}

impl std::fmt::Debug for GuardedRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GuardedRobot").field("robot", &self.robot.name()).field("monitor", &self.monitor).finish()
    }
}

impl GuardedRobot {
    /// `robot` behind a monitor with these limits and this emergency stop.
    pub fn new(robot: Box<dyn Robot>, limits: SafetyLimits, estop: EStop) -> GuardedRobot {
        GuardedRobot { robot, monitor: SafetyMonitor::new(limits, estop) }
    }

    /// The robot, read-only: nothing reachable through `&dyn Robot` moves it.
    pub fn robot(&self) -> &dyn Robot {
        self.robot.as_ref()
    }

    /// What the robot knows of the world.
    pub fn scene(&self) -> &dyn Scene {
        self.robot.scene()
    }

    /// The robot's pose (m, rad).
    pub fn pose(&self) -> Pose2 {
        self.robot.pose()
    }

    /// The monitor.
    pub fn monitor(&self) -> &SafetyMonitor {
        &self.monitor
    }

    /// The monitor's limits.
    pub fn limits(&self) -> SafetyLimits {
        self.monitor.limits
    }

    /// Whether the emergency stop is latched.
    pub fn estop_pressed(&self) -> bool {
        self.monitor.estop.is_pressed()
    }

    /// Sends one motion command for the next control step: through the monitor, then checked
    /// independently against the limits. While the stop is latched the drive brakes at its
    /// emergency deceleration (the zero command alone would only ramp the wheels down at the
    /// normal limit); a reset releases the brake.
    pub fn send(&mut self, requested: Command) -> SendOutcome {
        let dt = self.robot.step_s();
        let scan = self.robot.last_scan();
        let (ranges, angle_min, increment) =
            scan.as_ref().map_or((&[][..], 0.0, 0.0), |s| (&s.ranges_m[..], s.angle_min_rad, s.angle_increment_rad));
        let state = RobotState {
            pose: self.robot.pose(),
            scan: ranges,
            angle_min_rad: angle_min,
            angle_increment_rad: increment,
        };
        let prev = self.monitor.last();
        let estop_before = self.monitor.estop.is_pressed();
        let (sent, interventions) = self.monitor.filter(requested, &state, dt);
        let estop = estop_before || self.monitor.estop.is_pressed();
        let violations = check_command(&self.monitor.limits, prev, sent, &state, estop, dt);
        let vetoed = interventions.iter().any(|i| i.action.starts_with("veto"));
        let brake = self.monitor.estop.is_pressed();
        let decel = self.monitor.limits.estop_decel_mps2;
        let drive_error = match self.robot.drive() {
            None => (sent != Command::STOP).then(|| format!("robot `{}` has no drive base", self.robot.name())),
            Some(drive) => {
                let result = drive
                    .send_command(&sent)
                    .and_then(|()| if brake { drive.emergency_brake(decel) } else { drive.release_brake() });
                result.err().map(|e| e.to_string())
            }
        };
        SendOutcome { sent, interventions, violations, vetoed, drive_error }
    }

    /// Asks for a gripper force: limited by the monitor and checked independently. Returns the
    /// force applied (N), the monitor's intervention and the check's complaint, if any.
    pub fn grip_force(&mut self, requested_n: f64) -> (f64, Option<Intervention>, Option<String>) {
        let (force, intervention) = self.monitor.grip_force(requested_n);
        let violation = check_grip_force(&self.monitor.limits, force);
        (force, intervention, violation)
    }

    /// The monitor's verdict on a measured grip force (N).
    pub fn check_force_reading(&self, measured_n: f64) -> Option<Intervention> {
        self.monitor.check_force_reading(measured_n)
    }

    /// Advances the robot one control period.
    pub fn step(&mut self) -> ferrobot_core::Result<()> {
        self.robot.step()
    }

    /// The arm, or "robot `x` has no arm with a gripper".
    fn arm(&mut self) -> ferrobot_core::Result<&mut dyn Manipulator> {
        let missing = ferrobot_core::CoreError::Unsupported {
            robot: self.robot.name().to_string(),
            capability: Capability::Manipulator.describe().to_string(),
        };
        self.robot.manipulator().ok_or(missing)
    }

    /// Picks object `object` (an index of the scene's objects) with the arm.
    pub fn pick(&mut self, object: usize) -> ferrobot_core::Result<()> {
        self.arm()?.pick(object)
    }

    /// Puts what the arm holds down at `at`; returns the bin it landed in.
    pub fn place(&mut self, at: Vec2) -> ferrobot_core::Result<Option<usize>> {
        self.arm()?.place(at)
    }

    /// The object the arm holds.
    pub fn holding(&self) -> Option<usize> {
        self.robot.manipulator_state().and_then(|(_, held)| held)
    }

    /// One image from the robot's own camera.
    pub fn capture(&mut self) -> Option<ColorImage> {
        self.robot.camera().and_then(|c| c.capture().ok())
    }

    /// One image from above the robot.
    pub fn overhead_view(&mut self, spec: CameraSpec) -> ferrobot_core::Result<ColorImage> {
        self.robot.overhead_view(spec)
    }

    /// The latest laser scan.
    pub fn scan(&mut self) -> Option<LaserScan> {
        self.robot.laser().and_then(|l| l.scan().ok())
    }

    /// Adds an obstacle to a simulated world (fault injection).
    pub fn spawn_obstacle(&mut self, obstacle: Object) -> ferrobot_core::Result<()> {
        self.robot.spawn_obstacle(obstacle)
    }

    /// The robot back, for the next run.
    pub fn into_inner(self) -> Box<dyn Robot> {
        self.robot
    }
}
