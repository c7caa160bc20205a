//! Sensor settings: the LiDAR's geometry and noise, the odometry and IMU error models, and an
//! IMU reading. Below `robot` and `control`, so a controller can read a scan's geometry without
//! importing the robot model that holds the controller.

use crate::geometry::Vec2;
use serde::{Deserialize, Serialize};

/// A planar laser scanner's settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LidarSpec {
    /// Number of beams.
    pub beams: usize,
    /// Field of view (rad); 2π is a full turn (beams then do not repeat the first bearing).
    pub fov_rad: f64,
    /// Shortest range reported (m).
    pub range_min_m: f64,
    /// Longest range (m); beams that hit nothing read `inf`.
    pub range_max_m: f64,
    /// Standard deviation of Gaussian range noise (m).
    pub noise_std_m: f64,
    /// Sensor position in the robot frame (m).
    pub offset: Vec2,
}

impl LidarSpec {
    /// The TurtleBot3's LDS-01: 360 beams over 360°, 0.12–3.5 m.
    pub const LDS01: LidarSpec = LidarSpec {
        beams: 360,
        fov_rad: std::f64::consts::TAU,
        range_min_m: 0.12,
        range_max_m: 3.5,
        noise_std_m: 0.0,
        offset: Vec2::new(0.0, 0.0),
    };

    /// Bearing of the first beam in the sensor frame (rad): centred on the forward axis.
    pub fn angle_min_rad(&self) -> f64 {
        if self.is_full_turn() { 0.0 } else { -self.fov_rad / 2.0 }
    }

    /// Angle between beams (rad).
    pub fn angle_increment_rad(&self) -> f64 {
        if self.is_full_turn() || self.beams < 2 {
            self.fov_rad / self.beams.max(1) as f64
        } else {
            self.fov_rad / (self.beams - 1) as f64
        }
    }

    fn is_full_turn(&self) -> bool {
        (self.fov_rad - std::f64::consts::TAU).abs() < 1e-12
    }
}

/// Odometry error model: each step's measured wheel travel is off by a Gaussian fraction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OdometrySpec {
    /// Standard deviation of the relative error of distance travelled (fraction, e.g. 0.01).
    pub linear_noise: f64,
    /// Standard deviation of the relative error of rotation (fraction).
    pub angular_noise: f64,
}

/// IMU noise model (gyro z and planar accelerometer).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ImuSpec {
    /// Gyro white noise (rad/s).
    pub gyro_noise_std: f64,
    /// Constant gyro bias (rad/s).
    pub gyro_bias: f64,
    /// Accelerometer white noise (m/s²).
    pub accel_noise_std: f64,
}

/// One IMU reading.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ImuReading {
    /// Yaw rate (rad/s).
    pub gyro_z_radps: f64,
    /// Forward acceleration (m/s²).
    pub accel_x_mps2: f64,
    /// Leftward (centripetal) acceleration (m/s²).
    pub accel_y_mps2: f64,
}
