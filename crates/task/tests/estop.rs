//! The emergency stop brakes at the drive's emergency deceleration, not at its normal limit:
//! from full speed (0.22 m/s) the default robot is still within N = 1 control step of the stop
//! (0.05 s; it needs 0.044 s at 5 m/s²), and the distance it covers is v²/(2·a_estop).

use ferrobot_sim::Command;
use ferrobot_task::{
    Action, Destination, ESTOP_DECEL_MPS2, EStop, Observer, Plan, RunOptions, SafetyLimits, TaskEvent, TaskSpec,
};

/// Control steps within which the robot is stationary after an e-stop at full speed.
const N_STEPS: usize = 1;

fn go_to(x: f64, y: f64) -> Plan {
    let to = Destination { label: format!("({x}, {y})"), point: [x, y], bin: None };
    Plan { actions: vec![Action::GoTo { to, follow_line: false }] }
}

/// Presses the e-stop once the robot drives at (nearly) full speed, well into a straight drive.
struct PressAtSpeed {
    estop: EStop,
    pressed_at: Option<(f64, f64)>,
}

impl Observer for PressAtSpeed {
    fn on_step(&mut self, robot: &dyn ferrobot_core::robot::Robot) {
        let world = crate::robot_world(robot);
        let r = &world.robots[0];
        if self.pressed_at.is_none() && r.pose.x > 2.0 && r.velocity.vx > 0.215 {
            self.estop.press();
            self.pressed_at = Some((r.pose.x, r.velocity.vx));
        }
    }
}

fn moved(a: &ferrobot_core::Pose2, b: &ferrobot_core::Pose2) -> f64 {
    (a.x - b.x).hypot(a.y - b.y)
}

#[test]
fn the_default_estop_deceleration_is_far_above_the_normal_limits() {
    let limits = SafetyLimits::for_robot([0.0, 0.0], [6.0, 4.5], 0.105);
    assert_eq!(limits.estop_decel_mps2, ESTOP_DECEL_MPS2);
    assert!(limits.estop_decel_mps2 >= 5.0 * limits.max_linear_accel_mps2);
    // 0.22 m/s to standstill within one 0.05 s step.
    assert!(limits.max_linear_mps / limits.estop_decel_mps2 <= 0.05);
}

#[test]
fn an_estop_at_full_speed_stops_the_robot_within_one_step_after_v2_over_2a() {
    let mut world = crate::default_world(1).expect("default world");
    // From the start (0.9, 0.9) along the open floor line to n2 (5.1, 0.9): a straight drive.
    let plan = go_to(5.1, 0.9);
    let estop = EStop::new();
    let mut observer = PressAtSpeed { estop: estop.clone(), pressed_at: None };
    let report = crate::run_plan(
        &mut world,
        0,
        "",
        &TaskSpec { steps: vec![] },
        &plan,
        &RunOptions::default(),
        &estop,
        &mut observer,
    );
    assert_eq!(report.failure_reason.as_deref(), Some("emergency stop"));
    assert!(observer.pressed_at.is_some(), "the robot reached full speed");
    let a = ESTOP_DECEL_MPS2;
    assert_eq!(world.robots[0].emergency_brake_mps2, Some(a), "the brake is engaged while the stop is latched");
    let logged = report.events.iter().any(
        |e| matches!(e, TaskEvent::Log { message, .. } if message.starts_with("emergency stop: braking at 5 m/s²")),
    );
    assert!(logged, "the report says how it braked");

    // The world as the dashboard's idle loop then steps it.
    let v = world.robots[0].velocity;
    assert!(v.vx > 0.215, "{v:?}");
    let start = world.robots[0].pose;
    let mut normal = world.clone();
    // A command sent while braking is ignored.
    world.set_command(0, Command::new(0.22, 0.0));
    for _ in 0..N_STEPS {
        world.step();
    }
    let r = &world.robots[0];
    assert_eq!(r.velocity, Command::STOP, "stationary within {N_STEPS} step(s)");
    let expected = v.vx * v.vx / (2.0 * a);
    let d = moved(&start, &r.pose);
    assert!((d - expected).abs() < 1e-5, "stopped after {d} m, v²/(2a) = {expected} m");
    let stopped = r.pose;
    world.run(20);
    assert_eq!(world.robots[0].pose, stopped, "and it stays still while latched");
    assert_eq!(world.collisions(), 0);

    // Without the emergency brake a zero command only ramps the wheels down at the drive's
    // normal 2.5 m/s²: it takes longer.
    normal.release_emergency_brake(0);
    normal.set_command(0, Command::STOP);
    let mut steps = 0;
    while normal.robots[0].velocity != Command::STOP && steps < 100 {
        normal.step();
        steps += 1;
    }
    assert!(steps > N_STEPS, "the normal limit stops in {steps} steps");
}

#[test]
fn the_brake_covers_v2_over_2a_for_any_deceleration_and_releases() {
    // From 0.2 m/s, 0.2 / (a·0.05) steps rounded up: the stop falls inside the last one.
    for (a, steps) in [(0.45, 9usize), (0.9, 5), (1.9, 3), (5.0, 1), (40.0, 1)] {
        let mut world = crate::default_world(3).expect("default world");
        world.robots[0].spec.slip_std = 0.0;
        world.set_command(0, Command::new(0.2, 0.0));
        world.run(40);
        let v = world.robots[0].velocity.vx;
        assert!((v - 0.2).abs() < 1e-12, "{v}");
        let start = world.robots[0].pose;
        world.emergency_brake(0, a);
        let mut n = 0;
        while world.robots[0].velocity != Command::STOP {
            world.step();
            n += 1;
            assert!(n <= steps, "a = {a}: still moving after {n} steps");
        }
        assert_eq!(n, steps, "a = {a}");
        let d = moved(&start, &world.robots[0].pose);
        assert!((d - v * v / (2.0 * a)).abs() < 1e-9, "a = {a}: {d} m vs {} m", v * v / (2.0 * a));
        world.release_emergency_brake(0);
        world.run(10);
        assert!(world.robots[0].velocity.vx > 0.0, "released: it obeys its command again");
    }
}

#[test]
fn a_session_keeps_braking_while_latched_and_releases_on_reset() {
    let mut session = crate::session(crate::default_world(1).expect("world"));
    let estop = session.estop();
    estop.press();
    session.step_idle().expect("idle step");
    assert_eq!(crate::world(&session).robots[0].emergency_brake_mps2, Some(ESTOP_DECEL_MPS2));
    estop.reset();
    session.step_idle().expect("idle step");
    assert_eq!(crate::world(&session).robots[0].emergency_brake_mps2, None);
}
