//! The nodes BehaviorTree.CPP 4.x ships, ticked exactly as its sources do (each arm names the
//! BT.CPP class it follows). Controls set themselves RUNNING before ticking children, and reset
//! (halt if running, then IDLE) their children when they finish.

use crate::node::{
    Behavior, ControlContext, Node, NodeContext, PortSource, TickContext, port_binding, read_port, read_port_value,
    reset_children, set_status, write_port,
};
use crate::{BtError, NodeKind, NodeMeta, NodeModel, NodeStatus, PortModel, PortType, Script, ScriptEnums, Value};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use NodeStatus::{Failure, Idle, Running, Skipped, Success};

const CASE_PORTS: [&str; 6] = ["case_1", "case_2", "case_3", "case_4", "case_5", "case_6"];

fn idle_error(meta: &NodeMeta, child: usize) -> BtError {
    BtError::Logic { node: meta.path.clone(), message: format!("child {child} returned IDLE") }
}

/// BT.CPP's thresholds: a negative value counts from the number of children (`-1` = all).
fn threshold(value: i64, children: usize) -> usize {
    if value < 0 { (children as i64 + value + 1).max(0) as usize } else { value as usize }
}

/// BT.CPP's `CheckStringEquality` for `Switch`: same text, or same number (enums allowed).
fn switch_equal(a: &Value, b: &Value, enums: &ScriptEnums) -> bool {
    let (ta, tb) = (a.to_text(), b.to_text());
    if ta == tb {
        return true;
    }
    let number = |v: &Value, t: &str| -> Option<f64> {
        match v {
            Value::Str(_) => t.trim().parse::<f64>().ok().or_else(|| enums.get(t.trim()).map(|&e| e as f64)),
            other => other.as_f64(),
        }
    };
    matches!((number(a, &ta), number(b, &tb)), (Some(x), Some(y)) if x == y)
}

fn millis(ms: u64) -> Duration {
    Duration::from_millis(ms)
}

/// `now + ms`, saturating: a huge `msec` from the XML means "never", not a panic.
fn deadline_after(now: Duration, ms: u64) -> Duration {
    now.checked_add(millis(ms)).unwrap_or(Duration::MAX)
}

pub(crate) fn tick_behavior(node: &mut Node, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
    let Node { status, meta, ports, blackboard, behavior, children, .. } = node;
    let meta: &NodeMeta = meta;
    let n = children.len();
    macro_rules! input {
        ($t:ty, $name:expr) => {
            read_port::<$t>(ports, meta, blackboard, ctx.enums, $name)
        };
    }
    match behavior {
        // SequenceNode / SequenceWithMemory / AsyncSequence.
        Behavior::Sequence { current, skipped, memory, asynchronous } => {
            if !status.is_active() {
                *skipped = 0;
            }
            set_status(status, meta, Running, ctx);
            while *current < n {
                let child = &mut children[*current];
                let previous = child.status;
                match child.execute_tick(ctx)? {
                    Running => return Ok(Running),
                    Failure => {
                        if *memory {
                            // SequenceWithMemory keeps its index: the failed child is retried.
                            for c in &mut children[*current..] {
                                c.reset(ctx);
                            }
                        } else {
                            reset_children(children, ctx);
                            *current = 0;
                        }
                        return Ok(Failure);
                    }
                    Success => {
                        *current += 1;
                        if *asynchronous && previous == Idle && *current < n {
                            ctx.wake_requested = true;
                            return Ok(Running);
                        }
                    }
                    Skipped => {
                        *current += 1;
                        *skipped += 1;
                    }
                    Idle => return Err(idle_error(meta, *current)),
                }
            }
            let all_skipped = *skipped == n;
            reset_children(children, ctx);
            *current = 0;
            Ok(if all_skipped { Skipped } else { Success })
        }
        // ReactiveSequence: every tick starts from the first child; a RUNNING child halts the others.
        Behavior::ReactiveSequence { running } => {
            if *status == Idle {
                *running = None;
            }
            set_status(status, meta, Running, ctx);
            let mut all_skipped = true;
            for index in 0..n {
                let result = children[index].execute_tick(ctx)?;
                all_skipped &= result == Skipped;
                match result {
                    Running => {
                        for (j, c) in children.iter_mut().enumerate() {
                            if j != index {
                                c.reset(ctx);
                            }
                        }
                        running.get_or_insert(index);
                        return Ok(Running);
                    }
                    Failure => {
                        reset_children(children, ctx);
                        return Ok(Failure);
                    }
                    Success => {}
                    Skipped => children[index].reset(ctx),
                    Idle => return Err(idle_error(meta, index)),
                }
            }
            reset_children(children, ctx);
            Ok(if all_skipped { Skipped } else { Success })
        }
        // FallbackNode / AsyncFallback.
        Behavior::Fallback { current, skipped, asynchronous } => {
            if !status.is_active() {
                *skipped = 0;
            }
            set_status(status, meta, Running, ctx);
            while *current < n {
                let child = &mut children[*current];
                let previous = child.status;
                match child.execute_tick(ctx)? {
                    Running => return Ok(Running),
                    Success => {
                        reset_children(children, ctx);
                        *current = 0;
                        return Ok(Success);
                    }
                    Failure => {
                        *current += 1;
                        if *asynchronous && previous == Idle && *current < n {
                            ctx.wake_requested = true;
                            return Ok(Running);
                        }
                    }
                    Skipped => {
                        *current += 1;
                        *skipped += 1;
                    }
                    Idle => return Err(idle_error(meta, *current)),
                }
            }
            let all_skipped = *skipped == n;
            reset_children(children, ctx);
            *current = 0;
            Ok(if all_skipped { Skipped } else { Failure })
        }
        // ReactiveFallback.
        Behavior::ReactiveFallback { running } => {
            if *status == Idle {
                *running = None;
            }
            set_status(status, meta, Running, ctx);
            let mut all_skipped = true;
            for index in 0..n {
                let result = children[index].execute_tick(ctx)?;
                all_skipped &= result == Skipped;
                match result {
                    Running => {
                        for (j, c) in children.iter_mut().enumerate() {
                            if j != index {
                                c.reset(ctx);
                            }
                        }
                        running.get_or_insert(index);
                        return Ok(Running);
                    }
                    Failure => {}
                    Success => {
                        reset_children(children, ctx);
                        return Ok(Success);
                    }
                    Skipped => children[index].reset(ctx),
                    Idle => return Err(idle_error(meta, index)),
                }
            }
            reset_children(children, ctx);
            Ok(if all_skipped { Skipped } else { Failure })
        }
        // ParallelNode: thresholds are checked after every child, completed children are not re-ticked.
        Behavior::Parallel { completed, successes, failures } => {
            let success_count = input!(i64, "success_count")?;
            let failure_count = input!(i64, "failure_count")?;
            let need_success = threshold(success_count, n);
            let need_failure = threshold(failure_count, n);
            if n < need_success {
                return Err(BtError::Logic {
                    node: meta.path.clone(),
                    message: "number of children is less than success_count: can never succeed".into(),
                });
            }
            if n < need_failure {
                return Err(BtError::Logic {
                    node: meta.path.clone(),
                    message: "number of children is less than failure_count: can never fail".into(),
                });
            }
            set_status(status, meta, Running, ctx);
            completed.resize(n, false);
            let mut skipped = 0;
            for i in 0..n {
                if !completed[i] {
                    match children[i].execute_tick(ctx)? {
                        Skipped => skipped += 1,
                        Success => {
                            completed[i] = true;
                            *successes += 1;
                        }
                        Failure => {
                            completed[i] = true;
                            *failures += 1;
                        }
                        Running => {}
                        Idle => return Err(idle_error(meta, i)),
                    }
                }
                let done = if *successes >= need_success || (success_count < 0 && *successes + skipped >= need_success)
                {
                    Some(Success)
                } else if n - *failures < need_success || *failures == need_failure {
                    Some(Failure)
                } else {
                    None
                };
                if let Some(result) = done {
                    completed.iter_mut().for_each(|c| *c = false);
                    *successes = 0;
                    *failures = 0;
                    reset_children(children, ctx);
                    return Ok(result);
                }
            }
            Ok(if skipped == n { Skipped } else { Running })
        }
        // ParallelAllNode: runs every child to completion, fails if failures >= max_failures.
        Behavior::ParallelAll { completed, failures } => {
            let max_failures = threshold(input!(i64, "max_failures")?, n);
            if n < max_failures {
                return Err(BtError::Logic {
                    node: meta.path.clone(),
                    message: "number of children is less than max_failures".into(),
                });
            }
            set_status(status, meta, Running, ctx);
            completed.resize(n, false);
            let mut skipped = 0;
            for i in 0..n {
                if completed[i] {
                    continue;
                }
                match children[i].execute_tick(ctx)? {
                    Success => completed[i] = true,
                    Failure => {
                        completed[i] = true;
                        *failures += 1;
                    }
                    Running => {}
                    Skipped => skipped += 1,
                    Idle => return Err(idle_error(meta, i)),
                }
            }
            if skipped == n {
                return Ok(Skipped);
            }
            let done = completed.iter().filter(|c| **c).count();
            if skipped + done >= n {
                reset_children(children, ctx);
                completed.iter_mut().for_each(|c| *c = false);
                let result = if *failures >= max_failures { Failure } else { Success };
                *failures = 0;
                return Ok(result);
            }
            Ok(Running)
        }
        // IfThenElseNode.
        Behavior::IfThenElse { branch } => {
            set_status(status, meta, Running, ctx);
            if *branch == 0 {
                match children[0].execute_tick(ctx)? {
                    Running => return Ok(Running),
                    Success => *branch = 1,
                    Failure if n == 3 => *branch = 2,
                    Failure => return Ok(Failure),
                    Skipped => return Ok(Skipped),
                    Idle => return Err(idle_error(meta, 0)),
                }
            }
            let result = children[*branch].execute_tick(ctx)?;
            if result == Running {
                return Ok(Running);
            }
            reset_children(children, ctx);
            *branch = 0;
            Ok(result)
        }
        // WhileDoElseNode: the condition is re-evaluated every tick; switching branch halts the other.
        Behavior::WhileDoElse => {
            set_status(status, meta, Running, ctx);
            let result = match children[0].execute_tick(ctx)? {
                Running => return Ok(Running),
                Success => {
                    if n == 3 {
                        children[2].reset(ctx);
                    }
                    children[1].execute_tick(ctx)?
                }
                Failure if n == 3 => {
                    children[1].reset(ctx);
                    children[2].execute_tick(ctx)?
                }
                Failure => Failure,
                Skipped => return Ok(Skipped),
                Idle => return Err(idle_error(meta, 0)),
            };
            if result == Running {
                return Ok(Running);
            }
            reset_children(children, ctx);
            Ok(result)
        }
        // SwitchNode<N>: the last child is the default.
        Behavior::Switch { cases, running } => {
            let mut matched = *cases;
            if let Some(variable) = read_port_value(ports, meta, blackboard, ctx.enums, "variable")? {
                for (i, port) in CASE_PORTS.iter().enumerate().take(*cases) {
                    if let Some(case) = read_port_value(ports, meta, blackboard, ctx.enums, port)? {
                        if switch_equal(&variable, &case, ctx.enums) {
                            matched = i;
                            break;
                        }
                    }
                }
            }
            if let Some(r) = *running {
                if r != matched {
                    children[r].reset(ctx);
                }
            }
            let result = children[matched].execute_tick(ctx)?;
            match result {
                Skipped => *running = None,
                Running => *running = Some(matched),
                _ => {
                    reset_children(children, ctx);
                    *running = None;
                }
            }
            Ok(result)
        }
        // TryCatch (BT.CPP 4.8+): children 1..N-1 are a Sequence; on failure the last child runs
        // as the catch block and the node returns FAILURE whatever the catch returns.
        Behavior::TryCatch { current, catching, skipped } => {
            let try_count = n - 1;
            if !status.is_active() {
                *skipped = 0;
                *current = 0;
                *catching = false;
            }
            set_status(status, meta, Running, ctx);
            if !*catching {
                while *current < try_count {
                    match children[*current].execute_tick(ctx)? {
                        Running => return Ok(Running),
                        Success => *current += 1,
                        Skipped => {
                            *current += 1;
                            *skipped += 1;
                        }
                        Failure => {
                            for c in &mut children[..try_count] {
                                c.reset(ctx);
                            }
                            *catching = true;
                            break;
                        }
                        Idle => return Err(idle_error(meta, *current)),
                    }
                }
                if !*catching {
                    reset_children(children, ctx);
                    *current = 0;
                    return Ok(if *skipped == try_count { Skipped } else { Success });
                }
            }
            if children[try_count].execute_tick(ctx)? == Running {
                return Ok(Running);
            }
            reset_children(children, ctx);
            *catching = false;
            *current = 0;
            Ok(Failure)
        }
        // InverterNode / ForceSuccessNode / ForceFailureNode.
        Behavior::Inverter | Behavior::ForceSuccess | Behavior::ForceFailure => {
            set_status(status, meta, Running, ctx);
            let result = children[0].execute_tick(ctx)?;
            if !result.is_completed() {
                return Ok(result);
            }
            children[0].reset(ctx);
            Ok(match behavior {
                Behavior::Inverter if result == Success => Failure,
                Behavior::Inverter => Success,
                Behavior::ForceSuccess => Success,
                _ => Failure,
            })
        }
        // RepeatNode: after each success of a child that started this tick, yield (RUNNING plus a
        // wake-up) so that the loop stays interruptible, as BT.CPP 4 does.
        Behavior::Repeat { count } => {
            let cycles = input!(i64, "num_cycles")?;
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
                    Idle => return Err(idle_error(meta, 0)),
                }
            }
            *count = 0;
            Ok(Success)
        }
        // RetryNode (RetryUntilSuccessful).
        Behavior::Retry { count } => {
            let attempts = input!(i64, "num_attempts")?;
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
                    Idle => return Err(idle_error(meta, 0)),
                }
            }
            *count = 0;
            Ok(Failure)
        }
        // KeepRunningUntilFailureNode.
        Behavior::KeepRunningUntilFailure => {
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
        // TimeoutNode: BT.CPP halts the child from a timer thread; here the tree wakes up at the
        // deadline and the halt happens in that tick, which is the same observable sequence.
        Behavior::Timeout { started, deadline } => {
            let msec = input!(u64, "msec")?;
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
        // DelayNode.
        Behavior::Delay { started, deadline } => {
            let msec = input!(u64, "delay_msec")?;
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
        // RunOnceNode.
        Behavior::RunOnce { result } => {
            let then_skip = input!(bool, "then_skip")?;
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
        // PreconditionNode: `if` is checked until the child starts; then the child runs to the end.
        Behavior::Precondition { script, running } => {
            let otherwise = input!(NodeStatus, "else")?;
            if !*running {
                let parsed;
                let code = match script {
                    Some(s) => &*s,
                    None => {
                        let text = input!(String, "if")?;
                        parsed = Script::parse(&text)
                            .map_err(|m| BtError::Script { node: meta.path.clone(), message: m })?;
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
        // EntryUpdatedDecorator (SkipUnlessUpdated / WaitValueUpdate).
        Behavior::EntryUpdated { seen, running, if_not_updated } => {
            if !*running {
                let key = entry_key(ports, meta)?;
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
        // LoopNode<T>: pops one element per iteration into `value`; `if_empty` when exhausted.
        Behavior::Loop { item, queue, running } => {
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
                return input!(NodeStatus, "if_empty");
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
        // SubTreeNode.
        Behavior::SubTree => {
            if *status == Idle {
                set_status(status, meta, Running, ctx);
            }
            let result = children[0].execute_tick(ctx)?;
            if result.is_completed() {
                children[0].reset(ctx);
            }
            Ok(result)
        }
        Behavior::AlwaysSuccess => Ok(Success),
        Behavior::AlwaysFailure => Ok(Failure),
        Behavior::Script(script) | Behavior::ScriptCondition(script) => {
            let parsed;
            let code = match script {
                Some(s) => &*s,
                None => {
                    let text = input!(String, "code")?;
                    parsed =
                        Script::parse(&text).map_err(|m| BtError::Script { node: meta.path.clone(), message: m })?;
                    &parsed
                }
            };
            let value =
                code.run(blackboard, ctx.enums).map_err(|m| BtError::Script { node: meta.path.clone(), message: m })?;
            if matches!(behavior, Behavior::Script(_)) {
                return Ok(Success);
            }
            let ok = value.truthy().map_err(|m| BtError::Script { node: meta.path.clone(), message: m })?;
            Ok(if ok { Success } else { Failure })
        }
        // SetBlackboardNode: `value` may be a literal or `{other_key}` (copied with its type).
        Behavior::SetBlackboard => {
            let target = match &port_binding(ports, meta, "output_key")?.source {
                PortSource::Key(k) | PortSource::Literal(k) => k.clone(),
                PortSource::Unset => {
                    return Err(BtError::Port {
                        node: meta.path.clone(),
                        port: "output_key".into(),
                        message: "missing".into(),
                    });
                }
            };
            let value = match &port_binding(ports, meta, "value")?.source {
                PortSource::Literal(text) => Value::Str(text.clone()),
                PortSource::Key(k) => match blackboard.get(k) {
                    Some(Value::Empty) | None => return Ok(Failure),
                    Some(v) => v,
                },
                PortSource::Unset => return Ok(Failure),
            };
            blackboard.set_with_enums(&target, value, ctx.enums)?;
            Ok(Success)
        }
        Behavior::UnsetBlackboard => {
            let key = match &port_binding(ports, meta, "key")?.source {
                PortSource::Key(k) | PortSource::Literal(k) => k.clone(),
                PortSource::Unset => {
                    return Err(BtError::Port {
                        node: meta.path.clone(),
                        port: "key".into(),
                        message: "missing".into(),
                    });
                }
            };
            blackboard.unset(&key);
            Ok(Success)
        }
        Behavior::WasEntryUpdated { seen } => {
            let key = entry_key(ports, meta)?;
            match blackboard.entry(&key) {
                Some(entry) => {
                    let previous = std::mem::replace(seen, entry.sequence_id);
                    Ok(if previous != entry.sequence_id { Success } else { Failure })
                }
                None => Ok(Failure),
            }
        }
        // SleepNode (a StatefulActionNode).
        Behavior::Sleep { deadline } => {
            let now = ctx.clock.now();
            match *status {
                Running => match *deadline {
                    Some(d) if now < d => {
                        ctx.wake_at(d);
                        Ok(Running)
                    }
                    _ => {
                        *deadline = None;
                        Ok(Success)
                    }
                },
                Idle | Skipped => {
                    let msec = input!(u64, "msec")?;
                    if msec == 0 {
                        return Ok(Success);
                    }
                    let d = deadline_after(now, msec);
                    *deadline = Some(d);
                    ctx.wake_at(d);
                    Ok(Running)
                }
                other => Ok(other),
            }
        }
        Behavior::Sync(action) => {
            let mut node_ctx = NodeContext { meta, ports, blackboard, tick: ctx };
            let result = action.tick(&mut node_ctx)?;
            if result == Running {
                return Err(BtError::Logic {
                    node: meta.path.clone(),
                    message: "a synchronous action or condition must never return RUNNING".into(),
                });
            }
            Ok(result)
        }
        // StatefulActionNode.
        Behavior::Stateful(action) => {
            let mut node_ctx = NodeContext { meta, ports, blackboard, tick: ctx };
            match *status {
                Idle | Skipped => action.on_start(&mut node_ctx),
                Running => action.on_running(&mut node_ctx),
                other => Ok(other),
            }
        }
        Behavior::Custom(custom) => {
            let mut control = ControlContext { status, meta, ports, blackboard, children, tick: ctx };
            custom.tick(&mut control)
        }
    }
}

fn entry_key(ports: &[crate::node::PortBinding], meta: &NodeMeta) -> Result<String, BtError> {
    match &port_binding(ports, meta, "entry")?.source {
        PortSource::Key(k) | PortSource::Literal(k) => Ok(k.clone()),
        PortSource::Unset => {
            Err(BtError::Port { node: meta.path.clone(), port: "entry".into(), message: "missing".into() })
        }
    }
}

pub(crate) fn halt_behavior(node: &mut Node, ctx: &mut TickContext<'_>) {
    let Node { status, meta, ports, blackboard, behavior, children, .. } = node;
    match behavior {
        Behavior::Sequence { current, skipped, memory, .. } => {
            // SequenceWithMemory::halt deliberately keeps its index (BT.CPP comments it out).
            if !*memory {
                *current = 0;
            }
            *skipped = 0;
        }
        Behavior::Fallback { current, skipped, .. } => {
            *current = 0;
            *skipped = 0;
        }
        Behavior::ReactiveSequence { running } | Behavior::ReactiveFallback { running } => *running = None,
        Behavior::Parallel { completed, successes, failures } => {
            completed.iter_mut().for_each(|c| *c = false);
            *successes = 0;
            *failures = 0;
        }
        Behavior::ParallelAll { completed, failures } => {
            completed.iter_mut().for_each(|c| *c = false);
            *failures = 0;
        }
        Behavior::IfThenElse { branch } => *branch = 0,
        Behavior::Switch { running, .. } => *running = None,
        Behavior::TryCatch { current, catching, skipped } => {
            let catch_on_halt = read_port::<bool>(ports, meta, blackboard, ctx.enums, "catch_on_halt").unwrap_or(false);
            let n = children.len();
            if catch_on_halt && *status == Running && !*catching && n >= 2 {
                for c in &mut children[..n - 1] {
                    c.reset(ctx);
                }
                // The catch block gets one tick to clean up; if it wants more it is halted too.
                if let Err(e) = children[n - 1].execute_tick(ctx) {
                    ctx.halt_error.get_or_insert(e);
                }
            }
            *current = 0;
            *catching = false;
            *skipped = 0;
        }
        Behavior::Repeat { count } | Behavior::Retry { count } => *count = 0,
        Behavior::Timeout { started, .. } | Behavior::Delay { started, .. } => *started = false,
        Behavior::Precondition { running, .. }
        | Behavior::EntryUpdated { running, .. }
        | Behavior::Loop { running, .. } => *running = false,
        Behavior::Sleep { deadline } => *deadline = None,
        Behavior::Stateful(action) if *status == Running => {
            let mut node_ctx = NodeContext { meta, ports, blackboard, tick: ctx };
            action.on_halted(&mut node_ctx);
        }
        Behavior::Custom(custom) => custom.halt(),
        _ => {}
    }
    reset_children(children, ctx);
}

/// How many children a node kind accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum ChildRule {
    None,
    Exactly(usize),
    Between(usize, usize),
    AtLeast(usize),
}

impl ChildRule {
    pub(crate) fn for_kind(kind: NodeKind) -> ChildRule {
        match kind {
            NodeKind::Action | NodeKind::Condition | NodeKind::SubTree => ChildRule::None,
            NodeKind::Decorator => ChildRule::Exactly(1),
            NodeKind::Control => ChildRule::AtLeast(1),
        }
    }

    pub(crate) fn accepts(self, n: usize) -> bool {
        match self {
            ChildRule::None => n == 0,
            ChildRule::Exactly(k) => n == k,
            ChildRule::Between(a, b) => (a..=b).contains(&n),
            ChildRule::AtLeast(k) => n >= k,
        }
    }

    pub(crate) fn describe(self) -> String {
        match self {
            ChildRule::None => "no children".into(),
            ChildRule::Exactly(1) => "exactly 1 child".into(),
            ChildRule::Exactly(k) => format!("exactly {k} children"),
            ChildRule::Between(a, b) => format!("{a} or {b} children"),
            ChildRule::AtLeast(1) => "at least 1 child".into(),
            ChildRule::AtLeast(k) => format!("at least {k} children"),
        }
    }
}

pub(crate) fn builtin_child_rule(id: &str) -> Option<ChildRule> {
    Some(match id {
        "IfThenElse" | "WhileDoElse" => ChildRule::Between(2, 3),
        "TryCatch" => ChildRule::AtLeast(2),
        "Switch2" => ChildRule::Exactly(3),
        "Switch3" => ChildRule::Exactly(4),
        "Switch4" => ChildRule::Exactly(5),
        "Switch5" => ChildRule::Exactly(6),
        "Switch6" => ChildRule::Exactly(7),
        _ => return None,
    })
}

fn model(id: &str, kind: NodeKind, ports: Vec<PortModel>, description: &str) -> NodeModel {
    let mut m = NodeModel::new(id, kind).with_ports(ports);
    m.description = description.to_string();
    m.builtin = true;
    m
}

/// The models of every BT.CPP 4.x built-in node, with ports and defaults.
pub(crate) fn builtin_models() -> Vec<NodeModel> {
    use NodeKind::{Action, Condition, Control, Decorator};
    let int = |name: &str| PortModel::input::<i64>(name);
    let text = |name: &str| PortModel::input::<String>(name);
    let status_port = |name: &str, default: &str| PortModel::input::<NodeStatus>(name).with_default(default);
    let mut models = vec![
        model("Sequence", Control, vec![], "Ticks children in order; fails on the first failure"),
        model("SequenceWithMemory", Control, vec![], "Sequence that does not restart failed-before children"),
        model("ReactiveSequence", Control, vec![], "Sequence that re-checks earlier children every tick"),
        model("AsyncSequence", Control, vec![], "Sequence that yields after every child success"),
        model("Fallback", Control, vec![], "Ticks children in order until one succeeds"),
        model("ReactiveFallback", Control, vec![], "Fallback that re-checks earlier children every tick"),
        model("AsyncFallback", Control, vec![], "Fallback that yields after every child failure"),
        model(
            "Parallel",
            Control,
            vec![
                int("success_count")
                    .with_default("-1")
                    .with_description("children that must succeed (negative: count from the end)"),
                int("failure_count")
                    .with_default("1")
                    .with_description("children that must fail (negative: count from the end)"),
            ],
            "Ticks all children every tick",
        ),
        model(
            "ParallelAll",
            Control,
            vec![int("max_failures").with_default("1").with_description("FAILURE if at least this many children fail")],
            "Runs every child to completion",
        ),
        model("IfThenElse", Control, vec![], "if child 1 then child 2 else child 3"),
        model("WhileDoElse", Control, vec![], "Reactive if-then-else"),
        model(
            "TryCatch",
            Control,
            vec![PortModel::input::<bool>("catch_on_halt").with_default("false")],
            "Children 1..N-1 as a Sequence; on failure the last child cleans up",
        ),
        model("Inverter", Decorator, vec![], "Swaps SUCCESS and FAILURE"),
        model("ForceSuccess", Decorator, vec![], "SUCCESS whenever the child completes"),
        model("ForceFailure", Decorator, vec![], "FAILURE whenever the child completes"),
        model(
            "Repeat",
            Decorator,
            vec![int("num_cycles").with_description("-1 repeats forever")],
            "Repeats a successful child",
        ),
        model(
            "RetryUntilSuccessful",
            Decorator,
            vec![int("num_attempts").with_description("-1 retries forever")],
            "Retries a failed child",
        ),
        model("KeepRunningUntilFailure", Decorator, vec![], "RUNNING until the child fails"),
        model("Timeout", Decorator, vec![PortModel::input::<u64>("msec")], "Halts the child after msec milliseconds"),
        model("Delay", Decorator, vec![PortModel::input::<u64>("delay_msec")], "Ticks the child after a delay"),
        model(
            "RunOnce",
            Decorator,
            vec![PortModel::input::<bool>("then_skip").with_default("true")],
            "Executes the child once",
        ),
        model(
            "Precondition",
            Decorator,
            vec![text("if"), status_port("else", "FAILURE")],
            "Ticks the child if the script is true",
        ),
        model(
            "SkipUnlessUpdated",
            Decorator,
            vec![PortModel::input::<Value>("entry")],
            "SKIPPED unless the entry was written",
        ),
        model(
            "WaitValueUpdate",
            Decorator,
            vec![PortModel::input::<Value>("entry")],
            "RUNNING until the entry is written",
        ),
        model(
            "SubTree",
            NodeKind::SubTree,
            vec![PortModel::input::<bool>("_autoremap").with_default("false")],
            "Another BehaviorTree",
        ),
        model("AlwaysSuccess", Action, vec![], "SUCCESS"),
        model("AlwaysFailure", Action, vec![], "FAILURE"),
        model("Script", Action, vec![text("code")], "Runs a script; SUCCESS"),
        model("ScriptCondition", Condition, vec![text("code")], "SUCCESS if the script is true"),
        model(
            "SetBlackboard",
            Action,
            vec![PortModel::input::<Value>("value"), PortModel::inout::<String>("output_key")],
            "Writes value into output_key",
        ),
        model("UnsetBlackboard", Action, vec![text("key")], "Removes an entry"),
        model(
            "WasEntryUpdated",
            Condition,
            vec![PortModel::input::<Value>("entry")],
            "SUCCESS if the entry was written since the last check",
        ),
        model("Sleep", Action, vec![PortModel::input::<u64>("msec")], "RUNNING for msec milliseconds"),
    ];
    for cases in 2..=6 {
        let mut ports = vec![text("variable")];
        ports.extend(CASE_PORTS.iter().take(cases).map(|c| text(c)));
        models.push(model(&format!("Switch{cases}"), Control, ports, "Ticks the child whose case equals variable"));
    }
    for (id, item) in [
        ("LoopInt", PortType::Int),
        ("LoopBool", PortType::Bool),
        ("LoopDouble", PortType::Double),
        ("LoopString", PortType::Str),
    ] {
        models.push(model(
            id,
            Decorator,
            vec![
                PortModel::new("queue", crate::PortDirection::InOut, PortType::Queue),
                status_port("if_empty", "SUCCESS"),
                PortModel::new("value", crate::PortDirection::Output, item),
            ],
            "Pops one element per iteration into value",
        ));
    }
    models
}

/// The behaviour of a built-in, given its parsed literal scripts.
pub(crate) fn builtin_behavior(id: &str, code: Option<Script>) -> Option<Behavior> {
    Some(match id {
        "Sequence" => Behavior::Sequence { current: 0, skipped: 0, memory: false, asynchronous: false },
        "SequenceWithMemory" => Behavior::Sequence { current: 0, skipped: 0, memory: true, asynchronous: false },
        "AsyncSequence" => Behavior::Sequence { current: 0, skipped: 0, memory: false, asynchronous: true },
        "ReactiveSequence" => Behavior::ReactiveSequence { running: None },
        "Fallback" => Behavior::Fallback { current: 0, skipped: 0, asynchronous: false },
        "AsyncFallback" => Behavior::Fallback { current: 0, skipped: 0, asynchronous: true },
        "ReactiveFallback" => Behavior::ReactiveFallback { running: None },
        "Parallel" => Behavior::Parallel { completed: Vec::new(), successes: 0, failures: 0 },
        "ParallelAll" => Behavior::ParallelAll { completed: Vec::new(), failures: 0 },
        "IfThenElse" => Behavior::IfThenElse { branch: 0 },
        "WhileDoElse" => Behavior::WhileDoElse,
        "TryCatch" => Behavior::TryCatch { current: 0, catching: false, skipped: 0 },
        "Switch2" => Behavior::Switch { cases: 2, running: None },
        "Switch3" => Behavior::Switch { cases: 3, running: None },
        "Switch4" => Behavior::Switch { cases: 4, running: None },
        "Switch5" => Behavior::Switch { cases: 5, running: None },
        "Switch6" => Behavior::Switch { cases: 6, running: None },
        "Inverter" => Behavior::Inverter,
        "ForceSuccess" => Behavior::ForceSuccess,
        "ForceFailure" => Behavior::ForceFailure,
        "Repeat" => Behavior::Repeat { count: 0 },
        "RetryUntilSuccessful" => Behavior::Retry { count: 0 },
        "KeepRunningUntilFailure" => Behavior::KeepRunningUntilFailure,
        "Timeout" => Behavior::Timeout { started: false, deadline: Duration::ZERO },
        "Delay" => Behavior::Delay { started: false, deadline: Duration::ZERO },
        "RunOnce" => Behavior::RunOnce { result: None },
        "Precondition" => Behavior::Precondition { script: code, running: false },
        "SkipUnlessUpdated" => Behavior::EntryUpdated { seen: 0, running: false, if_not_updated: Skipped },
        "WaitValueUpdate" => Behavior::EntryUpdated { seen: 0, running: false, if_not_updated: Running },
        "LoopInt" => Behavior::Loop { item: PortType::Int, queue: None, running: false },
        "LoopBool" => Behavior::Loop { item: PortType::Bool, queue: None, running: false },
        "LoopDouble" => Behavior::Loop { item: PortType::Double, queue: None, running: false },
        "LoopString" => Behavior::Loop { item: PortType::Str, queue: None, running: false },
        "SubTree" => Behavior::SubTree,
        "AlwaysSuccess" => Behavior::AlwaysSuccess,
        "AlwaysFailure" => Behavior::AlwaysFailure,
        "Script" => Behavior::Script(code),
        "ScriptCondition" => Behavior::ScriptCondition(code),
        "SetBlackboard" => Behavior::SetBlackboard,
        "UnsetBlackboard" => Behavior::UnsetBlackboard,
        "WasEntryUpdated" => Behavior::WasEntryUpdated { seen: 0 },
        "Sleep" => Behavior::Sleep { deadline: None },
        _ => return None,
    })
}

/// The port holding a built-in's script, parsed at load time.
pub(crate) fn builtin_script_port(id: &str) -> Option<&'static str> {
    match id {
        "Script" | "ScriptCondition" => Some("code"),
        "Precondition" => Some("if"),
        _ => None,
    }
}
