//! The robot seam: one interface for "a robot a task can run on". The task layer, its safety
//! monitor and the server talk to a [`Robot`]; the simulator implements it, and so can a ROS 2
//! driver or a 3-D arm world, without either side depending on the other.
//!
//! A robot has a clock it steps (simulated time, or wall time on hardware), a pose, the devices
//! of [`crate::hardware`] it has ([`DriveBase`], [`LaserScanner`], [`Camera`],
//! [`Manipulator`], [`ForceTorqueSensor`], …), a list of [`Capabilities`] saying which, and a
//! [`Scene`]: what it knows of the world, ground truth in a simulator or a map plus perception
//! on hardware. Devices it lacks answer `None`, so a task that needs an arm on a robot without
//! one gets a sentence, not a crash:
//!
//! ```
//! use ferrobot_core::robot::{Capability, Robot};
//! # use ferrobot_core::robot::doc_robot;
//! let robot = doc_robot(); // a drive-only robot in an empty 4 m × 3 m room
//! let caps = robot.capabilities();
//! assert!(caps.has(Capability::Drive));
//! let err = caps.require(robot.name(), Capability::Manipulator).unwrap_err();
//! assert_eq!(err.to_string(), "robot `doc` has no arm with a gripper");
//! ```

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use crate::error::{CoreError, Result};
use crate::geometry::Pose2;
use crate::hardware::{
    Camera, CameraSpec, ColorImage, Command, DriveBase, ForceTorqueSensor, LaserScan, LaserScanner, Manipulator,
};
use crate::scene::{Object, Scene, Thing};

/// Something a robot may have.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Capability {
    /// A mobile base driven by velocity commands ([`Robot::drive`]).
    Drive,
    /// A planar laser scanner ([`Robot::laser`]).
    Laser,
    /// A colour camera of its own ([`Robot::camera`]).
    Camera,
    /// A view from above the robot ([`Robot::overhead_view`]): a ceiling camera, or a
    /// simulator's render.
    OverheadCamera,
    /// An arm with a gripper that picks and places objects ([`Robot::manipulator`]).
    Manipulator,
    /// A force/torque sensor at the wrist ([`Robot::force_torque`]).
    ForceTorque,
    /// A bumper: [`Robot::contacts`] reports what the body touched.
    Bumper,
    /// The scene is exact ground truth (a simulator).
    GroundTruth,
    /// Obstacles can be added to the world while it runs ([`Robot::spawn_obstacle`]; fault
    /// injection in a simulator).
    SpawnObstacles,
}

impl Capability {
    /// The capability in words, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            Capability::Drive => "drive base",
            Capability::Laser => "laser scanner",
            Capability::Camera => "camera",
            Capability::OverheadCamera => "overhead camera",
            Capability::Manipulator => "arm with a gripper",
            Capability::ForceTorque => "force/torque sensor",
            Capability::Bumper => "bumper",
            Capability::GroundTruth => "ground-truth world model",
            Capability::SpawnObstacles => "way to add obstacles",
        }
    }
}

/// What a fleet's traffic layer says of its robot now (see [`Robot::traffic`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrafficState {
    /// The layer is holding the robot back for another robot (a narrow passage the other one
    /// has claimed): skills must not count the wait as a lack of progress.
    pub holding: bool,
}

/// What a robot has.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Capabilities(BTreeSet<Capability>);

impl Capabilities {
    /// A set of capabilities.
    pub fn of(list: impl IntoIterator<Item = Capability>) -> Capabilities {
        Capabilities(list.into_iter().collect())
    }

    /// Whether the robot has `capability`.
    pub fn has(&self, capability: Capability) -> bool {
        self.0.contains(&capability)
    }

    /// `Ok` when the robot has `capability`, else [`CoreError::Unsupported`] naming it.
    pub fn require(&self, robot: &str, capability: Capability) -> Result<()> {
        if self.has(capability) {
            Ok(())
        } else {
            Err(CoreError::Unsupported { robot: robot.to_string(), capability: capability.describe().to_string() })
        }
    }

    /// The capabilities, in a fixed order.
    pub fn iter(&self) -> impl Iterator<Item = Capability> + '_ {
        self.0.iter().copied()
    }
}

pub use crate::hardware::JointStates;

/// A robot a task can run on.
///
/// Reads take `&self`; everything that moves the robot takes `&mut self`, so a holder of
/// `&dyn Robot` (a live view, the task layer's guarded wrapper handing out reads) cannot
/// actuate it. Commands take effect at the next [`Robot::step`]. A `&dyn Robot` upcasts to
/// `&dyn Any`, so a tool that knows the concrete robot (a simulator's GIF recorder) can get
/// it back with `downcast_ref`.
pub trait Robot: Send + std::any::Any {
    /// The robot's name.
    fn name(&self) -> &str;
    /// What it has.
    fn capabilities(&self) -> Capabilities;
    /// Radius of a disc that covers its footprint (m).
    fn footprint_radius_m(&self) -> f64;

    /// Time now (s since the start of the run): simulated time, or wall time on hardware.
    fn time_s(&self) -> f64;
    /// The control period (s): how far one [`Robot::step`] advances the clock.
    fn step_s(&self) -> f64;
    /// Advances one control period: a simulator steps its world; a driver waits for the next
    /// tick and reads its sensors.
    fn step(&mut self) -> Result<()>;

    /// Where the robot is, in the scene's frame (m, rad): localization on hardware, the true
    /// pose in a simulator.
    fn pose(&self) -> Pose2;
    /// Its body-frame velocity now (m/s, rad/s).
    fn velocity(&self) -> Command;
    /// What it knows of the world.
    fn scene(&self) -> &dyn Scene;
    /// This robot's index among [`Scene::robots`].
    fn scene_index(&self) -> usize;
    /// Whether the body was blocked by something during the last step (never, by default: a
    /// robot without a bumper).
    fn in_contact(&self) -> bool {
        false
    }
    /// What was touched during the last step (empty without a bumper).
    fn contacts(&self) -> Vec<Thing> {
        Vec::new()
    }

    /// The drive base, if it has one (none by default; so for every device below).
    fn drive(&mut self) -> Option<&mut dyn DriveBase> {
        None
    }
    /// The laser scanner, if it has one.
    fn laser(&mut self) -> Option<&mut dyn LaserScanner> {
        None
    }
    /// Its last laser scan without asking the device again (`None` without a scanner).
    fn last_scan(&self) -> Option<LaserScan> {
        None
    }
    /// Its own camera, if it has one.
    fn camera(&mut self) -> Option<&mut dyn Camera> {
        None
    }
    /// Its own camera's settings.
    fn camera_spec(&self) -> Option<CameraSpec> {
        None
    }
    /// An image from above the robot with `spec` (a top-down camera's settings).
    fn overhead_view(&mut self, spec: CameraSpec) -> Result<ColorImage> {
        let _ = spec;
        Err(CoreError::Unsupported {
            robot: self.name().to_string(),
            capability: Capability::OverheadCamera.describe().to_string(),
        })
    }
    /// The arm with its gripper, if it has one.
    fn manipulator(&mut self) -> Option<&mut dyn Manipulator> {
        None
    }
    /// The arm's limits and what it holds, without asking for `&mut`.
    fn manipulator_state(&self) -> Option<(crate::hardware::ManipulatorSpec, Option<usize>)> {
        None
    }
    /// The wrist's force/torque sensor, if it has one.
    fn force_torque(&mut self) -> Option<&mut dyn ForceTorqueSensor> {
        None
    }
    /// The joints as they are now, without asking for `&mut` (recordings and live views read
    /// them after every step); `None` for a robot without joints to show.
    fn joint_states(&self) -> Option<JointStates> {
        None
    }
    /// The wrist force/torque sensor's reading now and the frame it is in, without asking for
    /// `&mut`; `None` for a robot without one.
    fn wrench_reading(&self) -> Option<(crate::hardware::Wrench, &str)> {
        None
    }
    /// The fleet's traffic layer between the robot's skills and its drive, when it has one
    /// (none by default: a robot on its own). With one, the other robots of
    /// [`Scene::robots`] are that layer's to avoid (skills do not treat them as unknown
    /// obstacles), and while it holds the robot back, skills wait instead of giving up.
    fn traffic(&self) -> Option<TrafficState> {
        None
    }
    /// The solids of its world in 3-D, for live views; `None` (the default) for a robot
    /// seen from above only. [`Robot::poses_3d`] gives their poses, in this order.
    fn bodies_3d(&self) -> Option<Vec<crate::view3d::Body3>> {
        None
    }
    /// The poses of [`Robot::bodies_3d`] now.
    fn poses_3d(&self) -> Option<Vec<crate::view3d::Pose3>> {
        None
    }
    /// Its cameras' images now, for live views (rendered by a simulator, the latest frames on
    /// hardware); empty (the default) for a robot without cameras to show.
    fn camera_views(&self) -> Vec<crate::view3d::CameraView> {
        Vec::new()
    }
    /// Hands the frames of motions that run inside one call (an arm's pick) to `sink`, or to
    /// nobody with `None`. A robot whose calls all return within a step ignores it (the
    /// default): its observers see every step anyway.
    fn set_motion_sink(&mut self, sink: Option<crate::view3d::MotionSink>) {
        let _ = sink;
    }
    /// Adds a static-for-now obstacle to the world (a simulator's fault injection).
    fn spawn_obstacle(&mut self, obstacle: Object) -> Result<()> {
        let _ = obstacle;
        Err(CoreError::Unsupported {
            robot: self.name().to_string(),
            capability: Capability::SpawnObstacles.describe().to_string(),
        })
    }
}

/// The robot of the crate docs' example: drive only, in an empty walled room. Not part of the
/// API.
#[doc(hidden)]
pub fn doc_robot() -> impl Robot {
    use crate::hardware::DummyDriveBase;
    use crate::scene::SceneData;
    use crate::shape::Vec2;

    struct DocRobot {
        base: DummyDriveBase,
        scene: SceneData,
    }
    impl Robot for DocRobot {
        fn name(&self) -> &str {
            "doc"
        }
        fn capabilities(&self) -> Capabilities {
            Capabilities::of([Capability::Drive])
        }
        fn footprint_radius_m(&self) -> f64 {
            0.1
        }
        fn time_s(&self) -> f64 {
            0.0
        }
        fn step_s(&self) -> f64 {
            self.base.step_s
        }
        fn step(&mut self) -> Result<()> {
            Ok(())
        }
        fn pose(&self) -> Pose2 {
            self.base.pose
        }
        fn velocity(&self) -> Command {
            self.base.current_velocity().map(Command::from).unwrap_or_default()
        }
        fn scene(&self) -> &dyn Scene {
            &self.scene
        }
        fn scene_index(&self) -> usize {
            0
        }
        fn drive(&mut self) -> Option<&mut dyn DriveBase> {
            Some(&mut self.base)
        }
    }
    DocRobot { base: DummyDriveBase::new(0.05), scene: SceneData::empty(Vec2::new(0.0, 0.0), Vec2::new(4.0, 3.0)) }
}
