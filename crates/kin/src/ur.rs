//! Closed-form inverse kinematics for UR-style 6-DOF arms (all eight solutions).

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::chain::{Chain, JointKind, JointLimits};
use crate::error::KinError;
use crate::pose::{pose_error, wrap_angle};

/// Denavit–Hartenberg lengths (m) of a UR-style arm, in the standard DH convention.
///
/// The twists are fixed by the geometry: α = (π/2, 0, 0, π/2, −π/2, 0), and a1 = a4 = a5 = a6 =
/// d2 = d3 = 0. For the UR5: d1 = 0.089159, a2 = a3 = 0.425 / 0.39225 (sign depends on the x-axis
/// choice; here a2, a3 > 0), d4 = 0.10915, d5 = 0.09465, d6 = 0.0823.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UrDhParameters {
    /// Height of the shoulder above the DH base frame (m).
    pub d1: f64,
    /// Upper-arm length (m).
    pub a2: f64,
    /// Forearm length (m).
    pub a3: f64,
    /// Sideways offset of the wrist from the shoulder plane (m).
    pub d4: f64,
    /// Wrist 1 → wrist 2 offset (m).
    pub d5: f64,
    /// Wrist 2 → wrist 3 (flange) offset (m).
    pub d6: f64,
}

/// The closed-form IK of one chain with UR geometry, derived from its URDF joint origins.
///
/// Detection needs: six rotary joints; axis 1 ⟂ axis 2 and intersecting it; axes 2, 3, 4
/// parallel; axis 5 ⟂ axis 4 and intersecting it; axis 6 ⟂ axis 5 and intersecting it. From the
/// axis lines at the zero configuration the solver builds standard DH frames (z along each joint
/// axis, x along the common normals), so the URDF's base and tip frames, joint zero offsets and
/// axis signs may be anything: they become a fixed base transform, a fixed tool transform and a
/// per-joint `θ = s·q + offset`. The model is checked against the chain's FK before it is used.
///
/// The solution follows Hawkins, "Analytic Inverse Kinematics for the Universal Robots UR-5/UR-10
/// Arms" (2013), written with `atan2` everywhere so that no digits are lost to `acos` near ±1.
#[derive(Debug, Clone)]
pub struct UrKinematics {
    dh: UrDhParameters,
    /// URDF base frame → DH frame 0.
    base: Isometry3<f64>,
    /// DH frame 6 → the chain's tip link.
    tool: Isometry3<f64>,
    signs: [f64; 6],
    offsets: [f64; 6],
    limits: [JointLimits; 6],
}

/// One closed-form solution.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct UrSolution {
    /// Joint values (rad) within the chain's limits, each the representative nearest zero.
    pub joints: [f64; 6],
    /// Which branch: bit 2 = shoulder (θ1), bit 1 = wrist (θ5), bit 0 = elbow (θ3).
    pub branch: u8,
}

// Geometric tolerance for the detection checks (rad for angles between axes, m for distances):
// loose enough for URDFs that write π/2 with a handful of digits, while the FK check below
// is what guarantees the model.
const GEOMETRY_TOLERANCE: f64 = 1e-6;

impl UrKinematics {
    /// Derives the closed-form model from a chain, or says which UR condition fails.
    pub fn from_chain(chain: &Chain) -> Result<UrKinematics, KinError> {
        let fail = |reason: String| KinError::NotUrStyle {
            base: chain.base_link().to_string(),
            tip: chain.tip_link().to_string(),
            reason,
        };
        if chain.dof() != 6 {
            return Err(fail(format!("it has {} movable joints, not 6", chain.dof())));
        }
        if let Some(j) = chain.movable_joints().find(|j| j.kind == JointKind::Prismatic) {
            return Err(fail(format!("joint `{}` is prismatic", j.name)));
        }
        let zero = [0.0; 6];
        let axes = chain.joint_axes(&zero)?;
        let p: Vec<Vector3<f64>> = axes.iter().map(|a| a.point.coords).collect();
        let u: Vec<Vector3<f64>> = axes.iter().map(|a| a.direction.into_inner()).collect();
        let names = chain.joint_names();
        let perpendicular = |i: usize, j: usize| -> Result<(), KinError> {
            if u[i].dot(&u[j]).abs() > GEOMETRY_TOLERANCE {
                return Err(fail(format!(
                    "axes of `{}` and `{}` are not perpendicular (cos = {:.3e})",
                    names[i],
                    names[j],
                    u[i].dot(&u[j])
                )));
            }
            Ok(())
        };
        let intersection = |i: usize, j: usize| -> Result<Vector3<f64>, KinError> {
            let (a, b, gap) = closest_points(&p[i], &u[i], &p[j], &u[j]);
            if gap > GEOMETRY_TOLERANCE {
                return Err(fail(format!(
                    "axes of `{}` and `{}` do not intersect (gap {gap:.3e} m)",
                    names[i], names[j]
                )));
            }
            Ok((a + b) * 0.5)
        };
        let parallel_sign = |i: usize, reference: &Vector3<f64>| -> Result<f64, KinError> {
            if u[i].cross(reference).norm() > GEOMETRY_TOLERANCE {
                return Err(fail(format!("axis of `{}` is not parallel to the shoulder-lift axis", names[i])));
            }
            Ok(u[i].dot(reference).signum())
        };

        // Frame 0 on axis 1, at the foot of the perpendicular from the URDF base origin.
        let z0 = u[0];
        let o0 = p[0] - z0 * p[0].dot(&z0);
        perpendicular(0, 1)?;
        let o1 = intersection(0, 1)?;
        let z1 = u[1];
        let x1 = z0.cross(&z1).normalize();
        let d1 = (o1 - o0).dot(&z0);
        // x0 = x1 at q = 0, so joint 1 needs no offset.
        let x0 = x1;
        let base = frame(&o0, &x0, &z0);

        // Axes 2, 3, 4 are parallel; frames 2 and 3 sit on axes 3 and 4 in the plane of o1
        // (d2 = d3 = 0), so the whole sideways offset collects in d4.
        let s3 = parallel_sign(2, &z1)?;
        let s4 = parallel_sign(3, &z1)?;
        let on_line = |i: usize, through: &Vector3<f64>| p[i] + u[i] * (through - p[i]).dot(&u[i]);
        let o2 = on_line(2, &o1);
        let a2 = (o2 - o1).norm();
        let o3 = on_line(3, &o2);
        let a3 = (o3 - o2).norm();
        if a2 < GEOMETRY_TOLERANCE || a3 < GEOMETRY_TOLERANCE {
            return Err(fail("the upper arm or forearm has zero length".into()));
        }
        let x2 = (o2 - o1) / a2;
        let x3 = (o3 - o2) / a3;

        perpendicular(3, 4)?;
        let o4 = intersection(3, 4)?;
        let z4 = u[4];
        let x4 = z1.cross(&z4).normalize();
        let d4 = (o4 - o3).dot(&z1);

        perpendicular(4, 5)?;
        let o5 = intersection(4, 5)?;
        let z5 = u[5];
        let x5 = z5.cross(&z4).normalize();
        let d5 = (o5 - o4).dot(&z4);

        let tip_zero = chain.fk(&zero)?;
        let tip_point = tip_zero.translation.vector;
        let d6 = (tip_point - o5).dot(&z5);
        let o6 = o5 + z5 * d6;
        let tool = frame(&o6, &x5, &z5).inverse() * tip_zero;

        let offsets = [
            0.0,
            angle_about(&x1, &x2, &z1),
            angle_about(&x2, &x3, &z1),
            angle_about(&x3, &x4, &z1),
            angle_about(&x4, &x5, &z4),
            0.0,
        ];
        let limits_vec = chain.limits();
        let mut limits = [JointLimits::UNLIMITED; 6];
        limits.copy_from_slice(&limits_vec);
        let model = UrKinematics {
            dh: UrDhParameters { d1, a2, a3, d4, d5, d6 },
            base,
            tool,
            signs: [1.0, 1.0, s3, s4, 1.0, 1.0],
            offsets,
            limits,
        };

        // The construction only used the zero configuration; prove the model on others.
        let mut rng = ChaCha8Rng::seed_from_u64(0x5552);
        for _ in 0..8 {
            let q = chain.random_configuration(&mut rng);
            let mut joints = [0.0; 6];
            joints.copy_from_slice(&q);
            let (position, orientation) = pose_error(&model.fk(&joints), &chain.fk(&q)?);
            if position > 1e-6 || orientation > 1e-6 {
                return Err(fail(format!(
                    "the DH model disagrees with the URDF's FK by {position:.3e} m / {orientation:.3e} rad"
                )));
            }
        }
        Ok(model)
    }

    /// The DH lengths derived from the URDF.
    pub fn dh_parameters(&self) -> UrDhParameters {
        self.dh
    }

    /// Tip pose from the DH model (the same as the chain's FK, to rounding).
    pub fn fk(&self, q: &[f64; 6]) -> Isometry3<f64> {
        let theta = self.thetas(q);
        let mut pose = self.base;
        for (i, &t) in theta.iter().enumerate() {
            pose *= self.dh_link(i, t);
        }
        pose * self.tool
    }

    fn thetas(&self, q: &[f64; 6]) -> [f64; 6] {
        std::array::from_fn(|i| self.signs[i] * q[i] + self.offsets[i])
    }

    fn dh_link(&self, i: usize, theta: f64) -> Isometry3<f64> {
        use std::f64::consts::FRAC_PI_2;
        let UrDhParameters { d1, a2, a3, d4, d5, d6 } = self.dh;
        let (d, a, alpha) = [
            (d1, 0.0, FRAC_PI_2),
            (0.0, a2, 0.0),
            (0.0, a3, 0.0),
            (d4, 0.0, FRAC_PI_2),
            (d5, 0.0, -FRAC_PI_2),
            (d6, 0.0, 0.0),
        ][i];
        dh_transform(theta, d, a, alpha)
    }

    /// Every joint vector (up to 8) that puts the tip link at `target` (base frame), within the
    /// chain's limits. Near singular configurations (wrist 2 at 0 or π, elbow straight) branches
    /// coincide and the same solution may appear more than once.
    pub fn solve(&self, target: &Isometry3<f64>) -> Vec<UrSolution> {
        let UrDhParameters { d1: _, a2, a3, d4, d5: _, d6 } = self.dh;
        let t06 = self.base.inverse() * target * self.tool.inverse();
        let r: Matrix3<f64> = t06.rotation.to_rotation_matrix().into_inner();
        let (x6, y6, z6) = (r.column(0), r.column(1), r.column(2));
        let p = t06.translation.vector;
        let p05 = p - z6 * d6;
        let radius_sq = p05.x * p05.x + p05.y * p05.y;
        if radius_sq < d4 * d4 {
            return Vec::new();
        }
        let psi = p05.y.atan2(p05.x);
        let reach = (radius_sq - d4 * d4).sqrt();
        let mut solutions = Vec::with_capacity(8);
        for (shoulder, cos_sign) in [1.0, -1.0].into_iter().enumerate() {
            // Wrist centre o5 lies d4 off the arm plane: r·sin(θ1 − ψ) = d4.
            let theta1 = psi + d4.atan2(cos_sign * reach);
            let (s1, c1) = theta1.sin_cos();
            let z1 = Vector3::new(s1, -c1, 0.0);
            // z1 seen from frame 6 is (sin θ5 cos θ6, −sin θ5 sin θ6, cos θ5).
            let a = x6.dot(&z1);
            let b = y6.dot(&z1);
            let c = z6.dot(&z1);
            let sin5_abs = (a * a + b * b).sqrt();
            for (wrist, sin_sign) in [1.0, -1.0].into_iter().enumerate() {
                let theta5 = (sin_sign * sin5_abs).atan2(c);
                let s5 = sin_sign * sin5_abs;
                // At sin θ5 = 0 axes 4 and 6 line up and θ6 is free: take 0.
                let theta6 = if s5.abs() < 1e-12 { 0.0 } else { (-b / s5).atan2(a / s5) };
                let t14 = self.dh_link(0, theta1).inverse()
                    * t06
                    * self.dh_link(5, theta6).inverse()
                    * self.dh_link(4, theta5).inverse();
                let x = t14.translation.vector.x;
                let y = t14.translation.vector.y;
                let cos3 = (x * x + y * y - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
                if cos3.abs() > 1.0 + 1e-9 {
                    continue;
                }
                let cos3 = cos3.clamp(-1.0, 1.0);
                let sin3_abs = (1.0 - cos3 * cos3).sqrt();
                let r14: Matrix3<f64> = t14.rotation.to_rotation_matrix().into_inner();
                let theta234 = r14[(1, 0)].atan2(r14[(0, 0)]);
                for (elbow, elbow_sign) in [1.0, -1.0].into_iter().enumerate() {
                    let s3 = elbow_sign * sin3_abs;
                    let theta3 = s3.atan2(cos3);
                    let theta2 = y.atan2(x) - (a3 * s3).atan2(a2 + a3 * cos3);
                    let theta4 = theta234 - theta2 - theta3;
                    let theta = [theta1, theta2, theta3, theta4, theta5, theta6];
                    if let Some(joints) = self.joints_from_thetas(&theta) {
                        solutions.push(UrSolution {
                            joints,
                            branch: (shoulder as u8) << 2 | (wrist as u8) << 1 | elbow as u8,
                        });
                    }
                }
            }
        }
        solutions
    }

    /// q = s·(θ − offset), wrapped into (−π, π] and then moved by ±2π into the limits if needed.
    fn joints_from_thetas(&self, theta: &[f64; 6]) -> Option<[f64; 6]> {
        use std::f64::consts::TAU;
        let mut joints = [0.0; 6];
        for i in 0..6 {
            let q = wrap_angle(self.signs[i] * (theta[i] - self.offsets[i]));
            let limits = &self.limits[i];
            joints[i] = [q, q - TAU, q + TAU].into_iter().find(|&v| limits.contains(v))?;
        }
        Some(joints)
    }
}

/// Standard DH link transform Rz(θ)·Tz(d)·Tx(a)·Rx(α).
fn dh_transform(theta: f64, d: f64, a: f64, alpha: f64) -> Isometry3<f64> {
    let (s, c) = theta.sin_cos();
    Isometry3::from_parts(
        Translation3::new(a * c, a * s, d),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha),
    )
}

/// A right-handed frame at `origin` with the given x and z axes (z ⟂ x assumed, re-orthogonalized).
fn frame(origin: &Vector3<f64>, x: &Vector3<f64>, z: &Vector3<f64>) -> Isometry3<f64> {
    let z = z.normalize();
    let x = (x - z * x.dot(&z)).normalize();
    let y = z.cross(&x);
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Isometry3::from_parts(Translation3::from(*origin), UnitQuaternion::from_rotation_matrix(&rotation))
}

/// Signed angle (rad) turning `from` into `to` about `axis`.
fn angle_about(from: &Vector3<f64>, to: &Vector3<f64>, axis: &Vector3<f64>) -> f64 {
    from.cross(to).dot(axis).atan2(from.dot(to))
}

/// Closest points of two lines `p + s·u`, `q + t·v` (unit directions) and their distance (m).
/// Parallel lines return `p` and its foot on the other line.
fn closest_points(
    p: &Vector3<f64>,
    u: &Vector3<f64>,
    q: &Vector3<f64>,
    v: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>, f64) {
    let w = p - q;
    let b = u.dot(v);
    let d = u.dot(&w);
    let e = v.dot(&w);
    let denominator = 1.0 - b * b;
    let (s, t) = if denominator < 1e-12 { (0.0, e) } else { ((b * e - d) / denominator, (e - b * d) / denominator) };
    let a = p + u * s;
    let c = q + v * t;
    (a, c, (a - c).norm())
}
