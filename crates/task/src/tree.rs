//! Plan → behavior tree: every action becomes skills (leaves) wrapped in their recovery
//! branches (`Fallback` of the skill and a bounded `RetryUntilSuccessful` over the recoveries
//! and the skill again), written as BehaviorTree.CPP v4 XML and loaded by ferrobot-bt with leaves
//! that run the skills of [`crate::skills`] against the shared run state.

use std::fmt::Write as _;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use ferrobot_bt::{
    BehaviorTreeFactory, BtError, NodeContext, NodeMeta, NodeStatus, PortModel, StatefulAction, TreeLogger,
};
use ferrobot_core::Vec2;

use crate::grounded_plan::{Action, Delivery, Plan};
use crate::navigate::{Poll, path_length};
use crate::order::{OrderProblem, object_value};
use crate::recovery::{kinds_for, start_recovery};
use crate::run_state::{Cause, Exec, Progress, Shared, SkillSpec, TransitionBuffer, lock};
use crate::skills::{Run, start_skill, update_skill};

/// The ids of the skill leaves.
pub(crate) const LEAVES: [&str; 10] =
    ["NavigateTo", "FollowLine", "Approach", "Detect", "Pick", "Place", "Wait", "Stop", "Dock", "Search"];

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Builds the tree's XML and the skill table.
struct Builder<'a> {
    ex: &'a mut Exec,
    xml: String,
}

impl Builder<'_> {
    fn skill(&mut self, spec: SkillSpec) -> usize {
        self.ex.skills.push(spec);
        self.ex.progress.push(Progress::default());
        self.ex.skills.len() - 1
    }

    /// A leaf wrapped in its recovery branch.
    fn leaf(&mut self, id: &str, label: &str, spec: SkillSpec, depth: usize) {
        let kinds = kinds_for(&spec);
        let attempts = if matches!(spec, SkillSpec::Detect { .. }) { 4 } else { 3 };
        let i = self.skill(spec);
        let pad = "  ".repeat(depth);
        let name = esc(label);
        if kinds.is_empty() {
            let _ = writeln!(self.xml, "{pad}<{id} name=\"{name}\" skill=\"{i}\"/>");
            return;
        }
        let _ = writeln!(self.xml, "{pad}<Fallback name=\"{name}\">");
        let _ = writeln!(self.xml, "{pad}  <{id} name=\"{name}\" skill=\"{i}\"/>");
        let _ = writeln!(self.xml, "{pad}  <RetryUntilSuccessful num_attempts=\"{attempts}\">");
        let _ = writeln!(self.xml, "{pad}    <Sequence name=\"recover: {name}\">");
        let _ = writeln!(self.xml, "{pad}      <Fallback name=\"recoveries\">");
        for k in kinds {
            let _ = writeln!(self.xml, "{pad}        <Recover name=\"{k}\" kind=\"{k}\" skill=\"{i}\"/>");
        }
        let _ = writeln!(self.xml, "{pad}      </Fallback>");
        let _ = writeln!(self.xml, "{pad}      <{id} name=\"{name} (again)\" skill=\"{i}\"/>");
        let _ = writeln!(self.xml, "{pad}    </Sequence>");
        let _ = writeln!(self.xml, "{pad}  </RetryUntilSuccessful>");
        let _ = writeln!(self.xml, "{pad}</Fallback>");
    }

    fn open(&mut self, tag: &str, name: &str, depth: usize) {
        let _ = writeln!(self.xml, "{}<{tag} name=\"{}\">", "  ".repeat(depth), esc(name));
    }

    fn close(&mut self, tag: &str, depth: usize) {
        let _ = writeln!(self.xml, "{}</{tag}>", "  ".repeat(depth));
    }

    fn object(&self, name: &str) -> Result<usize, String> {
        if self.ex.detector == crate::run_state::Detector::Perception {
            // The perception model names what it saw; the actuator acts on the simulated object
            // nearest the detection.
            return crate::perceive::actuated_object(self.ex, name)
                .ok_or_else(|| format!("perception has not seen `{name}`, or nothing lies where it was seen"));
        }
        self.ex
            .scene()
            .objects()
            .iter()
            .position(|o| o.name == name)
            .ok_or_else(|| format!("there is no object `{name}` in the world"))
    }

    fn fetch(&mut self, object: usize, depth: usize) {
        let name = self.ex.scene().objects()[object].name.clone();
        self.leaf("Approach", &format!("approach {name}"), SkillSpec::Approach { object }, depth);
        self.leaf("Detect", &format!("detect {name}"), SkillSpec::Detect { object }, depth);
        self.leaf("Pick", &format!("pick {name}"), SkillSpec::Pick { object }, depth);
    }

    fn action(&mut self, action: &Action, depth: usize) -> Result<(), String> {
        match action {
            Action::Deliver { items } => {
                let order = self.order(items)?;
                if items.len() > 1 {
                    self.open("Sequence", &format!("deliver {} objects", items.len()), depth);
                }
                let d = depth + usize::from(items.len() > 1);
                for &k in &order {
                    let item = &items[k];
                    let object = self.object(&item.object)?;
                    self.open("Sequence", &format!("deliver {} to {}", item.object, item.to.label), d);
                    self.fetch(object, d + 1);
                    self.leaf(
                        "Place",
                        &format!("place {} at {}", item.object, item.to.label),
                        SkillSpec::Place { to: item.to.clone() },
                        d + 1,
                    );
                    self.close("Sequence", d);
                }
                if items.len() > 1 {
                    self.close("Sequence", depth);
                }
            }
            Action::Pick { object } => {
                let index = self.object(object)?;
                self.open("Sequence", &format!("pick up {object}"), depth);
                self.fetch(index, depth + 1);
                self.close("Sequence", depth);
            }
            Action::PlaceHeld { to } => {
                self.leaf("Place", &format!("place at {}", to.label), SkillSpec::Place { to: to.clone() }, depth);
            }
            Action::GoTo { to, follow_line } => {
                let (id, spec) = if *follow_line {
                    ("FollowLine", SkillSpec::FollowLine { goal: to.point, label: to.label.clone() })
                } else {
                    ("NavigateTo", SkillSpec::Navigate { goal: to.point, label: to.label.clone() })
                };
                let label = if *follow_line {
                    format!("follow the line to {}", to.label)
                } else {
                    format!("go to {}", to.label)
                };
                self.leaf(id, &label, spec, depth);
            }
            Action::Find { query, candidates } if self.ex.detector == crate::run_state::Detector::Perception => {
                let hints = candidates
                    .iter()
                    .filter_map(|c| self.ex.perceived.iter().find(|o| &o.name == c).map(|o| o.position))
                    .collect();
                let what = crate::perceive::describe_query(query);
                self.leaf(
                    "Search",
                    &format!("search for {what}"),
                    SkillSpec::Search { query: query.clone(), hints },
                    depth,
                );
            }
            Action::Find { query, candidates } => {
                if candidates.is_empty() {
                    let what = [query.colour.as_deref(), query.kind.as_deref().or(Some("object"))]
                        .into_iter()
                        .flatten()
                        .collect::<Vec<_>>()
                        .join(" ");
                    return Err(format!("there is no {what} to find"));
                }
                self.open("Fallback", "find", depth);
                for c in candidates.iter().take(4) {
                    let object = self.object(c)?;
                    self.open("Sequence", &format!("look for {c}"), depth + 1);
                    self.leaf("Approach", &format!("approach {c}"), SkillSpec::Approach { object }, depth + 2);
                    self.leaf("Detect", &format!("detect {c}"), SkillSpec::Detect { object }, depth + 2);
                    self.close("Sequence", depth + 1);
                }
                self.close("Fallback", depth);
            }
            Action::Wait { seconds } => {
                self.leaf("Wait", &format!("wait {seconds} s"), SkillSpec::Wait { seconds: *seconds }, depth)
            }
            Action::Stop => self.leaf("Stop", "stop", SkillSpec::Stop, depth),
            Action::Dock { at } => {
                self.leaf("Dock", &format!("dock at {}", at.label), SkillSpec::Dock { at: at.point }, depth)
            }
        }
        Ok(())
    }

    /// The delivery order maximizing value − distance over grid distances.
    fn order(&mut self, items: &[Delivery]) -> Result<Vec<usize>, String> {
        if items.len() <= 1 {
            return Ok((0..items.len()).collect());
        }
        let timer = self.ex.plan_timer();
        let grid = self.ex.map.grid(self.ex.scene(), None);
        let pose = self.ex.pose();
        let start = Vec2::new(pose.x, pose.y);
        let mut picks = Vec::new();
        let mut values = Vec::new();
        for item in items {
            let o = &self.ex.scene().objects()[self.object(&item.object)?];
            picks.push(Vec2::new(o.pose.x, o.pose.y));
            values.push(object_value(&o.kind));
        }
        let drops: Vec<Vec2> = items.iter().map(|i| Vec2::new(i.to.point[0], i.to.point[1])).collect();
        let problem = OrderProblem {
            values,
            from_start: picks.iter().map(|&p| path_length(&grid, start, p)).collect(),
            leg: picks.iter().zip(&drops).map(|(&p, &d)| path_length(&grid, p, d)).collect(),
            between: drops.iter().map(|&d| picks.iter().map(|&p| path_length(&grid, d, p)).collect()).collect(),
        };
        let order = problem.solve();
        self.ex.add_planning(timer);
        let names: Vec<&str> = order.iter().map(|&k| items[k].object.as_str()).collect();
        let objective = problem.objective(&order);
        self.ex.log(format!("delivery order {} (value − distance {objective:.1})", names.join(", ")));
        Ok(order)
    }
}

/// Writes the plan's tree and fills the run's skill table.
pub(crate) fn build_xml(ex: &mut Exec, plan: &Plan) -> Result<String, String> {
    let mut b = Builder { ex, xml: String::new() };
    b.xml.push_str("<root BTCPP_format=\"4\" main_tree_to_execute=\"Task\">\n  <BehaviorTree ID=\"Task\">\n");
    b.open("Sequence", "task", 2);
    if plan.actions.is_empty() {
        let _ = writeln!(b.xml, "      <AlwaysSuccess/>");
    }
    for a in &plan.actions {
        b.action(a, 3)?;
    }
    b.close("Sequence", 2);
    b.xml.push_str("  </BehaviorTree>\n</root>\n");
    Ok(b.xml)
}

/// A leaf: runs skill `skill` (or recovery `kind` for skill `skill`).
struct Leaf {
    shared: Shared,
    recover: bool,
    index: usize,
    run: Option<Run>,
}

impl Leaf {
    fn record(&self, ex: &mut Exec, cause: Cause, message: String) {
        ex.fail(cause, message);
        if !self.recover
            && let Some(p) = ex.progress.get_mut(self.index)
        {
            p.cause = Some(cause);
        }
    }

    fn poll(&mut self, ex: &mut Exec) -> NodeStatus {
        let Some(run) = self.run.as_mut() else { return NodeStatus::Failure };
        match update_skill(ex, self.index, run) {
            Ok(Poll::Running) => NodeStatus::Running,
            Ok(Poll::Done) => {
                self.run = None;
                NodeStatus::Success
            }
            Err((cause, message)) => {
                self.run = None;
                self.record(ex, cause, message);
                NodeStatus::Failure
            }
        }
    }
}

impl StatefulAction for Leaf {
    fn on_start(&mut self, ctx: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        let skill = ctx.get_input::<String>("skill")?;
        let kind = if self.recover { Some(ctx.get_input::<String>("kind")?) } else { None };
        let shared = self.shared.clone();
        let mut ex = lock(&shared);
        let Ok(index) = skill.trim().parse::<usize>() else {
            ex.fail(Cause::Fatal, format!("bad skill index `{skill}`"));
            return Ok(NodeStatus::Failure);
        };
        self.index = index;
        let started = match &kind {
            Some(k) => match start_recovery(&mut ex, k, index) {
                Ok(None) => return Ok(NodeStatus::Failure),
                Ok(Some(run)) => Ok(run),
                Err(e) => Err(e),
            },
            None => start_skill(&mut ex, index),
        };
        match started {
            Ok(run) => {
                self.run = Some(run);
                Ok(self.poll(&mut ex))
            }
            Err((cause, message)) => {
                self.record(&mut ex, cause, message);
                Ok(NodeStatus::Failure)
            }
        }
    }

    fn on_running(&mut self, _ctx: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        let shared = self.shared.clone();
        let mut ex = lock(&shared);
        Ok(self.poll(&mut ex))
    }

    fn on_halted(&mut self, _ctx: &mut NodeContext<'_, '_>) {
        self.run = None;
    }
}

/// Collects transitions for the run's event list (stamped with simulated time by the loop).
struct Transitions(TransitionBuffer);

impl TreeLogger for Transitions {
    fn on_transition(&mut self, _time: Duration, node: &NodeMeta, previous: NodeStatus, status: NodeStatus) {
        let name = if node.name.is_empty() { node.id.clone() } else { node.name.clone() };
        self.0.lock().unwrap_or_else(|e| e.into_inner()).push((
            name,
            previous.as_str().to_string(),
            status.as_str().to_string(),
        ));
    }
}

/// A factory with the skill and recovery leaves registered against `shared`.
pub(crate) fn factory(shared: &Shared) -> BehaviorTreeFactory {
    let mut f = BehaviorTreeFactory::new();
    for id in LEAVES {
        let s = shared.clone();
        f.register_stateful_action(id, [PortModel::input::<String>("skill")], move || Leaf {
            shared: s.clone(),
            recover: false,
            index: 0,
            run: None,
        });
    }
    let s = shared.clone();
    f.register_stateful_action(
        "Recover",
        [PortModel::input::<String>("skill"), PortModel::input::<String>("kind")],
        move || Leaf { shared: s.clone(), recover: true, index: 0, run: None },
    );
    f
}

/// Loads the tree; returns it with its exported XML and the transition buffer.
pub(crate) fn load(shared: &Shared, xml: &str) -> Result<(ferrobot_bt::Tree, String, TransitionBuffer), BtError> {
    let mut f = factory(shared);
    f.register_behavior_tree_from_text(xml)?;
    let mut tree = f.create_main_tree()?;
    let buffer = Arc::new(Mutex::new(Vec::new()));
    tree.add_logger(Box::new(Transitions(buffer.clone())));
    Ok((tree, f.to_xml(), buffer))
}
