//! The perception world model: objects come only from camera detections, and Find searches
//! viewpoints until what was asked for is seen.

use ferrobot_task::{Detector, ModelSource, NoObserver, RunOptions, Session, TaskEvent};

/// How close a detection's position must be to the simulated object's (m): the top-down
/// window's 0.5 cm pixels, plus the robot's pose noise.
const POSITION_TOLERANCE_M: f64 = 0.05;

fn options() -> RunOptions {
    RunOptions { detector: Detector::Perception, measure_wall_clock: false, seed: 1, ..RunOptions::default() }
}

fn find(session: &mut Session, command: &str) -> ferrobot_task::TaskReport {
    let spec = session.parse(command).expect("understood");
    session.run(command, &spec, &options(), &mut NoObserver)
}

#[test]
fn finds_the_blue_cube_with_ground_truth_off() {
    let mut session = crate::session(crate::default_world(1).expect("world"));
    assert!(session.perception_model().objects.is_empty(), "perception starts knowing no objects");
    let report = find(&mut session, "find the blue cube");
    assert!(report.success, "{:?}", report.failure_reason);
    assert_eq!(report.model_source, ModelSource::Perception);
    assert_eq!(report.safety_violations, 0);
    let model = session.perception_model();
    assert_eq!(model.source, ModelSource::Perception);
    let cube = model
        .objects
        .iter()
        .find(|o| o.colour.as_deref() == Some("blue") && o.kind == "cube")
        .expect("a blue cube in the perception model");
    let truth = crate::world(&session).objects.iter().find(|o| o.name == "blue_cube").expect("blue_cube");
    let error = (cube.position[0] - truth.pose.x).hypot(cube.position[1] - truth.pose.y);
    assert!(
        error <= POSITION_TOLERANCE_M,
        "detected at {:?}, true ({}, {})",
        cube.position,
        truth.pose.x,
        truth.pose.y
    );
    assert!(cube.name.starts_with("seen_"), "perception names what it saw itself: {}", cube.name);
}

#[test]
fn an_unseen_object_is_searched_for() {
    let mut session = crate::session(crate::default_world(1).expect("world"));
    assert!(find(&mut session, "find the blue cube").success);
    let before = session.perception_model();
    let is_green_cube = |o: &ferrobot_task::ObjectInfo| o.colour.as_deref() == Some("green") && o.kind == "cube";
    assert!(!before.objects.iter().any(is_green_cube), "the green cube is out of view on the way to the blue one");
    let report = find(&mut session, "look for the green cube");
    assert!(report.success, "{:?}", report.failure_reason);
    assert_eq!(report.model_source, ModelSource::Perception);
    let searched =
        report.events.iter().any(|e| matches!(e, TaskEvent::Log { message, .. } if message.starts_with("search for")));
    assert!(searched, "it went looking");
    assert!(report.distance_m > 0.5, "it drove to other viewpoints ({} m)", report.distance_m);
    let model = session.perception_model();
    let cube = model.objects.iter().find(|o| is_green_cube(o)).expect("now perceived");
    let truth = crate::world(&session).objects.iter().find(|o| o.name == "green_cube").expect("green_cube");
    let error = (cube.position[0] - truth.pose.x).hypot(cube.position[1] - truth.pose.y);
    assert!(error <= POSITION_TOLERANCE_M, "detected at {:?}", cube.position);
    // What was seen before is kept: the blue cube is still in the model.
    assert!(model.objects.iter().any(|o| o.colour.as_deref() == Some("blue") && o.kind == "cube"));
}

#[test]
fn same_seed_same_report() {
    let run = || {
        let mut session = crate::session(crate::default_world(3).expect("world"));
        let report = find(&mut session, "find the blue cube");
        serde_json::to_string(&report).expect("json")
    };
    assert_eq!(run(), run());
}

#[test]
fn a_perceived_object_can_be_picked_through_the_simulator() {
    let mut session = crate::session(crate::default_world(1).expect("world"));
    // Nothing seen yet: a pick has nothing to act on, and says so without moving.
    let spec = session.parse("pick up the blue cube").expect("understood");
    let report = session.run("pick up the blue cube", &spec, &options(), &mut NoObserver);
    assert!(!report.success);
    assert!(report.failure_reason.as_deref().is_some_and(|r| r.contains("can't see")), "{:?}", report.failure_reason);
    assert_eq!(report.model_source, ModelSource::Perception);
    let report = find(&mut session, "find the blue cube");
    assert!(report.success, "{:?}", report.failure_reason);
    let report = find(&mut session, "pick up the blue cube");
    assert!(report.success, "{:?}", report.failure_reason);
    assert_eq!(report.model_source, ModelSource::Perception);
    let held = crate::world(&session).robots[0]
        .arm
        .and_then(|a| a.held)
        .map(|i| crate::world(&session).objects[i].name.clone());
    assert_eq!(held.as_deref(), Some("blue_cube"));
}
