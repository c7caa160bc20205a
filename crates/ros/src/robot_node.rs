//! One robot as a TurtleBot3-style ROS 2 node: its sensors published, its `cmd_vel` received.

use ferrobot_core::Pose2;
use ferrobot_core::hardware::{ColorImage, Command, LaserScan as CoreScan};

use crate::bridge::{Frames, RobotState, image_message, odometry_message, scan_message, tf_message, transform_stamped};
use crate::error::Result;
use crate::manipulator::{self, ManipulatorCommand, ManipulatorResult, ObjectState};
use crate::msgs::geometry_msgs::Twist;
use crate::msgs::nav_msgs::{OccupancyGrid, Odometry};
use crate::msgs::sensor_msgs::{Image, JointState, LaserScan};
use crate::msgs::std_msgs::{Header, StringMessage};
use crate::msgs::tf2_msgs::TfMessage;
use crate::node::{Context, Node, Publisher, Subscription};
use crate::wire::Qos;

/// One robot's ROS 2 node: publishers of its sensors and a subscription to its `cmd_vel`.
pub struct RobotNode {
    node: Node,
    frames: Frames,
    scan: Publisher<LaserScan>,
    odom: Publisher<Odometry>,
    tf: Publisher<TfMessage>,
    tf_static: Publisher<TfMessage>,
    image: Publisher<Image>,
    joints: Publisher<JointState>,
    map: Publisher<OccupancyGrid>,
    cmd_vel: Subscription<Twist>,
    manipulator_commands: Subscription<StringMessage>,
    manipulator_results: Publisher<StringMessage>,
    objects: Publisher<StringMessage>,
}

impl RobotNode {
    /// A node `/name` whose topics live under `topic_namespace` (`/` for TurtleBot3's own
    /// layout, `/name` when several robots share the network), with these frames.
    pub fn new(context: &Context, name: &str, topic_namespace: &str, frames: Frames) -> Result<RobotNode> {
        let node = context.node("/", name)?;
        let ns = crate::wire::normalize_namespace(topic_namespace)?;
        let topic = |t: &str| if ns == "/" { format!("/{t}") } else { format!("{ns}/{t}") };
        let robot = RobotNode {
            scan: node.publisher(&topic("scan"), Qos::sensor_data())?,
            odom: node.publisher(&topic("odom"), Qos::reliable(10))?,
            tf: node.publisher(&topic("tf"), Qos::reliable(100))?,
            tf_static: node.publisher(&topic("tf_static"), Qos::latched(1))?,
            image: node.publisher(&topic("camera/image_raw"), Qos::sensor_data())?,
            joints: node.publisher(&topic("joint_states"), Qos::reliable(10))?,
            map: node.publisher(&topic("map"), Qos::latched(1))?,
            cmd_vel: node.subscription(&topic("cmd_vel"), Qos::reliable(10))?,
            manipulator_commands: node.subscription(&topic(manipulator::COMMAND_TOPIC), Qos::reliable(10))?,
            manipulator_results: node.publisher(&topic(manipulator::RESULT_TOPIC), Qos::reliable(10))?,
            objects: node.publisher(&topic(manipulator::OBJECTS_TOPIC), Qos::reliable(1))?,
            node,
            frames,
        };
        let laser = transform_stamped(0.0, &robot.frames.base, &robot.frames.laser, Pose2::new(0.0, 0.0, 0.0));
        robot.tf_static.publish(&TfMessage { transforms: vec![laser] })?;
        Ok(robot)
    }

    /// The node.
    pub fn node(&self) -> &Node {
        &self.node
    }

    /// Its frames.
    pub fn frames(&self) -> &Frames {
        &self.frames
    }

    /// Publishes the latched map.
    pub fn publish_map(&self, grid: &OccupancyGrid) -> Result<()> {
        self.map.publish(grid)
    }

    /// Publishes odometry and the `map → odom → base_link` transforms.
    pub fn publish_state(&self, state: &RobotState) -> Result<()> {
        self.odom.publish(&odometry_message(state, &self.frames))?;
        self.tf.publish(&tf_message(state, &self.frames))
    }

    /// Publishes a scan taken over `scan_time_s`.
    pub fn publish_scan(&self, scan: &CoreScan, scan_time_s: f64) -> Result<()> {
        self.scan.publish(&scan_message(scan, &self.frames.laser, scan_time_s))
    }

    /// Publishes a camera image.
    pub fn publish_image(&self, image: &ColorImage) -> Result<()> {
        self.image.publish(&image_message(image, &self.frames.camera))
    }

    /// Publishes joint positions (rad or m) by name.
    pub fn publish_joints(&self, time_s: f64, names: &[String], positions: &[f64]) -> Result<()> {
        self.joints.publish(&JointState {
            header: Header::at(time_s, &self.frames.base),
            name: names.to_vec(),
            position: positions.to_vec(),
            velocity: Vec::new(),
            effort: Vec::new(),
        })
    }

    /// The newest `cmd_vel` since the last call, with when it was published (ns, system clock).
    pub fn take_cmd_vel(&self) -> Option<(Command, i64)> {
        self.cmd_vel.latest().map(|r| (crate::bridge::command_of(&r.message), r.attachment.source_timestamp_ns))
    }

    /// What the `cmd_vel` subscription received and dropped.
    pub fn cmd_vel_stats(&self) -> crate::node::SubscriptionStats {
        self.cmd_vel.stats()
    }

    /// Manipulator commands received since the last call, oldest first; a payload that is not
    /// a command is an `Err` with the parser's reason (answer it with `ok: false`).
    pub fn take_manipulator_commands(&self) -> Vec<std::result::Result<ManipulatorCommand, String>> {
        self.manipulator_commands
            .drain()
            .into_iter()
            .map(|r| {
                serde_json::from_str(&r.message.data)
                    .map_err(|e| format!("not a manipulator command ({e}): {}", r.message.data))
            })
            .collect()
    }

    /// Answers a manipulator command.
    pub fn publish_manipulator_result(&self, result: &ManipulatorResult) -> Result<()> {
        let data = serde_json::to_string(result).unwrap_or_default();
        self.manipulator_results.publish(&StringMessage { data })
    }

    /// Publishes the objects the robot knows of.
    pub fn publish_objects(&self, objects: &[ObjectState]) -> Result<()> {
        let data = serde_json::to_string(objects).unwrap_or_default();
        self.objects.publish(&StringMessage { data })
    }
}
