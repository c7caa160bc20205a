//! A fleet across processes and machines, on the ROS 2 / Zenoh wire of `ferrobot-ros`: one
//! world process (`ferrobot sim ros`), one process per robot agent, one dispatcher.
//!
//! - [`protocol`]: what they say to each other (`/fleet/status`, `/fleet/assignments`,
//!   `/fleet/results`, `/fleet/control`, JSON in `std_msgs/msg/String`), and the liveliness tokens they watch.
//! - [`Floor`]: the shared floor plan (travel distances, narrow passages).
//! - [`Dispatcher`]: the queue and the matching of free robots to tasks by cost (Hungarian, or
//!   greedy as the baseline); exactly-once hand-out with start deadlines; re-queue on loss.
//! - [`Traffic`]: ORCA between robots from the poses they publish, and narrow passages taken
//!   in turn (so two robots meeting in a one-robot corridor do not deadlock).
//! - [`run_agent`]: an agent process — the task layer on a robot reached over ROS 2, behind
//!   [`FleetRobot`]; [`Coordinator`]: the dispatcher process's loop and the run's figures.
//! - [`carry`]: two robot processes carrying a 1.5 m beam through a doorway, the beam held
//!   (and dropped) by the world process, the pair planned as one body.
//!
//! The dispatcher's choice, without any network:
//!
//! ```
//! use std::sync::Arc;
//! use ferrobot_core::Vec2;
//! use ferrobot_core::scene::SceneData;
//! use ferrobot_fleet::{Dispatcher, Floor, Policy, protocol::{AgentState, AgentStatus}};
//!
//! let room = SceneData::empty(Vec2::new(0.0, 0.0), Vec2::new(6.0, 4.0));
//! let mut dispatcher = Dispatcher::new(Arc::new(Floor::new(&room, 0.105)), Policy::Hungarian);
//! let status = |robot: &str, x: f64| AgentStatus {
//!     robot: robot.into(), stamp_s: 0.0, pose: [x, 2.0, 0.0], velocity: [0.0, 0.0], radius_m: 0.105,
//!     state: AgentState::Idle, running: None, finished: None, claim: None, goal: None, done: 0,
//!     path: vec![],
//! };
//! dispatcher.on_status(0.0, status("west", 0.5));
//! dispatcher.on_status(0.0, status("east", 5.5));
//! dispatcher.submit(0.0, "go to (5, 2)", None, vec![Vec2::new(5.0, 2.0)]);
//! dispatcher.submit(0.0, "go to (1, 2)", None, vec![Vec2::new(1.0, 2.0)]);
//! let sent = dispatcher.tick(0.0, 100.0);
//! let to = |task: u32| sent.iter().find(|a| a.id.task == task).map(|a| a.robot.as_str());
//! assert_eq!((to(0), to(1)), (Some("east"), Some("west"))); // each takes the task near it
//! ```
#![deny(missing_docs)]

mod agent;
pub mod carry;
mod contacts;
mod coordinator;
pub mod dispatch;
mod drive;
mod error;
pub mod floor;
pub mod formation;
pub mod protocol;
pub mod traffic;
pub mod world;

pub use agent::{AgentOptions, FleetRobot, STATUS_PERIOD_S, run_agent};
pub use coordinator::{Coordinator, Failover, FleetReport};
pub use dispatch::{Dispatcher, FleetEvent, Policy, TaskEntry, TaskState, waypoints_of};
pub use error::{FleetError, Result};
pub use floor::Floor;
pub use traffic::{Decision, Neighbour, Traffic};
