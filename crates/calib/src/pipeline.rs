//! The whole calibration on synthetic data with known truth: render the board from every
//! station, detect its corners, calibrate the camera, then the hand-eye transform from the
//! camera's extrinsics and the flange poses, then the F/T sensor; measure every error.

use nalgebra::{Point2, Vector3};
use serde::Serialize;

use crate::camera::Intrinsics;
use crate::detect::{DetectorSettings, detect_corners};
use crate::error::Result;
use crate::file::{CalibrationFile, RigidTransform};
use crate::ft::{FtCalibration, STANDARD_GRAVITY, calibrate_ft};
use crate::hand_eye::{HandEyeCalibration, calibrate_hand_eye, pose_error};
use crate::render::{BoardRenderer, GrayImage, RenderSettings};
use crate::synthetic::{SyntheticRig, ft_readings, truth_ft};
use crate::zhang::{CameraCalibration, ClosedFormIntrinsics, calibrate_camera};

/// The aims of issue 21.
pub mod aims {
    /// RMS reprojection error (px).
    pub const REPROJECTION_RMS_PX: f64 = 0.3;
    /// Hand-eye translation error (mm).
    pub const HAND_EYE_TRANSLATION_MM: f64 = 2.0;
    /// Hand-eye rotation error (°).
    pub const HAND_EYE_ROTATION_DEG: f64 = 0.2;
    /// F/T force bias error (N, norm of the 3-vector).
    pub const FT_FORCE_BIAS_N: f64 = 0.05;
}

/// Knobs of a synthetic run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SyntheticSettings {
    /// Pixel noise of the rendered images (grey levels, σ of a Gaussian).
    pub noise_px: f64,
    /// Anti-aliasing samples per axis.
    pub supersampling: usize,
    /// F/T readings.
    pub ft_readings: usize,
    /// F/T force noise (N, σ per axis).
    pub ft_force_noise_n: f64,
    /// F/T torque noise (N·m, σ per axis).
    pub ft_torque_noise_nm: f64,
}

impl Default for SyntheticSettings {
    fn default() -> SyntheticSettings {
        SyntheticSettings {
            noise_px: 2.0,
            supersampling: 4,
            ft_readings: 24,
            ft_force_noise_n: 0.05,
            ft_torque_noise_nm: 0.003,
        }
    }
}

/// The camera's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CameraReport {
    /// RMS reprojection error after refinement (px).
    pub rms_px: f64,
    /// The aim (px).
    pub aim_rms_px: f64,
    /// RMS distance of the detected corners from the true projections (px).
    pub detection_rms_px: f64,
    /// (fx − truth) / truth.
    pub fx_error_relative: f64,
    /// (fy − truth) / truth.
    pub fy_error_relative: f64,
    /// cx − truth (px).
    pub cx_error_px: f64,
    /// cy − truth (px).
    pub cy_error_px: f64,
    /// Estimated − true distortion, OpenCV's order (k1, k2, p1, p2, k3).
    pub distortion_error: [f64; 5],
    /// Largest displacement between the estimated and the true distortion (px) where the board
    /// was seen: k2 and k3 trade off against each other, so their errors alone overstate the damage.
    pub distortion_max_displacement_px: f64,
    /// The estimate.
    pub estimate: Intrinsics,
    /// The truth.
    pub truth: Intrinsics,
    /// Zhang's closed form before refinement.
    pub closed_form: ClosedFormIntrinsics,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
}

/// The hand-eye figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HandEyeReport {
    /// The method.
    pub method: &'static str,
    /// ‖t − t_true‖ after refinement (mm).
    pub translation_error_mm: f64,
    /// Angle of R_trueᵀ·R after refinement (°).
    pub rotation_error_deg: f64,
    /// The same for Park–Martin's closed form (mm).
    pub park_martin_translation_error_mm: f64,
    /// The same for Park–Martin's closed form (°).
    pub park_martin_rotation_error_deg: f64,
    /// RMS residual of the board points round the chains (mm).
    pub rms_residual_mm: f64,
    /// The aims.
    pub aim_translation_mm: f64,
    /// The aims.
    pub aim_rotation_deg: f64,
}

/// The F/T figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FtReport {
    /// ‖b_f − truth‖ (N).
    pub force_bias_error_n: f64,
    /// ‖b_τ − truth‖ (N·m).
    pub torque_bias_error_nm: f64,
    /// m − truth (kg).
    pub mass_error_kg: f64,
    /// ‖c − truth‖ (mm).
    pub com_error_mm: f64,
    /// The aim (N).
    pub aim_force_bias_n: f64,
    /// Readings used.
    pub readings: usize,
    /// The estimate.
    pub estimate: FtCalibration,
}

/// The figures of one run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SyntheticReport {
    /// Views (stations).
    pub views: usize,
    /// Pixel noise (grey levels).
    pub noise_px: f64,
    /// Camera.
    pub camera: CameraReport,
    /// Hand-eye.
    pub hand_eye: HandEyeReport,
    /// F/T.
    pub ft: FtReport,
    /// Whether every aim is met.
    pub all_aims_met: bool,
}

/// Everything a run produced.
#[derive(Clone, Debug)]
pub struct SyntheticRun {
    /// The figures.
    pub report: SyntheticReport,
    /// The calibration file.
    pub file: CalibrationFile,
    /// The rendered images.
    pub images: Vec<GrayImage>,
    /// The detected corners per view.
    pub corners: Vec<Vec<Point2<f64>>>,
    /// The camera calibration.
    pub camera: CameraCalibration,
    /// The hand-eye calibration.
    pub hand_eye: HandEyeCalibration,
}

/// Largest pixel displacement between two distortion models over the part of the image the
/// board covered (normalized radius up to `max_radius`): beyond it a fit extrapolates.
fn distortion_displacement(estimate: &Intrinsics, truth: &Intrinsics, max_radius: f64) -> f64 {
    let mut worst = 0.0_f64;
    let mut other = *estimate;
    (other.fx, other.fy, other.cx, other.cy) = (truth.fx, truth.fy, truth.cx, truth.cy);
    for iy in 0..=48 {
        for ix in 0..=64 {
            let pixel = Point2::new(
                f64::from(truth.width_px - 1) * ix as f64 / 64.0,
                f64::from(truth.height_px - 1) * iy as f64 / 48.0,
            );
            let ray = truth.unproject(pixel);
            if ray.norm() > max_radius {
                continue;
            }
            if let Some(p) = other.project(&nalgebra::Point3::new(ray.x, ray.y, 1.0)) {
                worst = worst.max((p - pixel).norm());
            }
        }
    }
    worst
}

/// Runs the three calibrations on `rig` (whose stations may come from a robot's FK), the
/// images and F/T readings drawn from `rng`.
pub fn run_synthetic(
    rig: &SyntheticRig,
    settings: &SyntheticSettings,
    rng: &mut impl rand::Rng,
) -> Result<SyntheticRun> {
    let render_settings = RenderSettings {
        supersampling: settings.supersampling,
        noise_sigma: settings.noise_px,
        ..RenderSettings::default()
    };
    let renderer = BoardRenderer::new(rig.intrinsics, rig.board, render_settings)?;
    let images: Vec<GrayImage> = rig.stations.iter().map(|s| renderer.render(&s.camera_from_board, rng)).collect();
    let detector = DetectorSettings::default();
    let corners = images
        .iter()
        .enumerate()
        .map(|(view, image)| detect_corners(view, image, &rig.board, &detector))
        .collect::<Result<Vec<_>>>()?;
    let truth_corners = rig.projected_corners();
    let (mut squared, mut count) = (0.0, 0usize);
    for (found, truth) in corners.iter().zip(&truth_corners) {
        for (a, b) in found.iter().zip(truth) {
            squared += (a - b).norm_squared();
            count += 1;
        }
    }
    let detection_rms_px = (squared / count.max(1) as f64).sqrt();
    let max_radius = corners.iter().flatten().map(|p| rig.intrinsics.unproject(*p).norm()).fold(0.0, f64::max);
    let camera = calibrate_camera(&rig.board, &corners, rig.intrinsics.width_px, rig.intrinsics.height_px)?;
    let (estimate, truth) = (camera.intrinsics, rig.intrinsics);
    let camera_report = CameraReport {
        rms_px: camera.rms_px,
        aim_rms_px: aims::REPROJECTION_RMS_PX,
        detection_rms_px,
        fx_error_relative: (estimate.fx - truth.fx) / truth.fx,
        fy_error_relative: (estimate.fy - truth.fy) / truth.fy,
        cx_error_px: estimate.cx - truth.cx,
        cy_error_px: estimate.cy - truth.cy,
        distortion_error: std::array::from_fn(|k| estimate.distortion.to_array()[k] - truth.distortion.to_array()[k]),
        distortion_max_displacement_px: distortion_displacement(&estimate, &truth, max_radius),
        estimate,
        truth,
        closed_form: camera.closed_form,
        iterations: camera.iterations,
    };

    let flanges: Vec<_> = rig.stations.iter().map(|s| s.base_from_flange).collect();
    let hand_eye = calibrate_hand_eye(&flanges, &camera.camera_from_board, &rig.board.object_points())?;
    let (t_err, r_err) = pose_error(&hand_eye.flange_from_camera, &rig.flange_from_camera);
    let (pm_t, pm_r) = pose_error(&hand_eye.park_martin, &rig.flange_from_camera);
    let hand_eye_report = HandEyeReport {
        method: "Park–Martin (rotation by orthogonal Procrustes), then Levenberg–Marquardt on X and the board pose",
        translation_error_mm: t_err * 1e3,
        rotation_error_deg: r_err,
        park_martin_translation_error_mm: pm_t * 1e3,
        park_martin_rotation_error_deg: pm_r,
        rms_residual_mm: hand_eye.rms_residual_m * 1e3,
        aim_translation_mm: aims::HAND_EYE_TRANSLATION_MM,
        aim_rotation_deg: aims::HAND_EYE_ROTATION_DEG,
    };

    let gravity = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY);
    let ft_truth = truth_ft();
    let readings = ft_readings(
        &ft_truth,
        &gravity,
        settings.ft_readings,
        settings.ft_force_noise_n,
        settings.ft_torque_noise_nm,
        rng,
    )?;
    let ft = calibrate_ft(&readings, &gravity)?;
    let norm3 = |a: [f64; 3], b: [f64; 3]| Vector3::from(a).metric_distance(&Vector3::from(b));
    let ft_report = FtReport {
        force_bias_error_n: norm3(ft.force_bias_n, ft_truth.force_bias_n),
        torque_bias_error_nm: norm3(ft.torque_bias_nm, ft_truth.torque_bias_nm),
        mass_error_kg: ft.payload_mass_kg - ft_truth.payload_mass_kg,
        com_error_mm: norm3(ft.payload_com_m, ft_truth.payload_com_m) * 1e3,
        aim_force_bias_n: aims::FT_FORCE_BIAS_N,
        readings: readings.len(),
        estimate: ft,
    };
    let all_aims_met = camera_report.rms_px <= aims::REPROJECTION_RMS_PX
        && hand_eye_report.translation_error_mm <= aims::HAND_EYE_TRANSLATION_MM
        && hand_eye_report.rotation_error_deg <= aims::HAND_EYE_ROTATION_DEG
        && ft_report.force_bias_error_n <= aims::FT_FORCE_BIAS_N;
    let file = CalibrationFile { camera: estimate, hand_eye: RigidTransform::from(&hand_eye.flange_from_camera), ft };
    let report = SyntheticReport {
        views: rig.stations.len(),
        noise_px: settings.noise_px,
        camera: camera_report,
        hand_eye: hand_eye_report,
        ft: ft_report,
        all_aims_met,
    };
    Ok(SyntheticRun { report, file, images, corners, camera, hand_eye })
}
