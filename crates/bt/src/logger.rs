//! Seeing what happened: transition logs (console, JSONL, in memory) and per-node statistics.

use crate::{NodeMeta, NodeStatus};
use std::collections::BTreeMap;
use std::io::Write;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Receives every status change of every node, in order.
pub trait TreeLogger: Send {
    /// `node` went from `previous` to `status` at tree-clock time `time`.
    fn on_transition(&mut self, time: Duration, node: &NodeMeta, previous: NodeStatus, status: NodeStatus);

    /// Called after every tick of every node when [`TreeLogger::wants_ticks`] is `true`.
    fn on_tick(&mut self, _time: Duration, _node: &NodeMeta, _status: NodeStatus, _elapsed: Duration) {}

    /// Whether [`TreeLogger::on_tick`] is wanted (it costs a clock read per node tick).
    fn wants_ticks(&self) -> bool {
        false
    }

    /// Flushes buffered output.
    fn flush(&mut self) {}
}

/// One status change, as written to and read back from the JSONL log.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Transition {
    /// Tree-clock time (s).
    pub time_s: f64,
    /// The node's pre-order index.
    pub uid: u32,
    /// The node's path from the root (names joined by `/`).
    pub path: String,
    /// The node's name.
    pub name: String,
    /// The node's registration ID.
    pub id: String,
    /// Status before.
    pub from: NodeStatus,
    /// Status after.
    pub to: NodeStatus,
}

impl Transition {
    fn new(time: Duration, node: &NodeMeta, from: NodeStatus, to: NodeStatus) -> Transition {
        Transition {
            time_s: time.as_secs_f64(),
            uid: node.uid,
            path: node.path.clone(),
            name: node.name.clone(),
            id: node.id.clone(),
            from,
            to,
        }
    }

    /// One JSON line (no newline).
    pub fn to_json_line(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// Reads a JSONL transition log back; the error names the line.
pub fn parse_jsonl(text: &str) -> Result<Vec<Transition>, crate::BtError> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| crate::BtError::Format {
                file: "<jsonl>".into(),
                line: i + 1,
                message: e.to_string(),
            })
        })
        .collect()
}

/// Replays a log: the status of every node (by uid) after the first `count` transitions.
pub fn replay(transitions: &[Transition], count: usize) -> BTreeMap<u32, NodeStatus> {
    let mut statuses = BTreeMap::new();
    for t in transitions.iter().take(count) {
        statuses.insert(t.uid, t.to);
    }
    statuses
}

/// Writes one JSON object per transition to any writer (a file, stdout, a `Vec<u8>`).
pub struct JsonlLogger<W: Write + Send> {
    writer: W,
}

impl<W: Write + Send> JsonlLogger<W> {
    /// A logger writing to `writer`.
    pub fn new(writer: W) -> Self {
        JsonlLogger { writer }
    }
}

impl<W: Write + Send> TreeLogger for JsonlLogger<W> {
    fn on_transition(&mut self, time: Duration, node: &NodeMeta, previous: NodeStatus, status: NodeStatus) {
        // A full disk must not stop the robot: logging is best effort.
        let _ = writeln!(self.writer, "{}", Transition::new(time, node, previous, status).to_json_line());
    }

    fn flush(&mut self) {
        let _ = self.writer.flush();
    }
}

/// Prints `[  1.200 s] Root/Seq/Move  IDLE -> RUNNING` lines (to stderr by default).
pub struct ConsoleLogger<W: Write + Send> {
    writer: W,
}

impl ConsoleLogger<std::io::Stderr> {
    /// A logger printing to stderr.
    pub fn stderr() -> Self {
        ConsoleLogger { writer: std::io::stderr() }
    }
}

impl<W: Write + Send> ConsoleLogger<W> {
    /// A logger printing to `writer`.
    pub fn new(writer: W) -> Self {
        ConsoleLogger { writer }
    }
}

impl<W: Write + Send> TreeLogger for ConsoleLogger<W> {
    fn on_transition(&mut self, time: Duration, node: &NodeMeta, previous: NodeStatus, status: NodeStatus) {
        let _ = writeln!(self.writer, "[{:>9.3} s] {:<50} {} -> {}", time.as_secs_f64(), node.path, previous, status);
    }
}

/// Keeps transitions in memory; clone the handle before giving it to the tree to read them later.
#[derive(Clone, Default)]
pub struct TransitionRecorder(Arc<Mutex<Vec<Transition>>>);

impl TransitionRecorder {
    /// An empty recorder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Everything recorded so far.
    pub fn transitions(&self) -> Vec<Transition> {
        self.0.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }

    /// Forgets what was recorded.
    pub fn clear(&self) {
        self.0.lock().unwrap_or_else(|p| p.into_inner()).clear();
    }

    /// The log as JSONL text.
    pub fn to_jsonl(&self) -> String {
        self.transitions().iter().map(|t| t.to_json_line() + "\n").collect()
    }
}

impl TreeLogger for TransitionRecorder {
    fn on_transition(&mut self, time: Duration, node: &NodeMeta, previous: NodeStatus, status: NodeStatus) {
        self.0.lock().unwrap_or_else(|p| p.into_inner()).push(Transition::new(time, node, previous, status));
    }
}

/// Per-node counters gathered by [`StatisticsLogger`].
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct NodeStatistics {
    /// Node path.
    pub path: String,
    /// Registration ID.
    pub id: String,
    /// Times ticked.
    pub ticks: u64,
    /// Ticks that returned SUCCESS.
    pub successes: u64,
    /// Ticks that returned FAILURE.
    pub failures: u64,
    /// Ticks that returned RUNNING.
    pub running: u64,
    /// Ticks that returned SKIPPED.
    pub skipped: u64,
    /// Halts (RUNNING → IDLE transitions).
    pub halts: u64,
    /// Wall time spent inside the node's ticks, children included (s).
    pub tick_time_s: f64,
}

/// Counts ticks, results, halts and time per node (by uid). Clone the handle to read it.
#[derive(Clone, Default)]
pub struct StatisticsLogger(Arc<Mutex<BTreeMap<u32, NodeStatistics>>>);

impl StatisticsLogger {
    /// An empty collector.
    pub fn new() -> Self {
        Self::default()
    }

    /// The statistics, ordered by node uid.
    pub fn statistics(&self) -> Vec<NodeStatistics> {
        self.0.lock().unwrap_or_else(|p| p.into_inner()).values().cloned().collect()
    }
}

impl TreeLogger for StatisticsLogger {
    fn on_transition(&mut self, _time: Duration, node: &NodeMeta, previous: NodeStatus, status: NodeStatus) {
        if previous == NodeStatus::Running && status == NodeStatus::Idle {
            let mut map = self.0.lock().unwrap_or_else(|p| p.into_inner());
            map.entry(node.uid)
                .or_insert_with(|| NodeStatistics {
                    path: node.path.clone(),
                    id: node.id.clone(),
                    ..Default::default()
                })
                .halts += 1;
        }
    }

    fn on_tick(&mut self, _time: Duration, node: &NodeMeta, status: NodeStatus, elapsed: Duration) {
        let mut map = self.0.lock().unwrap_or_else(|p| p.into_inner());
        let s = map.entry(node.uid).or_insert_with(|| NodeStatistics {
            path: node.path.clone(),
            id: node.id.clone(),
            ..Default::default()
        });
        s.ticks += 1;
        s.tick_time_s += elapsed.as_secs_f64();
        match status {
            NodeStatus::Success => s.successes += 1,
            NodeStatus::Failure => s.failures += 1,
            NodeStatus::Running => s.running += 1,
            NodeStatus::Skipped => s.skipped += 1,
            NodeStatus::Idle => {}
        }
    }

    fn wants_ticks(&self) -> bool {
        true
    }
}
