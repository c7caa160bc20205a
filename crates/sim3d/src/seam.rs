//! The arm world behind the robot seam: [`ArmRobot`] is a `ferrobot_core::robot::Robot` with an
//! arm and gripper ([`Manipulator`]: pick an object, put it down at a point), a wrist
//! force/torque sensor and a wrist camera, and a [`Scene`] seen from above (the table and the
//! bookcase as obstacles, the objects where the physics has them, the table and the top board as
//! drop zones). It has no drive base: a task that needs one gets the seam's sentence.
//!
//! ```
//! use ferrobot_core::robot::{Capability, Robot};
//! use ferrobot_sim3d::ArmRobot;
//!
//! let mut robot = ArmRobot::bookshelf(7)?;
//! assert!(robot.capabilities().has(Capability::Manipulator));
//! let err = robot.capabilities().require(robot.name(), Capability::Drive).unwrap_err();
//! assert_eq!(err.to_string(), "robot `ur5` has no drive base");
//! # Ok::<(), ferrobot_sim3d::Sim3dError>(())
//! ```

use ferrobot_core::CoreError;
use ferrobot_core::Pose2;
use ferrobot_core::hardware::{
    Camera as CameraDevice, CameraKind, CameraSpec, ColorImage, Command, ForceTorqueSensor, Manipulator,
    ManipulatorSpec, Wrench,
};
use ferrobot_core::robot::{Capabilities, Capability, JointStates, Robot};
use ferrobot_core::scene::{Bin, Object, Obstacle, RobotView, Scene, SceneData};
use ferrobot_core::shape::{Shape, Vec2};
use ferrobot_core::view3d::{Body3, CameraView, MotionFrame, MotionSink, Pose3};
use nalgebra::Vector3;
use std::sync::Mutex;

use crate::camera::{CameraName, Cameras};
use crate::control::Arm;
use crate::error::{Result, Sim3dError};
use crate::safety::{Audit, SafetyMonitor};
use crate::skills;
use crate::spec::ObjectKind;
use crate::view::View;
use crate::world::ArmWorld;

/// The wrist camera's image size.
const CAMERA_SIZE: (u32, u32) = (320, 240);

/// The arm world as a robot.
pub struct ArmRobot {
    world: ArmWorld,
    scene: SceneData,
    /// Behind a lock: live views render through `&self` ([`Robot::camera_views`]).
    cameras: Mutex<Cameras>,
    monitor: SafetyMonitor,
    audit: Audit,
    held: Option<usize>,
    view: View,
    /// Where the frames of a skill's motion go (see [`Robot::set_motion_sink`]).
    sink: Option<MotionSink>,
}

/// Simulated time between the frames a skill hands its motion sink (30 per second).
const MOTION_FRAME_S: f64 = 1.0 / 30.0;
/// Motion frames between two that carry camera images, when the sink wants them (5 per second).
const VIEW_EVERY_FRAMES: u32 = 6;

/// Both cameras of `world` rendered now.
fn render_views(cameras: &Mutex<Cameras>, world: &ArmWorld) -> Vec<CameraView> {
    let mut cameras = cameras.lock().unwrap_or_else(|e| e.into_inner());
    [(CameraName::Overhead, "overhead"), (CameraName::Wrist, "wrist")]
        .into_iter()
        .filter_map(|(camera, name)| {
            let frame = cameras.render(world, camera).ok()?;
            Some(CameraView {
                name: name.to_owned(),
                frame_id: format!("{name}_camera_optical_frame"),
                image: ColorImage { width: frame.width, height: frame.height, rgb: frame.rgb, stamp_s: world.time_s() },
            })
        })
        .collect()
}

/// The arm's six joints (the URDF's names), then the gripper's opening as one prismatic
/// `gripper_joint` (m; its effort the mean of the two pads' squeeze, N).
fn joint_states_of(world: &ArmWorld) -> JointStates {
    let mut names: Vec<String> = world.chain().joint_names().iter().map(|n| n.to_string()).collect();
    let mut positions = world.joint_positions().to_vec();
    let mut velocities = world.joint_velocities().to_vec();
    let mut efforts = world.joint_torques().to_vec();
    names.push("gripper_joint".into());
    positions.push(world.finger_opening_m());
    velocities.push(0.0);
    let pads = world.pad_forces_n();
    efforts.push(0.5 * (pads[0] + pads[1]));
    JointStates { names, positions, velocities, efforts }
}

/// A skill's error as the seam's: the arm's own sentence.
fn core_err(e: Sim3dError) -> CoreError {
    CoreError::Manipulation { out_of_reach_m: None, message: e.to_string() }
}

impl ArmRobot {
    /// The bundled bookshelf world as a robot.
    pub fn bookshelf(seed: u64) -> Result<ArmRobot> {
        ArmRobot::new(ArmWorld::bookshelf(seed)?)
    }

    /// `world` as a robot.
    pub fn new(world: ArmWorld) -> Result<ArmRobot> {
        let cameras = Cameras::new(&world, CAMERA_SIZE.0, CAMERA_SIZE.1)?;
        let t = world.spec().table.clone();
        let s = world.spec().shelf.clone();
        let mut scene = SceneData::empty(Vec2::new(-1.0, -1.0), Vec2::new(1.5, 1.5));
        scene.name = world.spec().name.clone();
        scene.walls = false;
        let rect = |w: f64, h: f64| Shape::Box { width: w, height: h };
        scene.obstacles = vec![
            Obstacle {
                name: Some("table".into()),
                shape: rect(t.size_m[0], t.size_m[1]),
                pose: Pose2::new(t.center_xy[0], t.center_xy[1], 0.0),
                colour: [160, 120, 80],
            },
            Obstacle {
                name: Some("shelf".into()),
                shape: rect(s.width_m, s.depth_m),
                pose: Pose2::new(s.center_xy[0], s.center_xy[1], 0.0),
                colour: [125, 90, 60],
            },
        ];
        // Where things can be put down: the table's top and the top board.
        scene.bins = vec![
            Bin {
                name: "table".into(),
                colour: [160, 120, 80],
                colour_name: None,
                shape: rect(t.size_m[0], t.size_m[1]),
                pose: Pose2::new(t.center_xy[0], t.center_xy[1], 0.0),
            },
            Bin {
                name: "top shelf".into(),
                colour: [125, 90, 60],
                colour_name: None,
                shape: rect(s.width_m, s.depth_m),
                pose: Pose2::new(s.center_xy[0], s.center_xy[1], 0.0),
            },
        ];
        let view = View::new(&world);
        let mut robot = ArmRobot {
            world,
            scene,
            cameras: Mutex::new(cameras),
            monitor: SafetyMonitor::default(),
            audit: Audit::default(),
            held: None,
            view,
            sink: None,
        };
        robot.refresh();
        Ok(robot)
    }

    /// The world underneath.
    pub fn world(&self) -> &ArmWorld {
        &self.world
    }

    /// The independent audit of every step taken through this robot.
    pub fn audit(&self) -> &Audit {
        &self.audit
    }

    /// Brings the scene's objects and robot view up to the physics.
    fn refresh(&mut self) {
        let held = self.world.held_object();
        self.scene.objects = (0..self.world.objects().len())
            .map(|i| {
                let o = &self.world.objects()[i];
                let p = self.world.object_pose(i);
                let x_axis = p.rotation * Vector3::x();
                let shape = match o.spec.kind {
                    ObjectKind::Cylinder => Shape::Circle { radius: o.half_extents[0] },
                    _ => Shape::Box { width: 2.0 * o.half_extents[0], height: 2.0 * o.half_extents[1] },
                };
                Object {
                    name: o.spec.name.clone(),
                    kind: o.spec.kind.word().into(),
                    colour: o.colour,
                    colour_name: Some(o.spec.colour.clone()),
                    shape,
                    pose: Pose2::new(p.translation.x, p.translation.y, x_axis.y.atan2(x_axis.x)),
                    mass_kg: o.declared_mass_kg,
                    graspable: true,
                    held_by: (held == Some(i)).then_some(0),
                }
            })
            .collect();
        let base = self.world.world_from_base();
        self.scene.robots = vec![RobotView {
            name: "ur5".into(),
            pose: Pose2::new(base.translation.x, base.translation.y, 0.0),
            radius_m: 0.1,
            velocity: Command::default(),
            scan: None,
            path: Vec::new(),
        }];
    }

    fn with_arm<T>(&mut self, f: impl FnOnce(&mut Arm) -> Result<T>) -> Result<T> {
        let view = &self.view;
        let sink = &mut self.sink;
        let cameras = &self.cameras;
        let mut arm = Arm::new(&mut self.world);
        arm.monitor = std::mem::take(&mut self.monitor);
        arm.audit = std::mem::take(&mut self.audit);
        if let Some(sink) = sink.as_mut() {
            // The motion's frames, every MOTION_FRAME_S of simulated time; the sink's `false`
            // (the e-stop) brakes the arm at this step.
            let mut next_s = f64::NEG_INFINITY;
            let (mut want_views, mut since_views) = (false, VIEW_EVERY_FRAMES);
            arm.tap = Some(Box::new(move |world: &ArmWorld| {
                let t = world.time_s();
                if t < next_s {
                    return true;
                }
                // On a fixed schedule, so steps that do not divide the period do not slow it.
                next_s = if next_s + MOTION_FRAME_S > t { next_s + MOTION_FRAME_S } else { t + MOTION_FRAME_S };
                since_views += 1;
                let views = if want_views && since_views >= VIEW_EVERY_FRAMES {
                    since_views = 0;
                    render_views(cameras, world)
                } else {
                    Vec::new()
                };
                let reply = sink(&MotionFrame {
                    t_s: t,
                    poses: view.poses(world),
                    joints: Some(joint_states_of(world)),
                    wrench: Some((world.wrist_wrench(), "tool0".to_owned())),
                    views,
                });
                want_views = reply.views;
                reply.go_on
            }));
        }
        let r = f(&mut arm);
        let (monitor, audit) = (std::mem::take(&mut arm.monitor), std::mem::take(&mut arm.audit));
        // The tap borrows the sink and the view: the arm goes before the robot is touched again.
        drop(arm);
        self.monitor = monitor;
        self.audit = audit;
        self.held = self.world.held_object();
        self.refresh();
        r
    }
}

impl Robot for ArmRobot {
    fn name(&self) -> &str {
        "ur5"
    }
    fn capabilities(&self) -> Capabilities {
        Capabilities::of([
            Capability::Manipulator,
            Capability::ForceTorque,
            Capability::Camera,
            Capability::GroundTruth,
        ])
    }
    fn footprint_radius_m(&self) -> f64 {
        0.1
    }
    fn time_s(&self) -> f64 {
        self.world.time_s()
    }
    fn step_s(&self) -> f64 {
        self.world.dt_s()
    }
    fn step(&mut self) -> ferrobot_core::Result<()> {
        let r = self.monitor.step(&mut self.world);
        self.audit.observe(&self.world, &self.monitor.limits);
        self.refresh();
        r.map_err(|v| CoreError::Hardware { device: "arm", message: format!("safety stop: {} ({})", v.rule, v.detail) })
    }
    fn pose(&self) -> Pose2 {
        let b = self.world.world_from_base();
        Pose2::new(b.translation.x, b.translation.y, 0.0)
    }
    fn velocity(&self) -> Command {
        Command::default()
    }
    fn scene(&self) -> &dyn Scene {
        &self.scene
    }
    fn scene_index(&self) -> usize {
        0
    }
    fn camera(&mut self) -> Option<&mut dyn CameraDevice> {
        Some(self)
    }
    fn camera_spec(&self) -> Option<CameraSpec> {
        Some(CameraSpec {
            kind: CameraKind::FirstPerson,
            width: CAMERA_SIZE.0,
            height: CAMERA_SIZE.1,
            fov_rad: 70f64.to_radians(),
            view_m: 2.0,
        })
    }
    fn manipulator(&mut self) -> Option<&mut dyn Manipulator> {
        Some(self)
    }
    fn manipulator_state(&self) -> Option<(ManipulatorSpec, Option<usize>)> {
        Some((self.spec(), self.held))
    }
    fn force_torque(&mut self) -> Option<&mut dyn ForceTorqueSensor> {
        Some(self)
    }
    /// The arm's six joints (the URDF's names), then the gripper's opening as one prismatic
    /// `gripper_joint` (m; its effort the mean of the two pads' squeeze, N).
    fn joint_states(&self) -> Option<JointStates> {
        Some(joint_states_of(&self.world))
    }
    fn wrench_reading(&self) -> Option<(Wrench, &str)> {
        Some((self.world.wrist_wrench(), "tool0"))
    }
    /// The table, the bookcase's boards and panels, the pedestal, the arm's links, the palm and
    /// pads, and every object, as the cameras draw them (the floor left out).
    fn bodies_3d(&self) -> Option<Vec<Body3>> {
        Some(self.view.bodies.clone())
    }
    fn poses_3d(&self) -> Option<Vec<Pose3>> {
        Some(self.view.poses(&self.world))
    }
    /// A pick or place runs many physics steps inside one call: `sink` gets 30 frames per
    /// simulated second of it, and its `false` brakes the arm (the call then fails with
    /// "emergency stop at … s").
    fn set_motion_sink(&mut self, sink: Option<MotionSink>) {
        self.sink = sink;
    }
    /// The overhead and the wrist camera, 320 × 240, rendered now.
    fn camera_views(&self) -> Vec<CameraView> {
        render_views(&self.cameras, &self.world)
    }
}

impl Manipulator for ArmRobot {
    fn spec(&self) -> ManipulatorSpec {
        ManipulatorSpec {
            gripper_max_width_m: self.world.spec().gripper.stroke_m,
            // What the grasp is validated for (see the bench's heavy-book fault).
            payload_kg: 1.2,
            reach_m: (0.3, 0.8),
        }
    }
    fn holding(&self) -> Option<usize> {
        self.held
    }
    /// Picks object `object` off the table with the arm's pick skill, to completion: the
    /// physics runs until the object is lifted, or the skill says why not.
    fn pick(&mut self, object: usize) -> ferrobot_core::Result<()> {
        if object >= self.world.objects().len() {
            return Err(CoreError::Manipulation { out_of_reach_m: None, message: format!("no object {object}") });
        }
        self.with_arm(|arm| skills::pick(arm, object).map(|_| ())).map_err(core_err)
    }
    /// Puts what the gripper holds down in the drop zone under `at`: on the top board when `at`
    /// is over the shelf, else on the table (refused elsewhere), at the free spot the arm finds
    /// there (it sees what stands on each board in 3-D, which the top-down scene cannot tell
    /// from the boards below). Returns the drop zone it landed in.
    fn place(&mut self, at: Vec2) -> ferrobot_core::Result<Option<usize>> {
        let Some(held) = self.held else {
            return Err(CoreError::Manipulation { out_of_reach_m: None, message: "the gripper holds nothing".into() });
        };
        let s = self.world.spec().shelf.clone();
        let t = self.world.spec().table.clone();
        let over =
            |c: [f64; 2], size: [f64; 2]| (at.x - c[0]).abs() <= size[0] / 2.0 && (at.y - c[1]).abs() <= size[1] / 2.0;
        let zone = if over(s.center_xy, [s.width_m, s.depth_m]) {
            1
        } else if over(t.center_xy, t.size_m) {
            0
        } else {
            return Err(CoreError::Manipulation {
                out_of_reach_m: None,
                message: format!("({:.2}, {:.2}) is neither on the table nor over the shelf", at.x, at.y),
            });
        };
        let top = s.levels_m.len().saturating_sub(1);
        let full = |what: &str| CoreError::Manipulation {
            out_of_reach_m: None,
            message: format!("there is no free spot on the {what} within reach"),
        };
        if zone == 1 {
            let x = skills::free_spot_on_top_board(&self.world, held).ok_or_else(|| full("top board"))?;
            self.with_arm(|arm| skills::place_on_shelf(arm, top, x)).map_err(core_err)?;
        } else {
            let (x, y) = skills::free_spot_on_table(&self.world, held).ok_or_else(|| full("table"))?;
            self.with_arm(|arm| skills::place_on_table(arm, x, y)).map_err(core_err)?;
        }
        Ok(Some(zone))
    }
}

impl ForceTorqueSensor for ArmRobot {
    fn wrench(&mut self) -> ferrobot_core::Result<Wrench> {
        Ok(self.world.wrist_wrench())
    }
}

impl CameraDevice for ArmRobot {
    fn capture(&mut self) -> ferrobot_core::Result<ColorImage> {
        let frame = self
            .cameras
            .get_mut()
            .unwrap_or_else(|e| e.into_inner())
            .render(&self.world, CameraName::Wrist)
            .map_err(|e| CoreError::Hardware { device: "wrist camera", message: e.to_string() })?;
        Ok(ColorImage { width: frame.width, height: frame.height, rgb: frame.rgb, stamp_s: self.world.time_s() })
    }
    fn horizontal_fov_rad(&self) -> f64 {
        70f64.to_radians()
    }
}
