//! The planar geometry the simulator is built on lives in ferrobot-core ([`ferrobot_core::shape`]);
//! this module re-exports it under the simulator's old paths.

pub use ferrobot_core::shape::*;
