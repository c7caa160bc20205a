//! A robot driven into a wall reports a collision and stops; it never passes.

use super::room_with_robot;
use ferrobot_core::Pose2;
use ferrobot_sim::{Command, Controller, DriveModel, LidarSpec, Obstacle, Owner, RobotSpec, Shape, World};

#[test]
fn turtlebot_driven_into_a_wall_stops_at_the_wall() {
    let mut s = room_with_robot(-1.0, -1.0, 1.0, 1.0, Pose2::new(0.0, 0.0, 0.0), LidarSpec::LDS01);
    s.robots[0].controller = Controller::Constant(Command::new(0.22, 0.0));
    let mut world = World::new(s, 0).unwrap();
    let mut first_contact = None;
    for step in 1..=400 {
        world.step();
        let x = world.robots[0].pose.x;
        assert!(x + 0.105 <= 1.0 + 1e-12, "step {step}: robot edge at {} is past the wall", x + 0.105);
        if first_contact.is_none() && !world.contacts.is_empty() {
            first_contact = Some(step);
            assert_eq!(world.contacts[0].other.kind(), Owner::WALL);
        }
    }
    // 0.895 m at 0.22 m/s (after a 0.09 s ramp at 2.5 m/s²) is about 4.1 s, step 82.
    let step = first_contact.expect("the robot never touched the wall");
    assert!((75..=90).contains(&step), "first contact at step {step}");
    assert_eq!(world.collisions(), 1, "one contact event while pressed against the wall");
    assert!(world.robots[0].in_contact);
    assert_eq!(world.robots[0].velocity, Command::STOP);
    assert!(world.robots[0].pose.x > 1.0 - 0.105 - 1e-3, "stopped within 1 mm of the wall");
}

#[test]
fn fast_robot_does_not_tunnel_through_a_thin_wall() {
    // 5 m/s at 20 Hz moves 0.25 m a step; the wall is 1 cm thick.
    let mut s = room_with_robot(-5.0, -5.0, 5.0, 5.0, Pose2::new(0.0, 0.0, 0.0), LidarSpec::LDS01);
    s.obstacles.push(Obstacle {
        name: None,
        shape: Shape::Box { width: 0.01, height: 2.0 },
        pose: Pose2::new(1.0, 0.0, 0.0),
        colour: [0, 0, 0],
    });
    s.robots[0].drive = DriveModel::Unicycle { max_linear_mps: 5.0, max_angular_radps: 3.0 };
    s.robots[0].controller = Controller::Constant(Command::new(5.0, 0.0));
    let mut world = World::new(s, 0).unwrap();
    for _ in 0..100 {
        world.step();
        assert!(world.robots[0].pose.x < 1.0 - 0.005 - 0.105 + 1e-9);
    }
    assert_eq!(world.collisions(), 1);
    assert_eq!(world.contacts[0].other, Owner::new(Owner::OBSTACLE, 0));
}

#[test]
fn holonomic_robot_sliding_sideways_is_stopped_too() {
    let mut s = room_with_robot(-1.0, -1.0, 1.0, 1.0, Pose2::new(0.0, 0.0, 0.0), LidarSpec::LDS01);
    s.robots[0].drive = DriveModel::Holonomic { max_speed_mps: 1.0, max_angular_radps: 1.0 };
    s.robots[0].controller = Controller::Constant(Command { vx: 0.0, vy: 1.0, omega: 0.0 });
    let mut world = World::new(s, 0).unwrap();
    world.run(100);
    let p = world.robots[0].pose;
    assert!(p.y + 0.105 <= 1.0 + 1e-12 && p.y > 0.89, "y = {}", p.y);
    assert!(p.x.abs() < 1e-12);
    assert_eq!(world.collisions(), 1);
}

#[test]
fn robots_driving_head_on_stop_without_overlapping() {
    let mut s = room_with_robot(-3.0, -3.0, 3.0, 3.0, Pose2::new(-1.0, 0.0, 0.0), LidarSpec::LDS01);
    s.robots[0].controller = Controller::Constant(Command::new(0.2, 0.0));
    let mut b = RobotSpec::turtlebot3_burger("b", Pose2::new(1.0, 0.0, std::f64::consts::PI));
    b.controller = Controller::Constant(Command::new(0.2, 0.0));
    s.robots.push(b);
    let mut world = World::new(s, 0).unwrap();
    for _ in 0..300 {
        world.step();
        let (a, b) = (world.robots[0].pose, world.robots[1].pose);
        assert!(a.distance(&b) >= 0.21 - 1e-9, "overlap: {}", a.distance(&b));
    }
    assert!(world.collisions() >= 2, "both robots report the contact");
    assert!(world.robots.iter().all(|r| r.in_contact));
}

#[test]
fn a_robot_may_not_start_inside_an_obstacle() {
    let mut s = room_with_robot(-3.0, -3.0, 3.0, 3.0, Pose2::new(0.0, 0.0, 0.0), LidarSpec::LDS01);
    s.obstacles.push(Obstacle {
        name: None,
        shape: Shape::Circle { radius: 0.2 },
        pose: Pose2::new(0.25, 0.0, 0.0),
        colour: [0, 0, 0],
    });
    let err = World::new(s, 0).unwrap_err().to_string();
    assert_eq!(err, "<world>:0:0: robots[0].pose: robot `r` at (0, 0) starts overlapping obstacle 0");
}
