//! Picks succeed only when geometry allows: reach, gripper width, graspable flag, payload.

use super::room_with_robot;
use ferrobot_core::Pose2;
use ferrobot_core::hardware::{Arm, Gripper};
use ferrobot_sim::{
    ArmSpec, Bin, Command, GraspFailure, LidarSpec, Object, Shape, SimError, SimRobot, Vec2, World, share,
};

fn object(name: &str, shape: Shape, x: f64, y: f64, mass_kg: f64, graspable: bool) -> Object {
    Object {
        name: name.into(),
        kind: "ball".into(),
        colour: [220, 40, 40],
        colour_name: Some("red".into()),
        shape,
        pose: Pose2::new(x, y, 0.0),
        mass_kg,
        graspable,
        held_by: None,
    }
}

/// A robot at the origin facing +x with a 0.13 + 0.12 m arm at (0.05, 0): it reaches points
/// 0.01–0.25 m from (0.05, 0).
fn arm_world() -> World {
    let mut s = room_with_robot(-2.0, -2.0, 2.0, 2.0, Pose2::new(0.0, 0.0, 0.0), LidarSpec::LDS01);
    s.robots[0].arm = Some(ArmSpec::OPEN_MANIPULATOR);
    let ball = Shape::Circle { radius: 0.03 };
    s.objects.push(object("near_ball", ball.clone(), 0.25, 0.0, 0.1, true));
    s.objects.push(object("far_ball", ball.clone(), 0.05, -0.5, 0.1, true));
    s.objects.push(object("wide_box", Shape::Box { width: 0.1, height: 0.08 }, 0.2, 0.15, 0.1, true));
    s.objects.push(object("cube", Shape::Box { width: 0.05, height: 0.05 }, 0.15, -0.15, 0.1, false));
    s.objects.push(object("anvil", ball, 0.1, 0.2, 3.0, true));
    s.bins.push(Bin {
        name: "red_bin".into(),
        colour: [220, 40, 40],
        colour_name: Some("red".into()),
        shape: Shape::Box { width: 0.3, height: 0.3 },
        pose: Pose2::new(1.2, 0.0, 0.0),
    });
    World::new(s, 0).unwrap()
}

fn failure(result: Result<(), SimError>) -> GraspFailure {
    match result {
        Err(SimError::Grasp(f)) => f,
        other => panic!("expected a grasp failure, got {other:?}"),
    }
}

#[test]
fn out_of_reach_too_wide_not_graspable_and_too_heavy_are_refused() {
    let mut w = arm_world();
    let far = failure(w.pick(0, 1));
    assert_eq!(far, GraspFailure::OutOfReach { distance_m: 0.5, min_m: 0.010000000000000009, max_m: 0.25 });
    assert_eq!(far.to_string(), "target is 0.500 m from the shoulder; the arm reaches 0.010–0.250 m");
    assert_eq!(failure(w.pick(0, 2)).to_string(), "object `wide_box` is 0.080 m wide; the gripper opens 0.070 m");
    assert_eq!(failure(w.pick(0, 3)), GraspFailure::NotGraspable { object: "cube".into() });
    assert_eq!(failure(w.pick(0, 4)).to_string(), "object `anvil` weighs 3 kg; the arm lifts 0.5 kg");
    assert!(w.robots[0].arm.unwrap().held.is_none());
}

#[test]
fn pick_carry_and_place_in_the_matching_bin() {
    let mut w = arm_world();
    w.pick(0, 0).unwrap();
    assert_eq!(w.objects[0].held_by, Some(0));
    assert!(matches!(failure(w.pick(0, 1)), GraspFailure::AlreadyHolding { .. }));
    // The arm's gripper is on the ball: forward kinematics of the IK solution.
    let spec = w.robots[0].spec.arm.unwrap();
    let (_, tip) = spec.forward_kinematics(w.robots[0].arm.unwrap().joints);
    assert!((tip.x - 0.20).abs() < 1e-12 && tip.y.abs() < 1e-12);
    // Drive about 0.85 m forward: the held ball comes along (it no longer blocks the robot).
    w.set_command(0, Command::new(0.2, 0.0));
    w.run(85);
    w.set_command(0, Command::STOP);
    w.run(5);
    let x = w.robots[0].pose.x;
    assert!((x - 0.85).abs() < 1e-9, "robot at {x}"); // 0.125 ramp, 84 steps at 0.2, 0.075 braking
    assert!((w.objects[0].pose.x - (x + 0.25)).abs() < 1e-9, "ball carried at the gripper");
    // A place out of reach is refused, one into the bin counts as sorted.
    assert!(matches!(failure(w.place(0, Vec2::new(x + 1.0, 0.0)).map(|_| ())), GraspFailure::OutOfReach { .. }));
    let bin = w.place(0, Vec2::new(1.1, 0.0)).unwrap();
    assert_eq!(bin, Some(0));
    assert_eq!(w.sorted_count(), 1);
    assert!(matches!(failure(w.place(0, Vec2::new(1.1, 0.0)).map(|_| ())), GraspFailure::NotHolding));
}

#[test]
fn gripper_trait_closes_on_an_object_between_the_fingers() {
    let world = share(arm_world());
    let mut robot = SimRobot::new(world.clone(), 0);
    assert!(!robot.is_holding().unwrap());
    // Joints that put the gripper 0.2 m ahead of the shoulder: on the near ball.
    let spec = ArmSpec::OPEN_MANIPULATOR;
    let joints = spec.inverse_kinematics(Vec2::new(0.2, 0.0)).unwrap();
    robot.move_to(&joints, 1.0).unwrap();
    robot.open(0.07).unwrap();
    assert!(robot.close(5.0).unwrap());
    assert!(robot.is_holding().unwrap());
    assert!((robot.width_m().unwrap() - 0.06).abs() < 1e-12, "closed on the 6 cm ball");
    // Opening releases it where the gripper is.
    robot.open(0.07).unwrap();
    assert!(!robot.is_holding().unwrap());
    // With the gripper pointing at empty floor, closing grasps nothing.
    robot.move_to(&[1.5, 0.0], 1.0).unwrap();
    assert!(!robot.close(5.0).unwrap());
    assert!(robot.move_to(&[4.0, 0.0], 1.0).is_err(), "joint limits are checked");
}
