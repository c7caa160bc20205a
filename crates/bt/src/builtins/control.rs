//! BT.CPP 4.x's control nodes: Sequence and Fallback (plain, with memory, reactive, async),
//! Parallel, ParallelAll, IfThenElse, WhileDoElse, Switch2–Switch6 and TryCatch. Each type names
//! the BT.CPP class it follows. A control sets itself RUNNING before ticking children and
//! resets them (halt if running, then IDLE) when it finishes.

use crate::node::{Behavior, NodeParts, TickContext, idle_child_error, reset_children, set_status};
use crate::port::{read_port, read_port_value};
use crate::{BtError, NodeStatus, ScriptEnums, Value};

use NodeStatus::{Failure, Idle, Running, Skipped, Success};

/// The case ports of `Switch6`; `SwitchN` has the first N.
pub(crate) const CASE_PORTS: [&str; 6] = ["case_1", "case_2", "case_3", "case_4", "case_5", "case_6"];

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

/// `SequenceNode` / `SequenceWithMemory` (`memory`) / `AsyncSequence` (`asynchronous`).
pub(crate) struct Sequence {
    current: usize,
    skipped: usize,
    memory: bool,
    asynchronous: bool,
}

impl Sequence {
    pub(crate) fn new(memory: bool, asynchronous: bool) -> Sequence {
        Sequence { current: 0, skipped: 0, memory, asynchronous }
    }
}

impl Behavior for Sequence {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let Sequence { current, skipped, memory, asynchronous } = self;
        let NodeParts { status, meta, children, .. } = node;
        let n = children.len();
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
                Idle => return Err(idle_child_error(meta, *current)),
            }
        }
        let all_skipped = *skipped == n;
        reset_children(children, ctx);
        *current = 0;
        Ok(if all_skipped { Skipped } else { Success })
    }

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        // SequenceWithMemory::halt deliberately keeps its index (BT.CPP comments it out).
        if !self.memory {
            self.current = 0;
        }
        self.skipped = 0;
    }
}

/// `ReactiveSequence`: every tick starts from the first child; a RUNNING child halts the others.
pub(crate) struct ReactiveSequence {
    running: Option<usize>,
}

impl ReactiveSequence {
    pub(crate) fn new() -> ReactiveSequence {
        ReactiveSequence { running: None }
    }
}

impl Behavior for ReactiveSequence {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let ReactiveSequence { running } = self;
        let NodeParts { status, meta, children, .. } = node;
        let n = children.len();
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
                Idle => return Err(idle_child_error(meta, index)),
            }
        }
        reset_children(children, ctx);
        Ok(if all_skipped { Skipped } else { Success })
    }

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.running = None;
    }
}

/// `FallbackNode` / `AsyncFallback` (`asynchronous`).
pub(crate) struct Fallback {
    current: usize,
    skipped: usize,
    asynchronous: bool,
}

impl Fallback {
    pub(crate) fn new(asynchronous: bool) -> Fallback {
        Fallback { current: 0, skipped: 0, asynchronous }
    }
}

impl Behavior for Fallback {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let Fallback { current, skipped, asynchronous } = self;
        let NodeParts { status, meta, children, .. } = node;
        let n = children.len();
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
                Idle => return Err(idle_child_error(meta, *current)),
            }
        }
        let all_skipped = *skipped == n;
        reset_children(children, ctx);
        *current = 0;
        Ok(if all_skipped { Skipped } else { Failure })
    }

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.current = 0;
        self.skipped = 0;
    }
}

/// `ReactiveFallback`.
pub(crate) struct ReactiveFallback {
    running: Option<usize>,
}

impl ReactiveFallback {
    pub(crate) fn new() -> ReactiveFallback {
        ReactiveFallback { running: None }
    }
}

impl Behavior for ReactiveFallback {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let ReactiveFallback { running } = self;
        let NodeParts { status, meta, children, .. } = node;
        let n = children.len();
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
                Idle => return Err(idle_child_error(meta, index)),
            }
        }
        reset_children(children, ctx);
        Ok(if all_skipped { Skipped } else { Failure })
    }

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.running = None;
    }
}

/// `ParallelNode`: thresholds are checked after every child, completed children are not re-ticked.
pub(crate) struct Parallel {
    completed: Vec<bool>,
    successes: usize,
    failures: usize,
}

impl Parallel {
    pub(crate) fn new() -> Parallel {
        Parallel { completed: Vec::new(), successes: 0, failures: 0 }
    }
}

impl Behavior for Parallel {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let Parallel { completed, successes, failures } = self;
        let NodeParts { status, meta, ports, blackboard, children } = node;
        let n = children.len();
        let success_count = read_port::<i64>(ports, meta, blackboard, ctx.enums, "success_count")?;
        let failure_count = read_port::<i64>(ports, meta, blackboard, ctx.enums, "failure_count")?;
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
                    Idle => return Err(idle_child_error(meta, i)),
                }
            }
            let done = if *successes >= need_success || (success_count < 0 && *successes + skipped >= need_success) {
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

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.completed.iter_mut().for_each(|c| *c = false);
        self.successes = 0;
        self.failures = 0;
    }
}

/// `ParallelAllNode`: runs every child to completion, fails if failures >= max_failures.
pub(crate) struct ParallelAll {
    completed: Vec<bool>,
    failures: usize,
}

impl ParallelAll {
    pub(crate) fn new() -> ParallelAll {
        ParallelAll { completed: Vec::new(), failures: 0 }
    }
}

impl Behavior for ParallelAll {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let ParallelAll { completed, failures } = self;
        let NodeParts { status, meta, ports, blackboard, children } = node;
        let n = children.len();
        let max_failures = threshold(read_port::<i64>(ports, meta, blackboard, ctx.enums, "max_failures")?, n);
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
                Idle => return Err(idle_child_error(meta, i)),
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

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.completed.iter_mut().for_each(|c| *c = false);
        self.failures = 0;
    }
}

/// `IfThenElseNode`.
pub(crate) struct IfThenElse {
    branch: usize,
}

impl IfThenElse {
    pub(crate) fn new() -> IfThenElse {
        IfThenElse { branch: 0 }
    }
}

impl Behavior for IfThenElse {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let IfThenElse { branch } = self;
        let NodeParts { status, meta, children, .. } = node;
        let n = children.len();
        set_status(status, meta, Running, ctx);
        if *branch == 0 {
            match children[0].execute_tick(ctx)? {
                Running => return Ok(Running),
                Success => *branch = 1,
                Failure if n == 3 => *branch = 2,
                Failure => return Ok(Failure),
                Skipped => return Ok(Skipped),
                Idle => return Err(idle_child_error(meta, 0)),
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

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.branch = 0;
    }
}

/// `WhileDoElseNode`: the condition is re-evaluated every tick; switching branch halts the other.
pub(crate) struct WhileDoElse;

impl Behavior for WhileDoElse {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let NodeParts { status, meta, children, .. } = node;
        let n = children.len();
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
            Idle => return Err(idle_child_error(meta, 0)),
        };
        if result == Running {
            return Ok(Running);
        }
        reset_children(children, ctx);
        Ok(result)
    }
}

/// `SwitchNode<N>`: the last child is the default.
pub(crate) struct Switch {
    cases: usize,
    running: Option<usize>,
}

impl Switch {
    pub(crate) fn new(cases: usize) -> Switch {
        Switch { cases, running: None }
    }
}

impl Behavior for Switch {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let Switch { cases, running } = self;
        let NodeParts { meta, ports, blackboard, children, .. } = node;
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

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.running = None;
    }
}

/// TryCatch (BT.CPP 4.8+): children 1..N-1 are a Sequence; on failure the last child runs as
/// the catch block and the node returns FAILURE whatever the catch returns.
pub(crate) struct TryCatch {
    current: usize,
    catching: bool,
    skipped: usize,
}

impl TryCatch {
    pub(crate) fn new() -> TryCatch {
        TryCatch { current: 0, catching: false, skipped: 0 }
    }
}

impl Behavior for TryCatch {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let TryCatch { current, catching, skipped } = self;
        let NodeParts { status, meta, children, .. } = node;
        let try_count = children.len() - 1;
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
                    Idle => return Err(idle_child_error(meta, *current)),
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

    fn halt(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) {
        let TryCatch { current, catching, skipped } = self;
        let NodeParts { status, meta, ports, blackboard, children } = node;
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
}
