//! Robot models: drive kinematics with limits, slip and odometry drift, and sensor settings.

use crate::arm::ArmSpec;
use crate::control::Controller;
pub use crate::sensor::{ImuReading, ImuSpec, LidarSpec, OdometrySpec};
use ferrobot_core::Pose2;
pub use ferrobot_core::hardware::{CameraKind, CameraSpec, Command};
use serde::{Deserialize, Serialize};

/// How a base moves, with its limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum DriveModel {
    /// Two driven wheels on a common axle: commands become wheel speeds, which are limited,
    /// slip, and are integrated back into motion.
    DifferentialDrive {
        /// Wheel radius (m).
        wheel_radius_m: f64,
        /// Distance between the wheels (m).
        track_m: f64,
        /// Top forward speed (m/s).
        max_linear_mps: f64,
        /// Top yaw rate (rad/s).
        max_angular_radps: f64,
        /// Forward acceleration limit (m/s²).
        max_linear_accel_mps2: f64,
        /// Yaw acceleration limit (rad/s²).
        max_angular_accel_radps2: f64,
    },
    /// An ideal unicycle: forward speed and yaw rate applied directly, within limits.
    Unicycle {
        /// Top forward speed (m/s).
        max_linear_mps: f64,
        /// Top yaw rate (rad/s).
        max_angular_radps: f64,
    },
    /// A base that moves in any direction (mecanum/omni wheels, or an idealized swarm agent).
    Holonomic {
        /// Top speed in any direction (m/s).
        max_speed_mps: f64,
        /// Top yaw rate (rad/s).
        max_angular_radps: f64,
    },
    /// A base that does not move (a fixed arm's pedestal).
    Fixed,
}

impl DriveModel {
    /// TurtleBot3 Burger: wheel radius 0.033 m, track 0.160 m, 0.22 m/s, 2.84 rad/s
    /// (ROBOTIS e-Manual), acceleration limits 2.5 m/s² and 3.2 rad/s² (Nav2's TurtleBot3 config).
    pub const TURTLEBOT3_BURGER: DriveModel = DriveModel::DifferentialDrive {
        wheel_radius_m: 0.033,
        track_m: 0.160,
        max_linear_mps: 0.22,
        max_angular_radps: 2.84,
        max_linear_accel_mps2: 2.5,
        max_angular_accel_radps2: 3.2,
    };

    /// The fastest the base can translate (m/s).
    pub fn max_speed_mps(&self) -> f64 {
        match *self {
            DriveModel::DifferentialDrive { max_linear_mps, .. } | DriveModel::Unicycle { max_linear_mps, .. } => {
                max_linear_mps
            }
            DriveModel::Holonomic { max_speed_mps, .. } => max_speed_mps,
            DriveModel::Fixed => 0.0,
        }
    }

    /// The fastest the base can turn (rad/s).
    pub fn max_angular_radps(&self) -> f64 {
        match *self {
            DriveModel::DifferentialDrive { max_angular_radps, .. }
            | DriveModel::Unicycle { max_angular_radps, .. }
            | DriveModel::Holonomic { max_angular_radps, .. } => max_angular_radps,
            DriveModel::Fixed => 0.0,
        }
    }
}

/// Everything needed to put one robot in a world.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotSpec {
    /// Name (unique in the world).
    pub name: String,
    /// Starting pose (m, rad).
    pub pose: Pose2,
    /// Footprint radius (m).
    pub radius_m: f64,
    /// Drawing and camera colour (RGB).
    pub colour: [u8; 3],
    /// Drive kinematics and limits.
    pub drive: DriveModel,
    /// Standard deviation of per-wheel slip (fraction of wheel speed lost each step).
    pub slip_std: f64,
    /// Steps between a command and its effect (actuation latency).
    pub latency_steps: usize,
    /// Laser scanner, if fitted.
    pub lidar: Option<LidarSpec>,
    /// Odometry error model.
    pub odometry: OdometrySpec,
    /// IMU, if fitted.
    pub imu: Option<ImuSpec>,
    /// Camera, if fitted.
    pub camera: Option<CameraSpec>,
    /// Arm with gripper, if fitted.
    pub arm: Option<ArmSpec>,
    /// What drives the robot when nobody sends commands.
    pub controller: Controller,
}

impl RobotSpec {
    /// A TurtleBot3 Burger (radius 0.105 m) with an LDS-01 LiDAR at `pose`, no controller.
    pub fn turtlebot3_burger(name: &str, pose: Pose2) -> Self {
        Self {
            name: name.to_string(),
            pose,
            radius_m: 0.105,
            colour: [40, 40, 40],
            drive: DriveModel::TURTLEBOT3_BURGER,
            slip_std: 0.0,
            latency_steps: 0,
            lidar: Some(LidarSpec::LDS01),
            odometry: OdometrySpec::default(),
            imu: None,
            camera: None,
            arm: None,
            controller: Controller::Idle,
        }
    }
}
