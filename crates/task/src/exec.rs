//! The executor: the control loop that ticks the behavior tree and steps the robot, the check
//! that a run the tree reports done holds in the world, and [`run_plan`].

use std::sync::{Arc, Mutex};

use ferrobot_core::Command;
use ferrobot_core::Vec2;
use ferrobot_core::robot::Robot;

use crate::report::{Observer, TaskEvent};
use crate::run_state::{Detector, Exec, RunOptions, Shared, TransitionBuffer, lock};

/// How a run ended.
pub(crate) struct Outcome {
    pub success: bool,
    pub failure: Option<String>,
}

/// Ticks the tree once per control step and steps the world, until the tree finishes, the
/// observer cancels, the e-stop latches or the time limit passes.
pub(crate) fn control_loop(
    shared: &Shared,
    tree: &mut ferrobot_bt::Tree,
    transitions: &TransitionBuffer,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Outcome {
    let start = lock(shared).now();
    let mut delivered = 0usize;
    let mut last_pose = lock(shared).pose();
    loop {
        let stop_reason = {
            let ex = lock(shared);
            if ex.robot.estop_pressed() {
                Some("emergency stop")
            } else if ex.now() - start > options.time_limit_s {
                Some("time limit")
            } else {
                None
            }
        };
        let cancelled = observer.cancelled();
        if cancelled || stop_reason.is_some() {
            tree.halt();
            let mut ex = lock(shared);
            ex.pending = Some(Command::STOP);
            ex.send();
            let reason = if cancelled {
                "cancelled".to_string()
            } else if stop_reason == Some("time limit") {
                let last = ex.failure.clone().map(|f| format!(" (last problem: {f})")).unwrap_or_default();
                format!("time limit of {} s reached{last}", options.time_limit_s)
            } else {
                let v = ex.robot.robot().velocity().vx.abs();
                let a = ex.robot.limits().estop_decel_mps2;
                let t_s = ex.now();
                let message = format!(
                    "emergency stop: braking at {a} m/s² from {v:.3} m/s, stopping in {:.1} mm",
                    1000.0 * v * v / (2.0 * a)
                );
                ex.events.push(TaskEvent::Log { t_s, message });
                "emergency stop".to_string()
            };
            let t_s = ex.now();
            ex.events.push(TaskEvent::Log { t_s, message: format!("run ended: {reason}") });
            flush_events(&mut ex, &mut delivered, observer);
            return Outcome { success: false, failure: Some(reason) };
        }
        let status = tree.tick_exactly_once();
        let mut ex = lock(shared);
        let t_s = ex.now();
        {
            let mut buffer = transitions.lock().unwrap_or_else(|e| e.into_inner());
            for (node, from, to) in buffer.drain(..) {
                ex.events.push(TaskEvent::Transition { t_s, node, from, to });
            }
        }
        match status {
            Ok(ferrobot_bt::NodeStatus::Success) => {
                ex.pending = Some(Command::STOP);
                ex.send();
                flush_events(&mut ex, &mut delivered, observer);
                return Outcome { success: true, failure: None };
            }
            Ok(ferrobot_bt::NodeStatus::Failure) => {
                ex.pending = Some(Command::STOP);
                ex.send();
                let reason = ex.failure.clone().unwrap_or_else(|| "the task failed".into());
                flush_events(&mut ex, &mut delivered, observer);
                return Outcome { success: false, failure: Some(reason) };
            }
            Ok(_) => {}
            Err(e) => {
                ex.pending = Some(Command::STOP);
                ex.send();
                flush_events(&mut ex, &mut delivered, observer);
                return Outcome { success: false, failure: Some(format!("behavior tree: {e}")) };
            }
        }
        ex.send();
        if let Err(e) = ex.robot.step() {
            let message = format!("the robot failed to step: {e}");
            let t_s = ex.now();
            ex.events.push(TaskEvent::Log { t_s, message: message.clone() });
            flush_events(&mut ex, &mut delivered, observer);
            return Outcome { success: false, failure: Some(message) };
        }
        let pose = ex.pose();
        ex.distance_m += pose.distance(&last_pose);
        last_pose = pose;
        let contacts = ex.robot.robot().contacts();
        if !contacts.is_empty() {
            let what: Vec<String> = contacts.iter().map(|&c| ex.scene().describe(c)).collect();
            let message = format!("contact with {}", what.join(", "));
            ex.log(message);
        }
        observer.on_step(ex.robot.robot());
        flush_events(&mut ex, &mut delivered, observer);
    }
}

/// Hands the events not yet seen to the observer.
fn flush_events(ex: &mut Exec, delivered: &mut usize, observer: &mut dyn Observer) {
    for e in &ex.events[*delivered..] {
        observer.on_event(e);
    }
    *delivered = ex.events.len();
    for seconds in ex.new_plans_s.drain(..) {
        observer.on_planned(seconds);
    }
    if let Some(path) = ex.new_path.take() {
        let points: Vec<[f64; 2]> = path.iter().map(|p| [p.x, p.y]).collect();
        observer.on_path(&points);
    }
}

/// How far from a goal point the robot may end and still be there (m).
const AT_GOAL_M: f64 = 0.1;
/// How far from its destination point a delivered object may lie (m): the place skill tries
/// spots on rings up to 0.36 m out when the point itself is taken.
const DELIVERED_NEAR_M: f64 = 0.4;

/// The first goal of `plan` that does not hold in the robot's scene after a run the tree
/// reports done: a delivered object not in its bin (or not near its point), or the robot not at
/// the place its last move was to. Goals a later action undoes (the object is picked again) are
/// not checked; objects the scene does not know (perception's names) are not either.
fn unmet_goal(ex: &Exec, plan: &crate::grounded_plan::Plan) -> Option<String> {
    use crate::grounded_plan::Action;
    let scene = ex.scene();
    let object_index = |name: &str| scene.objects().iter().position(|o| o.name == name);
    let moved_later = |k: usize, name: &str| {
        plan.actions[k + 1..].iter().any(|a| match a {
            Action::Pick { object } => object == name,
            Action::Deliver { items } => items.iter().any(|d| d.object == name),
            _ => false,
        })
    };
    for (k, action) in plan.actions.iter().enumerate() {
        let Action::Deliver { items } = action else { continue };
        for item in items.iter().filter(|d| !moved_later(k, &d.object)) {
            let Some(i) = object_index(&item.object) else { continue };
            let o = &scene.objects()[i];
            if o.held_by.is_some() {
                return Some(format!("`{}` is still in the gripper, not at {}", item.object, item.to.label));
            }
            match &item.to.bin {
                Some(bin) => {
                    let landed = scene.bin_of(i).map(|b| scene.bins()[b].name.clone());
                    if landed.as_deref() != Some(bin.as_str()) {
                        return Some(format!("`{}` is not in {bin} at the end of the run", item.object));
                    }
                }
                None => {
                    let d = Vec2::new(o.pose.x, o.pose.y).distance(Vec2::new(item.to.point[0], item.to.point[1]));
                    if d > DELIVERED_NEAR_M {
                        return Some(format!(
                            "`{}` lies {d:.2} m from {} at the end of the run",
                            item.object, item.to.label
                        ));
                    }
                }
            }
        }
    }
    let last_move = plan.actions.iter().rev().find_map(|a| match a {
        Action::GoTo { to, .. } | Action::Dock { at: to } => Some(Some(to)),
        Action::Wait { .. } | Action::Stop => None,
        _ => Some(None),
    });
    if let Some(Some(to)) = last_move {
        let p = ex.pose();
        let d = Vec2::new(p.x, p.y).distance(Vec2::new(to.point[0], to.point[1]));
        if d > AT_GOAL_M {
            return Some(format!("the robot stopped {d:.2} m from {}", to.label));
        }
    }
    None
}

/// Executes a grounded plan with `robot`: builds the behavior tree, ticks it under the safety
/// monitor and returns the report, and the robot for the next run. `command` and `spec` are
/// recorded in the report. This is what [`Session::run`](crate::Session::run) calls after
/// resolving; tests call it with plans built by hand.
#[allow(clippy::too_many_arguments)]
pub fn run_plan(
    robot: Box<dyn Robot>,
    command: &str,
    spec: &crate::spec::TaskSpec,
    plan: &crate::grounded_plan::Plan,
    options: &RunOptions,
    estop: &crate::report::EStop,
    observer: &mut dyn Observer,
) -> (crate::report::TaskReport, Box<dyn Robot>) {
    run_plan_perceiving(robot, command, spec, plan, options, estop, observer, &mut Vec::new())
}

/// [`run_plan`] with the perception model's object list: `perceived` is what perception knew
/// before the run and what it knows after it.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_plan_perceiving(
    robot: Box<dyn Robot>,
    command: &str,
    spec: &crate::spec::TaskSpec,
    plan: &crate::grounded_plan::Plan,
    options: &RunOptions,
    estop: &crate::report::EStop,
    observer: &mut dyn Observer,
    perceived: &mut Vec<crate::world_model::ObjectInfo>,
) -> (crate::report::TaskReport, Box<dyn Robot>) {
    let start_s = robot.time_s();
    let mut exec = Exec::new(robot, options, estop.clone());
    exec.perceived = perceived.clone();
    let shared: Shared = Arc::new(Mutex::new(exec));
    let built = {
        let mut ex = lock(&shared);
        crate::tree::build_xml(&mut ex, plan)
    };
    let (outcome, tree_xml) = match built {
        Err(reason) => (Outcome { success: false, failure: Some(reason) }, String::new()),
        Ok(xml) => match crate::tree::load(&shared, &xml) {
            Err(e) => (Outcome { success: false, failure: Some(format!("behavior tree: {e}")) }, xml),
            Ok((mut tree, exported, transitions)) => {
                let outcome = control_loop(&shared, &mut tree, &transitions, options, observer);
                (outcome, exported)
            }
        },
    };
    // Every tree leaf holding the shared state is gone with the tree: the state is ours again.
    let Ok(ex) = Arc::try_unwrap(shared).map(|m| m.into_inner().unwrap_or_else(|e| e.into_inner())) else {
        unreachable!("the behavior tree, the only other holder of the run's state, was dropped")
    };
    perceived.clone_from(&ex.perceived);
    // The tree says it finished; the world must agree before the report says so.
    let outcome = match (outcome.success, unmet_goal(&ex, plan)) {
        (true, Some(reason)) => Outcome { success: false, failure: Some(reason) },
        _ => outcome,
    };
    let sim_time_s = ex.now() - start_s;
    let failure_reason = outcome.failure.map(|f| {
        if ex.retries > 0 && !f.starts_with("cancelled") && !f.starts_with("emergency") {
            format!("{f} (gave up after {} recoveries)", ex.retries)
        } else {
            f
        }
    });
    let report = crate::report::TaskReport {
        command: command.to_string(),
        parsed: spec.clone(),
        success: outcome.success,
        failure_reason,
        sim_time_s,
        retries: ex.retries,
        safety_violations: ex.violations,
        safety_interventions: ex.interventions,
        distance_m: ex.distance_m,
        detection_s: ex.detection_s,
        planning_s: ex.planning_s,
        execution_s: (sim_time_s - ex.detection_s).max(0.0),
        model_source: if options.detector == Detector::Perception {
            crate::world_model::ModelSource::Perception
        } else {
            crate::world_model::ModelSource::GroundTruth
        },
        events: ex.events,
        tree_xml,
    };
    (report, ex.robot.into_inner())
}
