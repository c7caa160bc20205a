//! ferrobot's deterministic 2-D robot simulator: differential-drive (TurtleBot3 Burger preset),
//! unicycle and holonomic robots with LiDAR, odometry, IMU and colour cameras; planar arms with
//! parallel grippers; movable objects, bins and floor-line graphs; exact f64 ray casts and
//! collisions through a BVH; YAML scenarios; PNG/GIF rendering; learn's `Env` for navigation.
//!
//! The same seed gives the same trajectory, bit for bit:
//!
//! ```
//! use ferrobot_core::Pose2;
//! use ferrobot_sim::{Command, Controller, RobotSpec, Scenario, Vec2, World};
//!
//! let mut scenario = Scenario::empty(Vec2::new(-1.0, -1.0), Vec2::new(1.0, 1.0));
//! let mut robot = RobotSpec::turtlebot3_burger("burger", Pose2::new(0.0, 0.0, 0.0));
//! robot.controller = Controller::Constant(Command::new(0.22, 0.0)); // full speed at the wall
//! scenario.robots.push(robot);
//!
//! let mut world = World::new(scenario.clone(), 42)?;
//! assert_eq!(world.robots[0].scan[0], 1.0); // LiDAR: the wall 1 m ahead, exactly
//! world.run(200); // 10 s at 20 Hz
//! assert_eq!(world.collisions(), 1); // it hit the wall once…
//! assert!(world.robots[0].pose.x + 0.105 <= 1.0); // …and stopped there
//!
//! let mut again = World::new(scenario, 42)?;
//! again.run(200);
//! assert_eq!(again.trajectory_hash(), world.trajectory_hash());
//! # Ok::<(), ferrobot_sim::SimError>(())
//! ```
//!
//! Scenario files (see `scenarios/` in this crate) load with [`load_world`]; errors name the
//! file, line, column and field.
#![deny(missing_docs)]

mod arm;
mod bench;
mod bvh;
mod camera;
mod control;
mod error;
mod font;
mod geometry;
mod hardware;
mod home;
mod nav_env;
mod render;
mod robot;
mod scenario;
mod seam;
mod sensor;
mod world;

pub use arm::{ArmSpec, ArmState, GraspFailure};
pub use bench::{BenchReport, cluttered_world, run_benchmark};
pub use bvh::{Bvh, Owner, RayHit};
pub use camera::{CAMERA_HEIGHT_M, PROFILE_STEP_M, capture as capture_camera, colour_at, first_person_owners};
pub use control::{Controller, LineFollower, Pid, PurePursuit, Wander};
pub use error::{Result, SimError};
pub use geometry::{Aabb, Primitive, Shape, Vec2};
pub use hardware::{SharedWorld, SimRobot, share};
pub use home::{HOME_WORLD_YAML, home_world, random_home_world};
pub use nav_env::{NavigationConfig, NavigationEnv, step_worlds_parallel};
pub use render::{EpisodeRecorder, RenderOptions, Renderer, render_png, write_png};
pub use robot::{CameraKind, CameraSpec, Command, DriveModel, ImuReading, ImuSpec, LidarSpec, OdometrySpec, RobotSpec};
pub use scenario::{COLOURS, colour_by_name, load_scenario, load_world, locate, parse_scenario};
pub use seam::SimulatedRobot;
pub use world::{
    Bin, Contact, LineGraph, LineNode, Object, Obstacle, Randomization, Robot, Scenario, World, integrate_body,
};
