//! Small, numerically careful helpers on poses and rotations.

use nalgebra::{Isometry3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};

/// Builds a pose from a position (m) and URDF roll-pitch-yaw angles (rad).
///
/// URDF's `rpy` is roll about x, then pitch about y, then yaw about z, all about the *fixed*
/// axes, i.e. `R = Rz(yaw) * Ry(pitch) * Rx(roll)`; nalgebra's `from_euler_angles` is the same.
pub fn pose_from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// Roll, pitch and yaw (rad) of a pose's rotation, in URDF's convention (see [`pose_from_xyz_rpy`]).
pub fn rpy_of(pose: &Isometry3<f64>) -> [f64; 3] {
    let (roll, pitch, yaw) = pose.rotation.euler_angles();
    [roll, pitch, yaw]
}

/// The pose as a row-major 4×4 homogeneous matrix.
pub fn matrix_rows(pose: &Isometry3<f64>) -> [[f64; 4]; 4] {
    let m: Matrix4<f64> = pose.to_homogeneous();
    let mut rows = [[0.0; 4]; 4];
    for (r, row) in rows.iter_mut().enumerate() {
        for (c, value) in row.iter_mut().enumerate() {
            *value = m[(r, c)];
        }
    }
    rows
}

/// Rotation vector (axis × angle, rad) of a unit quaternion, accurate for tiny angles.
///
/// nalgebra's `scaled_axis` goes through `acos(w)`, which loses half the digits near the
/// identity (an error of 1e-9 rad reads as ~1e-8); `2·atan2(|v|, w)` keeps them all.
pub fn rotation_vector(rotation: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = rotation.quaternion();
    // q and -q are the same rotation; pick the one with w >= 0 so the angle is in [0, π].
    let (w, v) = if q.w < 0.0 { (-q.w, -q.imag()) } else { (q.w, q.imag()) };
    let sin_half = v.norm();
    if sin_half == 0.0 {
        return Vector3::zeros();
    }
    let angle = 2.0 * sin_half.atan2(w);
    v * (angle / sin_half)
}

/// Angle (rad) of the rotation taking `a` to `b`, accurate near zero.
pub fn rotation_error_rad(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    rotation_vector(&(b * a.inverse())).norm()
}

/// Angle (rad) between two rotation matrices, accurate near zero: ‖Ra − Rb‖_F = 2√2·sin(θ/2).
pub fn rotation_matrix_error_rad(a: &Rotation3<f64>, b: &Rotation3<f64>) -> f64 {
    let frobenius = (a.matrix() - b.matrix()).norm();
    2.0 * (frobenius / (2.0 * std::f64::consts::SQRT_2)).min(1.0).asin()
}

/// Position error (m) and orientation error (rad) between two poses.
pub fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let position = (a.translation.vector - b.translation.vector).norm();
    (position, rotation_error_rad(&a.rotation, &b.rotation))
}

/// Wraps an angle into (−π, π].
pub(crate) fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut a = angle.rem_euclid(TAU);
    if a > PI {
        a -= TAU;
    }
    a
}

#[cfg(test)]
mod unit {
    use super::*;

    #[test]
    fn rotation_vector_is_accurate_for_tiny_angles() {
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 3e-12);
        let v = rotation_vector(&q);
        assert!((v.z - 3e-12).abs() < 1e-24, "{v:?}");
        let big = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 3.0);
        assert!((rotation_vector(&big).x - 3.0).abs() < 1e-14);
    }

    #[test]
    fn matrix_error_matches_angle() {
        let a = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.3);
        let b = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.3 + 1e-10);
        assert!((rotation_matrix_error_rad(&a, &b) - 1e-10).abs() < 1e-15);
    }

    #[test]
    fn wrap_angle_range() {
        use std::f64::consts::PI;
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
    }
}
