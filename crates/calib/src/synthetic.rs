//! Synthetic calibration data with known truth: a wrist camera on a robot's flange looking at a
//! board on the table from seeded stations, and seeded F/T readings.

use nalgebra::{Isometry3, Point2, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use rand_distr::{Distribution, Normal, StandardNormal};

use crate::board::Checkerboard;
use crate::camera::{Distortion, Intrinsics};
use crate::error::{CalibError, Result};
use crate::ft::{FtCalibration, FtReading};

/// One robot station: where the flange is and where the board is seen from it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Station {
    /// Flange frame → robot base frame (what FK reports).
    pub base_from_flange: Isometry3<f64>,
    /// Board frame → camera frame, true.
    pub camera_from_board: Isometry3<f64>,
}

/// The truth of a calibration scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SyntheticRig {
    /// The camera's true intrinsics.
    pub intrinsics: Intrinsics,
    /// The target.
    pub board: Checkerboard,
    /// Board frame → base frame: the board lies on the table, its z axis pointing down into it.
    pub base_from_board: Isometry3<f64>,
    /// Camera frame → flange frame: the true hand-eye transform X.
    pub flange_from_camera: Isometry3<f64>,
    /// The stations.
    pub stations: Vec<Station>,
}

/// A 640 × 480 camera with a 56° horizontal field of view and moderate barrel distortion.
pub fn truth_intrinsics() -> Intrinsics {
    Intrinsics {
        width_px: 640,
        height_px: 480,
        fx: 600.0,
        fy: 602.0,
        cx: 322.5,
        cy: 238.4,
        distortion: Distortion { k1: -0.12, k2: 0.06, p1: 0.0008, p2: -0.0006, k3: 0.0 },
    }
}

impl SyntheticRig {
    /// A rig with `views` stations drawn from `rng`: the camera 0.30–0.45 m from the board's
    /// centre, tilted 10–45° from its normal towards any side, rolled up to ±30°, every corner and
    /// the squares round the grid inside the image.
    pub fn new(views: usize, rng: &mut impl Rng) -> Result<SyntheticRig> {
        let intrinsics = truth_intrinsics();
        let board = Checkerboard::default();
        let base_from_board = Isometry3::from_parts(
            Translation3::new(0.35, -0.05, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3)
                * UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
        );
        let flange_from_camera = Isometry3::from_parts(
            Translation3::new(0.012, -0.068, 0.045),
            UnitQuaternion::from_euler_angles(0.12, -0.08, std::f64::consts::FRAC_PI_2),
        );
        let centre = Vector3::new(
            (board.cols - 1) as f64 * board.square_m / 2.0,
            (board.rows - 1) as f64 * board.square_m / 2.0,
            0.0,
        );
        let s = board.square_m;
        let outline = [
            nalgebra::Point3::new(-s, -s, 0.0),
            nalgebra::Point3::new(board.cols as f64 * s, -s, 0.0),
            nalgebra::Point3::new(board.cols as f64 * s, board.rows as f64 * s, 0.0),
            nalgebra::Point3::new(-s, board.rows as f64 * s, 0.0),
        ];
        let mut stations = Vec::with_capacity(views);
        for view in 0..views {
            let mut tries = 0;
            let camera_from_board = loop {
                tries += 1;
                if tries > 10_000 {
                    return Err(CalibError::Degenerate {
                        what: "synthetic rig",
                        reason: format!("view {view}: no camera pose sees the whole board"),
                    });
                }
                let tilt = rng.random_range(10.0_f64..45.0).to_radians();
                let azimuth = rng.random_range(0.0..std::f64::consts::TAU);
                let distance = rng.random_range(0.30..0.45);
                let roll = rng.random_range(-30.0_f64..30.0).to_radians();
                let aim = centre + Vector3::new(rng.random_range(-0.02..0.02), rng.random_range(-0.02..0.02), 0.0);
                // The camera sits on the board's front (−z) side.
                let direction = Vector3::new(tilt.sin() * azimuth.cos(), tilt.sin() * azimuth.sin(), -tilt.cos());
                let position = centre + distance * direction;
                let z = (aim - position).normalize();
                let x = (Vector3::x() - Vector3::x().dot(&z) * z).normalize();
                let x = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(z), roll) * x;
                let y = z.cross(&x);
                let rotation = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, y, z]));
                let board_from_camera = Isometry3::from_parts(
                    Translation3::from(position),
                    UnitQuaternion::from_rotation_matrix(&rotation),
                );
                let camera_from_board = board_from_camera.inverse();
                let corners_inside = board.object_points().iter().chain(outline.iter()).all(|p| {
                    intrinsics.project(&(camera_from_board * p)).is_some_and(|px| intrinsics.contains(&px, 8.0))
                });
                if corners_inside {
                    break camera_from_board;
                }
            };
            let base_from_flange = base_from_board * camera_from_board.inverse() * flange_from_camera.inverse();
            stations.push(Station { base_from_flange, camera_from_board });
        }
        Ok(SyntheticRig { intrinsics, board, base_from_board, flange_from_camera, stations })
    }

    /// Replaces the flange poses (e.g. with what FK reports after inverse kinematics reached
    /// them) and recomputes where the board is seen from each.
    pub fn set_flange_poses(&mut self, poses: &[Isometry3<f64>]) -> Result<()> {
        if poses.len() != self.stations.len() {
            return Err(CalibError::LengthMismatch {
                what: "synthetic rig",
                left_name: "flange poses",
                left: poses.len(),
                right_name: "stations",
                right: self.stations.len(),
            });
        }
        for (station, pose) in self.stations.iter_mut().zip(poses) {
            station.base_from_flange = *pose;
            station.camera_from_board = (pose * self.flange_from_camera).inverse() * self.base_from_board;
        }
        Ok(())
    }

    /// The true image positions of every view's corners (no detector, no noise).
    pub fn projected_corners(&self) -> Vec<Vec<Point2<f64>>> {
        let object = self.board.object_points();
        self.stations
            .iter()
            .map(|s| object.iter().filter_map(|p| self.intrinsics.project(&(s.camera_from_board * p))).collect())
            .collect()
    }
}

/// The F/T truth used by the synthetic runs: a 0.85 kg gripper whose centre of mass is 55 mm
/// out along the tool axis, and a bias of a few newtons.
pub fn truth_ft() -> FtCalibration {
    FtCalibration {
        force_bias_n: [1.2, -0.8, 2.5],
        torque_bias_nm: [0.05, -0.03, 0.02],
        payload_mass_kg: 0.85,
        payload_com_m: [0.002, -0.004, 0.055],
    }
}

/// `count` readings at random orientations (uniform over rotations), with Gaussian noise of
/// `force_noise_n` and `torque_noise_nm` per axis.
pub fn ft_readings(
    truth: &FtCalibration,
    gravity: &Vector3<f64>,
    count: usize,
    force_noise_n: f64,
    torque_noise_nm: f64,
    rng: &mut impl Rng,
) -> Result<Vec<FtReading>> {
    let normal = |sigma: f64, field: &str| {
        Normal::new(0.0, sigma).map_err(|_| CalibError::InvalidParameter {
            field: field.into(),
            reason: format!("must be a finite standard deviation ≥ 0, got {sigma}"),
        })
    };
    let (force_noise, torque_noise) =
        (normal(force_noise_n, "force_noise_n")?, normal(torque_noise_nm, "torque_noise_nm")?);
    let mut readings = Vec::with_capacity(count);
    for _ in 0..count {
        // A normalized 4-D Gaussian is a uniformly random unit quaternion.
        let q: [f64; 4] = std::array::from_fn(|_| StandardNormal.sample(rng));
        let rotation = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
        let (force, torque) = truth.predict(&rotation, gravity);
        let force_n = force + Vector3::from_fn(|_, _| force_noise.sample(rng));
        let torque_nm = torque + Vector3::from_fn(|_, _| torque_noise.sample(rng));
        readings.push(FtReading { base_from_sensor: rotation, force_n, torque_nm });
    }
    Ok(readings)
}
