//! Tree nodes: the tick protocol (pre/post conditions, status changes, halt) and the contexts
//! user nodes see.

use crate::builtins::{halt_behavior, tick_behavior};
use crate::{
    Blackboard, BtError, Clock, NodeKind, NodeStatus, PortDirection, PortType, PortValue, Script, ScriptEnums,
    TreeLogger, Value,
};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What a tree knows about one node instance, for loggers and exports.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeMeta {
    /// Pre-order index in the tree, unique, 0 for the root.
    pub uid: u32,
    /// Registration ID (`"Sequence"`, `"ComputePathToPose"`).
    pub id: String,
    /// The `name` attribute, or the ID when there is none.
    pub name: String,
    /// Names from the root down to this node, joined by `/`.
    pub path: String,
    /// Kind.
    pub kind: NodeKind,
    /// The XML attributes as written (ports and `_` attributes, not `ID`/`name`).
    pub attributes: Vec<(String, String)>,
    /// Source file (empty for trees built in code).
    pub file: Arc<PathBuf>,
    /// 1-based line in the source file (0 when built in code).
    pub line: usize,
    /// Depth from the root (root = 0).
    pub depth: usize,
}

#[derive(Clone, Debug)]
pub(crate) enum PortSource {
    Literal(String),
    Key(String),
    Unset,
}

#[derive(Clone, Debug)]
pub(crate) struct PortBinding {
    pub name: String,
    pub direction: PortDirection,
    pub port_type: PortType,
    pub source: PortSource,
}

/// `{key}` → `Some("key")`; `{=}` means "same name as the port".
pub(crate) fn blackboard_key(text: &str, port: &str) -> Option<String> {
    let inner = text.trim().strip_prefix('{')?.strip_suffix('}')?;
    if inner == "=" {
        return Some(port.to_string());
    }
    (!inner.is_empty()).then(|| inner.to_string())
}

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

pub(crate) enum Behavior {
    Sequence { current: usize, skipped: usize, memory: bool, asynchronous: bool },
    ReactiveSequence { running: Option<usize> },
    Fallback { current: usize, skipped: usize, asynchronous: bool },
    ReactiveFallback { running: Option<usize> },
    Parallel { completed: Vec<bool>, successes: usize, failures: usize },
    ParallelAll { completed: Vec<bool>, failures: usize },
    IfThenElse { branch: usize },
    WhileDoElse,
    Switch { cases: usize, running: Option<usize> },
    TryCatch { current: usize, catching: bool, skipped: usize },
    Inverter,
    ForceSuccess,
    ForceFailure,
    Repeat { count: i64 },
    Retry { count: i64 },
    KeepRunningUntilFailure,
    Timeout { started: bool, deadline: Duration },
    Delay { started: bool, deadline: Duration },
    RunOnce { result: Option<NodeStatus> },
    Precondition { script: Option<Script>, running: bool },
    EntryUpdated { seen: u64, running: bool, if_not_updated: NodeStatus },
    Loop { item: PortType, queue: Option<crate::SharedQueue>, running: bool },
    SubTree,
    AlwaysSuccess,
    AlwaysFailure,
    Script(Option<Script>),
    ScriptCondition(Option<Script>),
    SetBlackboard,
    UnsetBlackboard,
    WasEntryUpdated { seen: u64 },
    Sleep { deadline: Option<Duration> },
    Sync(Box<dyn SyncAction>),
    Stateful(Box<dyn StatefulAction>),
    Custom(Box<dyn CustomNode>),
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
    pub behavior: Behavior,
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
            None => tick_behavior(self, ctx)?,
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
        halt_behavior(self, ctx);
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

pub(crate) fn port_binding<'p>(
    ports: &'p [PortBinding],
    meta: &NodeMeta,
    name: &str,
) -> Result<&'p PortBinding, BtError> {
    ports.iter().find(|p| p.name == name).ok_or_else(|| BtError::Port {
        node: meta.path.clone(),
        port: name.to_string(),
        message: "not declared in the node's model".into(),
    })
}

pub(crate) fn read_port_value(
    ports: &[PortBinding],
    meta: &NodeMeta,
    blackboard: &Blackboard,
    enums: &ScriptEnums,
    name: &str,
) -> Result<Option<Value>, BtError> {
    let binding = port_binding(ports, meta, name)?;
    Ok(match &binding.source {
        PortSource::Literal(text) => {
            Some(binding.port_type.parse_literal(text, enums).unwrap_or_else(|| Value::Str(text.clone())))
        }
        PortSource::Key(key) => match blackboard.get(key) {
            Some(Value::Empty) | None => None,
            Some(v) => Some(v),
        },
        PortSource::Unset => None,
    })
}

pub(crate) fn read_port<T: PortValue>(
    ports: &[PortBinding],
    meta: &NodeMeta,
    blackboard: &Blackboard,
    enums: &ScriptEnums,
    name: &str,
) -> Result<T, BtError> {
    let error = |message: String| BtError::Port { node: meta.path.clone(), port: name.to_string(), message };
    let binding = port_binding(ports, meta, name)?;
    let value = match &binding.source {
        PortSource::Literal(text) => Value::Str(text.clone()),
        PortSource::Key(key) => match blackboard.get(key) {
            Some(Value::Empty) | None => return Err(error(format!("blackboard entry `{key}` is not set"))),
            Some(v) => v,
        },
        PortSource::Unset => return Err(error("not set in the XML and has no default".into())),
    };
    if let Some(v) = T::from_value(&value) {
        return Ok(v);
    }
    if let Value::Str(text) = &value {
        if let Some(v) = enums.get(text.trim()).and_then(|&e| T::from_value(&Value::Int(e))) {
            return Ok(v);
        }
    }
    Err(error(format!("cannot convert {value:?} to {}", T::port_type().cpp_name())))
}

pub(crate) fn write_port(
    ports: &[PortBinding],
    meta: &NodeMeta,
    blackboard: &Blackboard,
    enums: &ScriptEnums,
    name: &str,
    value: Value,
) -> Result<(), BtError> {
    let binding = port_binding(ports, meta, name)?;
    if binding.direction == PortDirection::Input {
        return Err(BtError::Port {
            node: meta.path.clone(),
            port: name.to_string(),
            message: "is an input port; only output and inout ports can be written".into(),
        });
    }
    match &binding.source {
        PortSource::Key(key) => blackboard.set_with_enums(key, value, enums),
        PortSource::Literal(text) => Err(BtError::Port {
            node: meta.path.clone(),
            port: name.to_string(),
            message: format!("output port holds the literal `{text}`, not a `{{key}}`"),
        }),
        PortSource::Unset => Err(BtError::Port {
            node: meta.path.clone(),
            port: name.to_string(),
            message: "output port is not connected to a blackboard entry".into(),
        }),
    }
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
