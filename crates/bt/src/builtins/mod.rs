//! The nodes BehaviorTree.CPP 4.x ships, ticked exactly as its sources do: the catalogue (models
//! with ports and defaults, child-count rules, constructors) is here; the behaviours are in one
//! module per family — [`control`], [`decorator`] (with SubTree) and [`action`] (actions and
//! conditions).

mod action;
mod control;
mod decorator;

pub(crate) use control::Sequence;
pub(crate) use decorator::SubTree;

use crate::node::Behavior;
use crate::{NodeKind, NodeModel, NodeStatus, PortDirection, PortModel, PortType, Script, Value};
use action::{Always, ScriptAction, ScriptCondition, SetBlackboard, Sleep, UnsetBlackboard, WasEntryUpdated};
use control::{
    CASE_PORTS, Fallback, IfThenElse, Parallel, ParallelAll, ReactiveFallback, ReactiveSequence, Switch, TryCatch,
    WhileDoElse,
};
use decorator::{
    Delay, EntryUpdated, ForceStatus, KeepRunningUntilFailure, Loop, Precondition, Repeat, Retry, RunOnce, Timeout,
};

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
                PortModel::new("queue", PortDirection::InOut, PortType::Queue),
                status_port("if_empty", "SUCCESS"),
                PortModel::new("value", PortDirection::Output, item),
            ],
            "Pops one element per iteration into value",
        ));
    }
    models
}

/// The behaviour of a built-in, given its parsed literal scripts.
pub(crate) fn builtin_behavior(id: &str, code: Option<Script>) -> Option<Box<dyn Behavior>> {
    use NodeStatus::{Failure, Running, Skipped, Success};
    Some(match id {
        "Sequence" => Box::new(Sequence::new(false, false)),
        "SequenceWithMemory" => Box::new(Sequence::new(true, false)),
        "AsyncSequence" => Box::new(Sequence::new(false, true)),
        "ReactiveSequence" => Box::new(ReactiveSequence::new()),
        "Fallback" => Box::new(Fallback::new(false)),
        "AsyncFallback" => Box::new(Fallback::new(true)),
        "ReactiveFallback" => Box::new(ReactiveFallback::new()),
        "Parallel" => Box::new(Parallel::new()),
        "ParallelAll" => Box::new(ParallelAll::new()),
        "IfThenElse" => Box::new(IfThenElse::new()),
        "WhileDoElse" => Box::new(WhileDoElse),
        "TryCatch" => Box::new(TryCatch::new()),
        "Switch2" => Box::new(Switch::new(2)),
        "Switch3" => Box::new(Switch::new(3)),
        "Switch4" => Box::new(Switch::new(4)),
        "Switch5" => Box::new(Switch::new(5)),
        "Switch6" => Box::new(Switch::new(6)),
        "Inverter" => Box::new(ForceStatus::inverter()),
        "ForceSuccess" => Box::new(ForceStatus::always(Success)),
        "ForceFailure" => Box::new(ForceStatus::always(Failure)),
        "Repeat" => Box::new(Repeat::new()),
        "RetryUntilSuccessful" => Box::new(Retry::new()),
        "KeepRunningUntilFailure" => Box::new(KeepRunningUntilFailure),
        "Timeout" => Box::new(Timeout::new()),
        "Delay" => Box::new(Delay::new()),
        "RunOnce" => Box::new(RunOnce::new()),
        "Precondition" => Box::new(Precondition::new(code)),
        "SkipUnlessUpdated" => Box::new(EntryUpdated::new(Skipped)),
        "WaitValueUpdate" => Box::new(EntryUpdated::new(Running)),
        "LoopInt" => Box::new(Loop::new(PortType::Int)),
        "LoopBool" => Box::new(Loop::new(PortType::Bool)),
        "LoopDouble" => Box::new(Loop::new(PortType::Double)),
        "LoopString" => Box::new(Loop::new(PortType::Str)),
        "SubTree" => Box::new(SubTree),
        "AlwaysSuccess" => Box::new(Always(Success)),
        "AlwaysFailure" => Box::new(Always(Failure)),
        "Script" => Box::new(ScriptAction(code)),
        "ScriptCondition" => Box::new(ScriptCondition(code)),
        "SetBlackboard" => Box::new(SetBlackboard),
        "UnsetBlackboard" => Box::new(UnsetBlackboard),
        "WasEntryUpdated" => Box::new(WasEntryUpdated::new()),
        "Sleep" => Box::new(Sleep::new()),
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
