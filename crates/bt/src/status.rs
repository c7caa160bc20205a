//! The five statuses of BehaviorTree.CPP v4.

use std::fmt;

/// What a node reports when ticked, with BT.CPP v4's meaning.
///
/// `Idle` is never returned by a tick: it is the state of a node that has not started or has
/// been reset by its parent. `Skipped` is returned when a pre-condition (`_skipIf`, `_while`)
/// says the node must not run; controls ignore skipped children and return `Skipped`
/// themselves when every child was skipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum NodeStatus {
    /// Not started, or reset after completion.
    Idle,
    /// Started and not finished: tick again.
    Running,
    /// Finished and succeeded.
    Success,
    /// Finished and failed.
    Failure,
    /// Not executed because a pre-condition said so.
    Skipped,
}

impl NodeStatus {
    /// `true` for `Success` and `Failure` (BT.CPP's `isStatusCompleted`).
    pub fn is_completed(self) -> bool {
        matches!(self, NodeStatus::Success | NodeStatus::Failure)
    }

    /// `true` for `Running`, `Success` and `Failure` (BT.CPP's `isStatusActive`).
    pub fn is_active(self) -> bool {
        !matches!(self, NodeStatus::Idle | NodeStatus::Skipped)
    }

    /// The upper-case name BT.CPP prints (`"RUNNING"`).
    pub fn as_str(self) -> &'static str {
        match self {
            NodeStatus::Idle => "IDLE",
            NodeStatus::Running => "RUNNING",
            NodeStatus::Success => "SUCCESS",
            NodeStatus::Failure => "FAILURE",
            NodeStatus::Skipped => "SKIPPED",
        }
    }

    /// Parses `"SUCCESS"`, `"failure"`, … (case-insensitive, as BT.CPP's `convertFromString`).
    pub fn parse(text: &str) -> Option<NodeStatus> {
        match text.trim().to_ascii_uppercase().as_str() {
            "IDLE" => Some(NodeStatus::Idle),
            "RUNNING" => Some(NodeStatus::Running),
            "SUCCESS" => Some(NodeStatus::Success),
            "FAILURE" => Some(NodeStatus::Failure),
            "SKIPPED" => Some(NodeStatus::Skipped),
            _ => None,
        }
    }
}

impl fmt::Display for NodeStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}
