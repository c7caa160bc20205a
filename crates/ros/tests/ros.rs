//! ferrobot-ros's integration tests: one binary (see STYLE.md).

mod messages;
mod wire_live;
