//! A robot reached only over ROS 2, behind the same [`Robot`] seam as the simulator's: the
//! task layer and its safety monitor drive it through `cmd_vel` and read it through `odom`,
//! `tf`, `scan`, `camera/image_raw` and `map`.
//!
//! Its clock is the wall clock: [`Robot::step`] sends the current command, waits for the next
//! control tick and reads what arrived. When odometry stops arriving for longer than
//! [`RosRobotOptions::stale_after`] (the robot's process died, the link dropped) `step` fails
//! with a sentence saying so, so a task ends as failed instead of driving blind or hanging.

use std::time::{Duration, Instant};

use ferrobot_core::hardware::{
    Camera, CameraSpec, ColorImage, Command, DriveBase, LaserScan as CoreScan, LaserScanner, Manipulator,
    ManipulatorSpec,
};
use ferrobot_core::robot::{Capabilities, Capability, Robot};
use ferrobot_core::scene::{RobotView, Scene, SceneData, Thing};
use ferrobot_core::{CoreError, Pose2, Twist2};

use crate::bridge::{self, Frames};
use crate::error::{Result, RosError};
use crate::msgs::geometry_msgs::Twist;
use crate::msgs::nav_msgs::{OccupancyGrid, Odometry};
use crate::msgs::sensor_msgs::{Image, LaserScan};
use crate::msgs::tf2_msgs::TfMessage;
use crate::node::{Context, Node, Publisher, Subscription};
use crate::wire::Qos;

/// How to reach and pace a ROS 2 robot.
#[derive(Clone, Debug)]
pub struct RosRobotOptions {
    /// The robot's name (for messages and the scene).
    pub name: String,
    /// The namespace its topics live under (`/` for a lone TurtleBot3).
    pub topic_namespace: String,
    /// Its frames.
    pub frames: Frames,
    /// The control period (s).
    pub step_s: f64,
    /// Footprint radius (m); TurtleBot3 Burger's is 0.105 m.
    pub radius_m: f64,
    /// How long odometry may be silent before the robot counts as lost.
    pub stale_after: Duration,
    /// How long [`RosRobot::connect`] waits for the first odometry.
    pub connect_timeout: Duration,
}

impl RosRobotOptions {
    /// Options for a robot whose topics live under `topic_namespace`.
    pub fn new(name: &str, topic_namespace: &str) -> RosRobotOptions {
        let prefix = topic_namespace.trim_matches('/');
        RosRobotOptions {
            name: name.to_string(),
            topic_namespace: topic_namespace.to_string(),
            frames: Frames::with_prefix(prefix),
            step_s: 0.05,
            radius_m: 0.105,
            stale_after: Duration::from_millis(1000),
            connect_timeout: Duration::from_secs(10),
        }
    }
}

/// A robot on the other end of ROS 2 topics.
pub struct RosRobot {
    options: RosRobotOptions,
    node: Node,
    cmd_vel: Publisher<Twist>,
    odom: Subscription<Odometry>,
    tf: Subscription<TfMessage>,
    scan: Subscription<LaserScan>,
    image: Subscription<Image>,
    map: Subscription<OccupancyGrid>,
    scene: SceneData,
    start: Instant,
    ticks: u64,
    command: Command,
    braking: bool,
    odometry: Pose2,
    map_to_odom: Pose2,
    velocity: Command,
    last_odom: Instant,
    last_scan: Option<CoreScan>,
    last_image: Option<ColorImage>,
}

impl std::fmt::Debug for RosRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RosRobot").field("name", &self.options.name).field("node", &self.node).finish()
    }
}

impl RosRobot {
    /// Connects to the robot: declares a node `/ferrobot_<name>` and its endpoints, waits for
    /// the first odometry (and a latched map, briefly), and takes `prior` for what the robot
    /// knows of the world beyond its map: named places, bins, objects.
    pub fn connect(context: &Context, options: RosRobotOptions, prior: SceneData) -> Result<RosRobot> {
        let node_name = format!("ferrobot_{}", options.name.replace(|c: char| !c.is_ascii_alphanumeric(), "_"));
        let node = context.node("/", &node_name)?;
        let ns = crate::wire::normalize_namespace(&options.topic_namespace)?;
        let topic = |t: &str| if ns == "/" { format!("/{t}") } else { format!("{ns}/{t}") };
        let cmd_vel = node.publisher(&topic("cmd_vel"), Qos::reliable(10))?;
        let odom: Subscription<Odometry> = node.subscription(&topic("odom"), Qos::reliable(10))?;
        let tf = node.subscription(&topic("tf"), Qos::reliable(100))?;
        let scan = node.subscription(&topic("scan"), Qos::sensor_data())?;
        let image = node.subscription(&topic("camera/image_raw"), Qos::sensor_data())?;
        let map = node.subscription(&topic("map"), Qos::latched(1))?;
        let Some(first) = odom.recv_timeout(options.connect_timeout) else {
            return Err(RosError::Timeout {
                what: format!(
                    "odometry on {} (is the robot running, and connected to the same Zenoh router?)",
                    odom.topic()
                ),
                seconds: options.connect_timeout.as_secs_f64(),
            });
        };
        let mut scene = prior;
        let odometry = bridge::pose2_of(&first.message.pose.pose);
        scene.robots = vec![RobotView {
            name: options.name.clone(),
            pose: odometry,
            radius_m: options.radius_m,
            velocity: Command::STOP,
            scan: None,
            path: Vec::new(),
        }];
        let mut robot = RosRobot {
            node,
            cmd_vel,
            odom,
            tf,
            scan,
            image,
            map,
            scene,
            start: Instant::now(),
            ticks: 0,
            command: Command::STOP,
            braking: false,
            odometry,
            map_to_odom: Pose2::new(0.0, 0.0, 0.0),
            velocity: Command::STOP,
            last_odom: Instant::now(),
            last_scan: None,
            last_image: None,
            options,
        };
        // A latched map, if the robot serves one, arrives within a few round trips.
        if let Some(grid) = robot.map.recv_timeout(Duration::from_millis(1500)) {
            robot.take_map(&grid.message);
        }
        robot.read_inputs();
        Ok(robot)
    }

    fn take_map(&mut self, grid: &OccupancyGrid) {
        if let Some(map) = bridge::grid_map(grid) {
            self.scene.map = Some(map);
        }
    }

    fn read_inputs(&mut self) {
        if let Some(odom) = self.odom.latest() {
            self.odometry = bridge::pose2_of(&odom.message.pose.pose);
            self.velocity = bridge::command_of(&odom.message.twist.twist);
            self.last_odom = Instant::now();
        }
        for tf in self.tf.drain() {
            for t in &tf.message.transforms {
                if t.header.frame_id == self.options.frames.map && t.child_frame_id == self.options.frames.odom {
                    let r = &t.transform;
                    self.map_to_odom = Pose2::new(r.translation.x, r.translation.y, r.rotation.yaw());
                }
            }
        }
        if let Some(scan) = self.scan.latest() {
            self.last_scan = Some(bridge::core_scan(&scan.message));
        }
        if let Some(image) = self.image.latest() {
            self.last_image = bridge::core_image(&image.message);
        }
        if let Some(grid) = self.map.latest() {
            self.take_map(&grid.message);
        }
        let pose = self.pose();
        if let Some(view) = self.scene.robots.first_mut() {
            view.pose = pose;
            view.velocity = self.velocity;
            view.scan = self.last_scan.clone();
        }
    }

    fn send(&mut self) -> ferrobot_core::Result<()> {
        let command = if self.braking { Command::STOP } else { self.command };
        self.cmd_vel
            .publish(&bridge::twist_of(command))
            .map_err(|e| CoreError::Hardware { device: "drive base", message: format!("cmd_vel: {e}") })
    }

    fn lost_error(&self, why: &str) -> CoreError {
        CoreError::Hardware {
            device: "drive base",
            message: format!("robot `{}` over ROS 2: {why}", self.options.name),
        }
    }
}

impl Robot for RosRobot {
    fn name(&self) -> &str {
        &self.options.name
    }
    fn capabilities(&self) -> Capabilities {
        let mut caps = vec![Capability::Drive];
        if self.last_scan.is_some() {
            caps.push(Capability::Laser);
        }
        if self.last_image.is_some() {
            caps.push(Capability::Camera);
        }
        Capabilities::of(caps)
    }
    fn footprint_radius_m(&self) -> f64 {
        self.options.radius_m
    }
    fn time_s(&self) -> f64 {
        self.ticks as f64 * self.options.step_s
    }
    fn step_s(&self) -> f64 {
        self.options.step_s
    }
    fn step(&mut self) -> ferrobot_core::Result<()> {
        self.send()?;
        self.ticks += 1;
        let due = self.start + Duration::from_secs_f64(self.ticks as f64 * self.options.step_s);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        self.read_inputs();
        let silent = self.last_odom.elapsed();
        if silent > self.options.stale_after {
            let why = format!(
                "no odometry on {} for {:.1} s (the robot's process stopped or the link is down)",
                self.odom.topic(),
                silent.as_secs_f64()
            );
            // Not latched: a robot whose process comes back serves the next task.
            return Err(self.lost_error(&why));
        }
        Ok(())
    }
    fn pose(&self) -> Pose2 {
        self.map_to_odom.compose(&self.odometry)
    }
    fn velocity(&self) -> Command {
        self.velocity
    }
    fn scene(&self) -> &dyn Scene {
        &self.scene
    }
    fn scene_index(&self) -> usize {
        0
    }
    fn in_contact(&self) -> bool {
        false
    }
    fn contacts(&self) -> Vec<Thing> {
        Vec::new()
    }
    fn drive(&mut self) -> Option<&mut dyn DriveBase> {
        Some(self)
    }
    fn laser(&mut self) -> Option<&mut dyn LaserScanner> {
        if self.last_scan.is_some() { Some(self) } else { None }
    }
    fn last_scan(&self) -> Option<CoreScan> {
        self.last_scan.clone()
    }
    fn camera(&mut self) -> Option<&mut dyn Camera> {
        if self.last_image.is_some() { Some(self) } else { None }
    }
    fn camera_spec(&self) -> Option<CameraSpec> {
        None
    }
    fn manipulator(&mut self) -> Option<&mut dyn Manipulator> {
        None
    }
    fn manipulator_state(&self) -> Option<(ManipulatorSpec, Option<usize>)> {
        None
    }
}

impl DriveBase for RosRobot {
    fn send_velocity(&mut self, twist: &Twist2) -> ferrobot_core::Result<()> {
        self.command = Command::from(*twist);
        Ok(())
    }
    fn odometry(&self) -> ferrobot_core::Result<Pose2> {
        Ok(self.odometry)
    }
    fn current_velocity(&self) -> ferrobot_core::Result<Twist2> {
        Ok(Twist2::new(self.velocity.vx, self.velocity.omega))
    }
    fn emergency_brake(&mut self, decel_mps2: f64) -> ferrobot_core::Result<()> {
        // Over cmd_vel the hardest brake there is: zero, at once and every tick until released
        // (the robot's own driver ramps as its firmware allows).
        let _ = decel_mps2;
        self.braking = true;
        self.command = Command::STOP;
        self.send()
    }
    fn release_brake(&mut self) -> ferrobot_core::Result<()> {
        self.braking = false;
        Ok(())
    }
}

impl LaserScanner for RosRobot {
    fn scan(&mut self) -> ferrobot_core::Result<CoreScan> {
        self.last_scan.clone().ok_or_else(|| self.lost_error("no scan has arrived"))
    }
}

impl Camera for RosRobot {
    fn capture(&mut self) -> ferrobot_core::Result<ColorImage> {
        self.last_image.clone().ok_or_else(|| self.lost_error("no camera image has arrived"))
    }
    fn horizontal_fov_rad(&self) -> f64 {
        // TurtleBot3 Waffle's RealSense R200 colour camera.
        1.047
    }
}

impl Drop for RosRobot {
    fn drop(&mut self) {
        // Leave the robot standing still.
        self.command = Command::STOP;
        let _ = self.send();
    }
}
