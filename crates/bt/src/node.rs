//! Tree nodes: the tick protocol (pre/post conditions, status changes, halt) and the contexts
//! user nodes see.

use crate::port::{PortBinding, PortSource, read_port, read_port_value, write_port};
use crate::{Blackboard, BtError, Clock, NodeMeta, NodeStatus, PortValue, Script, ScriptEnums, TreeLogger, Value};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Pre-conditions in BT.CPP's evaluation order, and post-conditions.
#[derive(Clone, Debug, Default)]
pub(crate) struct Conditions {
    pub failure_if: Option<Script>,
    pub success_if: Option<Script>,
    pub skip_if: Option<Script>,
    pub while_true: Option<Script>,
    pub on_halted: Option<Script>,
    pub on_failure: Option<Script>,
    pub on_success: Option<Script>,
    pub post: Option<Script>,
}

impl Conditions {
    fn has_pre(&self) -> bool {
        self.failure_if.is_some() || self.success_if.is_some() || self.skip_if.is_some() || self.while_true.is_some()
    }
}

/// A synchronous action or condition: one call per tick, never `Running`.
pub trait SyncAction: Send {
    /// Does the work and returns `Success` or `Failure`.
    fn tick(&mut self, ctx: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError>;
}

impl<F> SyncAction for F
where
    F: FnMut(&mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> + Send,
{
    fn tick(&mut self, ctx: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        self(ctx)
    }
}

/// An asynchronous action with BT.CPP's `StatefulActionNode` protocol: `on_start` when ticked
/// from IDLE, `on_running` on later ticks while RUNNING, `on_halted` when interrupted.
pub trait StatefulAction: Send {
    /// First tick. Return `Running` to continue in `on_running`.
    fn on_start(&mut self, ctx: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError>;
    /// Later ticks while running.
    fn on_running(&mut self, ctx: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError>;
    /// The node was halted while running: stop the work.
    fn on_halted(&mut self, ctx: &mut NodeContext<'_, '_>);
}

/// A user control or decorator node (the Nav2 controls are written with this).
pub trait CustomNode: Send {
    /// One tick; use [`ControlContext::tick_child`] to tick children.
    fn tick(&mut self, ctx: &mut ControlContext<'_, '_>) -> Result<NodeStatus, BtError>;
    /// Called when the node is halted, before its children are reset.
    fn halt(&mut self) {}
}

/// What a node does when ticked: a built-in's state (`crate::builtins`) or a user's node. The
/// protocol around it — pre/post conditions, status changes, halting — is [`Node`]'s, so a
/// behaviour only decides the status of this tick and resets its own state on a halt.
pub(crate) trait Behavior: Send {
    /// One tick; `node.status` is still the status before this tick.
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError>;
    /// The node is being halted: reset the behaviour's own state. The children are reset
    /// right after, so only a behaviour that must act on them first (TryCatch) touches them.
    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {}
}

/// Everything of a node but its behaviour, lent to the behaviour for one tick or halt.
pub(crate) struct NodeParts<'n> {
    pub status: &'n mut NodeStatus,
    pub meta: &'n NodeMeta,
    pub ports: &'n [PortBinding],
    pub blackboard: &'n Blackboard,
    pub children: &'n mut [Node],
}

/// The error for a child that broke the tick protocol by returning IDLE.
pub(crate) fn idle_child_error(meta: &NodeMeta, child: usize) -> BtError {
    BtError::Logic { node: meta.path.clone(), message: format!("child {child} returned IDLE") }
}

/// A [`SyncAction`] as a node's behaviour.
pub(crate) struct SyncBehavior(pub Box<dyn SyncAction>);

impl Behavior for SyncBehavior {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let NodeParts { meta, ports, blackboard, .. } = node;
        let mut node_ctx = NodeContext { meta, ports, blackboard, tick: ctx };
        let result = self.0.tick(&mut node_ctx)?;
        if result == NodeStatus::Running {
            return Err(BtError::Logic {
                node: meta.path.clone(),
                message: "a synchronous action or condition must never return RUNNING".into(),
            });
        }
        Ok(result)
    }
}

/// A [`StatefulAction`] as a node's behaviour: BT.CPP's `StatefulActionNode`.
pub(crate) struct StatefulBehavior(pub Box<dyn StatefulAction>);

impl Behavior for StatefulBehavior {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let NodeParts { status, meta, ports, blackboard, .. } = node;
        let mut node_ctx = NodeContext { meta, ports, blackboard, tick: ctx };
        match *status {
            NodeStatus::Idle | NodeStatus::Skipped => self.0.on_start(&mut node_ctx),
            NodeStatus::Running => self.0.on_running(&mut node_ctx),
            other => Ok(other),
        }
    }

    fn halt(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) {
        let NodeParts { status, meta, ports, blackboard, .. } = node;
        if *status == NodeStatus::Running {
            let mut node_ctx = NodeContext { meta, ports, blackboard, tick: ctx };
            self.0.on_halted(&mut node_ctx);
        }
    }
}

/// A [`CustomNode`] as a node's behaviour.
pub(crate) struct CustomBehavior(pub Box<dyn CustomNode>);

impl Behavior for CustomBehavior {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let NodeParts { status, meta, ports, blackboard, children } = node;
        let mut control = ControlContext { status, meta, ports, blackboard, children, tick: ctx };
        self.0.tick(&mut control)
    }

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.0.halt();
    }
}

/// State shared by every node during one tick of the root.
pub(crate) struct TickContext<'a> {
    pub clock: &'a Clock,
    pub enums: &'a ScriptEnums,
    pub loggers: &'a mut [Box<dyn TreeLogger>],
    pub observe_ticks: bool,
    pub wake_requested: bool,
    pub next_deadline: Option<Duration>,
    pub halt_error: Option<BtError>,
}

impl TickContext<'_> {
    pub(crate) fn wake_at(&mut self, deadline: Duration) {
        self.next_deadline = Some(self.next_deadline.map_or(deadline, |d| d.min(deadline)));
    }
}

pub(crate) struct Node {
    pub status: NodeStatus,
    pub meta: Arc<NodeMeta>,
    pub ports: Vec<PortBinding>,
    pub blackboard: Blackboard,
    pub conditions: Option<Box<Conditions>>,
    pub behavior: Box<dyn Behavior>,
    pub children: Vec<Node>,
}

pub(crate) fn set_status(status: &mut NodeStatus, meta: &NodeMeta, new: NodeStatus, ctx: &mut TickContext<'_>) {
    if *status != new {
        let previous = *status;
        *status = new;
        if !ctx.loggers.is_empty() {
            let now = ctx.clock.now();
            for logger in ctx.loggers.iter_mut() {
                logger.on_transition(now, meta, previous, new);
            }
        }
    }
}

enum PreOutcome {
    Status(NodeStatus),
    HaltThenSkip,
}

impl Node {
    /// BT.CPP's `executeTick`: pre-conditions, the tick itself, post-conditions, new status.
    pub(crate) fn execute_tick(&mut self, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let started = ctx.observe_ticks.then(Instant::now);
        let pre = match &self.conditions {
            Some(c) if c.has_pre() => self.check_pre(c, ctx)?,
            _ => None,
        };
        let status = match pre {
            Some(PreOutcome::Status(s)) => s,
            Some(PreOutcome::HaltThenSkip) => {
                self.halt(ctx);
                NodeStatus::Skipped
            }
            None => {
                let (behavior, parts) = self.split();
                behavior.tick(parts, ctx)?
            }
        };
        if status == NodeStatus::Idle {
            return Err(BtError::Logic { node: self.meta.path.clone(), message: "a tick must not return IDLE".into() });
        }
        if let Some(c) = &self.conditions {
            let script = match status {
                NodeStatus::Success => c.on_success.as_ref(),
                NodeStatus::Failure => c.on_failure.as_ref(),
                _ => None,
            };
            for s in script.into_iter().chain(if status.is_completed() { c.post.as_ref() } else { None }) {
                s.run(&self.blackboard, ctx.enums).map_err(|message| self.script_error(message))?;
            }
        }
        set_status(&mut self.status, &self.meta, status, ctx);
        if let Some(started) = started {
            let elapsed = started.elapsed();
            let now = ctx.clock.now();
            for logger in ctx.loggers.iter_mut() {
                logger.on_tick(now, &self.meta, status, elapsed);
            }
        }
        Ok(status)
    }

    /// The behaviour and, apart from it, the rest of the node it works on.
    fn split(&mut self) -> (&mut dyn Behavior, NodeParts<'_>) {
        let Node { status, meta, ports, blackboard, behavior, children, .. } = self;
        (behavior.as_mut(), NodeParts { status, meta, ports, blackboard, children })
    }

    fn script_error(&self, message: String) -> BtError {
        BtError::Script { node: self.meta.path.clone(), message }
    }

    fn check_pre(&self, c: &Conditions, ctx: &mut TickContext<'_>) -> Result<Option<PreOutcome>, BtError> {
        let eval = |s: &Script| s.run_bool(&self.blackboard, ctx.enums).map_err(|m| self.script_error(m));
        if matches!(self.status, NodeStatus::Idle | NodeStatus::Skipped) {
            let checks = [
                (&c.failure_if, true, NodeStatus::Failure),
                (&c.success_if, true, NodeStatus::Success),
                (&c.skip_if, true, NodeStatus::Skipped),
                (&c.while_true, false, NodeStatus::Skipped),
            ];
            for (script, fires_when, outcome) in checks {
                if let Some(s) = script {
                    if eval(s)? == fires_when {
                        return Ok(Some(PreOutcome::Status(outcome)));
                    }
                }
            }
        } else if self.status == NodeStatus::Running {
            if let Some(s) = &c.while_true {
                if !eval(s)? {
                    return Ok(Some(PreOutcome::HaltThenSkip));
                }
            }
        }
        Ok(None)
    }

    /// BT.CPP's `haltNode`: the node's own halt, then its `_onHalted` script.
    pub(crate) fn halt(&mut self, ctx: &mut TickContext<'_>) {
        let (behavior, parts) = self.split();
        behavior.halt(parts, ctx);
        reset_children(&mut self.children, ctx);
        if let Some(script) = self.conditions.as_ref().and_then(|c| c.on_halted.as_ref()) {
            if let Err(message) = script.run(&self.blackboard, ctx.enums) {
                if ctx.halt_error.is_none() {
                    ctx.halt_error = Some(self.script_error(message));
                }
            }
        }
    }

    /// BT.CPP's `haltChild`/`resetChild`: halt if running, then back to IDLE.
    pub(crate) fn reset(&mut self, ctx: &mut TickContext<'_>) {
        if self.status == NodeStatus::Running {
            self.halt(ctx);
        }
        set_status(&mut self.status, &self.meta, NodeStatus::Idle, ctx);
    }

    pub(crate) fn visit<'s>(&'s self, f: &mut dyn FnMut(&'s Node)) {
        f(self);
        for child in &self.children {
            child.visit(f);
        }
    }
}

pub(crate) fn reset_children(children: &mut [Node], ctx: &mut TickContext<'_>) {
    for child in children {
        child.reset(ctx);
    }
}

/// Port and blackboard access for a node while it is ticked.
pub struct NodeContext<'n, 'a> {
    pub(crate) meta: &'n NodeMeta,
    pub(crate) ports: &'n [PortBinding],
    pub(crate) blackboard: &'n Blackboard,
    pub(crate) tick: &'n mut TickContext<'a>,
}

impl NodeContext<'_, '_> {
    /// The node's name.
    pub fn name(&self) -> &str {
        &self.meta.name
    }

    /// The node's registration ID.
    pub fn id(&self) -> &str {
        &self.meta.id
    }

    /// Everything the tree knows about this node.
    pub fn meta(&self) -> &NodeMeta {
        self.meta
    }

    /// The node's blackboard (its SubTree's).
    pub fn blackboard(&self) -> &Blackboard {
        self.blackboard
    }

    /// The tree clock's current time.
    pub fn now(&self) -> Duration {
        self.tick.clock.now()
    }

    /// Asks the tree to tick again no later than `deadline` (tree clock time).
    pub fn wake_up_at(&mut self, deadline: Duration) {
        self.tick.wake_at(deadline);
    }

    /// Asks the tree to tick again without sleeping.
    pub fn emit_wake_up(&mut self) {
        self.tick.wake_requested = true;
    }

    /// The script enums registered with the factory.
    pub fn enums(&self) -> &ScriptEnums {
        self.tick.enums
    }

    /// Reads an input port as `T` (literals and string entries are converted).
    pub fn get_input<T: PortValue>(&self, port: &str) -> Result<T, BtError> {
        read_port(self.ports, self.meta, self.blackboard, self.tick.enums, port)
    }

    /// Reads an input port as a raw value; `None` when unset.
    pub fn get_input_value(&self, port: &str) -> Result<Option<Value>, BtError> {
        read_port_value(self.ports, self.meta, self.blackboard, self.tick.enums, port)
    }

    /// Writes an output port.
    pub fn set_output<T: PortValue>(&self, port: &str, value: T) -> Result<(), BtError> {
        write_port(self.ports, self.meta, self.blackboard, self.tick.enums, port, value.into_value())
    }

    /// Writes a raw value to an output port.
    pub fn set_output_value(&self, port: &str, value: Value) -> Result<(), BtError> {
        write_port(self.ports, self.meta, self.blackboard, self.tick.enums, port, value)
    }

    /// The blackboard key a port is connected to (`None` for literals and unset ports).
    pub fn port_key(&self, port: &str) -> Option<&str> {
        self.ports.iter().find(|p| p.name == port).and_then(|p| match &p.source {
            PortSource::Key(k) => Some(k.as_str()),
            _ => None,
        })
    }
}

/// What a [`CustomNode`] sees: its children, ports and status.
pub struct ControlContext<'n, 'a> {
    pub(crate) status: &'n mut NodeStatus,
    pub(crate) meta: &'n NodeMeta,
    pub(crate) ports: &'n [PortBinding],
    pub(crate) blackboard: &'n Blackboard,
    pub(crate) children: &'n mut [Node],
    pub(crate) tick: &'n mut TickContext<'a>,
}

impl ControlContext<'_, '_> {
    /// The node's own status before this tick.
    pub fn status(&self) -> NodeStatus {
        *self.status
    }

    /// Sets the node's status to RUNNING now (BT.CPP controls do this before ticking children).
    pub fn set_running(&mut self) {
        set_status(self.status, self.meta, NodeStatus::Running, self.tick);
    }

    /// The node's name.
    pub fn name(&self) -> &str {
        &self.meta.name
    }

    /// Number of children.
    pub fn child_count(&self) -> usize {
        self.children.len()
    }

    /// The status of child `i`.
    pub fn child_status(&self, i: usize) -> NodeStatus {
        self.children.get(i).map_or(NodeStatus::Idle, |c| c.status)
    }

    /// Ticks child `i`.
    pub fn tick_child(&mut self, i: usize) -> Result<NodeStatus, BtError> {
        let meta = self.meta;
        let child = self
            .children
            .get_mut(i)
            .ok_or_else(|| BtError::Logic { node: meta.path.clone(), message: format!("no child {i}") })?;
        child.execute_tick(self.tick)
    }

    /// Halts child `i` if running and resets it to IDLE (BT.CPP's `haltChild`).
    pub fn halt_child(&mut self, i: usize) {
        if let Some(child) = self.children.get_mut(i) {
            child.reset(self.tick);
        }
    }

    /// Halts and resets every child.
    pub fn reset_children(&mut self) {
        reset_children(self.children, self.tick);
    }

    /// Reads an input port.
    pub fn get_input<T: PortValue>(&self, port: &str) -> Result<T, BtError> {
        read_port(self.ports, self.meta, self.blackboard, self.tick.enums, port)
    }

    /// Writes an output port.
    pub fn set_output<T: PortValue>(&self, port: &str, value: T) -> Result<(), BtError> {
        write_port(self.ports, self.meta, self.blackboard, self.tick.enums, port, value.into_value())
    }

    /// Writes a raw value to an output port.
    pub fn set_output_value(&self, port: &str, value: Value) -> Result<(), BtError> {
        write_port(self.ports, self.meta, self.blackboard, self.tick.enums, port, value)
    }

    /// The blackboard key a port is connected to (`None` for literals and unset ports).
    pub fn port_key(&self, port: &str) -> Option<&str> {
        self.ports.iter().find(|p| p.name == port).and_then(|p| match &p.source {
            PortSource::Key(k) => Some(k.as_str()),
            _ => None,
        })
    }

    /// The tree clock's current time.
    pub fn now(&self) -> Duration {
        self.tick.clock.now()
    }

    /// Asks the tree to tick again no later than `deadline`.
    pub fn wake_up_at(&mut self, deadline: Duration) {
        self.tick.wake_at(deadline);
    }

    /// Asks the tree to tick again without sleeping.
    pub fn emit_wake_up(&mut self) {
        self.tick.wake_requested = true;
    }

    /// The node's blackboard.
    pub fn blackboard(&self) -> &Blackboard {
        self.blackboard
    }
}
