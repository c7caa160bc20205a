//! The swarm's 2-D vector is the workspace's one, [`ferrobot_core::Vec2`] (its `det`, `norm`,
//! `normalized` and `perp` are the plain-float forms the ORCA code and RVO2 use).

pub use ferrobot_core::Vec2;
