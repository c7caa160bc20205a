//! Executing hand-built plans in the default world: deliveries, navigation, recovery under
//! injected faults, determinism, e-stop and cancellation.

use super::recoveries;
use ferrobot_task::{
    Action, Delivery, Destination, EStop, Faults, NoObserver, Plan, RunOptions, TaskEvent, TaskReport, TaskSpec,
};

fn bin(world: &ferrobot_sim::World, name: &str) -> Destination {
    let b = world.bins.iter().find(|b| b.name == name).expect("bin");
    Destination { label: name.into(), point: [b.pose.x, b.pose.y], bin: Some(name.into()) }
}

fn deliver(objects: &[(&str, &str)]) -> (ferrobot_sim::World, Plan) {
    let world = crate::default_world(1).expect("default world");
    let items = objects.iter().map(|(o, b)| Delivery { object: (*o).into(), to: bin(&world, b) }).collect();
    (world, Plan { actions: vec![Action::Deliver { items }] })
}

fn run(world: &mut ferrobot_sim::World, plan: &Plan, options: &RunOptions) -> TaskReport {
    crate::run_plan(world, 0, "", &TaskSpec { steps: vec![] }, plan, options, &EStop::new(), &mut NoObserver)
}

fn logs(report: &TaskReport) -> Vec<String> {
    report
        .events
        .iter()
        .filter_map(|e| match e {
            TaskEvent::Log { t_s, message } => Some(format!("{t_s:.2} {message}")),
            TaskEvent::Recovery { t_s, kind, cause } => Some(format!("{t_s:.2} RECOVERY {kind}: {cause}")),
            _ => None,
        })
        .collect()
}

#[test]
fn delivers_the_red_ball_to_the_red_bin() {
    let (mut world, plan) = deliver(&[("red_ball", "red_bin")]);
    let report = run(&mut world, &plan, &RunOptions::default());
    assert!(report.success, "{:?}\n{}", report.failure_reason, logs(&report).join("\n"));
    let ball = world.object_index("red_ball").unwrap();
    assert_eq!(world.bin_of(ball).map(|b| world.bins[b].name.as_str()), Some("red_bin"));
    assert_eq!(report.safety_violations, 0);
    assert_eq!(world.collisions(), 0);
    assert!(report.tree_xml.contains("<Pick"), "{}", report.tree_xml);
    assert!(report.sim_time_s < 60.0, "{}", report.sim_time_s);
}

fn with_faults(specs: &[&str]) -> RunOptions {
    let specs: Vec<String> = specs.iter().map(|s| s.to_string()).collect();
    RunOptions { faults: Faults::parse(&specs).expect("faults"), ..RunOptions::default() }
}

#[test]
fn detector_misses_are_recovered_from_other_viewpoints() {
    let (mut world, plan) = deliver(&[("red_ball", "red_bin")]);
    let report = run(&mut world, &plan, &with_faults(&["detector-miss:2"]));
    assert!(report.success, "{:?}\n{}", report.failure_reason, logs(&report).join("\n"));
    assert_eq!(recoveries(&report), ["other_viewpoint", "other_viewpoint"]);
    assert_eq!(report.retries, 2);
    assert!(report.detection_s > 0.0);
}

#[test]
fn a_grasp_that_fails_twice_is_retried_from_other_angles() {
    let (mut world, plan) = deliver(&[("blue_ball", "blue_bin")]);
    let report = run(&mut world, &plan, &with_faults(&["grasp-fail:2"]));
    assert!(report.success, "{:?}\n{}", report.failure_reason, logs(&report).join("\n"));
    assert_eq!(recoveries(&report), ["regrasp_other_angle", "regrasp_other_angle"]);
    assert_eq!(report.safety_violations, 0);
}

#[test]
fn a_blocked_corridor_is_driven_round_after_backing_away_and_marking_the_map() {
    let (mut world, plan) = deliver(&[("yellow_dumbbell", "yellow_bin")]);
    let report = run(&mut world, &plan, &with_faults(&["block-corridor"]));
    assert!(report.success, "{:?}\n{}", report.failure_reason, logs(&report).join("\n"));
    assert!(world.objects.iter().any(|o| o.name == "blocker"), "the fault put an obstacle in the world");
    assert!(recoveries(&report).iter().any(|k| k == "back_away_and_replan"), "{:?}", recoveries(&report));
    assert!(logs(&report).iter().any(|l| l.contains("marked")));
    assert_eq!(report.safety_violations, 0);
}

#[test]
fn a_force_trip_releases_and_retries_with_a_lower_grip_force() {
    let (mut world, plan) = deliver(&[("green_cube", "green_bin")]);
    let report = run(&mut world, &plan, &with_faults(&["force-limit:1"]));
    assert!(report.success, "{:?}\n{}", report.failure_reason, logs(&report).join("\n"));
    assert_eq!(recoveries(&report), ["release_lower_force"]);
    assert!(
        report.events.iter().any(|e| matches!(e, TaskEvent::Intervention { action, .. } if action == "force_trip"))
    );
}

#[test]
fn every_fault_at_once_still_completes() {
    let (mut world, plan) = deliver(&[("red_cube", "red_bin"), ("blue_book", "blue_bin")]);
    let report =
        run(&mut world, &plan, &with_faults(&["detector-miss:1", "grasp-fail:1", "block-corridor", "force-limit:1"]));
    assert!(report.success, "{:?}\n{}", report.failure_reason, logs(&report).join("\n"));
    let kinds = recoveries(&report);
    for k in ["other_viewpoint", "regrasp_other_angle", "release_lower_force"] {
        assert!(kinds.iter().any(|x| x == k), "{k} missing from {kinds:?}");
    }
    assert_eq!(report.retries as usize, kinds.len());
}

#[test]
fn a_crate_is_not_picked_and_the_reason_says_why() {
    let world0 = crate::default_world(1).unwrap();
    let mut world = world0.clone();
    let plan = Plan { actions: vec![Action::Pick { object: "crate".into() }] };
    let report = run(&mut world, &plan, &RunOptions::default());
    assert!(!report.success);
    let reason = report.failure_reason.clone().unwrap_or_default();
    assert!(reason.contains("not graspable"), "{reason}");
    assert_eq!(report.retries, 0, "no recovery applies to an object that cannot be grasped");
}

#[test]
fn the_same_seed_gives_the_same_report_bytes() {
    let once = || {
        let (mut world, plan) = deliver(&[("red_ball", "red_bin"), ("green_cube", "green_bin")]);
        let options = RunOptions { measure_wall_clock: false, ..with_faults(&["detector-miss:1"]) };
        serde_json::to_string(&run(&mut world, &plan, &options)).unwrap()
    };
    assert_eq!(once(), once());
}

#[test]
fn multi_object_deliveries_follow_the_value_minus_distance_order() {
    let (mut world, plan) =
        deliver(&[("red_ball", "red_bin"), ("blue_ball", "blue_bin"), ("yellow_dumbbell", "yellow_bin")]);
    let report = run(&mut world, &plan, &RunOptions::default());
    assert!(report.success, "{:?}", report.failure_reason);
    assert_eq!(world.sorted_count(), 3);
    let order = logs(&report).into_iter().find(|l| l.contains("delivery order")).expect("order logged");
    // The dumbbell is worth 100, the balls 50: it goes first.
    assert!(order.contains("delivery order yellow_dumbbell"), "{order}");
}

#[test]
fn follows_the_floor_lines_and_docks() {
    let mut world = crate::default_world(2).unwrap();
    let graph = world.line_graph.clone();
    let n = |name: &str| {
        let i = graph.node(name).unwrap();
        let p = graph.nodes[i].position;
        Destination { label: name.into(), point: [p.x, p.y], bin: None }
    };
    let plan = Plan {
        actions: vec![
            Action::GoTo { to: n("n2"), follow_line: true },
            Action::Wait { seconds: 1.0 },
            Action::Dock { at: n("dock") },
        ],
    };
    let report = run(&mut world, &plan, &RunOptions::default());
    assert!(report.success, "{:?}\n{}", report.failure_reason, logs(&report).join("\n"));
    let dock = n("dock").point;
    let p = world.robots[0].pose;
    assert!((p.x - dock[0]).hypot(p.y - dock[1]) < 0.06, "docked at ({}, {})", p.x, p.y);
    assert!(report.tree_xml.contains("FollowLine") && report.tree_xml.contains("Dock"));
    assert!(report.events.iter().any(|e| matches!(e, TaskEvent::Transition { .. })));
}

struct CancelAfter(u32);

impl ferrobot_task::Observer for CancelAfter {
    fn on_step(&mut self, _robot: &dyn ferrobot_core::robot::Robot) {
        self.0 = self.0.saturating_sub(1);
    }
    fn cancelled(&mut self) -> bool {
        self.0 == 0
    }
}

#[test]
fn an_observer_can_cancel_a_run() {
    let (mut world, plan) = deliver(&[("blue_ball", "blue_bin")]);
    let report = crate::run_plan(
        &mut world,
        0,
        "",
        &TaskSpec { steps: vec![] },
        &plan,
        &RunOptions::default(),
        &EStop::new(),
        &mut CancelAfter(40),
    );
    assert!(!report.success);
    assert_eq!(report.failure_reason.as_deref(), Some("cancelled"));
    assert!(report.sim_time_s <= 40.0 * 0.05 + 1e-9);
}

struct PressAfter(u32, EStop, Vec<f64>);

impl ferrobot_task::Observer for PressAfter {
    fn on_step(&mut self, robot: &dyn ferrobot_core::robot::Robot) {
        let world = crate::robot_world(robot);
        self.0 = self.0.saturating_sub(1);
        if self.0 == 0 {
            self.1.press();
        }
        self.2.push(world.robots[0].commanded.vx.abs() + world.robots[0].commanded.omega.abs());
    }
}

#[test]
fn the_emergency_stop_ends_the_run_and_stays_latched() {
    let (mut world, plan) = deliver(&[("blue_ball", "blue_bin")]);
    let estop = EStop::new();
    let mut observer = PressAfter(100, estop.clone(), Vec::new());
    let report = crate::run_plan(
        &mut world,
        0,
        "",
        &TaskSpec { steps: vec![] },
        &plan,
        &RunOptions::default(),
        &estop,
        &mut observer,
    );
    assert_eq!(report.failure_reason.as_deref(), Some("emergency stop"));
    assert!(observer.2[98] > 0.0, "it was moving before the stop");
    assert_eq!(observer.2.len(), 100, "no step ran after the stop was pressed");
    assert_eq!(world.robots[0].external.map(|c| (c.vx, c.omega)), Some((0.0, 0.0)), "the last command is stop");
    assert!(estop.is_pressed(), "latched until reset");
    let again = crate::run_plan(
        &mut world,
        0,
        "",
        &TaskSpec { steps: vec![] },
        &plan,
        &RunOptions::default(),
        &estop,
        &mut NoObserver,
    );
    assert_eq!(again.failure_reason.as_deref(), Some("emergency stop"));
    assert_eq!(again.sim_time_s, 0.0);
}

#[test]
fn the_camera_detector_sees_objects_by_colour_segmentation() {
    for (object, bin_name) in [
        ("red_ball", "red_bin"),
        ("blue_book", "blue_bin"),
        ("green_cube", "green_bin"),
        ("yellow_dumbbell", "yellow_bin"),
    ] {
        let (mut world, plan) = deliver(&[(object, bin_name)]);
        let options = RunOptions { detector: ferrobot_task::Detector::Camera, ..RunOptions::default() };
        let report = run(&mut world, &plan, &options);
        assert!(report.success, "{object}: {:?}\n{}", report.failure_reason, logs(&report).join("\n"));
        assert!(logs(&report).iter().any(|l| l.contains("camera:")), "{object}");
    }
}

/// Collects the planning times an observer hears of.
#[derive(Default)]
struct Plans(Vec<f64>);

impl ferrobot_task::Observer for Plans {
    fn on_planned(&mut self, seconds: f64) {
        self.0.push(seconds);
    }
}

#[test]
fn the_observer_hears_each_planning_time_and_they_add_up_to_the_reports() {
    let (mut world, plan) = deliver(&[("red_ball", "red_bin")]);
    let mut plans = Plans::default();
    let report = crate::run_plan(
        &mut world,
        0,
        "",
        &TaskSpec { steps: vec![] },
        &plan,
        &RunOptions::default(),
        &EStop::new(),
        &mut plans,
    );
    assert!(report.success, "{:?}", report.failure_reason);
    assert!(plans.0.len() >= 2, "to the ball and to the bin: {:?}", plans.0);
    assert_eq!(plans.0.iter().sum::<f64>(), report.planning_s, "the same times, added in the same order");
    let (mut world, plan) = deliver(&[("red_ball", "red_bin")]);
    let mut unmeasured = Plans::default();
    let options = RunOptions { measure_wall_clock: false, ..RunOptions::default() };
    crate::run_plan(&mut world, 0, "", &TaskSpec { steps: vec![] }, &plan, &options, &EStop::new(), &mut unmeasured);
    assert_eq!(unmeasured.0, Vec::<f64>::new(), "no wall clock, no times");
}
