//! BT.CPP 4.x's decorators — Inverter, ForceSuccess, ForceFailure, Repeat,
//! RetryUntilSuccessful, KeepRunningUntilFailure, Timeout, Delay, RunOnce, Precondition,
//! SkipUnlessUpdated, WaitValueUpdate, LoopInt/Bool/Double/String — and SubTree, which ticks
//! its one child (the other tree's root) the same way. Each type names the BT.CPP class it
//! follows.

use crate::clock::deadline_after;
use crate::node::{Behavior, NodeParts, TickContext, idle_child_error, set_status};
use crate::port::{PortSource, named_key, port_binding, read_port, write_port};
use crate::{BtError, NodeStatus, PortType, Script, SharedQueue, Value};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use NodeStatus::{Failure, Idle, Running, Skipped, Success};

/// `InverterNode` / `ForceSuccessNode` / `ForceFailureNode`: the child's completed status
/// mapped to another one; RUNNING and SKIPPED pass through.
pub(crate) struct ForceStatus {
    on_success: NodeStatus,
    on_failure: NodeStatus,
}

impl ForceStatus {
    pub(crate) fn inverter() -> ForceStatus {
        ForceStatus { on_success: Failure, on_failure: Success }
    }

    pub(crate) fn always(status: NodeStatus) -> ForceStatus {
        ForceStatus { on_success: status, on_failure: status }
    }
}

impl Behavior for ForceStatus {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let NodeParts { status, meta, children, .. } = node;
        set_status(status, meta, Running, ctx);
        let result = children[0].execute_tick(ctx)?;
        if !result.is_completed() {
            return Ok(result);
        }
        children[0].reset(ctx);
        Ok(if result == Success { self.on_success } else { self.on_failure })
    }
}

/// `RepeatNode`: after each success of a child that started this tick, yield (RUNNING plus a
/// wake-up) so that the loop stays interruptible, as BT.CPP 4 does.
pub(crate) struct Repeat {
    count: i64,
}

impl Repeat {
    pub(crate) fn new() -> Repeat {
        Repeat { count: 0 }
    }
}

impl Behavior for Repeat {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let Repeat { count } = self;
        let NodeParts { status, meta, ports, blackboard, children } = node;
        let cycles = read_port::<i64>(ports, meta, blackboard, ctx.enums, "num_cycles")?;
        let mut again = *count < cycles || cycles == -1;
        set_status(status, meta, Running, ctx);
        while again {
            let previous = children[0].status;
            match children[0].execute_tick(ctx)? {
                Success => {
                    *count += 1;
                    again = *count < cycles || cycles == -1;
                    children[0].reset(ctx);
                    if previous == Idle && again {
                        ctx.wake_requested = true;
                        return Ok(Running);
                    }
                }
                Failure => {
                    *count = 0;
                    children[0].reset(ctx);
                    return Ok(Failure);
                }
                Running => return Ok(Running),
                Skipped => {
                    children[0].reset(ctx);
                    return Ok(Skipped);
                }
                Idle => return Err(idle_child_error(meta, 0)),
            }
        }
        *count = 0;
        Ok(Success)
    }

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.count = 0;
    }
}

/// `RetryNode` (RetryUntilSuccessful), yielding between attempts as Repeat does.
pub(crate) struct Retry {
    count: i64,
}

impl Retry {
    pub(crate) fn new() -> Retry {
        Retry { count: 0 }
    }
}

impl Behavior for Retry {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let Retry { count } = self;
        let NodeParts { status, meta, ports, blackboard, children } = node;
        let attempts = read_port::<i64>(ports, meta, blackboard, ctx.enums, "num_attempts")?;
        let mut again = *count < attempts || attempts == -1;
        set_status(status, meta, Running, ctx);
        while again {
            let previous = children[0].status;
            match children[0].execute_tick(ctx)? {
                Success => {
                    *count = 0;
                    children[0].reset(ctx);
                    return Ok(Success);
                }
                Failure => {
                    *count += 1;
                    again = *count < attempts || attempts == -1;
                    children[0].reset(ctx);
                    if previous == Idle && again {
                        ctx.wake_requested = true;
                        return Ok(Running);
                    }
                }
                Running => return Ok(Running),
                Skipped => {
                    children[0].reset(ctx);
                    return Ok(Skipped);
                }
                Idle => return Err(idle_child_error(meta, 0)),
            }
        }
        *count = 0;
        Ok(Failure)
    }

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.count = 0;
    }
}

/// `KeepRunningUntilFailureNode`.
pub(crate) struct KeepRunningUntilFailure;

impl Behavior for KeepRunningUntilFailure {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let NodeParts { status, meta, children, .. } = node;
        set_status(status, meta, Running, ctx);
        match children[0].execute_tick(ctx)? {
            Failure => {
                children[0].reset(ctx);
                Ok(Failure)
            }
            Success => {
                children[0].reset(ctx);
                Ok(Running)
            }
            _ => Ok(Running),
        }
    }
}

/// `TimeoutNode`: BT.CPP halts the child from a timer thread; here the tree wakes up at the
/// deadline and the halt happens in that tick, which is the same observable sequence.
pub(crate) struct Timeout {
    started: bool,
    deadline: Duration,
}

impl Timeout {
    pub(crate) fn new() -> Timeout {
        Timeout { started: false, deadline: Duration::ZERO }
    }
}

impl Behavior for Timeout {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let Timeout { started, deadline } = self;
        let NodeParts { status, meta, ports, blackboard, children } = node;
        let msec = read_port::<u64>(ports, meta, blackboard, ctx.enums, "msec")?;
        let now = ctx.clock.now();
        if !*started {
            *started = true;
            set_status(status, meta, Running, ctx);
            *deadline = deadline_after(now, msec);
        }
        if msec > 0 && now >= *deadline && children[0].status == Running {
            children[0].reset(ctx);
            *started = false;
            return Ok(Failure);
        }
        let result = children[0].execute_tick(ctx)?;
        if result.is_completed() {
            *started = false;
            children[0].reset(ctx);
        } else if msec > 0 {
            ctx.wake_at(*deadline);
        }
        Ok(result)
    }

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.started = false;
    }
}

/// `DelayNode`.
pub(crate) struct Delay {
    started: bool,
    deadline: Duration,
}

impl Delay {
    pub(crate) fn new() -> Delay {
        Delay { started: false, deadline: Duration::ZERO }
    }
}

impl Behavior for Delay {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let Delay { started, deadline } = self;
        let NodeParts { status, meta, ports, blackboard, children } = node;
        let msec = read_port::<u64>(ports, meta, blackboard, ctx.enums, "delay_msec")?;
        let now = ctx.clock.now();
        if !*started {
            *started = true;
            set_status(status, meta, Running, ctx);
            *deadline = deadline_after(now, msec);
        }
        if now < *deadline {
            ctx.wake_at(*deadline);
            return Ok(Running);
        }
        let result = children[0].execute_tick(ctx)?;
        if result.is_completed() {
            *started = false;
            children[0].reset(ctx);
        }
        Ok(result)
    }

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.started = false;
    }
}

/// `RunOnceNode`.
pub(crate) struct RunOnce {
    result: Option<NodeStatus>,
}

impl RunOnce {
    pub(crate) fn new() -> RunOnce {
        RunOnce { result: None }
    }
}

impl Behavior for RunOnce {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let RunOnce { result } = self;
        let NodeParts { status, meta, ports, blackboard, children } = node;
        let then_skip = read_port::<bool>(ports, meta, blackboard, ctx.enums, "then_skip")?;
        if let Some(r) = *result {
            return Ok(if then_skip { Skipped } else { r });
        }
        set_status(status, meta, Running, ctx);
        let r = children[0].execute_tick(ctx)?;
        if r.is_completed() {
            *result = Some(r);
            children[0].reset(ctx);
        }
        Ok(r)
    }
}

/// `PreconditionNode`: `if` is checked until the child starts; then the child runs to the end.
/// `script` is the `if` literal parsed at load time, `None` when it comes from the blackboard.
pub(crate) struct Precondition {
    script: Option<Script>,
    running: bool,
}

impl Precondition {
    pub(crate) fn new(script: Option<Script>) -> Precondition {
        Precondition { script, running: false }
    }
}

impl Behavior for Precondition {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let Precondition { script, running } = self;
        let NodeParts { meta, ports, blackboard, children, .. } = node;
        let otherwise = read_port::<NodeStatus>(ports, meta, blackboard, ctx.enums, "else")?;
        if !*running {
            let parsed;
            let code = match script {
                Some(s) => &*s,
                None => {
                    let text = read_port::<String>(ports, meta, blackboard, ctx.enums, "if")?;
                    parsed =
                        Script::parse(&text).map_err(|m| BtError::Script { node: meta.path.clone(), message: m })?;
                    &parsed
                }
            };
            *running = code
                .run_bool(blackboard, ctx.enums)
                .map_err(|m| BtError::Script { node: meta.path.clone(), message: m })?;
            if !*running {
                return Ok(otherwise);
            }
        }
        let result = children[0].execute_tick(ctx)?;
        if result.is_completed() {
            children[0].reset(ctx);
            *running = false;
        }
        Ok(result)
    }

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.running = false;
    }
}

/// `EntryUpdatedDecorator`: SkipUnlessUpdated (`if_not_updated` SKIPPED) and WaitValueUpdate
/// (RUNNING).
pub(crate) struct EntryUpdated {
    seen: u64,
    running: bool,
    if_not_updated: NodeStatus,
}

impl EntryUpdated {
    pub(crate) fn new(if_not_updated: NodeStatus) -> EntryUpdated {
        EntryUpdated { seen: 0, running: false, if_not_updated }
    }
}

impl Behavior for EntryUpdated {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let EntryUpdated { seen, running, if_not_updated } = self;
        let NodeParts { meta, ports, blackboard, children, .. } = node;
        if !*running {
            let key = named_key(ports, meta, "entry")?;
            match blackboard.entry(&key) {
                Some(entry) if entry.sequence_id != *seen => *seen = entry.sequence_id,
                _ => return Ok(*if_not_updated),
            }
        }
        let result = children[0].execute_tick(ctx)?;
        *running = result == Running;
        if result.is_completed() {
            children[0].reset(ctx);
        }
        Ok(result)
    }

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.running = false;
    }
}

/// `LoopNode<T>`: pops one element per iteration into `value`; `if_empty` when exhausted.
pub(crate) struct Loop {
    item: PortType,
    queue: Option<SharedQueue>,
    running: bool,
}

impl Loop {
    pub(crate) fn new(item: PortType) -> Loop {
        Loop { item, queue: None, running: false }
    }
}

impl Behavior for Loop {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let Loop { item, queue, running } = self;
        let NodeParts { status, meta, ports, blackboard, children } = node;
        let binding = port_binding(ports, meta, "queue")?;
        if *status == Idle {
            *running = false;
            *queue = None;
            let text = match &binding.source {
                PortSource::Literal(t) => Some(t.clone()),
                PortSource::Key(k) => match blackboard.get(k) {
                    Some(Value::Str(s)) => Some(s),
                    _ => None,
                },
                PortSource::Unset => None,
            };
            if let Some(text) = text {
                let mut items = std::collections::VecDeque::new();
                for part in text.split(';').map(str::trim).filter(|p| !p.is_empty()) {
                    let v = item.parse_literal(part, ctx.enums).ok_or_else(|| BtError::Port {
                        node: meta.path.clone(),
                        port: "queue".into(),
                        message: format!("`{part}` is not a {}", item.cpp_name()),
                    })?;
                    items.push_back(v);
                }
                *queue = Some(Arc::new(Mutex::new(items)));
            }
        }
        let mut popped = false;
        if !*running {
            if let PortSource::Key(k) = &binding.source {
                if let Some(Value::Queue(q)) = blackboard.get(k) {
                    *queue = Some(q);
                }
            }
            let next = queue.as_ref().and_then(|q| q.lock().unwrap_or_else(|p| p.into_inner()).pop_front());
            if let Some(v) = next {
                popped = true;
                let v = item.coerce(v, ctx.enums).map_err(|m| BtError::Port {
                    node: meta.path.clone(),
                    port: "queue".into(),
                    message: m,
                })?;
                write_port(ports, meta, blackboard, ctx.enums, "value", v)?;
            }
        }
        if !popped && !*running {
            return read_port::<NodeStatus>(ports, meta, blackboard, ctx.enums, "if_empty");
        }
        if *status == Idle {
            set_status(status, meta, Running, ctx);
        }
        let result = children[0].execute_tick(ctx)?;
        *running = result == Running;
        if result.is_completed() {
            children[0].reset(ctx);
        }
        Ok(if result == Failure { Failure } else { Running })
    }

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.running = false;
    }
}

/// `SubTreeNode`: its one child is the root of the other tree.
pub(crate) struct SubTree;

impl Behavior for SubTree {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let NodeParts { status, meta, children, .. } = node;
        if *status == Idle {
            set_status(status, meta, Running, ctx);
        }
        let result = children[0].execute_tick(ctx)?;
        if result.is_completed() {
            children[0].reset(ctx);
        }
        Ok(result)
    }
}
