//! Trajectories (profiles, splines, path timing) and path-tracking controllers.
//!
//! Every profile is sampled densely: limits never exceeded, endpoints exact, durations positive.

use ferrobot_core::{Pose2, Twist2};
use ferrobot_plan::PlanError;
use ferrobot_plan::tracking::{DwaConfig, DynamicWindow, HeadingController, PurePursuit};
use ferrobot_plan::trajectory::{
    CubicSpline, Limits, MotionProfile, ProfileShape, QuinticPolynomial, State1, SynchronizedProfile,
    time_parameterize_path,
};
use proptest::prelude::*;

const SAMPLES: usize = 2000;

/// Relative slack for rounding in limit checks.
fn slack(limit: f64) -> f64 {
    limit * 1e-9 + 1e-12
}

/// Samples `[0, duration]` densely and checks velocity/acceleration (and jerk by finite
/// differences of the acceleration) against `limits`.
fn assert_within_limits(sample: impl Fn(f64) -> State1, duration: f64, limits: Limits) {
    let mut previous: Option<State1> = None;
    let dt = duration / SAMPLES as f64;
    for i in 0..=SAMPLES {
        let t = i as f64 * dt;
        let s = sample(t);
        assert!(s.velocity.abs() <= limits.max_velocity + slack(limits.max_velocity), "v = {} at t = {t}", s.velocity);
        assert!(
            s.acceleration.abs() <= limits.max_acceleration + slack(limits.max_acceleration),
            "a = {} at t = {t}",
            s.acceleration
        );
        if limits.max_jerk.is_finite() && i < SAMPLES {
            if let Some(p) = previous {
                let jerk = (s.acceleration - p.acceleration) / dt;
                assert!(jerk.abs() <= limits.max_jerk * (1.0 + 1e-6) + 1e-6, "jerk {jerk} at t = {t}");
            }
        }
        previous = Some(s);
    }
}

/// Position is the integral of velocity: trapezoid rule over dense samples.
fn assert_consistent(sample: impl Fn(f64) -> State1, duration: f64, from: f64, to: f64) {
    let n = 20_000;
    let dt = duration / n as f64;
    let mut position = from;
    for i in 0..n {
        position += 0.5 * (sample(i as f64 * dt).velocity + sample((i + 1) as f64 * dt).velocity) * dt;
    }
    assert!((position - to).abs() < 1e-4 * (1.0 + (to - from).abs()), "integrated {position} vs {to}");
}

#[test]
fn trapezoid_known_durations() {
    // 10 m at 2 m/s, 1 m/s²: 2 s up (2 m), 3 s cruise (6 m), 2 s down (2 m) = 7 s.
    let p = MotionProfile::trapezoidal(0.0, 10.0, Limits::new(2.0, 1.0)).unwrap();
    assert_eq!(p.shape(), ProfileShape::Trapezoidal);
    assert!((p.duration() - 7.0).abs() < 1e-12);
    assert!((p.sample(1.0).position - 0.5).abs() < 1e-12);
    assert!((p.sample(3.5).velocity - 2.0).abs() < 1e-12);
    assert_eq!(p.sample(7.0).position, 10.0);
    // Backwards, triangular: 1 m with 1 m/s² → 2 s, peak 1 m/s.
    let p = MotionProfile::trapezoidal(3.0, 2.0, Limits::new(5.0, 1.0)).unwrap();
    assert_eq!(p.shape(), ProfileShape::Triangular);
    assert!((p.duration() - 2.0).abs() < 1e-12);
    assert!((p.sample(1.0).velocity + 1.0).abs() < 1e-12);
    assert_eq!(p.sample(p.duration()).position, 2.0);
    assert_eq!(p.sample(-1.0).position, 3.0);
}

#[test]
fn trapezoid_with_boundary_velocities() {
    // Start at 1 m/s, end at 0.5 m/s, 2 m/s max, 1 m/s²: triangle peak √(d·a + (u0²+u1²)/2).
    let p = MotionProfile::trapezoidal_with_velocities(0.0, 1.0, 1.0, 0.5, Limits::new(2.0, 1.0)).unwrap();
    assert_eq!(p.shape(), ProfileShape::Triangular);
    assert!((p.peak_velocity() - (1.0f64 + 0.625).sqrt()).abs() < 1e-12);
    assert!((p.sample(0.0).velocity - 1.0).abs() < 1e-12);
    let end = p.sample(p.duration());
    assert_eq!((end.position, end.velocity), (1.0, 0.5));
    assert_consistent(|t| p.sample(t), p.duration(), 0.0, 1.0);
    // Can't stop from 2 m/s within 1 m at 1 m/s² (needs 2 m).
    let err = MotionProfile::trapezoidal_with_velocities(0.0, 1.0, 2.0, 0.0, Limits::new(2.0, 1.0)).unwrap_err();
    assert!(matches!(err, PlanError::Infeasible { .. }), "{err}");
    let err = MotionProfile::trapezoidal(0.0, 1.0, Limits::new(0.0, 1.0)).unwrap_err();
    assert_eq!(err.to_string(), "max_velocity must be finite and positive, got 0");
    assert!(MotionProfile::trapezoidal(f64::NAN, 1.0, Limits::new(1.0, 1.0)).is_err());
}

#[test]
fn s_curve_known_cases() {
    // All limits reached: v=1, a=1, j=1 → tj=1, tc=0... use j=2: tj=0.5, tc=0.5, accel phase 1.5 s
    // covering 0.75 m; 10 m → cruise 8.5 s; total 1.5+8.5+1.5 = 11.5 s.
    let p = MotionProfile::s_curve(0.0, 10.0, Limits::with_jerk(1.0, 1.0, 2.0)).unwrap();
    assert_eq!(p.shape(), ProfileShape::SCurve { reaches_max_velocity: true, reaches_max_acceleration: true });
    assert!((p.duration() - 11.5).abs() < 1e-12, "{}", p.duration());
    assert!((p.sample(0.5).acceleration - 1.0).abs() < 1e-12);
    assert_eq!(p.sample(11.5).position, 10.0);
    assert_consistent(|t| p.sample(t), p.duration(), 0.0, 10.0);
    // Short: neither limit reached; d = 2·v^{3/2}/√j.
    let p = MotionProfile::s_curve(0.0, 0.01, Limits::with_jerk(1.0, 1.0, 2.0)).unwrap();
    assert_eq!(p.shape(), ProfileShape::SCurve { reaches_max_velocity: false, reaches_max_acceleration: false });
    assert!((2.0 * p.peak_velocity().powf(1.5) / 2f64.sqrt() - 0.01).abs() < 1e-12);
    assert_consistent(|t| p.sample(t), p.duration(), 0.0, 0.01);
    // Middle: acceleration limit reached, velocity not.
    let p = MotionProfile::s_curve(0.0, -1.0, Limits::with_jerk(10.0, 1.0, 2.0)).unwrap();
    assert_eq!(p.shape(), ProfileShape::SCurve { reaches_max_velocity: false, reaches_max_acceleration: true });
    assert_consistent(|t| p.sample(t), p.duration(), 0.0, -1.0);
    assert!(MotionProfile::s_curve(0.0, 1.0, Limits::new(1.0, 1.0)).is_err(), "infinite jerk is rejected");
}

#[test]
fn synchronized_joints_finish_together() {
    let limits = [Limits::new(1.0, 2.0), Limits::new(0.5, 0.5), Limits::new(3.0, 3.0)];
    let sync = SynchronizedProfile::trapezoidal(&[0.0, 1.0, -1.0], &[2.0, 0.0, -1.0], &limits).unwrap();
    let slowest = MotionProfile::trapezoidal(1.0, 0.0, limits[1]).unwrap();
    assert!((sync.duration() - slowest.duration()).abs() < 1e-12);
    for (axis, l) in sync.axes().iter().zip(limits) {
        assert!((axis.duration() - sync.duration()).abs() < 1e-9);
        assert_within_limits(|t| axis.sample(t), sync.duration(), l);
    }
    let end = sync.sample(sync.duration());
    assert_eq!(end.iter().map(|s| s.position).collect::<Vec<_>>(), vec![2.0, 0.0, -1.0]);
    assert_consistent(|t| sync.axes()[0].sample(t), sync.duration(), 0.0, 2.0);
    assert!(SynchronizedProfile::trapezoidal(&[0.0], &[1.0, 2.0], &limits[..1]).is_err());
}

#[test]
fn splines_interpolate_and_respect_boundaries() {
    let times = [0.0, 1.0, 2.5, 4.0];
    let values = [0.0, 2.0, -1.0, 3.0];
    let natural = CubicSpline::natural(&times, &values).unwrap();
    let clamped = CubicSpline::clamped(&times, &values, 1.0, -2.0).unwrap();
    for (t, y) in times.iter().zip(values) {
        assert!((natural.sample(*t).position - y).abs() < 1e-9);
        assert!((clamped.sample(*t).position - y).abs() < 1e-9);
    }
    assert!(natural.sample(0.0).acceleration.abs() < 1e-9 && natural.sample(4.0).acceleration.abs() < 1e-9);
    assert!((clamped.sample(0.0).velocity - 1.0).abs() < 1e-9 && (clamped.sample(4.0).velocity + 2.0).abs() < 1e-9);
    // C²: derivatives agree on both sides of interior knots.
    for &k in &times[1..3] {
        let (l, r) = (natural.sample(k - 1e-7), natural.sample(k + 1e-7));
        assert!((l.velocity - r.velocity).abs() < 1e-5 && (l.acceleration - r.acceleration).abs() < 1e-5);
    }
    // A cubic reproduces a straight line exactly.
    let line = CubicSpline::natural(&[0.0, 1.0, 3.0], &[1.0, 3.0, 7.0]).unwrap();
    assert!((line.sample(2.0).position - 5.0).abs() < 1e-12 && (line.sample(2.0).velocity - 2.0).abs() < 1e-12);
    assert!(CubicSpline::natural(&[0.0, 0.0], &[1.0, 2.0]).is_err());

    let start = State1 { position: 1.0, velocity: 0.5, acceleration: -1.0 };
    let end = State1 { position: -2.0, velocity: 0.0, acceleration: 0.3 };
    let q = QuinticPolynomial::new(start, end, 2.0).unwrap();
    let s0 = q.sample(0.0);
    assert!(
        (s0.position - 1.0).abs() < 1e-12 && (s0.velocity - 0.5).abs() < 1e-12 && (s0.acceleration + 1.0).abs() < 1e-12
    );
    let near_end = q.sample(2.0 - 1e-9);
    assert!((near_end.position + 2.0).abs() < 1e-8 && near_end.velocity.abs() < 1e-7);
    assert!((near_end.acceleration - 0.3).abs() < 1e-6);
    assert_eq!(q.sample(2.0), end);
    assert_consistent(|t| q.sample(t), 2.0, 1.0, -2.0);
}

#[test]
fn path_timing_stops_at_corners_and_merges_collinear_legs() {
    let limits = [Limits::new(1.0, 1.0), Limits::new(0.5, 2.0)];
    let path = vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![2.0, 0.0], vec![2.0, 1.0], vec![2.0, 1.0]];
    let trajectory = time_parameterize_path(&path, &limits).unwrap();
    assert_eq!(trajectory.leg_count(), 2);
    // Leg 1: 2 m on joint 0 (1 m/s, 1 m/s²) → 3 s. Leg 2: 1 m on joint 1 (0.5, 2) → 0.25+1.75+0.25 = 2.25 s.
    assert!((trajectory.duration() - 5.25).abs() < 1e-12, "{}", trajectory.duration());
    let corner = trajectory.sample(3.0);
    assert!(corner.velocities.iter().all(|v| v.abs() < 1e-9), "stopped at the corner: {corner:?}");
    assert_eq!(trajectory.sample(5.25).positions, vec![2.0, 1.0]);
    assert!(time_parameterize_path(&[vec![0.0]], &limits).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn trapezoids_keep_limits_and_endpoints(
        from in -10.0f64..10.0, to in -10.0f64..10.0, v in 0.05f64..5.0, a in 0.05f64..5.0,
    ) {
        let limits = Limits::new(v, a);
        let p = MotionProfile::trapezoidal(from, to, limits).unwrap();
        prop_assert!(p.duration() > 0.0 || from == to);
        assert_within_limits(|t| p.sample(t), p.duration(), limits);
        prop_assert!((p.sample(0.0).position - from).abs() <= 1e-9);
        prop_assert_eq!(p.sample(p.duration()).position, to);
        // The triangle is reached exactly when the distance is shorter than v²/a.
        let short = (to - from).abs() < v * v / a;
        prop_assert_eq!(p.shape() == ProfileShape::Triangular, short && from != to);
        // Time-optimal: the closed-form minimum time of a bang-coast-bang move.
        let d = (to - from).abs();
        let optimum = if short { 2.0 * (d / a).sqrt() } else { d / v + v / a };
        prop_assert!((p.duration() - optimum).abs() <= 1e-9 * (1.0 + optimum));
        if short && from != to {
            prop_assert!((p.peak_velocity() - ((to - from).abs() * a).sqrt()).abs() < 1e-9);
        }
    }

    #[test]
    fn trapezoids_with_velocities_keep_limits(
        to in 0.5f64..10.0, v in 0.5f64..5.0, a in 0.5f64..5.0, f0 in 0.0f64..1.0, f1 in 0.0f64..1.0,
    ) {
        let limits = Limits::new(v, a);
        let (v0, v1) = (f0 * v, f1 * v);
        match MotionProfile::trapezoidal_with_velocities(0.0, to, v0, v1, limits) {
            Ok(p) => {
                prop_assert!(p.duration() > 0.0);
                assert_within_limits(|t| p.sample(t), p.duration(), limits);
                prop_assert!((p.sample(0.0).velocity - v0).abs() <= 1e-9);
                let end = p.sample(p.duration());
                prop_assert_eq!((end.position, end.velocity), (to, v1));
                let before = p.sample(p.duration() * (1.0 - 1e-12));
                prop_assert!((before.position - to).abs() < 1e-6 && (before.velocity - v1).abs() < 1e-6);
            }
            Err(PlanError::Infeasible { .. }) => prop_assert!((v1 * v1 - v0 * v0).abs() / (2.0 * a) > to * (1.0 - 1e-9)),
            Err(e) => prop_assert!(false, "unexpected {e}"),
        }
    }

    #[test]
    fn s_curves_keep_limits_and_endpoints(
        from in -5.0f64..5.0, to in -5.0f64..5.0, v in 0.1f64..3.0, a in 0.1f64..3.0, j in 0.1f64..10.0,
    ) {
        let limits = Limits::with_jerk(v, a, j);
        let p = MotionProfile::s_curve(from, to, limits).unwrap();
        prop_assert!(p.duration() > 0.0 || from == to);
        assert_within_limits(|t| p.sample(t), p.duration(), limits);
        prop_assert_eq!(p.sample(p.duration()).position, to);
        let before = p.sample(p.duration() * (1.0 - 1e-12));
        prop_assert!((before.position - to).abs() < 1e-9, "continuous into the end: {} vs {}", before.position, to);
        prop_assert!(before.velocity.abs() < 1e-6);
    }

    #[test]
    fn synchronized_profiles_keep_each_joints_limits(
        joints in proptest::collection::vec((-3.0f64..3.0, -3.0f64..3.0, 0.1f64..3.0, 0.1f64..3.0), 1..6),
    ) {
        let from: Vec<f64> = joints.iter().map(|j| j.0).collect();
        let to: Vec<f64> = joints.iter().map(|j| j.1).collect();
        let limits: Vec<Limits> = joints.iter().map(|j| Limits::new(j.2, j.3)).collect();
        let sync = SynchronizedProfile::trapezoidal(&from, &to, &limits).unwrap();
        for (i, axis) in sync.axes().iter().enumerate() {
            prop_assert!((axis.duration() - sync.duration()).abs() <= 1e-9 * (1.0 + sync.duration()));
            assert_within_limits(|t| axis.sample(t), sync.duration(), limits[i]);
            prop_assert_eq!(axis.sample(sync.duration()).position, to[i]);
            let before = axis.sample(sync.duration() * (1.0 - 1e-12));
            prop_assert!((before.position - to[i]).abs() < 1e-9);
        }
    }

    #[test]
    fn splines_hit_their_waypoints_and_boundaries(
        steps in proptest::collection::vec((0.1f64..2.0, -5.0f64..5.0), 1..8),
        y0 in -5.0f64..5.0, v0 in -2.0f64..2.0, v1 in -2.0f64..2.0, a0 in -2.0f64..2.0, a1 in -2.0f64..2.0,
    ) {
        let mut times = vec![0.0];
        let mut values = vec![y0];
        for (dt, y) in &steps {
            times.push(times[times.len() - 1] + dt);
            values.push(*y);
        }
        let natural = CubicSpline::natural(&times, &values).unwrap();
        let clamped = CubicSpline::clamped(&times, &values, v0, v1).unwrap();
        for (t, y) in times.iter().zip(&values) {
            prop_assert!((natural.sample(*t).position - y).abs() <= 1e-9);
            prop_assert!((clamped.sample(*t).position - y).abs() <= 1e-9);
        }
        let end = times[times.len() - 1];
        prop_assert!((clamped.sample(0.0).velocity - v0).abs() <= 1e-9);
        prop_assert!((clamped.sample(end).velocity - v1).abs() <= 1e-9);
        prop_assert!(natural.sample(0.0).acceleration.abs() <= 1e-9 && natural.sample(end).acceleration.abs() <= 1e-9);

        let start = State1 { position: y0, velocity: v0, acceleration: a0 };
        let goal = State1 { position: values[1], velocity: v1, acceleration: a1 };
        let q = QuinticPolynomial::new(start, goal, steps[0].0).unwrap();
        let s0 = q.sample(0.0);
        prop_assert!((s0.position - y0).abs() <= 1e-9 && (s0.velocity - v0).abs() <= 1e-9 && (s0.acceleration - a0).abs() <= 1e-9);
        // The polynomial itself (not the clamped end state) meets the goal just before the end.
        let before = q.sample(steps[0].0 * (1.0 - 1e-13));
        prop_assert!((before.position - goal.position).abs() <= 1e-9, "{} vs {}", before.position, goal.position);
        prop_assert!((before.velocity - v1).abs() <= 1e-6 && (before.acceleration - a1).abs() <= 1e-5);
    }

    #[test]
    fn synchronized_s_curves_keep_each_joints_limits(
        joints in proptest::collection::vec((-3.0f64..3.0, -3.0f64..3.0, 0.1f64..3.0, 0.1f64..3.0, 0.1f64..10.0), 1..5),
    ) {
        let from: Vec<f64> = joints.iter().map(|j| j.0).collect();
        let to: Vec<f64> = joints.iter().map(|j| j.1).collect();
        let limits: Vec<Limits> = joints.iter().map(|j| Limits::with_jerk(j.2, j.3, j.4)).collect();
        let sync = SynchronizedProfile::s_curve(&from, &to, &limits).unwrap();
        let slowest = (0..from.len())
            .map(|i| MotionProfile::s_curve(from[i], to[i], limits[i]).unwrap().duration())
            .fold(0.0, f64::max);
        prop_assert_eq!(sync.duration(), slowest);
        for (i, axis) in sync.axes().iter().enumerate() {
            prop_assert_eq!(axis.duration(), sync.duration());
            assert_within_limits(|t| axis.sample(t), sync.duration(), limits[i]);
            prop_assert_eq!(axis.sample(sync.duration()).position, to[i]);
            let before = axis.sample(sync.duration() * (1.0 - 1e-12));
            prop_assert!((before.position - to[i]).abs() < 1e-9);
        }
    }

    #[test]
    fn path_timing_keeps_joint_limits(
        points in proptest::collection::vec(proptest::collection::vec(-2.0f64..2.0, 3), 2..6),
        v in proptest::collection::vec(0.1f64..2.0, 3), a in proptest::collection::vec(0.1f64..2.0, 3),
    ) {
        let limits: Vec<Limits> = v.iter().zip(&a).map(|(v, a)| Limits::new(*v, *a)).collect();
        let trajectory = time_parameterize_path(&points, &limits).unwrap();
        prop_assert!(trajectory.duration() > 0.0);
        let n = 3000;
        for i in 0..=n {
            let state = trajectory.sample(trajectory.duration() * i as f64 / n as f64);
            for (j, l) in limits.iter().enumerate() {
                prop_assert!(state.velocities[j].abs() <= l.max_velocity + slack(l.max_velocity));
                prop_assert!(state.accelerations[j].abs() <= l.max_acceleration + slack(l.max_acceleration));
            }
        }
        prop_assert_eq!(&trajectory.sample(trajectory.duration()).positions, points.last().unwrap());
        let start = trajectory.sample(0.0).positions;
        for (q, p) in start.iter().zip(&points[0]) {
            prop_assert!((q - p).abs() <= 1e-9);
        }
    }
}

// ---- path tracking: a unicycle integrated with Pose2::integrate ----

const DT: f64 = 0.05;

fn straight() -> Vec<Pose2> {
    vec![Pose2::new(0.0, 0.0, 0.0), Pose2::new(20.0, 0.0, 0.0)]
}

fn l_shape() -> Vec<Pose2> {
    vec![Pose2::new(0.0, 0.0, 0.0), Pose2::new(5.0, 0.0, 0.0), Pose2::new(5.0, 5.0, 0.0)]
}

/// Runs `controller` until it commands zero or `steps` run out; returns the visited poses.
fn simulate(mut pose: Pose2, steps: usize, mut controller: impl FnMut(&Pose2) -> Twist2) -> Vec<Pose2> {
    let mut visited = vec![pose];
    for _ in 0..steps {
        let twist = controller(&pose);
        if twist == Twist2::ZERO {
            break;
        }
        pose = pose.integrate(&twist, DT);
        visited.push(pose);
    }
    visited
}

#[test]
fn heading_pid_converges_to_a_straight_line_and_finishes_the_l() {
    let path = straight();
    let mut controller = HeadingController::new(1.0, 0.5);
    let visited = simulate(Pose2::new(0.0, 1.0, 0.8), 2000, |p| controller.compute(p, &path, DT));
    // After 10 m the cross-track error has died out.
    let late: Vec<&Pose2> = visited.iter().filter(|p| p.x > 10.0).collect();
    assert!(!late.is_empty());
    assert!(late.iter().all(|p| p.y.abs() < 0.02), "cross-track {:?}", late.iter().map(|p| p.y).fold(0.0, f64::max));

    let path = l_shape();
    let mut controller = HeadingController::new(0.8, 0.5);
    let visited = simulate(Pose2::new(0.0, -0.3, 0.0), 4000, |p| controller.compute(p, &path, DT));
    let end = visited.last().unwrap();
    assert!(end.distance(&path[2]) <= controller.goal_tolerance_m + 1e-9, "ended at {end:?}");
}

#[test]
fn pure_pursuit_converges_and_finishes_the_l() {
    let path = straight();
    let controller = PurePursuit::new(1.0, 0.8);
    let visited = simulate(Pose2::new(0.0, -1.5, -0.5), 2000, |p| controller.compute(p, &path));
    assert!(visited.iter().filter(|p| p.x > 10.0).all(|p| p.y.abs() < 0.01));
    assert!(visited.last().unwrap().distance(&path[1]) <= controller.goal_tolerance_m + 1e-9);

    let path = l_shape();
    let visited = simulate(Pose2::new(0.0, 0.0, std::f64::consts::PI), 4000, |p| controller.compute(p, &path));
    let end = visited.last().unwrap();
    assert!(end.distance(&path[2]) <= controller.goal_tolerance_m + 1e-9, "ended at {end:?}");
    // Corner cut is bounded by the lookahead.
    assert!(visited.iter().all(|p| p.x <= 5.0 + 0.5 && p.y >= -0.5 - 1e-9 || p.x < 0.5));
    assert_eq!(controller.compute(&Pose2::default(), &[]), Twist2::ZERO);
    assert_eq!(HeadingController::new(1.0, 1.0).compute(&Pose2::default(), &[], DT), Twist2::ZERO);
    let dwa = DynamicWindow::new(DwaConfig::default());
    assert_eq!(dwa.compute(&Pose2::default(), &Twist2::ZERO, &[], &[]), Twist2::ZERO);
}

#[test]
fn dwa_avoids_a_point_obstacle_on_the_line_and_keeps_its_limits() {
    let path = vec![Pose2::new(0.0, 0.0, 0.0), Pose2::new(10.0, 0.0, 0.0)];
    let obstacles = [(5.0, 0.0)];
    let config = DwaConfig::default();
    let planner = DynamicWindow::new(config.clone());
    let (mut pose, mut velocity) = (Pose2::new(0.0, 0.0, 0.0), Twist2::ZERO);
    let mut closest = f64::INFINITY;
    let mut reached = false;
    for _ in 0..2000 {
        let command = planner.compute(&pose, &velocity, &path, &obstacles);
        let eps = 1e-9;
        assert!((command.linear - velocity.linear).abs() <= config.linear_acceleration * config.control_period_s + eps);
        assert!(
            (command.angular - velocity.angular).abs() <= config.angular_acceleration * config.control_period_s + eps
        );
        assert!(command.linear <= config.max_linear + eps && command.linear >= config.min_linear - eps);
        assert!(command.angular.abs() <= config.max_angular + eps);
        // Apply it for one control period, checking clearance along the way.
        for _ in 0..4 {
            pose = pose.integrate(&command, config.control_period_s / 4.0);
            closest = closest.min((pose.x - 5.0).hypot(pose.y));
        }
        velocity = command;
        if pose.distance(&path[1]) <= config.goal_tolerance_m {
            reached = true;
            break;
        }
    }
    assert!(reached, "stopped at {pose:?}");
    assert!(closest > config.robot_radius_m, "came within {closest} m of the obstacle");
    // With no obstacle it drives straight down the line.
    let command = planner.compute(&Pose2::new(1.0, 0.0, 0.0), &Twist2::new(0.8, 0.0), &path, &[]);
    assert!(command.angular.abs() < 1e-9 && (command.linear - 0.8).abs() < 1e-9, "{command:?}");
}
