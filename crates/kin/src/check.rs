//! Accuracy and convergence measurements over seeded random configurations.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::chain::Chain;
use crate::error::KinError;
use crate::ik::{DlsSolver, IkTarget};
use crate::pose::{pose_error, wrap_angle};
use crate::ur::UrKinematics;

/// How well the closed form inverts FK over random configurations.
#[derive(Debug, Clone, Serialize)]
pub struct ClosedFormReport {
    /// Random configurations tried (uniform within the joint limits).
    pub samples: usize,
    /// Seed of the configuration stream.
    pub seed: u64,
    /// Largest position error (m) of any returned solution, measured by the chain's FK.
    pub max_position_error_m: f64,
    /// Largest orientation error (rad) of any returned solution.
    pub max_orientation_error_rad: f64,
    /// Samples where one solution equals the sampled configuration (each joint within 1e-6 rad,
    /// modulo 2π): the closed form finds the configuration that produced the pose.
    pub recovered: usize,
    /// Mean number of solutions per pose.
    pub mean_solutions: f64,
    /// Fewest solutions returned for any pose.
    pub min_solutions: usize,
    /// Poses with all eight solutions inside the joint limits.
    pub samples_with_8: usize,
}

/// Runs the closed form on the FK pose of `samples` random configurations of `chain`.
pub fn check_closed_form(
    chain: &Chain,
    model: &UrKinematics,
    samples: usize,
    seed: u64,
) -> Result<ClosedFormReport, KinError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut report = ClosedFormReport {
        samples,
        seed,
        max_position_error_m: 0.0,
        max_orientation_error_rad: 0.0,
        recovered: 0,
        mean_solutions: 0.0,
        min_solutions: if samples == 0 { 0 } else { usize::MAX },
        samples_with_8: 0,
    };
    let mut total_solutions = 0;
    for _ in 0..samples {
        let q = chain.random_configuration(&mut rng);
        let target = chain.fk(&q)?;
        let solutions = model.solve(&target);
        total_solutions += solutions.len();
        report.min_solutions = report.min_solutions.min(solutions.len());
        if solutions.len() == 8 {
            report.samples_with_8 += 1;
        }
        let mut found = false;
        for solution in &solutions {
            let (position, orientation) = pose_error(&chain.fk(&solution.joints)?, &target);
            report.max_position_error_m = report.max_position_error_m.max(position);
            report.max_orientation_error_rad = report.max_orientation_error_rad.max(orientation);
            let worst = solution.joints.iter().zip(&q).map(|(a, b)| wrap_angle(a - b).abs()).fold(0.0, f64::max);
            found |= worst < 1e-6;
        }
        if found {
            report.recovered += 1;
        }
    }
    if samples > 0 {
        report.mean_solutions = total_solutions as f64 / samples as f64;
    }
    Ok(report)
}

/// How often damped least squares reaches random reachable targets.
#[derive(Debug, Clone, Serialize)]
pub struct DlsReport {
    /// Targets tried: FK poses of random configurations within the limits, so all reachable.
    pub targets: usize,
    /// Seed of the target stream (target `i` restarts from seed + i).
    pub seed: u64,
    /// Targets reached within the solver's tolerances.
    pub converged: usize,
    /// `converged / targets`.
    pub convergence_rate: f64,
    /// Mean steps per target, over all attempts.
    pub mean_iterations: f64,
    /// Mean attempts per target (1 = no restart needed).
    pub mean_attempts: f64,
    /// Most attempts any target needed.
    pub max_attempts: usize,
    /// Largest position error (m) among converged targets.
    pub max_position_error_m: f64,
    /// Largest orientation error (rad) among converged targets.
    pub max_orientation_error_rad: f64,
    /// The solver's settings (its `seed` is replaced per target).
    pub solver: DlsSolver,
}

/// Solves for the FK pose of `targets` random configurations, starting each from the zero
/// configuration clamped into the limits.
pub fn check_dls(chain: &Chain, solver: &DlsSolver, targets: usize, seed: u64) -> Result<DlsReport, KinError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let start = vec![0.0; chain.dof()];
    let mut report = DlsReport {
        targets,
        seed,
        converged: 0,
        convergence_rate: 0.0,
        mean_iterations: 0.0,
        mean_attempts: 0.0,
        max_attempts: 0,
        max_position_error_m: 0.0,
        max_orientation_error_rad: 0.0,
        solver: solver.clone(),
    };
    let (mut iterations, mut attempts) = (0, 0);
    for index in 0..targets {
        let q = chain.random_configuration(&mut rng);
        let target = IkTarget::Pose(chain.fk(&q)?);
        let per_target = DlsSolver { seed: seed.wrapping_add(index as u64), ..solver.clone() };
        let solution = per_target.solve(chain, &target, &start)?;
        iterations += solution.iterations;
        attempts += solution.attempts;
        report.max_attempts = report.max_attempts.max(solution.attempts);
        if solution.converged {
            report.converged += 1;
            report.max_position_error_m = report.max_position_error_m.max(solution.position_error_m);
            report.max_orientation_error_rad = report.max_orientation_error_rad.max(solution.orientation_error_rad);
        }
    }
    if targets > 0 {
        report.convergence_rate = report.converged as f64 / targets as f64;
        report.mean_iterations = iterations as f64 / targets as f64;
        report.mean_attempts = attempts as f64 / targets as f64;
    }
    Ok(report)
}
