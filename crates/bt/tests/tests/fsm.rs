//! The typed state machine, with the seed's pick-and-place robot as the worked example.

use ferrobot_bt::{FsmTransition, StateMachine, Unhandled};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Idle,
    Searching,
    Approaching,
    Grasping,
    Transporting,
    Placing,
    Error,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Event {
    StartTask,
    ObjectDetected,
    Timeout,
    ReachedTarget,
    LostTarget,
    GraspSuccess,
    GraspFail,
    ReachedPlace,
    DroppedObject,
    PlaceSuccess,
    PlaceFail,
    Reset,
}

#[derive(Debug, Default)]
struct Robot {
    grasp_failures: u32,
    grasped: bool,
    log: Vec<String>,
}

/// After three grasp failures the robot gives up (the seed's `error_count >= 3`).
const MAX_GRASP_FAILURES: u32 = 3;

fn pick_and_place() -> StateMachine<State, Event, Robot> {
    use Event::*;
    use State::*;
    let mut fsm = StateMachine::new(Idle, Robot::default());
    fsm.add(FsmTransition::new(Idle, StartTask, Searching))
        .add(FsmTransition::new(Searching, ObjectDetected, Approaching))
        .add(FsmTransition::new(Searching, Timeout, Error))
        .add(FsmTransition::new(Approaching, ReachedTarget, Grasping))
        .add(FsmTransition::new(Approaching, LostTarget, Searching))
        .add(
            FsmTransition::new(Grasping, GraspSuccess, Transporting)
                .action("grasped = true", |r: &mut Robot| r.grasped = true),
        )
        .add(
            FsmTransition::new(Grasping, GraspFail, Approaching)
                .guard("failures < 2", |r: &Robot| r.grasp_failures + 1 < MAX_GRASP_FAILURES)
                .action("failures += 1", |r: &mut Robot| r.grasp_failures += 1),
        )
        .add(
            FsmTransition::new(Grasping, GraspFail, Error)
                .guard("failures >= 2", |r: &Robot| r.grasp_failures + 1 >= MAX_GRASP_FAILURES)
                .action("failures += 1", |r: &mut Robot| r.grasp_failures += 1),
        )
        .add(FsmTransition::new(Transporting, ReachedPlace, Placing))
        .add(
            FsmTransition::new(Transporting, DroppedObject, Searching)
                .action("grasped = false", |r: &mut Robot| r.grasped = false),
        )
        .add(FsmTransition::new(Placing, PlaceSuccess, Idle).action("release", |r: &mut Robot| r.grasped = false))
        .add(FsmTransition::new(Placing, PlaceFail, Grasping))
        .add(FsmTransition::new(Error, Reset, Idle).action("failures = 0", |r: &mut Robot| r.grasp_failures = 0));
    fsm.on_entry(Grasping, |r: &mut Robot| r.log.push("enter Grasping".into()));
    fsm.on_exit(Grasping, |r: &mut Robot| r.log.push("exit Grasping".into()));
    fsm
}

#[test]
fn pick_and_place_retries_after_a_grasp_failure_and_completes() {
    use Event::*;
    use State::*;
    let mut fsm = pick_and_place();
    let events =
        [StartTask, ObjectDetected, ReachedTarget, GraspFail, ReachedTarget, GraspSuccess, ReachedPlace, PlaceSuccess];
    let states: Vec<State> = events.iter().map(|e| fsm.fire(*e).unwrap()).collect();
    assert_eq!(states, [Searching, Approaching, Grasping, Approaching, Grasping, Transporting, Placing, Idle]);
    assert_eq!(fsm.context().grasp_failures, 1);
    assert!(!fsm.context().grasped);
    assert_eq!(fsm.history().len(), 8);
    assert!(fsm.unhandled().is_empty());
}

#[test]
fn third_grasp_failure_goes_to_error_and_reset_recovers() {
    use Event::*;
    use State::*;
    let mut fsm = pick_and_place();
    for e in [StartTask, ObjectDetected, ReachedTarget, GraspFail, ReachedTarget, GraspFail, ReachedTarget] {
        fsm.fire(e).unwrap();
    }
    assert_eq!(fsm.fire(GraspFail), Ok(Error));
    assert_eq!(fsm.context().grasp_failures, 3);
    assert_eq!(fsm.fire(Reset), Ok(Idle));
    assert_eq!(fsm.context().grasp_failures, 0);
}

#[test]
fn unhandled_events_are_reported_and_the_state_is_kept() {
    let mut fsm = pick_and_place();
    let u = fsm.fire(Event::GraspSuccess).unwrap_err();
    assert_eq!(u, Unhandled { state: State::Idle, event: Event::GraspSuccess, guarded: false });
    assert_eq!(*fsm.state(), State::Idle);
    assert_eq!(fsm.unhandled(), [u]);
}

#[test]
fn a_false_guard_is_reported_as_guarded() {
    let mut fsm = StateMachine::new(State::Idle, 0u32);
    fsm.add(FsmTransition::new(State::Idle, Event::StartTask, State::Searching).guard("ready", |n: &u32| *n > 0));
    let u = fsm.fire(Event::StartTask).unwrap_err();
    assert!(u.guarded);
    *fsm.context_mut() = 1;
    assert_eq!(fsm.fire(Event::StartTask), Ok(State::Searching));
}

#[test]
fn exit_then_action_then_entry() {
    let mut fsm = StateMachine::new(State::Idle, Vec::<&str>::new());
    fsm.add(
        FsmTransition::new(State::Idle, Event::StartTask, State::Idle)
            .action("act", |v: &mut Vec<&str>| v.push("action")),
    );
    fsm.on_exit(State::Idle, |v: &mut Vec<&str>| v.push("exit"));
    fsm.on_entry(State::Idle, |v: &mut Vec<&str>| v.push("entry"));
    fsm.fire(Event::StartTask).unwrap();
    // A self-transition leaves and re-enters the state.
    assert_eq!(*fsm.context(), ["exit", "action", "entry"]);
}

#[test]
fn entry_and_exit_actions_run_on_each_visit() {
    use Event::*;
    let mut fsm = pick_and_place();
    for e in [StartTask, ObjectDetected, ReachedTarget, GraspFail, ReachedTarget] {
        fsm.fire(e).unwrap();
    }
    assert_eq!(fsm.context().log, ["enter Grasping", "exit Grasping", "enter Grasping"]);
}

#[test]
fn transition_table_prints_and_draws() {
    let fsm = pick_and_place();
    let table = fsm.table();
    assert_eq!(table.len(), 13);
    assert_eq!(table[6].guard, "failures < 2");
    let markdown = fsm.table_markdown();
    assert!(markdown.contains("| Grasping | GraspFail | failures >= 2 | failures += 1 | Error |"), "{markdown}");
    let dot = fsm.to_dot();
    assert!(
        dot.contains("\"Grasping\" -> \"Approaching\" [label=\"GraspFail [failures < 2] / failures += 1\"];"),
        "{dot}"
    );
    assert!(dot.contains("\"Idle\" [label=\"Idle\", style=bold];"));
}
