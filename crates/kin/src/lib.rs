//! Kinematics for ferrobot: serial chains from URDF and planar N-link arms, forward kinematics
//! for every link, geometric Jacobians, inverse kinematics (damped least squares with joint
//! limits and seeded restarts; the closed form for UR-style 6-DOF arms), configuration-space
//! obstacle maps for 2-DOF planar arms with a roadmap (PRM + Dijkstra) drawn over them, and
//! collision-free arm motion: links as capsules against boxes and each other, IK + RRT-Connect +
//! shortcutting in joint space, timing under the joint limits, checked by sampling.
//!
//! Units are SI: metres, radians. Joint vectors list the movable joints from base to tip.
//!
//! ```
//! use ferrobot_kin::{Chain, UrKinematics, pose_error};
//!
//! let chain = Chain::from_urdf_file("tests/data/ur5_kinematic.urdf", Some("ee_link"))?;
//! let q = [0.3, -1.2, 1.5, -0.4, 1.1, 0.2];
//! let pose = chain.fk(&q)?;
//!
//! // All closed-form solutions reach the same pose; one of them is `q` itself.
//! let ur = UrKinematics::from_chain(&chain)?;
//! let solutions = ur.solve(&pose);
//! assert_eq!(solutions.len(), 8);
//! for solution in &solutions {
//!     let (position_m, angle_rad) = pose_error(&chain.fk(&solution.joints)?, &pose);
//!     assert!(position_m < 1e-9 && angle_rad < 1e-9);
//! }
//! # Ok::<(), ferrobot_kin::KinError>(())
//! ```

mod arm_plan;
mod chain;
mod check;
mod collision;
mod cspace;
mod cspace_prm;
mod error;
mod ik;
mod pose;
mod ur;

/// The linear-algebra crate every pose and Jacobian here is written in, re-exported so callers
/// use the same version.
pub use nalgebra;

pub use arm_plan::{
    ArmBenchFailure, ArmBenchReport, ArmBenchSettings, ArmPlan, ArmPlanner, ArmPlannerSettings, TrajectoryCheck,
    UR_HOME, run_arm_bench, workcell_obstacles,
};
pub use chain::{Chain, ChainJoint, JointAxis, JointKind, JointLimits};
pub use check::{ClosedFormReport, DlsReport, check_closed_form, check_dls};
pub use collision::{Aabb, ArmCapsule, ArmCollisionModel, Contact, DisabledPair, Segment, segment_distance};
pub use cspace::{CSpaceMap, Rect, TwoLinkArm, load_obstacles, parse_obstacles};
pub use cspace_prm::{CSpacePath, CSpacePrmSettings, CSpaceRoadmap, densify_path, draw_cspace_prm, torus_distance};
pub use error::KinError;
pub use ik::{DlsSolver, IkSolution, IkTarget};
pub use pose::{
    matrix_rows, pose_error, pose_from_xyz_rpy, rotation_error_rad, rotation_matrix_error_rad, rotation_vector, rpy_of,
};
pub use ur::{UrDhParameters, UrKinematics, UrSolution};
