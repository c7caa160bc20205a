//! BT.CPP 4.x's leaf nodes: AlwaysSuccess, AlwaysFailure, Script, ScriptCondition,
//! SetBlackboard, UnsetBlackboard, WasEntryUpdated and Sleep. Each type names the BT.CPP class
//! it follows.

use crate::clock::deadline_after;
use crate::node::{Behavior, NodeParts, TickContext};
use crate::port::{PortSource, named_key, port_binding, read_port};
use crate::{BtError, NodeMeta, NodeStatus, Script, Value};
use std::time::Duration;

use NodeStatus::{Failure, Idle, Running, Skipped, Success};

/// `AlwaysSuccessNode` / `AlwaysFailureNode`.
pub(crate) struct Always(pub NodeStatus);

impl Behavior for Always {
    fn tick(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        Ok(self.0)
    }
}

/// Runs a `code` script: the literal parsed at load time, or the text read from the port.
fn run_code(script: &Option<Script>, node: &NodeParts<'_>, ctx: &TickContext<'_>) -> Result<Value, BtError> {
    let script_error = |meta: &NodeMeta, m: String| BtError::Script { node: meta.path.clone(), message: m };
    let parsed;
    let code = match script {
        Some(s) => s,
        None => {
            let text = read_port::<String>(node.ports, node.meta, node.blackboard, ctx.enums, "code")?;
            parsed = Script::parse(&text).map_err(|m| script_error(node.meta, m))?;
            &parsed
        }
    };
    code.run(node.blackboard, ctx.enums).map_err(|m| script_error(node.meta, m))
}

/// `ScriptNode`: runs the script and succeeds.
pub(crate) struct ScriptAction(pub Option<Script>);

impl Behavior for ScriptAction {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        run_code(&self.0, &node, ctx)?;
        Ok(Success)
    }
}

/// `ScriptCondition`: SUCCESS if the script's value is true.
pub(crate) struct ScriptCondition(pub Option<Script>);

impl Behavior for ScriptCondition {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let value = run_code(&self.0, &node, ctx)?;
        let ok = value.truthy().map_err(|m| BtError::Script { node: node.meta.path.clone(), message: m })?;
        Ok(if ok { Success } else { Failure })
    }
}

/// `SetBlackboardNode`: `value` may be a literal or `{other_key}` (copied with its type).
pub(crate) struct SetBlackboard;

impl Behavior for SetBlackboard {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let NodeParts { meta, ports, blackboard, .. } = node;
        let target = named_key(ports, meta, "output_key")?;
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
}

/// `UnsetBlackboardNode`.
pub(crate) struct UnsetBlackboard;

impl Behavior for UnsetBlackboard {
    fn tick(&mut self, node: NodeParts<'_>, _ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let key = named_key(node.ports, node.meta, "key")?;
        node.blackboard.unset(&key);
        Ok(Success)
    }
}

/// `WasEntryUpdatedAction`: SUCCESS if the entry was written since the last check.
pub(crate) struct WasEntryUpdated {
    seen: u64,
}

impl WasEntryUpdated {
    pub(crate) fn new() -> WasEntryUpdated {
        WasEntryUpdated { seen: 0 }
    }
}

impl Behavior for WasEntryUpdated {
    fn tick(&mut self, node: NodeParts<'_>, _ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let key = named_key(node.ports, node.meta, "entry")?;
        match node.blackboard.entry(&key) {
            Some(entry) => {
                let previous = std::mem::replace(&mut self.seen, entry.sequence_id);
                Ok(if previous != entry.sequence_id { Success } else { Failure })
            }
            None => Ok(Failure),
        }
    }
}

/// `SleepNode` (a StatefulActionNode).
pub(crate) struct Sleep {
    deadline: Option<Duration>,
}

impl Sleep {
    pub(crate) fn new() -> Sleep {
        Sleep { deadline: None }
    }
}

impl Behavior for Sleep {
    fn tick(&mut self, node: NodeParts<'_>, ctx: &mut TickContext<'_>) -> Result<NodeStatus, BtError> {
        let Sleep { deadline } = self;
        let NodeParts { status, meta, ports, blackboard, .. } = node;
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
                let msec = read_port::<u64>(ports, meta, blackboard, ctx.enums, "msec")?;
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

    fn halt(&mut self, _node: NodeParts<'_>, _ctx: &mut TickContext<'_>) {
        self.deadline = None;
    }
}
