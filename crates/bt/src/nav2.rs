//! Nav2's own control and decorator nodes (`nav2_behavior_tree`), so Nav2 trees run with their
//! real flow: `PipelineSequence`, `RecoveryNode`, `RoundRobin` and `RateController`. Their
//! leaves (planners, controllers, recoveries) need ROS; mock them or register your own.

use crate::{
    BehaviorTreeFactory, BtError, ControlContext, CustomNode, NodeImpl, NodeKind, NodeModel, NodeStatus, PortModel,
};
use std::time::Duration;

use NodeStatus::{Failure, Idle, Running, Skipped, Success};

/// `nav2_behavior_tree::PipelineSequence`: re-ticks every earlier child each tick; a RUNNING
/// child before the furthest one reached does not stop the walk.
#[derive(Default)]
struct PipelineSequence {
    last_child_ticked: usize,
}

impl CustomNode for PipelineSequence {
    fn tick(&mut self, ctx: &mut ControlContext<'_, '_>) -> Result<NodeStatus, BtError> {
        ctx.set_running();
        for i in 0..ctx.child_count() {
            match ctx.tick_child(i)? {
                Failure => {
                    ctx.reset_children();
                    self.last_child_ticked = 0;
                    return Ok(Failure);
                }
                Success | Skipped => {}
                Running => {
                    if i >= self.last_child_ticked {
                        self.last_child_ticked = i;
                        return Ok(Running);
                    }
                }
                Idle => {
                    return Err(BtError::Logic { node: ctx.name().to_string(), message: "child returned IDLE".into() });
                }
            }
        }
        ctx.reset_children();
        self.last_child_ticked = 0;
        Ok(Success)
    }

    fn halt(&mut self) {
        self.last_child_ticked = 0;
    }
}

/// `nav2_behavior_tree::RecoveryNode`: child 1 is the action, child 2 the recovery; after each
/// failure of the action the recovery runs, up to `number_of_retries` times.
#[derive(Default)]
struct RecoveryNode {
    current: usize,
    retries: i64,
}

impl CustomNode for RecoveryNode {
    fn tick(&mut self, ctx: &mut ControlContext<'_, '_>) -> Result<NodeStatus, BtError> {
        let allowed: i64 = ctx.get_input("number_of_retries")?;
        ctx.set_running();
        while self.current < 2 && self.retries <= allowed {
            let status = ctx.tick_child(self.current)?;
            if self.current == 0 {
                match status {
                    Skipped => {
                        self.reset(ctx);
                        return Ok(Skipped);
                    }
                    Success => {
                        self.reset(ctx);
                        return Ok(Success);
                    }
                    Running => return Ok(Running),
                    _ => {
                        if self.retries < allowed {
                            ctx.halt_child(0);
                            self.current = 1;
                        } else {
                            self.reset(ctx);
                            return Ok(Failure);
                        }
                    }
                }
            } else {
                match status {
                    Skipped => {
                        self.current = 0;
                        ctx.halt_child(1);
                        return Ok(Failure);
                    }
                    Running => return Ok(Running),
                    Success => {
                        ctx.halt_child(1);
                        self.retries += 1;
                        self.current = 0;
                    }
                    _ => {
                        self.reset(ctx);
                        return Ok(Failure);
                    }
                }
            }
        }
        self.reset(ctx);
        Ok(Failure)
    }

    fn halt(&mut self) {
        self.current = 0;
        self.retries = 0;
    }
}

impl RecoveryNode {
    fn reset(&mut self, ctx: &mut ControlContext<'_, '_>) {
        ctx.reset_children();
        self.current = 0;
        self.retries = 0;
    }
}

/// `nav2_behavior_tree::RoundRobinNode`: each activation resumes at the child after the one
/// that last finished, so successive recoveries try successive actions.
#[derive(Default)]
struct RoundRobin {
    current: usize,
    failed: usize,
}

impl CustomNode for RoundRobin {
    fn tick(&mut self, ctx: &mut ControlContext<'_, '_>) -> Result<NodeStatus, BtError> {
        let n = ctx.child_count();
        ctx.set_running();
        let mut skipped = 0;
        while self.failed + skipped < n {
            let status = ctx.tick_child(self.current)?;
            if status != Running {
                self.current = (self.current + 1) % n;
            }
            match status {
                Success => {
                    self.failed = 0;
                    ctx.reset_children();
                    return Ok(Success);
                }
                Failure => self.failed += 1,
                Skipped => skipped += 1,
                Running => return Ok(Running),
                Idle => {
                    return Err(BtError::Logic { node: ctx.name().to_string(), message: "child returned IDLE".into() });
                }
            }
        }
        ctx.reset_children();
        self.current = 0;
        self.failed = 0;
        Ok(Failure)
    }

    fn halt(&mut self) {
        self.current = 0;
        self.failed = 0;
    }
}

/// `nav2_behavior_tree::RateController`: ticks its child at most `hz` times per second (tree
/// clock); once the child is RUNNING it is ticked every tick until it finishes.
#[derive(Default)]
struct RateController {
    start: Duration,
    first_time: bool,
}

impl CustomNode for RateController {
    fn tick(&mut self, ctx: &mut ControlContext<'_, '_>) -> Result<NodeStatus, BtError> {
        let hz: f64 = ctx.get_input("hz")?;
        let period =
            if hz > 0.0 { Duration::try_from_secs_f64(1.0 / hz).unwrap_or(Duration::MAX) } else { Duration::MAX };
        if ctx.status() == Idle {
            self.start = ctx.now();
            self.first_time = true;
        }
        ctx.set_running();
        let elapsed = ctx.now().saturating_sub(self.start);
        if self.first_time || ctx.child_status(0) == Running || elapsed >= period {
            self.first_time = false;
            return match ctx.tick_child(0)? {
                Running => Ok(Running),
                Success => {
                    self.start = ctx.now();
                    ctx.halt_child(0);
                    Ok(Success)
                }
                other => {
                    ctx.halt_child(0);
                    Ok(if other == Skipped { Skipped } else { Failure })
                }
            };
        }
        if let Some(next) = self.start.checked_add(period) {
            ctx.wake_up_at(next);
        }
        Ok(Running)
    }
}

/// Registers Nav2's `PipelineSequence`, `RecoveryNode`, `RoundRobin` and `RateController` with
/// the ports of `nav2_tree_nodes.xml`.
pub fn register_nav2_nodes(factory: &mut BehaviorTreeFactory) {
    factory.register_node(NodeModel::new("PipelineSequence", NodeKind::Control), |_| {
        NodeImpl::Custom(Box::<PipelineSequence>::default())
    });
    factory.register_node(
        NodeModel::new("RecoveryNode", NodeKind::Control)
            .with_ports([PortModel::input::<i64>("number_of_retries").with_default("1")]),
        |_| NodeImpl::Custom(Box::<RecoveryNode>::default()),
    );
    factory.register_node(
        NodeModel::new("RoundRobin", NodeKind::Control)
            .with_ports([PortModel::input::<bool>("wrap_around").with_default("false")]),
        |_| NodeImpl::Custom(Box::<RoundRobin>::default()),
    );
    factory.register_node(
        NodeModel::new("RateController", NodeKind::Decorator)
            .with_ports([PortModel::input::<f64>("hz").with_default("10.0")]),
        |_| NodeImpl::Custom(Box::<RateController>::default()),
    );
}
