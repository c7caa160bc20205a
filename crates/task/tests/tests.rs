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

use ferrobot_task::{TaskEvent, TaskReport};

/// The kinds of the recoveries a run went through, in order.
pub(crate) fn recoveries(report: &TaskReport) -> Vec<String> {
    report
        .events
        .iter()
        .filter_map(|e| match e {
            TaskEvent::Recovery { kind, .. } => Some(kind.clone()),
            _ => None,
        })
        .collect()
}
