//! The safety monitor: no command over a limit ever reaches the robot, the e-stop halts motion
//! within one control step, and interventions say why.

use ferrobot_core::Pose2;
use ferrobot_sim::{Command, Controller, RobotSpec, Scenario, Vec2, World};
use ferrobot_task::{EStop, RobotState, SafetyLimits, SafetyMonitor, check_command, check_grip_force};
use proptest::prelude::*;

const DT: f64 = 0.05;

fn limits() -> SafetyLimits {
    SafetyLimits::for_robot([0.0, 0.0], [6.0, 4.5], 0.105)
}

fn state(pose: Pose2, scan: &[f64]) -> RobotState<'_> {
    RobotState { pose, scan, angle_min_rad: 0.0, angle_increment_rad: std::f64::consts::TAU / scan.len().max(1) as f64 }
}

fn any_speed() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -3.0..3.0f64,
        1 => Just(0.0),
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(1e9)],
    ]
}

fn any_command() -> impl Strategy<Value = Command> {
    (any_speed(), prop_oneof![9 => Just(0.0), 1 => -1.0..1.0f64], any_speed()).prop_map(|(vx, vy, omega)| Command {
        vx,
        vy,
        omega,
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Whatever the skills ask, over a whole sequence of steps with random poses and scans,
    /// what the monitor lets through passes the independent check.
    #[test]
    fn no_command_over_a_limit_gets_through(
        steps in prop::collection::vec(
            (any_command(), -0.5..6.5f64, -0.5..5.0f64, -4.0..4.0f64, prop::collection::vec(0.12..3.5f64, 36), any::<bool>()),
            1..40,
        ),
        press_at in prop::option::of(0usize..40),
    ) {
        let estop = EStop::new();
        let mut monitor = SafetyMonitor::new(limits(), estop.clone());
        for (k, (request, x, y, theta, scan, far)) in steps.iter().enumerate() {
            if press_at == Some(k) {
                estop.press();
            }
            // Half the time the room is open: only far returns.
            let scan: Vec<f64> = scan.iter().map(|r| if *far { r + 1.0 } else { *r }).collect();
            let s = state(Pose2::new(*x, *y, *theta), &scan);
            let prev = monitor.last();
            let (sent, _) = monitor.filter(*request, &s, DT);
            let broken = check_command(&monitor.limits, prev, sent, &s, estop.is_pressed(), DT);
            prop_assert!(broken.is_empty(), "request {:?} → sent {:?}: {:?}", request, sent, broken);
        }
    }

    /// Gripper forces are limited.
    #[test]
    fn no_grip_force_over_the_limit(requested in prop_oneof![-10.0..100.0f64, Just(f64::NAN), Just(f64::INFINITY)]) {
        let monitor = SafetyMonitor::new(limits(), EStop::new());
        let (force, intervention) = monitor.grip_force(requested);
        prop_assert!(check_grip_force(&monitor.limits, force).is_none());
        let within = requested <= monitor.limits.max_grip_force_n;
        prop_assert_eq!(intervention.is_some(), !within);
    }

    /// Pressed at any moment of a drive at any speed, the e-stop makes the very next command
    /// that reaches the robot a full stop; from then on the base only slows (at its own braking
    /// limit: 2.5 m/s², 3.2 rad/s² for the TurtleBot3) and is still within a few steps.
    #[test]
    fn an_estop_halts_motion_within_one_control_step(speed in 0.05..0.22f64, turn in -1.5..1.5f64, press_at in 1u64..60) {
        let mut scenario = Scenario::empty(Vec2::new(0.0, 0.0), Vec2::new(20.0, 20.0));
        let mut robot = RobotSpec::turtlebot3_burger("burger", Pose2::new(10.0, 10.0, 0.0));
        robot.controller = Controller::Idle;
        scenario.robots.push(robot);
        let mut world = World::new(scenario, 7).unwrap();
        let estop = EStop::new();
        let mut monitor = SafetyMonitor::new(SafetyLimits::for_robot([0.0, 0.0], [20.0, 20.0], 0.105), estop.clone());
        for step in 0..press_at + 20 {
            if step == press_at {
                estop.press();
            }
            let r = &world.robots[0];
            let s = RobotState { pose: r.pose, scan: &r.scan, angle_min_rad: 0.0, angle_increment_rad: std::f64::consts::TAU / 360.0 };
            let (sent, _) = monitor.filter(Command::new(speed, turn), &s, DT);
            if step >= press_at {
                prop_assert_eq!(sent, Command::STOP, "step {} after the press", step - press_at);
            }
            let before = world.robots[0].velocity;
            world.set_command(0, sent);
            world.step();
            if step >= press_at {
                prop_assert_eq!(world.robots[0].external, Some(Command::STOP));
                let after = world.robots[0].velocity;
                prop_assert!(after.vx.abs() <= before.vx.abs() + 1e-12 && after.omega.abs() <= before.omega.abs() + 1e-12);
            }
        }
        prop_assert!(world.robots[0].velocity.vx.abs() < 1e-9 && world.robots[0].velocity.omega.abs() < 1e-9);
    }
}

#[test]
fn forward_motion_towards_a_close_obstacle_is_vetoed_with_a_reason() {
    let mut monitor = SafetyMonitor::new(limits(), EStop::new());
    let mut scan = vec![3.0; 360];
    scan[0] = 0.13; // 2.5 cm from the robot's edge, straight ahead
    let s = state(Pose2::new(3.0, 2.0, 0.0), &scan);
    for _ in 0..5 {
        let (sent, why) = monitor.filter(Command::new(0.2, 0.3), &s, DT);
        assert_eq!(sent.vx, 0.0);
        assert!(sent.omega != 0.0, "turning away is still allowed");
        assert!(why.iter().any(|i| i.action == "veto_obstacle" && i.reason.contains("ahead")), "{why:?}");
    }
    // Backing away is allowed.
    let (sent, _) = monitor.filter(Command::new(-0.05, 0.0), &s, DT);
    assert!(sent.vx < 0.0);
}

#[test]
fn speed_and_acceleration_are_clamped_and_the_workspace_kept() {
    let mut monitor = SafetyMonitor::new(limits(), EStop::new());
    let scan = vec![f64::INFINITY; 360];
    let s = state(Pose2::new(3.0, 2.0, 0.0), &scan);
    let (sent, why) = monitor.filter(Command::new(5.0, 9.0), &s, DT);
    assert!((sent.vx - 1.0 * DT).abs() < 1e-12, "one step of 1 m/s² from rest: {sent:?}");
    assert!((sent.omega - 4.0 * DT).abs() < 1e-12);
    assert!(why.iter().any(|i| i.action == "clamp_velocity"));
    assert!(why.iter().any(|i| i.action == "clamp_acceleration"));
    // At the wall's edge of the workspace, heading out: no forward motion.
    let edge = state(Pose2::new(5.874, 2.0, 0.0), &scan);
    let mut monitor = SafetyMonitor::new(limits(), EStop::new());
    let (sent, why) = monitor.filter(Command::new(0.04, 0.0), &edge, DT);
    assert_eq!(sent.vx, 0.0);
    assert!(why.iter().any(|i| i.action == "veto_workspace"), "{why:?}");
}

#[test]
fn the_independent_check_catches_what_the_monitor_would_not_send() {
    let l = limits();
    let scan = vec![f64::INFINITY; 360];
    let s = state(Pose2::new(3.0, 2.0, 0.0), &scan);
    assert!(!check_command(&l, Command::STOP, Command::new(0.3, 0.0), &s, false, DT).is_empty(), "too fast");
    assert!(!check_command(&l, Command::STOP, Command::new(0.2, 0.0), &s, false, DT).is_empty(), "too sudden");
    assert!(!check_command(&l, Command::new(0.1, 0.0), Command::new(0.1, 0.0), &s, true, DT).is_empty(), "e-stop");
    assert!(
        check_command(&l, Command::new(0.2, 0.0), Command::new(0.0, 0.0), &s, false, DT).is_empty(),
        "braking is fine"
    );
    let mut close = vec![f64::INFINITY; 360];
    close[0] = 0.12;
    let near = state(Pose2::new(3.0, 2.0, 0.0), &close);
    assert!(
        !check_command(&l, Command::new(0.05, 0.0), Command::new(0.05, 0.0), &near, false, DT).is_empty(),
        "obstacle"
    );
}

#[test]
fn a_latched_estop_holds_until_reset() {
    let estop = EStop::new();
    let mut monitor = SafetyMonitor::new(limits(), estop.clone());
    let scan = vec![f64::INFINITY; 360];
    let s = state(Pose2::new(3.0, 2.0, 0.0), &scan);
    estop.press();
    let (sent, why) = monitor.filter(Command::new(0.05, 0.0), &s, DT);
    assert_eq!(sent, Command::STOP);
    assert_eq!(why[0].action, "estop");
    let (sent, why) = monitor.filter(Command::new(0.05, 0.0), &s, DT);
    assert_eq!(sent, Command::STOP);
    assert!(why.is_empty(), "reported once per latch");
    estop.reset();
    let (sent, _) = monitor.filter(Command::new(0.05, 0.0), &s, DT);
    assert!(sent.vx > 0.0);
    // A non-finite command is a software fault: it latches the stop.
    let (sent, _) = monitor.filter(Command::new(f64::NAN, 0.0), &s, DT);
    assert_eq!(sent, Command::STOP);
    assert!(estop.is_pressed());
}
