//! Damped least squares: convergence on reachable targets, limits, residuals, determinism.

use ferrobot_kin::{Chain, DlsSolver, IkTarget, JointLimits, KinError, check_dls};
use nalgebra::Point3;

use crate::ur5;

#[test]
fn dls_reaches_99_percent_of_random_ur5_targets() {
    let chain = ur5();
    let report = check_dls(&chain, &DlsSolver::default(), 300, 11).unwrap();
    assert!(report.convergence_rate >= 0.99, "{report:?}");
    assert!(report.max_position_error_m <= 1e-6 && report.max_orientation_error_rad <= 1e-6);
}

#[test]
fn same_seed_same_answer() {
    let chain = ur5();
    let target = IkTarget::Pose(chain.fk(&[1.0, -2.0, 2.5, 0.3, -1.0, 2.0]).unwrap());
    let solver = DlsSolver { seed: 42, ..DlsSolver::default() };
    let a = solver.solve(&chain, &target, &[0.0; 6]).unwrap();
    let b = solver.solve(&chain, &target, &[0.0; 6]).unwrap();
    assert!(a.converged);
    assert_eq!(serde_json::to_string(&a).unwrap(), serde_json::to_string(&b).unwrap());
}

#[test]
fn two_link_position_target_has_a_known_answer() {
    // l1 = l2 = 1 m, target (1, 1): the elbow-up/-down answers are (0, π/2) and (π/2, −π/2).
    let chain = Chain::planar(&[1.0, 1.0]).unwrap();
    let target = IkTarget::Position(Point3::new(1.0, 1.0, 0.0));
    let solution = DlsSolver::default().solve(&chain, &target, &[0.3, 0.3]).unwrap();
    assert!(solution.converged, "{solution:?}");
    assert!(solution.position_error_m <= 1e-6);
    let [q1, q2] = [solution.joints[0], solution.joints[1]];
    let near = |a: f64, b: f64| (a - b).abs() < 1e-5;
    let half_pi = std::f64::consts::FRAC_PI_2;
    assert!((near(q1, 0.0) && near(q2, half_pi)) || (near(q1, half_pi) && near(q2, -half_pi)), "{q1} {q2}");
}

#[test]
fn joint_limits_hold_and_pick_the_allowed_branch() {
    // Forbid negative elbow angles: only the (0, π/2) answer remains.
    let mut chain = Chain::planar(&[1.0, 1.0]).unwrap();
    chain.set_limits(1, JointLimits { lower: 0.0, upper: 3.0 }).unwrap();
    let target = IkTarget::Position(Point3::new(1.0, 1.0, 0.0));
    let solver = DlsSolver { seed: 5, ..DlsSolver::default() };
    let solution = solver.solve(&chain, &target, &[1.5, -1.5]).unwrap();
    assert!(solution.converged, "{solution:?}");
    assert!(chain.within_limits(&solution.joints));
    assert!((solution.joints[1] - std::f64::consts::FRAC_PI_2).abs() < 1e-5, "{solution:?}");
}

#[test]
fn unreachable_target_reports_the_residual() {
    // 3 m away from a 2 m arm: the best it can do is stretch out, 1 m short.
    let chain = Chain::planar(&[1.0, 1.0]).unwrap();
    let target = IkTarget::Position(Point3::new(3.0, 0.0, 0.0));
    let solver = DlsSolver { max_restarts: 3, ..DlsSolver::default() };
    let solution = solver.solve(&chain, &target, &[0.2, 0.2]).unwrap();
    assert!(!solution.converged);
    assert_eq!(solution.attempts, 4);
    assert!((solution.position_error_m - 1.0).abs() < 1e-4, "{solution:?}");
}

#[test]
fn three_link_planar_pose_target() {
    let chain = Chain::planar(&[0.5, 0.4, 0.3]).unwrap();
    let q = [0.7, -1.1, 0.9];
    let target = IkTarget::Pose(chain.fk(&q).unwrap());
    let solution = DlsSolver::default().solve(&chain, &target, &[0.0; 3]).unwrap();
    assert!(solution.converged, "{solution:?}");
    assert!(solution.orientation_error_rad <= 1e-6);
}

#[test]
fn wrong_initial_length_is_an_error() {
    let chain = ur5();
    let target = IkTarget::Position(Point3::new(0.3, 0.2, 0.4));
    let error = DlsSolver::default().solve(&chain, &target, &[0.0; 3]).unwrap_err();
    assert!(matches!(error, KinError::JointCount { expected: 6, found: 3, .. }));
}

#[test]
fn dls_reaches_99_percent_on_a_redundant_7_dof_arm() {
    let chain = Chain::from_urdf_file(crate::data("arm7.urdf"), None).unwrap();
    assert_eq!((chain.dof(), chain.tip_link()), (7, "tool"));
    assert!(ferrobot_kin::UrKinematics::from_chain(&chain).is_err());
    let report = check_dls(&chain, &DlsSolver::default(), 200, 3).unwrap();
    assert!(report.convergence_rate >= 0.99, "{report:?}");
}
