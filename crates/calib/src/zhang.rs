//! Camera calibration from views of a planar target (Zhang, "A flexible new technique for
//! camera calibration", IEEE TPAMI 22(11), 2000): one homography per view, the closed-form
//! intrinsics from the image of the absolute conic, the extrinsics per view, then
//! Levenberg–Marquardt over all intrinsics, distortion and poses.

use nalgebra::{
    DMatrix, DVector, Isometry3, Matrix3, Point2, Point3, Rotation3, Translation3, UnitQuaternion, Vector3,
};
use serde::Serialize;

use crate::board::Checkerboard;
use crate::camera::{Distortion, Intrinsics};
use crate::error::{CalibError, Result};
use crate::homography::{fit_homography, null_vector};
use crate::lm::{LmSettings, minimize};

const WHAT: &str = "camera calibration";

/// The closed-form estimate (no distortion) of Zhang's §3.1, before refinement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ClosedFormIntrinsics {
    /// Focal length along x (px).
    pub fx: f64,
    /// Focal length along y (px).
    pub fy: f64,
    /// Principal point x (px).
    pub cx: f64,
    /// Principal point y (px).
    pub cy: f64,
    /// Skew γ (px); a real camera's is ≈ 0 and the refinement fixes it at 0.
    pub skew: f64,
}

/// The result of [`calibrate_camera`].
#[derive(Clone, Debug, PartialEq)]
pub struct CameraCalibration {
    /// Refined intrinsics and distortion.
    pub intrinsics: Intrinsics,
    /// The closed-form start.
    pub closed_form: ClosedFormIntrinsics,
    /// Board frame → camera frame, one per view.
    pub camera_from_board: Vec<Isometry3<f64>>,
    /// RMS reprojection error over all corners (px): √(Σ‖e‖² / N), as OpenCV reports it.
    pub rms_px: f64,
    /// Levenberg–Marquardt iterations taken.
    pub iterations: usize,
}

/// Zhang's closed-form intrinsics from plane-to-image homographies (needs ≥ 3 views in general
/// position).
pub fn closed_form_intrinsics(homographies: &[Matrix3<f64>]) -> Result<ClosedFormIntrinsics> {
    if homographies.len() < 3 {
        return Err(CalibError::TooFewViews { what: WHAT, needed: 3, got: homographies.len(), unit: "views" });
    }
    // v_ij of Zhang's eq. (8), with h_i the i-th column of H.
    let v = |h: &Matrix3<f64>, i: usize, j: usize| -> [f64; 6] {
        let (hi, hj) = (h.column(i), h.column(j));
        [
            hi[0] * hj[0],
            hi[0] * hj[1] + hi[1] * hj[0],
            hi[1] * hj[1],
            hi[2] * hj[0] + hi[0] * hj[2],
            hi[2] * hj[1] + hi[1] * hj[2],
            hi[2] * hj[2],
        ]
    };
    let mut system = DMatrix::<f64>::zeros(2 * homographies.len(), 6);
    for (k, h) in homographies.iter().enumerate() {
        // Scale each H to unit norm so that every view weighs the same.
        let h = h / h.norm();
        let (v12, v11, v22) = (v(&h, 0, 1), v(&h, 0, 0), v(&h, 1, 1));
        for c in 0..6 {
            system[(2 * k, c)] = v12[c];
            system[(2 * k + 1, c)] = v11[c] - v22[c];
        }
    }
    let degenerate = |reason: &str| CalibError::Degenerate { what: WHAT, reason: reason.into() };
    let b = null_vector(system).ok_or_else(|| {
        degenerate("the views do not determine the absolute conic (are the board's poses all parallel?)")
    })?;
    let (b11, b12, b22, b13, b23, b33) = (b[0], b[1], b[2], b[3], b[4], b[5]);
    // Zhang's appendix B.
    let denominator = b11 * b22 - b12 * b12;
    if denominator.abs() < 1e-300 || b11.abs() < 1e-300 {
        return Err(degenerate("the image of the absolute conic is singular"));
    }
    let cy = (b12 * b13 - b11 * b23) / denominator;
    let lambda = b33 - (b13 * b13 + cy * (b12 * b13 - b11 * b23)) / b11;
    let alpha2 = lambda / b11;
    let beta2 = lambda * b11 / denominator;
    if !(alpha2 > 0.0 && beta2 > 0.0) {
        return Err(degenerate("the image of the absolute conic is not positive definite (poses too alike, or noise)"));
    }
    let (fx, fy) = (alpha2.sqrt(), beta2.sqrt());
    let skew = -b12 * fx * fx * fy / lambda;
    let cx = skew * cy / fy - b13 * fx * fx / lambda;
    let result = ClosedFormIntrinsics { fx, fy, cx, cy, skew };
    if [fx, fy, cx, cy, skew].iter().all(|v| v.is_finite()) {
        Ok(result)
    } else {
        Err(degenerate("the closed form gave non-finite intrinsics"))
    }
}

/// The board pose of one view from its homography and K (Zhang §3.1): r1 = λK⁻¹h1,
/// r2 = λK⁻¹h2, r3 = r1 × r2, t = λK⁻¹h3, made orthonormal by SVD.
pub fn pose_from_homography(k: &Matrix3<f64>, h: &Matrix3<f64>) -> Option<Isometry3<f64>> {
    let k_inv = k.try_inverse()?;
    let (a1, a2, a3) = (k_inv * h.column(0), k_inv * h.column(1), k_inv * h.column(2));
    let mut lambda = 1.0 / a1.norm();
    // The homography's sign is arbitrary: the board must lie in front of the camera.
    if (lambda * a3).z < 0.0 {
        lambda = -lambda;
    }
    let (r1, r2) = (lambda * a1, lambda * a2);
    let r3 = r1.cross(&r2);
    let t = lambda * a3;
    let q = Matrix3::from_columns(&[r1, r2, r3]);
    let svd = q.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let mut r = u * v_t;
    if r.determinant() < 0.0 {
        let mut u = u;
        u.column_mut(2).neg_mut();
        r = u * v_t;
    }
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Some(Isometry3::from_parts(Translation3::from(t), rotation))
}

/// Packs a pose as (rotation vector, translation).
pub(crate) fn pose_to_params(pose: &Isometry3<f64>) -> [f64; 6] {
    let r = pose.rotation.scaled_axis();
    let t = pose.translation.vector;
    [r.x, r.y, r.z, t.x, t.y, t.z]
}

/// Unpacks a pose from (rotation vector, translation).
pub(crate) fn pose_from_params(p: &[f64]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[3], p[4], p[5]),
        UnitQuaternion::from_scaled_axis(Vector3::new(p[0], p[1], p[2])),
    )
}

fn intrinsics_from_params(width_px: u32, height_px: u32, p: &[f64]) -> Intrinsics {
    Intrinsics {
        width_px,
        height_px,
        fx: p[0],
        fy: p[1],
        cx: p[2],
        cy: p[3],
        distortion: Distortion::from_array([p[4], p[5], p[6], p[7], p[8]]),
    }
}

/// Reprojection residuals (px) of every corner of every view, x then y.
fn residuals(
    intrinsics: &Intrinsics,
    poses: &[Isometry3<f64>],
    object: &[Point3<f64>],
    views: &[Vec<Point2<f64>>],
) -> DVector<f64> {
    let n: usize = views.iter().map(Vec::len).sum();
    let mut r = DVector::zeros(2 * n);
    let mut k = 0;
    for (pose, view) in poses.iter().zip(views) {
        for (p, observed) in object.iter().zip(view) {
            // A point behind the camera gets a large residual instead of a NaN.
            let projected = intrinsics.project(&(pose * p)).unwrap_or(Point2::new(1e6, 1e6));
            r[k] = projected.x - observed.x;
            r[k + 1] = projected.y - observed.y;
            k += 2;
        }
    }
    r
}

/// Calibrates a camera from the board's corners in each view (in the order of
/// [`Checkerboard::object_points`]). Needs ≥ 3 views in general position.
pub fn calibrate_camera(
    board: &Checkerboard,
    views: &[Vec<Point2<f64>>],
    width_px: u32,
    height_px: u32,
) -> Result<CameraCalibration> {
    board.validate()?;
    if views.len() < 3 {
        return Err(CalibError::TooFewViews { what: WHAT, needed: 3, got: views.len(), unit: "views" });
    }
    let object = board.object_points();
    let plane: Vec<Point2<f64>> = object.iter().map(|p| Point2::new(p.x, p.y)).collect();
    let mut homographies = Vec::with_capacity(views.len());
    for (index, view) in views.iter().enumerate() {
        if view.len() != object.len() {
            return Err(CalibError::InvalidParameter {
                field: format!("view {index}"),
                reason: format!(
                    "has {} corners, the {}×{} board has {}",
                    view.len(),
                    board.cols,
                    board.rows,
                    object.len()
                ),
            });
        }
        if view.iter().any(|p| !(p.x.is_finite() && p.y.is_finite())) {
            return Err(CalibError::InvalidParameter {
                field: format!("view {index}"),
                reason: "a corner has a non-finite coordinate".into(),
            });
        }
        let h = fit_homography(&plane, view).ok_or_else(|| CalibError::Degenerate {
            what: WHAT,
            reason: format!("view {index}: the corners do not determine a homography (collinear or coincident)"),
        })?;
        homographies.push(h);
    }
    let closed_form = closed_form_intrinsics(&homographies)?;
    let k = Matrix3::new(closed_form.fx, 0.0, closed_form.cx, 0.0, closed_form.fy, closed_form.cy, 0.0, 0.0, 1.0);
    let mut x0 = vec![closed_form.fx, closed_form.fy, closed_form.cx, closed_form.cy, 0.0, 0.0, 0.0, 0.0, 0.0];
    for (index, h) in homographies.iter().enumerate() {
        let pose = pose_from_homography(&k, h).ok_or_else(|| CalibError::Degenerate {
            what: WHAT,
            reason: format!("view {index}: no pose from the homography"),
        })?;
        x0.extend_from_slice(&pose_to_params(&pose));
    }
    let unpack = |x: &DVector<f64>| -> (Intrinsics, Vec<Isometry3<f64>>) {
        let intrinsics = intrinsics_from_params(width_px, height_px, &x.as_slice()[..9]);
        let poses = x.as_slice()[9..].chunks(6).map(pose_from_params).collect();
        (intrinsics, poses)
    };
    let outcome = minimize(
        |x| {
            let (intrinsics, poses) = unpack(x);
            residuals(&intrinsics, &poses, &object, views)
        },
        DVector::from_vec(x0),
        LmSettings::default(),
    );
    let (intrinsics, camera_from_board) = unpack(&outcome.x);
    let n: usize = views.iter().map(Vec::len).sum();
    let rms_px = (outcome.residuals.norm_squared() / n as f64).sqrt();
    if !rms_px.is_finite() || intrinsics.fx <= 0.0 || intrinsics.fy <= 0.0 {
        return Err(CalibError::Degenerate { what: WHAT, reason: "the refinement diverged".into() });
    }
    Ok(CameraCalibration { intrinsics, closed_form, camera_from_board, rms_px, iterations: outcome.iterations })
}
