//! ROS 2 on the wire through Zenoh, byte-compatible with `rmw_zenoh_cpp`, the Zenoh middleware
//! ROS 2 ships: an unmodified ROS 2 node running rmw_zenoh sees ferrobot's nodes and topics, and
//! ferrobot reads theirs.
//!
//! - [`msgs`]: the messages ferrobot speaks (geometry, navigation, sensors, tf), with CDR
//!   encoding and REP 2011 type hashes computed from their descriptions.
//! - [`wire`]: rmw_zenoh's key expressions, liveliness tokens, QoS strings and attachments.
//! - [`Node`]: a ROS 2 node on a Zenoh session, with publishers and subscriptions that count and
//!   drop what they cannot decode; [`Router`]: a Zenoh router as rmw_zenoh expects one.
//! - [`RobotNode`]: any robot's sensors and `cmd_vel` as a TurtleBot3-style ROS 2 node;
//!   [`RosRobot`]: a robot reached over ROS 2, behind the same robot seam as the simulator.
//!
//! ```
//! use ferrobot_ros::msgs::std_msgs::StringMessage;
//! use ferrobot_ros::Message;
//! // The hash ROS 2's own generated std_msgs/msg/String.json publishes.
//! assert_eq!(
//!     StringMessage::type_hash(),
//!     "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
//! );
//! ```
#![deny(missing_docs)]

pub mod bridge;
pub mod cdr;
mod error;
#[cfg(feature = "foxglove")]
mod foxglove;
#[cfg(feature = "foxglove")]
mod foxglove_shim;
#[cfg(feature = "zenoh")]
pub mod manipulator;
pub mod message;
pub mod msgs;
#[cfg(feature = "zenoh")]
mod node;
#[cfg(feature = "zenoh")]
mod robot;
#[cfg(feature = "zenoh")]
mod robot_node;
pub mod wire;

pub use bridge::{Frames, RobotState};
pub use error::{Result, RosError};
#[cfg(feature = "foxglove")]
pub use foxglove::FoxgloveServer;
pub use message::{Field, Message};
#[cfg(feature = "zenoh")]
pub use node::{
    Context, ContextOptions, DEFAULT_MAX_PAYLOAD, Node, NodeEvent, NodeWatch, Publisher, Received, Router,
    Subscription, SubscriptionStats, load_config_file, session_config,
};
#[cfg(feature = "zenoh")]
pub use robot::{RosRobot, RosRobotOptions};
#[cfg(feature = "zenoh")]
pub use robot_node::RobotNode;
