//! Numerical inverse kinematics: damped least squares with joint limits and seeded restarts.

use nalgebra::{DMatrix, DVector, Isometry3, Point3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::chain::{Chain, JointKind};
use crate::error::KinError;
use crate::pose::{pose_error, rotation_vector, wrap_angle};

/// What the tip link should reach.
#[derive(Debug, Clone, Copy)]
pub enum IkTarget {
    /// Position and orientation of the tip link in the base frame.
    Pose(Isometry3<f64>),
    /// Position (m) of the tip link's origin in the base frame; orientation is free.
    Position(Point3<f64>),
}

/// Damped least squares (Levenberg–Marquardt) IK with joint limits and random restarts.
///
/// Each step solves `(JᵀJ + λ²I) Δq = Jᵀe` (Wampler 1986; Nakamura & Hanafusa 1986), where `e`
/// stacks the position error (m) and the rotation vector of the orientation error (rad), then
/// clamps `q + Δq` into the joint limits. λ adapts as in Levenberg–Marquardt: a step that lowers
/// ‖e‖ is kept and λ shrinks; one that does not is dropped and λ grows. When λ grows past its
/// ceiling the attempt is stuck in a local minimum (or against a limit) and a restart draws a
/// fresh configuration, uniform within the limits, from a ChaCha8 stream seeded by `seed`.
#[derive(Debug, Clone, Serialize)]
pub struct DlsSolver {
    /// Steps tried per attempt (accepted or not).
    pub max_iterations: usize,
    /// Random restarts after the first attempt (which starts from the caller's configuration).
    pub max_restarts: usize,
    /// Converged when the position error is at most this (m).
    pub position_tolerance_m: f64,
    /// Converged when the orientation error is at most this (rad); ignored for position targets.
    pub orientation_tolerance_rad: f64,
    /// Damping λ at the start of each attempt.
    pub initial_damping: f64,
    /// Seed of the restart stream: the same seed gives the same answer.
    pub seed: u64,
}

impl Default for DlsSolver {
    fn default() -> Self {
        DlsSolver {
            max_iterations: 100,
            max_restarts: 50,
            position_tolerance_m: 1e-6,
            orientation_tolerance_rad: 1e-6,
            initial_damping: 0.1,
            seed: 0,
        }
    }
}

/// The outcome of an IK solve: the best configuration found and how good it is.
#[derive(Debug, Clone, Serialize)]
pub struct IkSolution {
    /// Joint values (rad or m), within the chain's limits.
    pub joints: Vec<f64>,
    /// Whether the errors are within the solver's tolerances.
    pub converged: bool,
    /// Steps tried over all attempts.
    pub iterations: usize,
    /// Attempts made: 1 plus the restarts used.
    pub attempts: usize,
    /// Distance (m) between the reached and target positions.
    pub position_error_m: f64,
    /// Angle (rad) between the reached and target orientations (0 for position targets).
    pub orientation_error_rad: f64,
}

// Below λ_min the normal equations of a rank-deficient Jacobian (a planar arm has three zero
// rows) become ill-conditioned; above λ_max the steps are too short to matter.
const DAMPING_MIN: f64 = 1e-6;
const DAMPING_MAX: f64 = 1e3;
const STALL_WINDOW: usize = 10;

impl DlsSolver {
    /// Solves for `target`, starting from `initial` (clamped into the limits).
    pub fn solve(&self, chain: &Chain, target: &IkTarget, initial: &[f64]) -> Result<IkSolution, KinError> {
        chain.check_joints(initial)?;
        if let IkTarget::Pose(pose) = target {
            let t = pose.translation.vector;
            if !(t.iter().all(|c| c.is_finite()) && pose.rotation.coords.iter().all(|c| c.is_finite())) {
                return Err(KinError::InvalidParameter {
                    name: "target pose".into(),
                    value: f64::NAN,
                    reason: "must be finite",
                });
            }
        }
        if let IkTarget::Position(p) = target
            && !p.coords.iter().all(|c| c.is_finite())
        {
            return Err(KinError::InvalidParameter {
                name: "target position".into(),
                value: f64::NAN,
                reason: "must be finite",
            });
        }
        let limits = chain.limits();
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut iterations = 0;
        let mut attempts = 0;
        for attempt in 0..=self.max_restarts {
            attempts += 1;
            let start: Vec<f64> = if attempt == 0 {
                initial.iter().zip(&limits).map(|(&v, l)| l.clamp(v)).collect()
            } else {
                chain.random_configuration(&mut rng)
            };
            let (q, cost, steps, converged) = self.attempt(chain, target, start);
            iterations += steps;
            if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                best = Some((cost, q));
            }
            if converged {
                break;
            }
        }
        let (_, mut joints) = best.unwrap_or_default();
        for (value, joint) in joints.iter_mut().zip(chain.movable_joints()) {
            if joint.kind == JointKind::Continuous {
                *value = wrap_angle(*value);
            }
        }
        let reached = chain.fk_unchecked(&joints);
        let (position_error_m, orientation_error_rad) = match target {
            IkTarget::Pose(pose) => pose_error(&reached, pose),
            IkTarget::Position(p) => ((reached.translation.vector - p.coords).norm(), 0.0),
        };
        Ok(IkSolution {
            converged: self.is_converged(position_error_m, orientation_error_rad),
            joints,
            iterations,
            attempts,
            position_error_m,
            orientation_error_rad,
        })
    }

    fn is_converged(&self, position_error: f64, orientation_error: f64) -> bool {
        position_error <= self.position_tolerance_m && orientation_error <= self.orientation_tolerance_rad
    }

    /// One attempt from `q`: (final q, final ‖e‖², steps tried, converged).
    fn attempt(&self, chain: &Chain, target: &IkTarget, mut q: Vec<f64>) -> (Vec<f64>, f64, usize, bool) {
        let limits = chain.limits();
        let n = q.len();
        let (mut error, mut jacobian, mut errors) = residual(chain, target, &q);
        let mut cost = error.norm_squared();
        let mut damping = self.initial_damping;
        let mut steps = 0;
        let mut checkpoint_cost = cost;
        while steps < self.max_iterations {
            if self.is_converged(errors.0, errors.1) {
                return (q, cost, steps, true);
            }
            // Near a solution LM converges quadratically; an attempt that has not halved its
            // error in STALL_WINDOW steps is creeping along a limit or into a local minimum,
            // and a restart is the cheaper way out.
            if steps > 0 && steps % STALL_WINDOW == 0 {
                if cost > 0.25 * checkpoint_cost {
                    break;
                }
                checkpoint_cost = cost;
            }
            steps += 1;
            let jt = jacobian.transpose();
            let mut normal: DMatrix<f64> = &jt * &jacobian;
            for i in 0..n {
                normal[(i, i)] += damping * damping;
            }
            let gradient: DVector<f64> = &jt * &error;
            let Some(cholesky) = normal.cholesky() else {
                damping *= 10.0;
                if damping > DAMPING_MAX {
                    break;
                }
                continue;
            };
            let step = cholesky.solve(&gradient);
            let candidate: Vec<f64> =
                q.iter().zip(step.iter()).zip(&limits).map(|((&v, &d), l)| l.clamp(v + d)).collect();
            let (new_error, new_jacobian, new_errors) = residual(chain, target, &candidate);
            let new_cost = new_error.norm_squared();
            if new_cost < cost {
                q = candidate;
                error = new_error;
                jacobian = new_jacobian;
                errors = new_errors;
                cost = new_cost;
                damping = (damping * 0.3).max(DAMPING_MIN);
            } else {
                damping *= 10.0;
                if damping > DAMPING_MAX {
                    break;
                }
            }
        }
        let converged = self.is_converged(errors.0, errors.1);
        (q, cost, steps, converged)
    }
}

/// Error vector, Jacobian rows that match it, and (position error m, orientation error rad).
fn residual(chain: &Chain, target: &IkTarget, q: &[f64]) -> (DVector<f64>, DMatrix<f64>, (f64, f64)) {
    let (tip, jacobian6) = chain.jacobian_unchecked(q);
    match target {
        IkTarget::Pose(pose) => {
            let dp = pose.translation.vector - tip.translation.vector;
            // World-frame rotation vector from the current to the target orientation: the
            // angular part of the Jacobian is in world frame too.
            let dr = rotation_vector(&(pose.rotation * tip.rotation.inverse()));
            let error = DVector::from_iterator(6, dp.iter().chain(dr.iter()).copied());
            let jacobian = DMatrix::from_iterator(6, q.len(), jacobian6.iter().copied());
            (error, jacobian, (dp.norm(), dr.norm()))
        }
        IkTarget::Position(p) => {
            let dp = p.coords - tip.translation.vector;
            let error = DVector::from_column_slice(dp.as_slice());
            let jacobian = DMatrix::from_fn(3, q.len(), |r, c| jacobian6[(r, c)]);
            (error, jacobian, (dp.norm(), 0.0))
        }
    }
}
