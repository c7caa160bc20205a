//! The 3-D arm world: a UR5 with a parallel-jaw gripper beside a table and a bookcase, in
//! rapier3d physics.
//!
//! ```
//! use ferrobot_sim3d::ArmWorld;
//!
//! let mut world = ArmWorld::bookshelf(7)?;
//! world.run(50);
//! assert_eq!(world.objects().len(), 10);
//! # Ok::<(), ferrobot_sim3d::Sim3dError>(())
//! ```

pub mod bench;
pub mod camera;
pub mod checks;
pub mod control;
mod convert;
mod error;
pub mod plan;
pub mod safety;
mod seam;
pub mod skills;
pub mod spec;
mod view;
mod world;

pub use error::{Result, Sim3dError};
pub use seam::ArmRobot;
pub use spec::{WorldSpec, load_world_spec, parse_world_spec};
pub use world::{ArmWorld, GripCommand, JointCommand, Part, UR5_EFFORT_NM, UR5_LINK_MASSES_KG, WorldObject};
