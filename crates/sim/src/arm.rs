//! A planar two-link arm with a parallel gripper, mounted on a robot (or a fixed pedestal).

use crate::geometry::Vec2;
use ferrobot_core::Pose2;
use serde::{Deserialize, Serialize};

/// The arm's geometry and limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmSpec {
    /// Lengths of the upper and lower link (m).
    pub link_lengths_m: [f64; 2],
    /// Shoulder position in the robot frame (m).
    pub mount: Vec2,
    /// Widest the gripper opens (m): objects wider than this cannot be grasped.
    pub gripper_max_width_m: f64,
    /// Heaviest object the arm lifts (kg).
    pub payload_kg: f64,
}

impl ArmSpec {
    /// OpenMANIPULATOR-X-like reach on a TurtleBot3: 0.13 m + 0.12 m links at the front,
    /// a 0.07 m gripper and a 0.5 kg payload.
    pub const OPEN_MANIPULATOR: ArmSpec = ArmSpec {
        link_lengths_m: [0.13, 0.12],
        mount: Vec2::new(0.05, 0.0),
        gripper_max_width_m: 0.07,
        payload_kg: 0.5,
    };

    /// Nearest and farthest reachable distance from the shoulder (m).
    pub fn reach_m(&self) -> (f64, f64) {
        let [a, b] = self.link_lengths_m;
        ((a - b).abs(), a + b)
    }

    /// Elbow-down inverse kinematics for a target in the shoulder frame: joint angles (rad)
    /// relative to the robot's heading, or `None` out of reach.
    pub fn inverse_kinematics(&self, target: Vec2) -> Option<[f64; 2]> {
        let [a, b] = self.link_lengths_m;
        let r2 = target.length_squared();
        let (lo, hi) = self.reach_m();
        let r = r2.sqrt();
        if r < lo - 1e-12 || r > hi + 1e-12 {
            return None;
        }
        let cos_q2 = ((r2 - a * a - b * b) / (2.0 * a * b)).clamp(-1.0, 1.0);
        let q2 = cos_q2.acos();
        let q1 = target.y.atan2(target.x) - (b * q2.sin()).atan2(a + b * q2.cos());
        Some([q1, q2])
    }

    /// Forward kinematics: elbow and gripper positions in the shoulder frame (m).
    pub fn forward_kinematics(&self, joints: [f64; 2]) -> (Vec2, Vec2) {
        let [a, b] = self.link_lengths_m;
        let elbow = Vec2::from_angle(joints[0]) * a;
        (elbow, elbow + Vec2::from_angle(joints[0] + joints[1]) * b)
    }

    /// The shoulder's pose in the world for a robot at `base`.
    pub fn shoulder(&self, base: &Pose2) -> Pose2 {
        let p = self.mount.transformed(base);
        Pose2::new(p.x, p.y, base.theta)
    }
}

/// The arm's changing state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ArmState {
    /// Joint angles (rad).
    pub joints: [f64; 2],
    /// Current gripper opening (m).
    pub gripper_width_m: f64,
    /// Index of the held object, if any.
    pub held: Option<usize>,
}

/// Why a pick or place did not happen. Each says what the geometry was.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GraspFailure {
    /// The robot has no arm.
    #[error("robot `{robot}` has no arm")]
    NoArm {
        /// The robot.
        robot: String,
    },
    /// The target is nearer than the folded arm or farther than the stretched arm.
    #[error("target is {distance_m:.3} m from the shoulder; the arm reaches {min_m:.3}–{max_m:.3} m")]
    OutOfReach {
        /// Distance from the shoulder (m).
        distance_m: f64,
        /// Nearest reach (m).
        min_m: f64,
        /// Farthest reach (m).
        max_m: f64,
    },
    /// The object is wider than the gripper opens.
    #[error("object `{object}` is {width_m:.3} m wide; the gripper opens {max_m:.3} m")]
    TooWide {
        /// The object.
        object: String,
        /// Its grasp width (m).
        width_m: f64,
        /// The gripper's opening (m).
        max_m: f64,
    },
    /// The object is marked as not graspable (an obstacle block).
    #[error("object `{object}` is not graspable")]
    NotGraspable {
        /// The object.
        object: String,
    },
    /// The object is heavier than the arm's payload.
    #[error("object `{object}` weighs {mass_kg} kg; the arm lifts {payload_kg} kg")]
    TooHeavy {
        /// The object.
        object: String,
        /// Its mass (kg).
        mass_kg: f64,
        /// The payload (kg).
        payload_kg: f64,
    },
    /// The gripper already holds something.
    #[error("the gripper already holds `{object}`")]
    AlreadyHolding {
        /// The held object.
        object: String,
    },
    /// A place was asked with nothing in the gripper, or a close found nothing between the fingers.
    #[error("the gripper holds nothing")]
    NotHolding,
    /// The object is already held by another robot.
    #[error("object `{object}` is held by another robot")]
    HeldElsewhere {
        /// The object.
        object: String,
    },
    /// The place position overlaps an obstacle or another object.
    #[error("cannot place at ({x:.3}, {y:.3}): the spot is occupied")]
    Occupied {
        /// Target x (m).
        x: f64,
        /// Target y (m).
        y: f64,
    },
}
