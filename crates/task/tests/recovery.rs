//! The replan-via-waypoint recovery, triggered: by an injected planner failure (it plans through
//! an intermediate waypoint and the task completes) and by a world set-up whose goal has no free
//! space (it tries bounded waypoints, then gives up with the reason).

use super::recoveries;
use ferrobot_task::{
    Action, Destination, EStop, Faults, NoObserver, Plan, RunOptions, TaskEvent, TaskReport, TaskSpec,
};

fn go_to(x: f64, y: f64) -> Plan {
    let to = Destination { label: format!("({x}, {y})"), point: [x, y], bin: None };
    Plan { actions: vec![Action::GoTo { to, follow_line: false }] }
}

fn logs(report: &TaskReport) -> Vec<String> {
    report
        .events
        .iter()
        .filter_map(|e| match e {
            TaskEvent::Log { message, .. } => Some(message.clone()),
            _ => None,
        })
        .collect()
}

#[test]
fn a_planner_failure_is_recovered_by_replanning_via_a_waypoint() {
    let mut world = crate::default_world(1).expect("default world");
    let faults = Faults::parse(&["planner-fail:1".to_string()]).expect("fault");
    let options = RunOptions { faults, ..RunOptions::default() };
    let report = crate::run_plan(
        &mut world,
        0,
        "go to (2, 2)",
        &TaskSpec { steps: vec![] },
        &go_to(2.0, 2.0),
        &options,
        &EStop::new(),
        &mut NoObserver,
    );
    let log = logs(&report);
    assert!(report.success, "{:?}\n{}", report.failure_reason, log.join("\n"));
    assert_eq!(recoveries(&report), ["replan_via_waypoint"]);
    assert_eq!(report.retries, 1);
    assert!(log.iter().any(|m| m.contains("(injected)")), "{log:?}");
    let via = log.iter().find(|m| m.starts_with("recovery: replanning via")).expect("the waypoint is logged");
    // The waypoint lies off the straight line, beside its middle: 0.6 m along the normal.
    let nums: Vec<f64> = via
        .trim_start_matches("recovery: replanning via (")
        .trim_end_matches(')')
        .split(", ")
        .map(|s| s.parse().unwrap())
        .collect();
    let mid = (1.45, 1.45);
    let off = (nums[0] - mid.0).hypot(nums[1] - mid.1);
    assert!((off - 0.6).abs() < 0.02, "waypoint {nums:?} is {off} m from the middle");
    let p = world.robots[0].pose;
    assert!((p.x - 2.0).hypot(p.y - 2.0) < 0.06, "arrived at {p:?}");
    assert_eq!(report.safety_violations, 0);
    assert_eq!(world.collisions(), 0);
}

#[test]
fn a_goal_inside_a_closed_pen_gets_bounded_waypoint_replans_then_a_reason() {
    // World set-up: four heavy boards close a 0.6 m pen round (1.6, 2.3). The inside is free
    // space, so the goal is on the map, but no path leads in.
    let mut world = crate::default_world(1).expect("default world");
    let (cx, cy) = (1.6, 2.3);
    let boards =
        [(cx - 0.35, cy, 0.1, 0.8), (cx + 0.35, cy, 0.1, 0.8), (cx, cy - 0.35, 0.8, 0.1), (cx, cy + 0.35, 0.8, 0.1)];
    for (k, (x, y, w, h)) in boards.into_iter().enumerate() {
        world.objects.push(ferrobot_sim::Object {
            name: format!("board_{k}"),
            kind: "board".into(),
            colour: [90, 90, 90],
            colour_name: Some("grey".into()),
            shape: ferrobot_sim::Shape::Box { width: w, height: h },
            pose: ferrobot_core::Pose2::new(x, y, 0.0),
            mass_kg: 20.0,
            graspable: false,
            held_by: None,
        });
    }
    world.refresh_objects();
    let start = world.robots[0].pose;
    let report = crate::run_plan(
        &mut world,
        0,
        "go to (1.6, 2.3)",
        &TaskSpec { steps: vec![] },
        &go_to(cx, cy),
        &RunOptions::default(),
        &EStop::new(),
        &mut NoObserver,
    );
    assert!(!report.success, "{:?}", logs(&report));
    assert_eq!(recoveries(&report), ["replan_via_waypoint"; 3], "{:?}", logs(&report));
    assert_eq!(report.retries, 3);
    let reason = report.failure_reason.unwrap_or_default();
    assert!(reason.contains("no path") && reason.ends_with("(gave up after 3 recoveries)"), "{reason}");
    assert_eq!(world.robots[0].pose, start, "nothing moved for a goal it cannot reach");
}
