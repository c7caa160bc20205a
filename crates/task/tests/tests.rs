//! ferrobot-task's integration tests: one binary, one module per area.

mod bench;
mod estop;
mod exec;
mod lang;
mod llm;
mod metrics;
mod order;
mod perception;
mod recovery;
mod resolve;
mod safety;
mod session;
// (test modules: add `mod <name>;` lines above this one, files in tests/<name>.rs)
