//! Hardware-abstraction traits: behaviour code talks to these, and the simulator or a real
//! robot's driver implements them. All are `Send + Sync`-friendly and fallible, and each has a
//! dummy implementation here so planners and apps can be tested without hardware.

use crate::error::{CoreError, Result};
use crate::geometry::{Pose2, Twist2};
use crate::shape::Vec2;
use serde::{Deserialize, Serialize};

/// A velocity command in the body frame: forward `vx` (m/s), sideways `vy` (m/s, holonomic
/// bases only) and yaw rate `omega` (rad/s). [`Twist2`] is its non-holonomic special case.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Command {
    /// Forward speed (m/s).
    pub vx: f64,
    /// Leftward speed (m/s); ignored by non-holonomic bases.
    pub vy: f64,
    /// Yaw rate (rad/s), counter-clockwise positive.
    pub omega: f64,
}

impl Command {
    /// Stand still.
    pub const STOP: Command = Command { vx: 0.0, vy: 0.0, omega: 0.0 };

    /// A forward-and-turn command (m/s, rad/s).
    pub fn new(vx: f64, omega: f64) -> Self {
        Self { vx, vy: 0.0, omega }
    }
}

impl From<Twist2> for Command {
    fn from(t: Twist2) -> Self {
        Command::new(t.linear, t.angular)
    }
}

/// A mobile base driven by body-frame velocity commands.
pub trait DriveBase: Send {
    /// Commands a body-frame velocity (m/s, rad/s); the base holds it until the next command.
    fn send_velocity(&mut self, twist: &Twist2) -> Result<()>;
    /// The base's pose estimate from odometry, in the odometry frame (m, rad).
    fn odometry(&self) -> Result<Pose2>;
    /// The velocity the base is moving at now (m/s, rad/s).
    fn current_velocity(&self) -> Result<Twist2>;
    /// Stops the base (zero velocity).
    fn stop(&mut self) -> Result<()> {
        self.send_velocity(&Twist2::ZERO)
    }
    /// Commands a body-frame velocity with a sideways part. A holonomic base overrides this;
    /// the default sends `vx`/`omega` and refuses a sideways speed.
    fn send_command(&mut self, command: &Command) -> Result<()> {
        if command.vy != 0.0 {
            return Err(CoreError::Hardware {
                device: "drive base",
                message: format!("sideways speed {} m/s on a non-holonomic base", command.vy),
            });
        }
        self.send_velocity(&Twist2::new(command.vx, command.omega))
    }
    /// Engages the drive's emergency brake: every command is ignored and the wheels stop at
    /// `decel_mps2` (m/s²) until [`DriveBase::release_brake`]. The default commands zero.
    fn emergency_brake(&mut self, decel_mps2: f64) -> Result<()> {
        let _ = decel_mps2;
        self.stop()
    }
    /// Releases the emergency brake (the default does nothing: it never engaged one).
    fn release_brake(&mut self) -> Result<()> {
        Ok(())
    }
}

/// One planar laser scan, as ROS `sensor_msgs/LaserScan`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    /// Angle of the first beam in the sensor frame (rad).
    pub angle_min_rad: f64,
    /// Angle between consecutive beams (rad).
    pub angle_increment_rad: f64,
    /// Shortest range the sensor reports (m).
    pub range_min_m: f64,
    /// Longest range the sensor reports (m); beams that hit nothing read this or `inf`.
    pub range_max_m: f64,
    /// Measured ranges, one per beam (m).
    pub ranges_m: Vec<f64>,
    /// Time of the scan (s since the start of the run).
    pub stamp_s: f64,
}

impl LaserScan {
    /// Bearing of beam `i` in the sensor frame (rad).
    pub fn angle_of(&self, i: usize) -> f64 {
        self.angle_min_rad + self.angle_increment_rad * i as f64
    }
}

/// A 2-D laser scanner.
pub trait LaserScanner: Send {
    /// The most recent scan.
    fn scan(&mut self) -> Result<LaserScan>;
}

/// An 8-bit RGB image, row-major, top row first.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width · height · 3` bytes, RGB.
    pub rgb: Vec<u8>,
    /// Time of capture (s since the start of the run).
    pub stamp_s: f64,
}

impl ColorImage {
    /// The image as a PNG file's bytes (8-bit RGB).
    pub fn to_png(&self) -> Result<Vec<u8>> {
        use image::ImageEncoder as _;
        let expected = self.width as usize * self.height as usize * 3;
        if self.rgb.len() != expected {
            return Err(CoreError::Encode {
                format: "PNG",
                message: format!(
                    "{} bytes for a {}×{} RGB image (want {expected})",
                    self.rgb.len(),
                    self.width,
                    self.height
                ),
            });
        }
        let mut out = Vec::new();
        image::codecs::png::PngEncoder::new(&mut out)
            .write_image(&self.rgb, self.width, self.height, image::ExtendedColorType::Rgb8)
            .map_err(|e| CoreError::Encode { format: "PNG", message: e.to_string() })?;
        Ok(out)
    }
}

/// Which way a camera looks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CameraKind {
    /// Looks forward from the robot: each column is a ray; with `height > 1` objects are drawn
    /// as upright columns whose height falls off with distance (a 2-D image), with height 1 a
    /// 1-D colour strip.
    FirstPerson,
    /// Looks down on the robot: a square window of the world centred on it, heading up.
    TopDown,
}

/// A colour camera's settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraSpec {
    /// First-person or top-down.
    pub kind: CameraKind,
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Horizontal field of view (rad), first-person only.
    pub fov_rad: f64,
    /// Side of the square window (m), top-down only; also the first-person view distance.
    pub view_m: f64,
}

/// A colour camera.
pub trait Camera: Send {
    /// Captures one image.
    fn capture(&mut self) -> Result<ColorImage>;
    /// Horizontal field of view (rad).
    fn horizontal_fov_rad(&self) -> f64;
}

/// A serial-chain arm commanded in joint space.
pub trait Arm: Send {
    /// Number of joints.
    fn joint_count(&self) -> usize;
    /// Measured joint positions (rad for revolute joints, m for prismatic).
    fn joint_positions(&self) -> Result<Vec<f64>>;
    /// Moves to joint positions (rad or m) within `duration_s` seconds.
    fn move_to(&mut self, joint_positions: &[f64], duration_s: f64) -> Result<()>;
}

/// A parallel gripper.
pub trait Gripper: Send {
    /// Opens to `width_m` metres between the fingers.
    fn open(&mut self, width_m: f64) -> Result<()>;
    /// Closes with at most `force_n` newtons; returns whether an object is now held.
    fn close(&mut self, force_n: f64) -> Result<bool>;
    /// Current finger opening (m).
    fn width_m(&self) -> Result<f64>;
    /// Whether an object is held.
    fn is_holding(&self) -> Result<bool>;
}

/// What a mobile manipulator's arm can take.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ManipulatorSpec {
    /// Widest the gripper opens (m).
    pub gripper_max_width_m: f64,
    /// Heaviest object the arm lifts (kg).
    pub payload_kg: f64,
    /// Nearest and farthest reach from the arm's base (m).
    pub reach_m: (f64, f64),
}

/// An arm with a gripper commanded by task: pick this object, put it down there. Its driver
/// plans the arm's motion (inverse kinematics, a grasp, force control) itself; joint-level
/// control is [`Arm`] and [`Gripper`]. Object indices are those of the robot's
/// scene (`ferrobot_core::scene::Scene`).
pub trait Manipulator: Send {
    /// What the arm can take.
    fn spec(&self) -> ManipulatorSpec;
    /// The object in the gripper, if any.
    fn holding(&self) -> Option<usize>;
    /// Grasps object `object` and lifts it. [`CoreError::Manipulation`] says why not, with the
    /// distance when it is out of reach.
    fn pick(&mut self, object: usize) -> Result<()>;
    /// Puts what the gripper holds down at `at` (m, scene frame); returns the bin it landed in.
    fn place(&mut self, at: Vec2) -> Result<Option<usize>>;
}

/// A force and torque at a sensor, in the sensor frame (N, N·m).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Wrench {
    /// Force (N): x, y, z.
    pub force_n: [f64; 3],
    /// Torque (N·m): x, y, z.
    pub torque_nm: [f64; 3],
}

/// A six-axis force/torque sensor (at a wrist, under a gripper).
pub trait ForceTorqueSensor: Send {
    /// The latest reading.
    fn wrench(&mut self) -> Result<Wrench>;
}

/// A drive base that integrates commands exactly over a fixed step: each command advances the
/// pose by `step_s` seconds, so tests can drive it without a clock.
#[derive(Clone, Debug)]
pub struct DummyDriveBase {
    /// Pose in the odometry frame (m, rad).
    pub pose: Pose2,
    /// Time each command is applied for (s).
    pub step_s: f64,
    /// Largest forward speed accepted (m/s); faster commands are refused.
    pub max_linear_mps: f64,
    velocity: Twist2,
}

impl DummyDriveBase {
    /// A base at the origin that applies each command for `step_s` seconds, limited to 0.22 m/s
    /// (TurtleBot3 Burger's top speed).
    pub fn new(step_s: f64) -> Self {
        Self { pose: Pose2::default(), step_s, max_linear_mps: 0.22, velocity: Twist2::ZERO }
    }
}

impl DriveBase for DummyDriveBase {
    fn send_velocity(&mut self, twist: &Twist2) -> Result<()> {
        if !(twist.linear.is_finite() && twist.angular.is_finite()) {
            return Err(CoreError::Hardware { device: "drive base", message: "velocity must be finite".into() });
        }
        if twist.linear.abs() > self.max_linear_mps {
            return Err(CoreError::Hardware {
                device: "drive base",
                message: format!("{} m/s exceeds the limit of {} m/s", twist.linear, self.max_linear_mps),
            });
        }
        self.velocity = *twist;
        self.pose = self.pose.integrate(twist, self.step_s);
        Ok(())
    }

    fn odometry(&self) -> Result<Pose2> {
        Ok(self.pose)
    }

    fn current_velocity(&self) -> Result<Twist2> {
        Ok(self.velocity)
    }
}

/// A scanner that always returns the same scan (e.g. a recorded one).
#[derive(Clone, Debug, Default)]
pub struct DummyLaserScanner {
    /// The scan returned by every call.
    pub scan: LaserScan,
}

impl DummyLaserScanner {
    /// A scanner of `beams` beams over 360° that sees a circular wall at `range_m` metres.
    pub fn circular_room(beams: usize, range_m: f64) -> Self {
        let beams = beams.max(1);
        Self {
            scan: LaserScan {
                angle_min_rad: 0.0,
                angle_increment_rad: std::f64::consts::TAU / beams as f64,
                range_min_m: 0.12,
                range_max_m: 3.5,
                ranges_m: vec![range_m; beams],
                stamp_s: 0.0,
            },
        }
    }
}

impl LaserScanner for DummyLaserScanner {
    fn scan(&mut self) -> Result<LaserScan> {
        Ok(self.scan.clone())
    }
}

/// A camera that returns a uniformly coloured image.
#[derive(Clone, Debug)]
pub struct DummyCamera {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// The colour of every pixel.
    pub colour: [u8; 3],
}

impl Camera for DummyCamera {
    fn capture(&mut self) -> Result<ColorImage> {
        let pixels = (self.width * self.height) as usize;
        Ok(ColorImage {
            width: self.width,
            height: self.height,
            rgb: self.colour.iter().copied().cycle().take(pixels * 3).collect(),
            stamp_s: 0.0,
        })
    }

    fn horizontal_fov_rad(&self) -> f64 {
        60f64.to_radians()
    }
}

/// An arm that reaches any commanded joint vector inside its limits instantly.
#[derive(Clone, Debug)]
pub struct DummyArm {
    positions: Vec<f64>,
    /// Per-joint `(lower, upper)` limits (rad or m).
    pub limits: Vec<(f64, f64)>,
}

impl DummyArm {
    /// An arm with `joints` revolute joints limited to ±π, at zero.
    pub fn new(joints: usize) -> Self {
        Self { positions: vec![0.0; joints], limits: vec![(-std::f64::consts::PI, std::f64::consts::PI); joints] }
    }
}

impl Arm for DummyArm {
    fn joint_count(&self) -> usize {
        self.positions.len()
    }

    fn joint_positions(&self) -> Result<Vec<f64>> {
        Ok(self.positions.clone())
    }

    fn move_to(&mut self, joint_positions: &[f64], duration_s: f64) -> Result<()> {
        let arm_error = |message: String| CoreError::Hardware { device: "arm", message };
        if joint_positions.len() != self.positions.len() {
            return Err(arm_error(format!(
                "{} joint positions given for a {}-joint arm",
                joint_positions.len(),
                self.positions.len()
            )));
        }
        if !(duration_s.is_finite() && duration_s >= 0.0) {
            return Err(arm_error(format!("duration must be ≥ 0 s, found {duration_s}")));
        }
        for (i, (&q, &(lo, hi))) in joint_positions.iter().zip(&self.limits).enumerate() {
            if !(lo..=hi).contains(&q) {
                return Err(arm_error(format!("joint {i} target {q} is outside [{lo}, {hi}]")));
            }
        }
        self.positions.copy_from_slice(joint_positions);
        Ok(())
    }
}

/// A gripper that holds an object when closed on one no wider than its opening.
#[derive(Clone, Debug)]
pub struct DummyGripper {
    width_m: f64,
    holding: bool,
    /// Width of the object between the fingers, if any (m).
    pub object_width_m: Option<f64>,
    /// Maximum opening (m).
    pub max_width_m: f64,
}

impl Default for DummyGripper {
    fn default() -> Self {
        Self { width_m: 0.08, holding: false, object_width_m: None, max_width_m: 0.08 }
    }
}

impl Gripper for DummyGripper {
    fn open(&mut self, width_m: f64) -> Result<()> {
        if !(0.0..=self.max_width_m).contains(&width_m) {
            return Err(CoreError::Hardware {
                device: "gripper",
                message: format!("opening {width_m} m is outside [0, {}] m", self.max_width_m),
            });
        }
        self.width_m = width_m;
        self.holding = false;
        Ok(())
    }

    fn close(&mut self, force_n: f64) -> Result<bool> {
        if !(force_n.is_finite() && force_n > 0.0) {
            return Err(CoreError::Hardware {
                device: "gripper",
                message: format!("force must be > 0 N, found {force_n}"),
            });
        }
        match self.object_width_m {
            Some(w) if w <= self.width_m => {
                self.width_m = w;
                self.holding = true;
            }
            _ => {
                self.width_m = 0.0;
                self.holding = false;
            }
        }
        Ok(self.holding)
    }

    fn width_m(&self) -> Result<f64> {
        Ok(self.width_m)
    }

    fn is_holding(&self) -> Result<bool> {
        Ok(self.holding)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dummy_base_integrates_and_refuses_overspeed() {
        let mut base = DummyDriveBase::new(1.0);
        base.send_velocity(&Twist2::new(0.2, 0.0)).unwrap();
        assert!((base.odometry().unwrap().x - 0.2).abs() < 1e-12);
        let err = base.send_velocity(&Twist2::new(1.0, 0.0)).unwrap_err();
        assert_eq!(err.to_string(), "drive base: 1 m/s exceeds the limit of 0.22 m/s");
    }

    #[test]
    fn dummy_gripper_holds_only_what_fits() {
        let mut gripper = DummyGripper { object_width_m: Some(0.05), ..Default::default() };
        assert!(gripper.close(10.0).unwrap());
        gripper.open(0.03).unwrap();
        assert!(!gripper.close(10.0).unwrap());
    }

    #[test]
    fn dummy_arm_checks_length_and_limits() {
        let mut arm = DummyArm::new(2);
        assert!(arm.move_to(&[0.1], 1.0).is_err());
        assert!(arm.move_to(&[0.1, 4.0], 1.0).is_err());
        arm.move_to(&[0.1, -0.2], 1.0).unwrap();
        assert_eq!(arm.joint_positions().unwrap(), vec![0.1, -0.2]);
    }
}

/// A robot's joints at one instant, as ROS's `sensor_msgs/JointState` has them: names with
/// positions (rad, or m for a prismatic joint such as a gripper's opening), velocities (rad/s
/// or m/s) and efforts (N·m or N); the lists are as long as the names.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointStates {
    /// Joint names, as the robot's URDF names them.
    pub names: Vec<String>,
    /// Positions.
    pub positions: Vec<f64>,
    /// Velocities.
    pub velocities: Vec<f64>,
    /// Efforts.
    pub efforts: Vec<f64>,
}
