//! ferrobot-record's integration tests: one binary (see STYLE.md).

mod live;
mod recording;
