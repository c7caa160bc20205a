//! Calibration with known truth, as a robot does before it trusts a camera or a force sensor:
//!
//! - **camera intrinsics** by Zhang's method ([`calibrate_camera`]): a pinhole camera with
//!   Brown–Conrady distortion, from a checkerboard's corners found in images by a real detector
//!   ([`detect_corners`]: saddle response, ring test, `cornerSubPix`-style refinement, grid
//!   ordering), the images drawn by a small anti-aliasing renderer ([`BoardRenderer`]);
//! - **hand-eye calibration** of a wrist camera, AX = XB ([`calibrate_hand_eye`]: Park–Martin,
//!   then Levenberg–Marquardt);
//! - **F/T bias and payload** ([`calibrate_ft`]: linear least squares);
//! - one [`CalibrationFile`] (JSON) holding all three, loaded with errors that name the field.
//!
//! [`run_synthetic`] runs all three on seeded synthetic data and measures every error.
//!
//! ```
//! use ferrobot_calib::{SyntheticRig, calibrate_camera};
//!
//! let rig = SyntheticRig::new(6, &mut ferrobot_core::seeded_rng(1))?;
//! // Exact corners (no renderer, no detector): Zhang plus refinement recovers the truth.
//! let found = calibrate_camera(&rig.board, &rig.projected_corners(), 640, 480)?;
//! assert!((found.intrinsics.fx - rig.intrinsics.fx).abs() < 1e-6 * rig.intrinsics.fx);
//! assert!(found.rms_px < 1e-6);
//! # Ok::<(), ferrobot_calib::CalibError>(())
//! ```
#![deny(missing_docs)]

mod board;
mod camera;
mod detect;
mod error;
mod file;
mod ft;
mod hand_eye;
mod homography;
mod lm;
mod pipeline;
mod render;
mod synthetic;
mod zhang;

pub use board::Checkerboard;
pub use camera::{Distortion, Intrinsics};
pub use detect::{DetectorSettings, detect_corners};
pub use error::{CalibError, Result};
pub use file::{CalibrationFile, RigidTransform};
pub use ft::{FtCalibration, FtReading, STANDARD_GRAVITY, calibrate_ft};
pub use hand_eye::{HandEyeCalibration, calibrate_hand_eye, park_martin, pose_error};
pub use nalgebra;
pub use pipeline::{
    CameraReport, FtReport, HandEyeReport, SyntheticReport, SyntheticRun, SyntheticSettings, aims, run_synthetic,
};
pub use render::{BoardRenderer, GrayImage, RenderSettings};
pub use synthetic::{Station, SyntheticRig, ft_readings, truth_ft, truth_intrinsics};
pub use zhang::{
    CameraCalibration, ClosedFormIntrinsics, calibrate_camera, closed_form_intrinsics, pose_from_homography,
};
