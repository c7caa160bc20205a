//! ferrobot-ros's integration tests: one binary (see STYLE.md).

mod messages;
#[cfg(feature = "zenoh")]
mod wire_live;
