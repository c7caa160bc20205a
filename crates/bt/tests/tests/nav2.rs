//! Nav2's control nodes, pinned to nav2_behavior_tree's sources and docs.

use super::common::{Harness, spec_for, wrap};
use ferrobot_bt::NodeStatus::{Failure, Running, Success};
use ferrobot_bt::{BehaviorTreeFactory, Blackboard, Clock, TransitionRecorder, register_nav2_nodes};

fn nav2_harness(body: &str, mocks: &[(&str, &str)]) -> Harness {
    let spec = spec_for(mocks);
    let mut factory = BehaviorTreeFactory::new();
    register_nav2_nodes(&mut factory);
    spec.install(&mut factory);
    factory.register_behavior_tree_from_text(&wrap(body)).unwrap();
    let mut tree = factory.create_tree_with("T", Blackboard::new(), Clock::manual()).unwrap();
    let log = TransitionRecorder::new();
    tree.add_logger(Box::new(log.clone()));
    Harness { tree, log, spec }
}

const S: &str = r#"["SUCCESS"]"#;

#[test]
fn pipeline_sequence_re_ticks_earlier_children_while_a_later_one_runs() {
    let mut h = nav2_harness(
        "<PipelineSequence><A/><B/><C/></PipelineSequence>",
        &[("A", S), ("B", r#"[{"running_ticks": 9}]"#), ("C", r#"[{"running_ticks": 2}]"#)],
    );
    // B keeps RUNNING; once C was reached, B's RUNNING no longer stops the walk.
    assert_eq!(h.ticks(2), [Running, Running]);
    assert_eq!(h.activations("A"), 2);
    assert_eq!(h.activations("C"), 0, "C is reached only after B finished once");
}

#[test]
fn pipeline_sequence_fails_and_halts_everything_on_a_failure() {
    let mut h = nav2_harness(
        "<PipelineSequence><A/><B/></PipelineSequence>",
        &[("A", r#"["SUCCESS", "FAILURE"]"#), ("B", r#"[{"running_ticks": 9}]"#)],
    );
    assert_eq!(h.ticks(2), [Running, Failure]);
    assert_eq!(h.halts("B"), 1);
}

#[test]
fn recovery_node_retries_the_action_after_each_successful_recovery() {
    let mut h = nav2_harness(
        r#"<RecoveryNode number_of_retries="2"><Act/><Fix/></RecoveryNode>"#,
        &[("Act", r#"["FAILURE", "FAILURE", "SUCCESS"]"#), ("Fix", S)],
    );
    assert_eq!(h.tick(), Success);
    assert_eq!((h.activations("Act"), h.activations("Fix")), (3, 2));
}

#[test]
fn recovery_node_fails_when_retries_are_exhausted() {
    let mut h = nav2_harness(
        r#"<RecoveryNode number_of_retries="1"><Act/><Fix/></RecoveryNode>"#,
        &[("Act", r#"["FAILURE"]"#), ("Fix", S)],
    );
    assert_eq!(h.tick(), Failure);
    assert_eq!((h.activations("Act"), h.activations("Fix")), (2, 1));
}

#[test]
fn recovery_node_fails_when_the_recovery_fails() {
    let mut h = nav2_harness(
        r#"<RecoveryNode number_of_retries="5"><Act/><Fix/></RecoveryNode>"#,
        &[("Act", r#"["FAILURE"]"#), ("Fix", r#"["FAILURE"]"#)],
    );
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.activations("Act"), 1);
}

#[test]
fn round_robin_resumes_after_the_child_that_last_finished() {
    let mut h = nav2_harness("<RoundRobin><A/><B/><C/></RoundRobin>", &[("A", S), ("B", S), ("C", S)]);
    assert_eq!(h.ticks(4), [Success, Success, Success, Success]);
    assert_eq!((h.activations("A"), h.activations("B"), h.activations("C")), (2, 1, 1));
}

#[test]
fn round_robin_fails_only_when_every_child_fails() {
    let mut h = nav2_harness(
        "<RoundRobin><A/><B/></RoundRobin>",
        &[("A", r#"["FAILURE"]"#), ("B", r#"["FAILURE", "SUCCESS"]"#)],
    );
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.tick(), Success);
}

#[test]
fn rate_controller_ticks_its_child_at_most_hz_times_per_second() {
    let mut h = nav2_harness(r#"<RateController hz="2"><A/></RateController>"#, &[("A", S)]);
    // The first tick always reaches the child; then only when 0.5 s have passed.
    assert_eq!(h.tick(), Success);
    h.advance_ms(100);
    assert_eq!(h.tick(), Success, "a new activation after IDLE restarts the period");
    let mut h = nav2_harness(
        r#"<PipelineSequence><RateController hz="2"><A/></RateController><B/></PipelineSequence>"#,
        &[("A", S), ("B", r#"[{"running_ticks": 100}]"#)],
    );
    for _ in 0..10 {
        h.tick();
        h.advance_ms(100);
    }
    // Ticks at t = 0.0, 0.1, …, 0.9 s at 2 Hz: the child runs at 0.0 s and 0.5 s only.
    assert_eq!(h.activations("A"), 2);
}
