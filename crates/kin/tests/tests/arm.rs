//! Arm collision model and collision-free planning to poses.

use ferrobot_kin::nalgebra::Point3;
use ferrobot_kin::{
    Aabb, ArmBenchSettings, ArmCollisionModel, ArmPlanner, ArmPlannerSettings, Contact, UR_HOME, run_arm_bench,
    segment_distance, workcell_obstacles,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::ur5;

/// Minimum over a convex function of t ∈ [0, 1] by golden-section search: the reference the
/// exact segment–box distance is compared with.
fn golden_min(f: impl Fn(f64) -> f64) -> f64 {
    let (mut a, mut b) = (0.0_f64, 1.0_f64);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..200 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if f(c) < f(d) { b = d } else { a = c }
    }
    f(0.5 * (a + b)).min(f(0.0)).min(f(1.0))
}

#[test]
fn segment_box_distance_matches_a_numerical_minimum() {
    let boxed = Aabb::new([-0.3, 0.1, 0.0], [0.2, 0.5, 0.4]).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut touching = 0;
    for _ in 0..2000 {
        let mut point =
            || Point3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        let (a, b) = (point(), point());
        let exact = boxed.distance_to_segment(&a, &b);
        let reference = golden_min(|t| boxed.distance_to_point(&(a + (b - a) * t)));
        assert!((exact - reference).abs() < 1e-9, "{a} {b}: {exact} vs {reference}");
        if exact == 0.0 {
            touching += 1;
        }
        for r in [0.01, 0.1, 0.3] {
            assert_eq!(boxed.touches_capsule(&a, &b, r), exact <= r);
        }
    }
    assert!(touching > 100 && touching < 1900, "{touching}");
}

#[test]
fn segment_distance_is_symmetric_and_below_endpoint_distances() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..1000 {
        let mut point =
            || Point3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        let (p1, q1, p2, q2) = (point(), point(), point(), point());
        let d = segment_distance(&p1, &q1, &p2, &q2);
        assert!((d - segment_distance(&p2, &q2, &p1, &q1)).abs() < 1e-12);
        // Brute force over a grid of parameter pairs can only be larger.
        let mut brute = f64::INFINITY;
        for i in 0..=50 {
            for j in 0..=50 {
                let x = p1 + (q1 - p1) * (i as f64 / 50.0);
                let y = p2 + (q2 - p2) * (j as f64 / 50.0);
                brute = brute.min((x - y).norm());
            }
        }
        assert!(d <= brute + 1e-12 && brute - d < 0.05, "{d} vs {brute}");
    }
}

#[test]
fn ur5_capsules_and_disabled_pairs() {
    let chain = ur5();
    let model = ArmCollisionModel::new(&chain, &[0.05], &workcell_obstacles(), 0.0).unwrap();
    let links: Vec<(String, String)> = ArmCollisionModel::capsule_links(&chain);
    assert_eq!(links.len(), 7);
    assert_eq!(links[0], ("base_link".to_string(), "shoulder_link".to_string()));
    assert!(model.capsules()[0].fixed_to_base);
    assert!(model.capsules()[1..].iter().all(|c| !c.fixed_to_base));
    // Upper arm 0.425 m long with the 0.1197 m sideways step; forearm 0.39225 m.
    assert!((model.capsules()[2].length_m - 0.425f64.hypot(0.1197)).abs() < 1e-12);
    assert!((model.capsules()[3].length_m - 0.39225).abs() < 1e-12);
    // Adjacent pairs are never checked; the forearm and the wrist-2 link are always 0.093 m
    // apart (the wrist-1 offset), under their 0.1 m radius sum, so that pair is disabled too.
    assert!(model.disabled_pairs().iter().filter(|p| p.reason == "adjacent").count() == 6);
    assert!(model.disabled_pairs().iter().any(|p| p.a == 3 && p.b == 5 && p.reason == "always"));
    assert!(!model.checked_pairs().contains(&(3, 5)));
    assert!(model.checked_pairs().contains(&(1, 3)));
    // Home (upright) is free; stretched flat along the table it is not.
    assert_eq!(model.first_contact(&UR_HOME).unwrap(), None);
    let down = [0.0, 0.3, 0.0, 0.0, 0.0, 0.0];
    assert!(matches!(model.first_contact(&down).unwrap(), Some(Contact::Obstacle { obstacle: 0, .. })));
    // Elbow folded fully back: the forearm meets the upper arm's start.
    let folded = [0.0, -1.57, 3.1, 0.0, 0.0, 0.0];
    assert!(matches!(model.first_contact(&folded).unwrap(), Some(Contact::SelfCollision { .. })));
    assert!(model.first_contact(&[0.0; 5]).is_err());
}

#[test]
fn motion_margin_bounds_displacement() {
    let chain = ur5();
    let bound = ArmCollisionModel::motion_bound_m_per_rad(&chain);
    let model = ArmCollisionModel::new(&chain, &[0.05], &[], 0.0).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..500 {
        let q = chain.random_configuration(&mut rng);
        let dq: Vec<f64> = (0..6).map(|_| rng.random_range(-0.01..0.01)).collect();
        let step = dq.iter().map(|d| d * d).sum::<f64>().sqrt();
        let q2: Vec<f64> = q.iter().zip(&dq).map(|(a, b)| a + b).collect();
        let (s1, s2) = (model.segments(&q).unwrap(), model.segments(&q2).unwrap());
        for ((a1, b1), (a2, b2)) in s1.iter().zip(&s2) {
            assert!((a1 - a2).norm() <= bound * step + 1e-12);
            assert!((b1 - b2).norm() <= bound * step + 1e-12);
        }
    }
    assert!((ArmCollisionModel::motion_margin(&chain, 0.01) - 0.005 * bound).abs() < 1e-15);
}

#[test]
fn plans_a_checked_motion_to_a_pose() {
    let chain = ur5();
    let planner = ArmPlanner::new(&chain, 0.05, &workcell_obstacles(), ArmPlannerSettings::default()).unwrap();
    // A pose on the far side of the pillar, reached from home.
    let goal_q = [2.2, -1.0, 1.2, -1.5, -1.2, 0.4];
    assert!(planner.is_valid(&goal_q));
    let target = chain.fk(&goal_q).unwrap();
    let plan = planner.plan_to_pose(&UR_HOME, &target, 5).unwrap();
    assert_eq!(plan.path.first().unwrap(), &UR_HOME.to_vec());
    assert_eq!(plan.path.last().unwrap(), &plan.goal);
    assert!(plan.length_rad <= plan.raw_length_rad + 1e-12);
    let (position, angle) = ferrobot_kin::pose_error(&chain.fk(&plan.goal).unwrap(), &target);
    assert!(position < 1e-9 && angle < 1e-9);
    assert_eq!(plan.check.limit_violations, 0);
    assert_eq!(plan.check.collisions, 0);
    assert!(plan.check.max_velocity_ratio <= 1.0 + 1e-9 && plan.check.max_velocity_ratio > 0.5);
    assert!(plan.check.endpoint_error_rad < 1e-12);
    // Every state of the path is valid in the padded model, and the same seed repeats it.
    assert!(plan.path.iter().all(|q| planner.is_valid(q)));
    let again = planner.plan_to_pose(&UR_HOME, &target, 5).unwrap();
    assert_eq!(again.path, plan.path);
}

#[test]
fn unreachable_and_blocked_requests_fail_clearly() {
    let chain = ur5();
    let planner = ArmPlanner::new(&chain, 0.05, &workcell_obstacles(), ArmPlannerSettings::default()).unwrap();
    let far = ferrobot_kin::pose_from_xyz_rpy([3.0, 0.0, 0.5], [0.0, 0.0, 0.0]);
    let error = planner.plan_to_pose(&UR_HOME, &far, 1).unwrap_err().to_string();
    assert!(error.starts_with("ik: 0 IK solutions"), "{error}");
    let error = planner.plan_to_pose(&[0.0, 0.3, 0.0, 0.0, 0.0, 0.0], &far, 1).unwrap_err().to_string();
    assert!(error.contains("start") && error.contains("collision"), "{error}");
}

#[test]
fn small_benchmark_plans_every_target() {
    let settings = ArmBenchSettings { targets: 6, seed: 2, ..ArmBenchSettings::default() };
    let report = run_arm_bench(&ur5(), &workcell_obstacles(), &settings).unwrap();
    eprintln!("{}", serde_json::to_string(&report).unwrap());
    assert_eq!(report.planned, 6, "{:?}", report.failures);
    assert_eq!(report.limit_violations, 0);
    assert_eq!(report.trajectory_collisions, 0);
    assert!(report.self_collision_pairs_checked > 0);
}
