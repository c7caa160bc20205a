//! The simulator behind ferrobot-core's robot seam: a [`World`] is a [`Scene`] (its ground
//! truth), and a [`SimulatedRobot`] — one robot of a world it owns — is a [`Robot`] the task
//! layer and the server drive exactly as they would drive hardware.
//!
//! ```
//! use ferrobot_core::robot::{Capability, Robot};
//! use ferrobot_core::{Command, Pose2};
//! use ferrobot_sim::{RobotSpec, Scenario, SimulatedRobot, Vec2, World};
//!
//! let mut scenario = Scenario::empty(Vec2::new(-1.0, -1.0), Vec2::new(1.0, 1.0));
//! scenario.robots.push(RobotSpec::turtlebot3_burger("burger", Pose2::new(0.0, 0.0, 0.0)));
//! let mut robot = SimulatedRobot::new(World::new(scenario, 1)?, 0)?;
//! assert!(robot.capabilities().has(Capability::GroundTruth));
//! robot.drive().expect("a base").send_command(&Command::new(0.1, 0.0))?;
//! for _ in 0..20 {
//!     robot.step()?;
//! }
//! assert!(robot.pose().x > 0.05); // it moved forward in simulated time
//! assert!((robot.time_s() - 1.0).abs() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use ferrobot_core::hardware::{
    Camera, CameraSpec, ColorImage, Command, DriveBase, LaserScan, LaserScanner, Manipulator, ManipulatorSpec,
};
use ferrobot_core::robot::{Capabilities, Capability, Robot};
use ferrobot_core::scene::{Bin, LineGraph, Object, Obstacle, RobotView, Scene, Thing};
use ferrobot_core::{Aabb, CoreError, GridMap, Pose2, Twist2, Vec2};

use crate::arm::GraspFailure;
use crate::bvh::Owner;
use crate::error::{Result, SimError};
use crate::world::World;

fn thing(owner: Owner) -> Thing {
    match owner.kind() {
        Owner::WALL => Thing::Wall,
        Owner::OBSTACLE => Thing::Obstacle(owner.index()),
        Owner::OBJECT => Thing::Object(owner.index()),
        Owner::ROBOT => Thing::Robot(owner.index()),
        _ => Thing::Map,
    }
}

fn owner(thing: Thing) -> Owner {
    match thing {
        Thing::Wall => Owner::new(Owner::WALL, 0),
        Thing::Obstacle(i) => Owner::new(Owner::OBSTACLE, i),
        Thing::Map => Owner::new(Owner::MAP, 0),
        Thing::Object(i) => Owner::new(Owner::OBJECT, i),
        Thing::Robot(i) => Owner::new(Owner::ROBOT, i),
    }
}

impl Scene for World {
    fn name(&self) -> &str {
        &self.name
    }
    fn bounds(&self) -> Aabb {
        self.bounds
    }
    fn static_map(&self) -> Option<&GridMap> {
        self.map.as_ref()
    }
    fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }
    fn objects(&self) -> &[Object] {
        &self.objects
    }
    fn bins(&self) -> &[Bin] {
        &self.bins
    }
    fn line_graph(&self) -> &LineGraph {
        &self.line_graph
    }
    fn robots(&self) -> Vec<RobotView> {
        (0..self.robots.len())
            .map(|i| {
                let r = &self.robots[i];
                RobotView {
                    name: r.spec.name.clone(),
                    pose: r.pose,
                    radius_m: r.spec.radius_m,
                    velocity: r.velocity,
                    scan: self.laser_scan(i),
                    path: r.controller.planned_path(&self.line_graph),
                }
            })
            .collect()
    }
    fn is_free(&self, p: Vec2, radius_m: f64) -> bool {
        World::is_free(self, p, radius_m)
    }
    fn is_free_of_statics(&self, p: Vec2, radius_m: f64) -> bool {
        World::is_free_of_statics(self, p, radius_m)
    }
    fn first_hit(&self, from: Vec2, dir: Vec2, range_m: f64, ignore_robot: Option<usize>) -> Option<(Thing, f64)> {
        let ignore = ignore_robot.map(|i| Owner::new(Owner::ROBOT, i));
        self.cast_dir(from, dir, range_m, ignore).map(|hit| (thing(hit.owner), hit.distance_m))
    }
    fn is_ground_truth(&self) -> bool {
        true
    }
    fn bin_of(&self, object: usize) -> Option<usize> {
        World::bin_of(self, object)
    }
    fn describe(&self, thing: Thing) -> String {
        World::describe(self, owner(thing))
    }
}

/// One robot of a world the robot owns: the world steps when the robot does. The scene it
/// answers with is the world itself (ground truth).
#[derive(Clone, Debug)]
pub struct SimulatedRobot {
    world: World,
    robot: usize,
}

impl SimulatedRobot {
    /// Robot `robot` of `world`.
    pub fn new(world: World, robot: usize) -> Result<SimulatedRobot> {
        if robot >= world.robots.len() {
            return Err(SimError::NotFound { kind: "robot", name: robot.to_string() });
        }
        Ok(SimulatedRobot { world, robot })
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The world, to edit a scenario by hand (call [`World::refresh_objects`] after moving
    /// objects). Behaviour code goes through the [`Robot`] interface instead.
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// The world back.
    pub fn into_world(self) -> World {
        self.world
    }

    /// The world behind `robot` when it is a [`SimulatedRobot`] (for pictures of a run).
    pub fn world_of(robot: &dyn Robot) -> Option<&World> {
        let any: &dyn std::any::Any = robot;
        any.downcast_ref::<SimulatedRobot>().map(|r| &r.world)
    }

    /// The robot's index in the world.
    pub fn index(&self) -> usize {
        self.robot
    }

    fn robot(&self) -> &crate::world::Robot {
        &self.world.robots[self.robot]
    }
}

fn hw(device: &'static str, message: impl Into<String>) -> CoreError {
    CoreError::Hardware { device, message: message.into() }
}

fn manipulation(e: SimError) -> CoreError {
    let out_of_reach_m = match &e {
        SimError::Grasp(GraspFailure::OutOfReach { distance_m, .. }) => Some(*distance_m),
        _ => None,
    };
    CoreError::Manipulation { out_of_reach_m, message: e.to_string() }
}

impl Robot for SimulatedRobot {
    fn name(&self) -> &str {
        &self.robot().spec.name
    }
    fn capabilities(&self) -> Capabilities {
        let spec = &self.robot().spec;
        let mut caps = vec![
            Capability::Drive,
            Capability::OverheadCamera,
            Capability::Bumper,
            Capability::GroundTruth,
            Capability::SpawnObstacles,
        ];
        if spec.lidar.is_some() {
            caps.push(Capability::Laser);
        }
        if spec.camera.is_some() {
            caps.push(Capability::Camera);
        }
        if spec.arm.is_some() {
            caps.push(Capability::Manipulator);
        }
        Capabilities::of(caps)
    }
    fn footprint_radius_m(&self) -> f64 {
        self.robot().spec.radius_m
    }
    fn time_s(&self) -> f64 {
        self.world.time_s()
    }
    fn step_s(&self) -> f64 {
        self.world.step_s
    }
    fn step(&mut self) -> ferrobot_core::Result<()> {
        self.world.step();
        Ok(())
    }
    fn pose(&self) -> Pose2 {
        self.robot().pose
    }
    fn velocity(&self) -> Command {
        self.robot().velocity
    }
    fn scene(&self) -> &dyn Scene {
        &self.world
    }
    fn scene_index(&self) -> usize {
        self.robot
    }
    fn in_contact(&self) -> bool {
        self.robot().in_contact
    }
    fn contacts(&self) -> Vec<Thing> {
        if !self.robot().in_contact {
            return Vec::new();
        }
        self.world.contacts.iter().filter(|c| c.robot == self.robot).map(|c| thing(c.other)).collect()
    }
    fn drive(&mut self) -> Option<&mut dyn DriveBase> {
        Some(self)
    }
    fn laser(&mut self) -> Option<&mut dyn LaserScanner> {
        if self.robot().spec.lidar.is_some() { Some(self) } else { None }
    }
    fn last_scan(&self) -> Option<LaserScan> {
        self.world.laser_scan(self.robot)
    }
    fn camera(&mut self) -> Option<&mut dyn Camera> {
        if self.robot().spec.camera.is_some() { Some(self) } else { None }
    }
    fn camera_spec(&self) -> Option<CameraSpec> {
        self.robot().spec.camera
    }
    fn overhead_view(&mut self, spec: CameraSpec) -> ferrobot_core::Result<ColorImage> {
        // Render through the simulator's camera model with this spec, then put the robot's back.
        let own = self.robot().spec.camera;
        self.world.robots[self.robot].spec.camera = Some(spec);
        let frame = crate::camera::capture(&self.world, self.robot);
        self.world.robots[self.robot].spec.camera = own;
        frame.ok_or_else(|| hw("overhead camera", "no image"))
    }
    fn manipulator(&mut self) -> Option<&mut dyn Manipulator> {
        if self.robot().spec.arm.is_some() { Some(self) } else { None }
    }
    fn manipulator_state(&self) -> Option<(ManipulatorSpec, Option<usize>)> {
        let r = self.robot();
        let arm = r.spec.arm?;
        Some((arm_spec(&arm), r.arm.and_then(|a| a.held)))
    }
    fn spawn_obstacle(&mut self, obstacle: Object) -> ferrobot_core::Result<()> {
        self.world.objects.push(obstacle);
        self.world.refresh_objects();
        Ok(())
    }
}

fn arm_spec(arm: &crate::arm::ArmSpec) -> ManipulatorSpec {
    ManipulatorSpec { gripper_max_width_m: arm.gripper_max_width_m, payload_kg: arm.payload_kg, reach_m: arm.reach_m() }
}

impl DriveBase for SimulatedRobot {
    fn send_velocity(&mut self, twist: &Twist2) -> ferrobot_core::Result<()> {
        self.send_command(&Command::from(*twist))
    }
    fn send_command(&mut self, command: &Command) -> ferrobot_core::Result<()> {
        if !(command.vx.is_finite() && command.vy.is_finite() && command.omega.is_finite()) {
            return Err(hw("drive base", "velocity must be finite"));
        }
        self.world.set_command(self.robot, *command);
        Ok(())
    }
    fn odometry(&self) -> ferrobot_core::Result<Pose2> {
        Ok(self.robot().odometry)
    }
    fn current_velocity(&self) -> ferrobot_core::Result<Twist2> {
        let v = self.robot().velocity;
        Ok(Twist2::new(v.vx, v.omega))
    }
    fn emergency_brake(&mut self, decel_mps2: f64) -> ferrobot_core::Result<()> {
        self.world.emergency_brake(self.robot, decel_mps2);
        Ok(())
    }
    fn release_brake(&mut self) -> ferrobot_core::Result<()> {
        self.world.release_emergency_brake(self.robot);
        Ok(())
    }
}

impl LaserScanner for SimulatedRobot {
    fn scan(&mut self) -> ferrobot_core::Result<LaserScan> {
        self.world
            .laser_scan(self.robot)
            .ok_or_else(|| hw("laser scanner", format!("robot {} has no LiDAR", self.robot)))
    }
}

impl Camera for SimulatedRobot {
    fn capture(&mut self) -> ferrobot_core::Result<ColorImage> {
        crate::camera::capture(&self.world, self.robot).ok_or_else(|| hw("camera", "no image"))
    }
    fn horizontal_fov_rad(&self) -> f64 {
        self.robot().spec.camera.map_or(0.0, |c| c.fov_rad)
    }
}

impl Manipulator for SimulatedRobot {
    fn spec(&self) -> ManipulatorSpec {
        self.robot()
            .spec
            .arm
            .map_or(ManipulatorSpec { gripper_max_width_m: 0.0, payload_kg: 0.0, reach_m: (0.0, 0.0) }, |a| {
                arm_spec(&a)
            })
    }
    fn holding(&self) -> Option<usize> {
        self.robot().arm.and_then(|a| a.held)
    }
    fn pick(&mut self, object: usize) -> ferrobot_core::Result<()> {
        self.world.pick(self.robot, object).map_err(manipulation)
    }
    fn place(&mut self, at: Vec2) -> ferrobot_core::Result<Option<usize>> {
        self.world.place(self.robot, at).map_err(manipulation)
    }
}
