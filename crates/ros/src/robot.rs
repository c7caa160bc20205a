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
use crate::manipulator::{self, ManipulatorAction, ManipulatorCommand, ManipulatorResult, ObjectState};
use crate::msgs::geometry_msgs::Twist;
use crate::msgs::nav_msgs::{OccupancyGrid, Odometry};
use crate::msgs::sensor_msgs::{Image, LaserScan};
use crate::msgs::std_msgs::StringMessage;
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
    /// The arm, when the robot has one behind `manipulator/command` (see [`manipulator`]).
    pub manipulator: Option<ManipulatorSpec>,
    /// How long a manipulator command may take before it counts as lost.
    pub manipulator_timeout: Duration,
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
            manipulator: None,
            manipulator_timeout: Duration::from_secs(10),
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
    manipulator_commands: Publisher<StringMessage>,
    manipulator_results: Subscription<StringMessage>,
    objects: Subscription<StringMessage>,
    next_command: u64,
    holding: Option<usize>,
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
        let manipulator_commands = node.publisher(&topic(manipulator::COMMAND_TOPIC), Qos::reliable(10))?;
        let manipulator_results = node.subscription(&topic(manipulator::RESULT_TOPIC), Qos::reliable(10))?;
        let objects = node.subscription(&topic(manipulator::OBJECTS_TOPIC), Qos::reliable(1))?;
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
            manipulator_commands,
            manipulator_results,
            objects,
            next_command: 0,
            holding: None,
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
        if let Some(objects) = self.objects.latest() {
            self.take_objects(&objects.message.data);
        }
        let pose = self.pose();
        if let Some(view) = self.scene.robots.first_mut() {
            view.pose = pose;
            view.velocity = self.velocity;
            view.scan = self.last_scan.clone();
        }
    }

    /// Takes the robot's view of the objects: poses by name, and which one it holds.
    fn take_objects(&mut self, json: &str) {
        let Ok(states) = serde_json::from_str::<Vec<ObjectState>>(json) else { return };
        for state in states {
            if let Some((i, object)) = self.scene.objects.iter_mut().enumerate().find(|(_, o)| o.name == state.name) {
                object.pose = Pose2::new(state.pose[0], state.pose[1], state.pose[2]);
                object.held_by = state.held.then_some(0);
                if state.held {
                    self.holding = Some(i);
                } else if self.holding == Some(i) {
                    self.holding = None;
                }
            }
        }
    }

    /// Sends one manipulator command and waits for its result.
    fn manipulate(&mut self, action: ManipulatorAction) -> ferrobot_core::Result<ManipulatorResult> {
        self.next_command += 1;
        let id = self.next_command;
        let data = serde_json::to_string(&ManipulatorCommand { id, action }).unwrap_or_default();
        let fail = |message: String| CoreError::Manipulation { out_of_reach_m: None, message };
        self.manipulator_commands
            .publish(&StringMessage { data })
            .map_err(|e| fail(format!("manipulator/command: {e}")))?;
        let deadline = Instant::now() + self.options.manipulator_timeout;
        loop {
            let left = deadline.checked_duration_since(Instant::now()).ok_or_else(|| {
                fail(format!(
                    "robot `{}` over ROS 2: no answer on {} within {:.0} s",
                    self.options.name,
                    self.manipulator_results.topic(),
                    self.options.manipulator_timeout.as_secs_f64()
                ))
            })?;
            let Some(reply) = self.manipulator_results.recv_timeout(left) else { continue };
            let Ok(result) = serde_json::from_str::<ManipulatorResult>(&reply.message.data) else { continue };
            if result.id != id {
                continue; // an answer to someone else's (or an earlier, timed-out) command
            }
            // The objects' new poses follow on their own topic; take the newest now.
            if let Some(objects) = self.objects.latest() {
                self.take_objects(&objects.message.data);
            }
            if result.ok {
                return Ok(result);
            }
            return Err(CoreError::Manipulation {
                out_of_reach_m: result.out_of_reach_m,
                message: result.error.unwrap_or_else(|| "the manipulator refused".to_string()),
            });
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
        if self.options.manipulator.is_some() {
            caps.push(Capability::Manipulator);
        }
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
        if self.options.manipulator.is_some() { Some(self) } else { None }
    }
    fn manipulator_state(&self) -> Option<(ManipulatorSpec, Option<usize>)> {
        self.options.manipulator.map(|spec| (spec, self.holding))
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

impl Manipulator for RosRobot {
    fn spec(&self) -> ManipulatorSpec {
        self.options.manipulator.unwrap_or(ManipulatorSpec {
            gripper_max_width_m: 0.0,
            payload_kg: 0.0,
            reach_m: (0.0, 0.0),
        })
    }
    fn holding(&self) -> Option<usize> {
        self.holding
    }
    fn pick(&mut self, object: usize) -> ferrobot_core::Result<()> {
        let name = self.scene.objects.get(object).map(|o| o.name.clone()).ok_or_else(|| CoreError::Manipulation {
            out_of_reach_m: None,
            message: format!("no object {object} in the scene"),
        })?;
        self.manipulate(ManipulatorAction::Pick { object: name })?;
        self.holding = Some(object);
        if let Some(o) = self.scene.objects.get_mut(object) {
            o.held_by = Some(0);
        }
        Ok(())
    }
    fn place(&mut self, at: ferrobot_core::shape::Vec2) -> ferrobot_core::Result<Option<usize>> {
        let result = self.manipulate(ManipulatorAction::Place { at: [at.x, at.y] })?;
        if let Some(held) = self.holding.take()
            && let Some(o) = self.scene.objects.get_mut(held)
        {
            o.held_by = None;
            o.pose = Pose2::new(at.x, at.y, o.pose.theta);
        }
        Ok(result.placed_in.and_then(|name| self.scene.bins.iter().position(|b| b.name == name)))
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
