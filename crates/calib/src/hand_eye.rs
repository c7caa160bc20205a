//! Hand-eye calibration of a wrist camera (eye-in-hand), AX = XB.
//!
//! With F_i the flange pose in the robot base (from FK), X the camera pose in the flange (the
//! unknown) and C_i the board pose in the camera (from the camera calibration's extrinsics), the
//! board stays put: F_i·X·C_i = W for every station. Between stations i and j this gives
//! A·X = X·B with A = F_i⁻¹F_j and B = C_i·C_j⁻¹.
//!
//! The start is Park & Martin's ("Robot sensor calibration: solving AX = XB on the Euclidean
//! group", IEEE T-RA 10(5), 1994): the rotation axes satisfy α = R_X·β, so R_X is the rotation
//! that best aligns the β's with the α's — solved here as the orthogonal Procrustes problem
//! (SVD of Σ α βᵀ), which equals their (MᵀM)^(−½)Mᵀ when that exists and also works with
//! rotations about only two axes; then t_X from the stacked (R_A − I)·t_X = R_X·t_B − t_A.
//! The refinement moves X and W together to bring the board's corners, carried round every
//! station's chain F_i·X·C_i, onto W's (a residual in metres, so rotation and translation need
//! no hand-set weights).

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};

use crate::error::{CalibError, Result};
use crate::lm::{LmSettings, minimize};
use crate::zhang::{pose_from_params, pose_to_params};

const WHAT: &str = "hand-eye calibration";

/// The result of [`calibrate_hand_eye`].
#[derive(Clone, Debug, PartialEq)]
pub struct HandEyeCalibration {
    /// Camera frame → flange frame: X (refined).
    pub flange_from_camera: Isometry3<f64>,
    /// Park–Martin's closed-form X, before refinement.
    pub park_martin: Isometry3<f64>,
    /// Board frame → robot base frame: W (refined).
    pub base_from_board: Isometry3<f64>,
    /// RMS distance between a target point carried round a station's chain and where W puts it (m).
    pub rms_residual_m: f64,
}

/// Park–Martin's closed-form X from station poses (≥ 3 stations whose relative rotations are
/// about at least two different axes).
pub fn park_martin(
    base_from_flange: &[Isometry3<f64>],
    camera_from_board: &[Isometry3<f64>],
) -> Result<Isometry3<f64>> {
    check_inputs(base_from_flange, camera_from_board)?;
    let n = base_from_flange.len();
    let mut pairs = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let a = base_from_flange[i].inverse() * base_from_flange[j];
            let b = camera_from_board[i] * camera_from_board[j].inverse();
            pairs.push((a, b));
        }
    }
    let mut m = Matrix3::zeros();
    let mut useful = 0;
    for (a, b) in &pairs {
        let (alpha, beta) = (a.rotation.scaled_axis(), b.rotation.scaled_axis());
        // A motion without rotation says nothing about R_X.
        if alpha.norm() > 1e-6 {
            useful += 1;
        }
        m += alpha * beta.transpose();
    }
    let degenerate = |reason: &str| CalibError::Degenerate { what: WHAT, reason: reason.into() };
    if useful == 0 {
        return Err(degenerate("the flange never rotates between stations"));
    }
    let svd = m.svd(true, true);
    let sigma = svd.singular_values;
    let mut order = [0, 1, 2];
    order.sort_by(|&p, &q| sigma[q].total_cmp(&sigma[p]));
    if sigma[order[1]] <= 1e-6 * sigma[order[0]] {
        return Err(degenerate(
            "every rotation between stations is about one axis; X's rotation about it is unobservable",
        ));
    }
    let (u, v_t) = (svd.u.ok_or_else(|| degenerate("SVD failed"))?, svd.v_t.ok_or_else(|| degenerate("SVD failed"))?);
    let d = (u * v_t).determinant().signum();
    let r = u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * v_t;
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    // Translation: (R_A − I)·t_X = R_X·t_B − t_A, stacked over the pairs.
    let mut lhs = DMatrix::<f64>::zeros(3 * pairs.len(), 3);
    let mut rhs = DVector::<f64>::zeros(3 * pairs.len());
    for (k, (a, b)) in pairs.iter().enumerate() {
        let ra = a.rotation.to_rotation_matrix().into_inner() - Matrix3::identity();
        let right = rotation * b.translation.vector - a.translation.vector;
        lhs.view_mut((3 * k, 0), (3, 3)).copy_from(&ra);
        rhs.rows_mut(3 * k, 3).copy_from(&right);
    }
    let svd = lhs.svd(true, true);
    let t = svd.solve(&rhs, 1e-10).map_err(|_| degenerate("the translation system has no solution"))?;
    let translation = Vector3::new(t[0], t[1], t[2]);
    Ok(Isometry3::from_parts(translation.into(), rotation))
}

fn check_inputs(base_from_flange: &[Isometry3<f64>], camera_from_board: &[Isometry3<f64>]) -> Result<()> {
    if base_from_flange.len() != camera_from_board.len() {
        return Err(CalibError::LengthMismatch {
            what: WHAT,
            left_name: "flange poses",
            left: base_from_flange.len(),
            right_name: "camera-to-board poses",
            right: camera_from_board.len(),
        });
    }
    if base_from_flange.len() < 3 {
        return Err(CalibError::TooFewViews { what: WHAT, needed: 3, got: base_from_flange.len(), unit: "stations" });
    }
    let finite = |p: &Isometry3<f64>| {
        p.translation.vector.iter().all(|v| v.is_finite()) && p.rotation.coords.iter().all(|v| v.is_finite())
    };
    if let Some(index) = base_from_flange.iter().zip(camera_from_board).position(|(f, c)| !finite(f) || !finite(c)) {
        return Err(CalibError::InvalidParameter {
            field: format!("station {index}"),
            reason: "a pose has a non-finite component".into(),
        });
    }
    Ok(())
}

/// Hand-eye calibration: Park–Martin, then Levenberg–Marquardt over X and W on `target_points`
/// (points fixed to the board, m: e.g. its corners).
pub fn calibrate_hand_eye(
    base_from_flange: &[Isometry3<f64>],
    camera_from_board: &[Isometry3<f64>],
    target_points: &[Point3<f64>],
) -> Result<HandEyeCalibration> {
    let start = park_martin(base_from_flange, camera_from_board)?;
    if target_points.is_empty() {
        return Err(CalibError::InvalidParameter {
            field: "target_points".into(),
            reason: "the refinement needs at least one point on the board".into(),
        });
    }
    let w0 = base_from_flange[0] * start * camera_from_board[0];
    let mut x0 = pose_to_params(&start).to_vec();
    x0.extend_from_slice(&pose_to_params(&w0));
    let f = |x: &DVector<f64>| {
        let (x_pose, w_pose) = (pose_from_params(&x.as_slice()[..6]), pose_from_params(&x.as_slice()[6..]));
        let mut r = DVector::zeros(3 * target_points.len() * base_from_flange.len());
        let mut k = 0;
        for (flange, camera) in base_from_flange.iter().zip(camera_from_board) {
            let chain = flange * x_pose * camera;
            for p in target_points {
                let e = chain * p - w_pose * p;
                r.rows_mut(k, 3).copy_from(&e);
                k += 3;
            }
        }
        r
    };
    let outcome = minimize(f, DVector::from_vec(x0), LmSettings::default());
    let flange_from_camera = pose_from_params(&outcome.x.as_slice()[..6]);
    let base_from_board = pose_from_params(&outcome.x.as_slice()[6..]);
    let count = target_points.len() * base_from_flange.len();
    let rms_residual_m = (outcome.residuals.norm_squared() / count as f64).sqrt();
    Ok(HandEyeCalibration { flange_from_camera, park_martin: start, base_from_board, rms_residual_m })
}

/// Translation (m) and rotation (°) between two poses: how far an estimate is from the truth.
pub fn pose_error(estimate: &Isometry3<f64>, truth: &Isometry3<f64>) -> (f64, f64) {
    let translation = (estimate.translation.vector - truth.translation.vector).norm();
    let rotation = (estimate.rotation.inverse() * truth.rotation).angle().to_degrees();
    (translation, rotation)
}
