//! Pure pursuit reaches its goal; the PID line follower stays on the floor lines.

use super::{room_with_robot, shipped};
use ferrobot_core::Pose2;
use ferrobot_core::hardware::{DriveBase, LaserScanner};
use ferrobot_sim::{Controller, LidarSpec, PurePursuit, SimRobot, Vec2, World, load_world, share};

fn distance_to_lines(world: &World, p: Vec2) -> f64 {
    let g = &world.line_graph;
    g.edges
        .iter()
        .map(|&(a, b)| {
            let (a, b) = (g.nodes[a].position, g.nodes[b].position);
            let e = b - a;
            let s = ((p - a).dot(e) / e.dot(e)).clamp(0.0, 1.0);
            p.distance(a + e * s)
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn pick_and_sort_robot_follows_the_floor_lines_to_the_end_of_its_route() {
    let mut world = load_world(shipped("pick_and_sort.yaml"), 0).unwrap();
    let mut worst: f64 = 0.0;
    let mut steps = 0;
    while !world.robots[0].controller.finished() && steps < 20_000 {
        world.step();
        steps += 1;
        let p = world.robots[0].pose;
        worst = worst.max(distance_to_lines(&world, Vec2::new(p.x, p.y)));
    }
    assert!(world.robots[0].controller.finished(), "route not finished after {steps} steps");
    assert_eq!(world.collisions(), 0);
    assert!(worst < 0.02, "the robot strayed {worst} m from the lines");
    // Home again: the route ends at n0.
    let p = world.robots[0].pose;
    assert!(Vec2::new(p.x, p.y).distance(Vec2::new(0.6, 0.6)) < 0.03, "ended at ({}, {})", p.x, p.y);
}

#[test]
fn pure_pursuit_reaches_the_last_waypoint() {
    let mut s = room_with_robot(-3.0, -3.0, 3.0, 3.0, Pose2::new(-2.0, -2.0, 0.0), LidarSpec::LDS01);
    let path = vec![Vec2::new(-1.0, -2.0), Vec2::new(0.0, -1.0), Vec2::new(0.0, 1.5), Vec2::new(2.0, 2.0)];
    s.robots[0].controller = Controller::PurePursuit(PurePursuit::new(path, 0.3, 0.2));
    let mut world = World::new(s, 0).unwrap();
    let mut steps = 0;
    while !world.robots[0].controller.finished() && steps < 5000 {
        world.step();
        steps += 1;
    }
    let p = world.robots[0].pose;
    assert!(world.robots[0].controller.finished());
    assert!(Vec2::new(p.x, p.y).distance(Vec2::new(2.0, 2.0)) <= 0.05 + 1e-9);
    assert_eq!(world.collisions(), 0);
}

#[test]
fn drive_base_trait_moves_the_robot_and_reports_odometry() {
    let world = share(
        World::new(room_with_robot(-3.0, -3.0, 3.0, 3.0, Pose2::new(0.0, 0.0, 0.0), LidarSpec::LDS01), 0).unwrap(),
    );
    let mut robot = SimRobot::new(world.clone(), 0);
    robot.send_velocity(&ferrobot_core::Twist2::new(0.2, 0.0)).unwrap();
    world.lock().unwrap().run(100); // 5 s
    let odom = robot.odometry().unwrap();
    // 2.5 m/s² at 20 Hz ramps 0.125 m/s the first step, then 99 steps at 0.2 m/s.
    assert!((odom.x - (0.125 * 0.05 + 0.2 * 0.05 * 99.0)).abs() < 1e-9, "odometry x = {}", odom.x);
    assert!((robot.current_velocity().unwrap().linear - 0.2).abs() < 1e-12);
    let scan = robot.scan().unwrap();
    assert_eq!(scan.ranges_m.len(), 360);
    assert!((scan.ranges_m[0] - (3.0 - odom.x)).abs() < 1e-9, "no odometry noise: truth = odometry");
}
