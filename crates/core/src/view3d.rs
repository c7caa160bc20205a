//! What a robot shows of its world in 3-D, for live views (the dashboard's 3-D scene): its
//! solids once ([`Body3`]: name, role, shape, colour), then their poses ([`Pose3`]) at every
//! frame, in the same order. A robot whose skills run many physics steps inside one call (an
//! arm's pick) hands those frames to a [`MotionSink`] as it goes, so a view sees the motion and
//! an emergency stop reaches the arm within a step.
//!
//! ```
//! use ferrobot_core::view3d::{Pose3, Shape3};
//!
//! let pose = Pose3::from_rotation_z([0.5, 0.0, 0.75], std::f64::consts::FRAC_PI_2);
//! assert_eq!(pose.compact(), [0.5, 0.0, 0.75, 0.0, 0.0, 0.7071, 0.7071]);
//! let book = Shape3::Box { half_extents: [0.015, 0.1, 0.12] };
//! assert_eq!(serde_json::to_string(&book).unwrap(), r#"{"type":"box","half_extents":[0.015,0.1,0.12]}"#);
//! ```

use serde::Serialize;

use crate::hardware::{ColorImage, JointStates, Wrench};

/// What a solid is, for a view's colours and picking.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BodyRole {
    /// The floor, a table, a shelf board, a pedestal.
    Fixture,
    /// A link of the arm.
    Link,
    /// The gripper's palm or a finger pad.
    Gripper,
    /// A movable object (see [`Body3::object`]).
    Object,
}

/// A solid's shape in its own frame; cylinders stand on their z axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Shape3 {
    /// A box with these half extents (m).
    Box {
        /// Half the size along x, y and z (m).
        half_extents: [f64; 3],
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half its length (m).
        half_height: f64,
    },
    /// A capsule along z: a cylinder of `half_height` with hemispherical ends.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Half the length of its cylindrical part (m).
        half_height: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
}

/// One solid of the world.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Body3 {
    /// A name to show ("table", "shoulder_link", "Swarm Robotics").
    pub name: String,
    /// What it is.
    pub role: BodyRole,
    /// Its shape.
    pub shape: Shape3,
    /// Its colour (sRGB).
    pub colour: [u8; 3],
    /// For an object, its index among the scene's objects.
    pub object: Option<usize>,
    /// Text printed on it: a book's title, down its spine (see [`Body3::spine_face`]).
    pub label: Option<String>,
}

impl Body3 {
    /// The face a book's spine is on, for a box: `-y` standing on a shelf (taller than thick),
    /// `-x` lying on the table; `None` for other shapes. The dashboard prints the label there.
    pub fn spine_face(&self) -> Option<&'static str> {
        match self.shape {
            Shape3::Box { half_extents } if self.label.is_some() => {
                Some(if half_extents[2] > half_extents[0] { "-y" } else { "-x" })
            }
            _ => None,
        }
    }
}

/// A pose in the world frame (REP-103: x forward, y left, z up; m) with a unit quaternion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Pose3 {
    /// Position (m).
    pub position: [f64; 3],
    /// Orientation as x, y, z, w.
    pub orientation: [f64; 4],
}

impl Pose3 {
    /// `position`, turned by `yaw` about z.
    pub fn from_rotation_z(position: [f64; 3], yaw: f64) -> Pose3 {
        let (s, c) = (0.5 * yaw).sin_cos();
        Pose3 { position, orientation: [0.0, 0.0, s, c] }
    }

    /// The seven numbers a frame carries, rounded to 0.1 mm and 1e-4 (a view needs no more,
    /// and a frame of 60 bodies stays a few kilobytes).
    pub fn compact(&self) -> [f64; 7] {
        let r = |v: f64| (v * 1e4).round() / 1e4;
        let [x, y, z] = self.position;
        let [qx, qy, qz, qw] = self.orientation;
        [r(x), r(y), r(z), r(qx), r(qy), r(qz), r(qw)]
    }
}

/// The world at one instant of a motion.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionFrame {
    /// The robot's time (s).
    pub t_s: f64,
    /// Every body's pose, in the order of the robot's bodies.
    pub poses: Vec<Pose3>,
    /// The joints.
    pub joints: Option<JointStates>,
    /// The wrist force/torque reading and its frame.
    pub wrench: Option<(Wrench, String)>,
    /// The robot's camera images, when the sink asked for them ([`MotionReply::views`]); at
    /// most about 5 per simulated second, empty otherwise.
    pub views: Vec<CameraView>,
}

/// One camera's image now, for a live view.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraView {
    /// The camera's name ("overhead", "wrist").
    pub name: String,
    /// Its optical frame (ROS: z forward, x right, y down).
    pub frame_id: String,
    /// The image.
    pub image: ColorImage,
}

/// A motion sink's answer to a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MotionReply {
    /// `false` stops the motion: the robot brakes and the call ends with an error (the
    /// emergency stop, a cancel).
    pub go_on: bool,
    /// Whether the next frames should carry the cameras' images (someone is looking).
    pub views: bool,
}

/// What a robot calls with the frames of a motion that runs inside one call (at most about
/// 30 per simulated second). It may pace the motion (sleep); its [`MotionReply`] can stop it.
pub type MotionSink = Box<dyn FnMut(&MotionFrame) -> MotionReply + Send>;
