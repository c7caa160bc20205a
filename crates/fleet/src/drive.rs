//! What the fleet's robot processes (formation members, carriers) share about driving a robot
//! reached over ROS 2.

use ferrobot_core::hardware::Command;
use ferrobot_core::robot::Robot;
use ferrobot_ros::RosRobot;

use crate::error::FleetError;

/// The robot's own failure (its odometry stopped: the world process is gone), said as such.
pub(crate) fn robot_error(e: ferrobot_core::CoreError) -> FleetError {
    FleetError::Parameter { name: "robot", message: e.to_string() }
}

/// Commands the robot still and steps once, so the zero command goes out; failures are moot
/// here (the process is stopping, or the world is gone).
pub(crate) fn stop(robot: &mut RosRobot) {
    if let Some(drive) = robot.drive() {
        let _ = drive.send_command(&Command::STOP);
    }
    let _ = robot.step();
}
