//! ferrobot-sim's integration tests: one binary, one module per contract.

#[path = "tests/camera.rs"]
mod camera;
#[path = "tests/collision.rs"]
mod collision;
#[path = "tests/control.rs"]
mod control;
#[path = "tests/determinism.rs"]
mod determinism;
#[path = "tests/env.rs"]
mod env;
#[path = "tests/grasp.rs"]
mod grasp;
#[path = "tests/lidar.rs"]
mod lidar;
#[path = "tests/render.rs"]
mod render;
#[path = "tests/scenario.rs"]
mod scenario;

use ferrobot_core::Pose2;
use ferrobot_sim::{Controller, LidarSpec, RobotSpec, Scenario, Vec2};

/// An empty walled room `[x0, x1] × [y0, y1]` with one LiDAR robot at `pose`.
pub fn room_with_robot(x0: f64, y0: f64, x1: f64, y1: f64, pose: Pose2, lidar: LidarSpec) -> Scenario {
    let mut s = Scenario::empty(Vec2::new(x0, y0), Vec2::new(x1, y1));
    let mut robot = RobotSpec::turtlebot3_burger("r", pose);
    robot.lidar = Some(lidar);
    robot.controller = Controller::Idle;
    s.robots.push(robot);
    s
}

/// Path of a shipped scenario.
pub fn shipped(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios").join(name)
}
