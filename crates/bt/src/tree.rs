//! An instantiated tree: ticking (once, or until done with a wake-up-aware sleep), halting,
//! loggers, snapshots and Graphviz export.

use crate::node::{Node, TickContext, set_status};
use crate::{Blackboard, BtError, Clock, NodeKind, NodeMeta, NodeStatus, ScriptEnums, TreeLogger, WakeUpSignal};
use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Duration;

/// A node's identity and current status, as returned by [`Tree::nodes`].
#[derive(Clone, Debug, PartialEq)]
pub struct NodeSnapshot {
    /// What the tree knows about the node.
    pub meta: Arc<NodeMeta>,
    /// Its status now.
    pub status: NodeStatus,
}

/// A behavior tree ready to tick. Built by [`crate::BehaviorTreeFactory`].
pub struct Tree {
    pub(crate) root: Node,
    pub(crate) blackboard: Blackboard,
    pub(crate) clock: Clock,
    pub(crate) wake: WakeUpSignal,
    pub(crate) loggers: Vec<Box<dyn TreeLogger>>,
    pub(crate) enums: Arc<ScriptEnums>,
    pub(crate) ticks: u64,
    pub(crate) wake_requested: bool,
    pub(crate) next_deadline: Option<Duration>,
    pub(crate) last_status: NodeStatus,
}

impl std::fmt::Debug for Tree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tree")
            .field("root", &self.root.meta.path)
            .field("nodes", &self.node_count())
            .field("ticks", &self.ticks)
            .finish()
    }
}

impl Tree {
    /// Ticks the root exactly once (BT.CPP's `tickExactlyOnce`).
    pub fn tick_exactly_once(&mut self) -> Result<NodeStatus, BtError> {
        let observe_ticks = self.loggers.iter().any(|l| l.wants_ticks());
        let mut ctx = TickContext {
            clock: &self.clock,
            enums: &self.enums,
            loggers: &mut self.loggers,
            observe_ticks,
            wake_requested: false,
            next_deadline: None,
            halt_error: None,
        };
        let status = self.root.execute_tick(&mut ctx)?;
        // BT.CPP resets a completed root, so the next tick starts the tree afresh.
        if status.is_completed() {
            set_status(&mut self.root.status, &self.root.meta, NodeStatus::Idle, &mut ctx);
        }
        let (wake, deadline, halt_error) = (ctx.wake_requested, ctx.next_deadline, ctx.halt_error);
        self.wake_requested = wake;
        self.next_deadline = deadline;
        self.ticks += 1;
        self.last_status = status;
        match halt_error {
            Some(e) => Err(e),
            None => Ok(status),
        }
    }

    /// Ticks once, and again at once while a node asked for a wake-up and the tree is still
    /// RUNNING (BT.CPP's `tickOnce`).
    pub fn tick_once(&mut self) -> Result<NodeStatus, BtError> {
        let mut status = self.tick_exactly_once()?;
        while status == NodeStatus::Running && (self.wake_requested || self.wake.take()) {
            status = self.tick_exactly_once()?;
        }
        Ok(status)
    }

    /// Ticks until the tree is no longer RUNNING, sleeping at most `sleep` between ticks; the
    /// sleep ends early at the next timer deadline or when the wake-up signal is raised.
    pub fn tick_while_running(&mut self, sleep: Duration) -> Result<NodeStatus, BtError> {
        self.tick_while_running_limited(sleep, u64::MAX)
    }

    /// As [`Tree::tick_while_running`], but stops after `max_ticks` root ticks (returns RUNNING then).
    pub fn tick_while_running_limited(&mut self, sleep: Duration, max_ticks: u64) -> Result<NodeStatus, BtError> {
        let start = self.ticks;
        loop {
            let mut status = self.tick_exactly_once()?;
            while status == NodeStatus::Running
                && (self.wake_requested || self.wake.take())
                && self.ticks - start < max_ticks
            {
                status = self.tick_exactly_once()?;
            }
            if status != NodeStatus::Running || self.ticks - start >= max_ticks {
                return Ok(status);
            }
            let now = self.clock.now();
            let nap = match self.next_deadline {
                Some(deadline) => sleep.min(deadline.saturating_sub(now)),
                None => sleep,
            };
            self.clock.sleep(nap, &self.wake);
        }
    }

    /// Halts every running node and resets the tree to IDLE.
    pub fn halt(&mut self) {
        let mut ctx = TickContext {
            clock: &self.clock,
            enums: &self.enums,
            loggers: &mut self.loggers,
            observe_ticks: false,
            wake_requested: false,
            next_deadline: None,
            halt_error: None,
        };
        self.root.reset(&mut ctx);
    }

    /// The status returned by the last tick.
    pub fn status(&self) -> NodeStatus {
        self.last_status
    }

    /// Root ticks so far.
    pub fn tick_count(&self) -> u64 {
        self.ticks
    }

    /// The root blackboard.
    pub fn blackboard(&self) -> &Blackboard {
        &self.blackboard
    }

    /// The tree's clock.
    pub fn clock(&self) -> &Clock {
        &self.clock
    }

    /// Replaces the clock (do it before the first tick).
    pub fn set_clock(&mut self, clock: Clock) {
        self.clock = clock;
    }

    /// A handle other threads use to cut the sleep between ticks short.
    pub fn wake_up_signal(&self) -> WakeUpSignal {
        self.wake.clone()
    }

    /// Adds a logger; it sees every transition from now on.
    pub fn add_logger(&mut self, logger: Box<dyn TreeLogger>) {
        self.loggers.push(logger);
    }

    /// Flushes every logger.
    pub fn flush_loggers(&mut self) {
        for logger in &mut self.loggers {
            logger.flush();
        }
    }

    /// Every node in pre-order with its status.
    pub fn nodes(&self) -> Vec<NodeSnapshot> {
        let mut out = Vec::new();
        self.root.visit(&mut |n| out.push(NodeSnapshot { meta: n.meta.clone(), status: n.status }));
        out
    }

    /// Number of nodes (SubTree nodes and the nodes inside them included).
    pub fn node_count(&self) -> usize {
        let mut count = 0;
        self.root.visit(&mut |_| count += 1);
        count
    }

    /// The status of the first node (pre-order) whose name or path is `name`.
    pub fn status_of(&self, name: &str) -> Option<NodeStatus> {
        let mut found = None;
        self.root.visit(&mut |n| {
            if found.is_none() && (n.meta.name == name || n.meta.path == name) {
                found = Some(n.status);
            }
        });
        found
    }

    /// A Graphviz DOT picture of the tree, nodes coloured by their current status.
    pub fn to_dot(&self) -> String {
        let mut out =
            String::from("digraph BehaviorTree {\n  rankdir=TB;\n  node [fontname=\"Helvetica\", fontsize=10];\n");
        fn walk(node: &Node, out: &mut String) {
            let m = &node.meta;
            let shape = match m.kind {
                NodeKind::Control => "box",
                NodeKind::Decorator => "hexagon",
                NodeKind::Action => "box, style=\"rounded,filled\"",
                NodeKind::Condition => "ellipse",
                NodeKind::SubTree => "box3d",
            };
            let fill = match node.status {
                NodeStatus::Idle => "white",
                NodeStatus::Running => "gold",
                NodeStatus::Success => "palegreen",
                NodeStatus::Failure => "salmon",
                NodeStatus::Skipped => "lightgrey",
            };
            let label = if m.name == m.id { m.id.clone() } else { format!("{}\\n{}", m.id, m.name) };
            let style = if m.kind == NodeKind::Action { "" } else { ", style=filled" };
            let _ = writeln!(
                out,
                "  n{} [label=\"{}\", shape={shape}{style}, fillcolor={fill}];",
                m.uid,
                label.replace('"', "\\\"")
            );
            for child in &node.children {
                let _ = writeln!(out, "  n{} -> n{};", m.uid, child.meta.uid);
                walk(child, out);
            }
        }
        walk(&self.root, &mut out);
        out.push_str("}\n");
        out
    }
}
