//! Decorators, pinned to BT.CPP 4.x's documented behaviour.

use super::common::harness;
use ferrobot_bt::NodeStatus::{Failure, Idle, Running, Skipped, Success};
use ferrobot_bt::{SharedQueue, Value};
use std::time::Duration;

const S: &str = r#"["SUCCESS"]"#;
const F: &str = r#"["FAILURE"]"#;

fn running(ticks: u32) -> String {
    format!(r#"[{{"running_ticks": {ticks}, "status": "SUCCESS"}}]"#)
}

#[test]
fn inverter_turns_success_into_failure() {
    let mut h = harness("<Inverter><A/></Inverter>", &[("A", S)]);
    assert_eq!(h.tick(), Failure);
}

#[test]
fn inverter_turns_failure_into_success() {
    let mut h = harness("<Inverter><A/></Inverter>", &[("A", F)]);
    assert_eq!(h.tick(), Success);
}

#[test]
fn inverter_passes_running_through() {
    let mut h = harness("<Inverter><A/></Inverter>", &[("A", &running(1))]);
    assert_eq!(h.ticks(2), [Running, Failure]);
}

#[test]
fn inverter_passes_skipped_through() {
    let mut h = harness(r#"<Inverter><A _skipIf="true"/></Inverter>"#, &[("A", S)]);
    assert_eq!(h.tick(), Skipped);
}

#[test]
fn force_success_hides_a_failure() {
    let mut h = harness("<ForceSuccess><A/></ForceSuccess>", &[("A", F)]);
    assert_eq!(h.tick(), Success);
}

#[test]
fn force_failure_hides_a_success() {
    let mut h = harness("<ForceFailure><A/></ForceFailure>", &[("A", S)]);
    assert_eq!(h.tick(), Failure);
}

#[test]
fn force_success_passes_running_through() {
    let mut h = harness("<ForceSuccess><A/></ForceSuccess>", &[("A", &running(2))]);
    assert_eq!(h.ticks(3), [Running, Running, Success]);
}

#[test]
fn decorators_reset_their_child_after_completion() {
    let mut h = harness("<ForceFailure><A/></ForceFailure>", &[("A", S)]);
    h.tick();
    assert_eq!(h.status_of("A"), Idle);
}

// ---- Repeat ----

#[test]
fn repeat_runs_a_successful_child_num_cycles_times_yielding_between_cycles() {
    let mut h = harness(r#"<Repeat num_cycles="3"><A/></Repeat>"#, &[("A", S)]);
    assert_eq!(h.ticks(3), [Running, Running, Success]);
    assert_eq!(h.activations("A"), 3);
}

#[test]
fn repeat_completes_within_one_tick_once_call() {
    let mut h = harness(r#"<Repeat num_cycles="3"><A/></Repeat>"#, &[("A", S)]);
    assert_eq!(h.tree.tick_once().unwrap(), Success);
    assert_eq!(h.activations("A"), 3);
}

#[test]
fn repeat_stops_at_the_first_failure_and_resets_its_count() {
    let mut h = harness(r#"<Repeat num_cycles="2"><A/></Repeat>"#, &[("A", r#"["SUCCESS", "FAILURE", "SUCCESS"]"#)]);
    assert_eq!(h.ticks(2), [Running, Failure]);
    // The count restarted: two more successes are needed.
    assert_eq!(h.ticks(2), [Running, Success]);
}

#[test]
fn repeat_minus_one_repeats_forever() {
    let mut h = harness(r#"<Repeat num_cycles="-1"><A/></Repeat>"#, &[("A", S)]);
    assert!(h.ticks(20).iter().all(|s| *s == Running));
    assert_eq!(h.activations("A"), 20);
}

#[test]
fn repeat_zero_cycles_succeeds_without_ticking_the_child() {
    let mut h = harness(r#"<Repeat num_cycles="0"><A/></Repeat>"#, &[("A", S)]);
    assert_eq!(h.tick(), Success);
    assert_eq!(h.activations("A"), 0);
}

#[test]
fn repeat_without_num_cycles_fails_at_tick_naming_the_port() {
    let mut h = harness("<Repeat><A/></Repeat>", &[("A", S)]);
    let error = h.tree.tick_once().unwrap_err().to_string();
    assert_eq!(error, "node `Repeat`: port `num_cycles`: not set in the XML and has no default");
}

#[test]
fn repeat_keeps_ticking_a_running_child() {
    let mut h = harness(r#"<Repeat num_cycles="2"><A/></Repeat>"#, &[("A", &running(1))]);
    // The second cycle starts in the same tick as the first one ends: no yield after a child
    // that was already RUNNING (BT.CPP yields only after a child that started this tick).
    assert_eq!(h.ticks(3), [Running, Running, Success]);
    assert_eq!(h.activations("A"), 2);
}

// ---- RetryUntilSuccessful ----

#[test]
fn retry_until_successful_retries_failures() {
    let mut h = harness(
        r#"<RetryUntilSuccessful num_attempts="3"><A/></RetryUntilSuccessful>"#,
        &[("A", r#"["FAILURE", "FAILURE", "SUCCESS"]"#)],
    );
    assert_eq!(h.ticks(3), [Running, Running, Success]);
    assert_eq!(h.activations("A"), 3);
}

#[test]
fn retry_until_successful_gives_up_after_num_attempts() {
    let mut h = harness(r#"<RetryUntilSuccessful num_attempts="3"><A/></RetryUntilSuccessful>"#, &[("A", F)]);
    assert_eq!(h.tree.tick_once().unwrap(), Failure);
    assert_eq!(h.activations("A"), 3);
}

#[test]
fn retry_until_successful_resets_its_count_after_success() {
    let mut h = harness(
        r#"<RetryUntilSuccessful num_attempts="2"><A/></RetryUntilSuccessful>"#,
        &[("A", r#"["FAILURE", "SUCCESS", "FAILURE", "SUCCESS"]"#)],
    );
    assert_eq!(h.tree.tick_once().unwrap(), Success);
    assert_eq!(h.tree.tick_once().unwrap(), Success);
    assert_eq!(h.activations("A"), 4);
}

#[test]
fn retry_until_successful_minus_one_retries_forever() {
    let mut h = harness(r#"<RetryUntilSuccessful num_attempts="-1"><A/></RetryUntilSuccessful>"#, &[("A", F)]);
    assert!(h.ticks(10).iter().all(|s| *s == Running));
}

#[test]
fn retry_until_successful_passes_running_through() {
    let mut h = harness(r#"<RetryUntilSuccessful num_attempts="2"><A/></RetryUntilSuccessful>"#, &[("A", &running(1))]);
    assert_eq!(h.ticks(2), [Running, Success]);
}

// ---- KeepRunningUntilFailure ----

#[test]
fn keep_running_until_failure_turns_success_into_running() {
    let mut h = harness(
        "<KeepRunningUntilFailure><A/></KeepRunningUntilFailure>",
        &[("A", r#"["SUCCESS", "SUCCESS", "FAILURE"]"#)],
    );
    assert_eq!(h.ticks(3), [Running, Running, Failure]);
}

// ---- Timeout / Delay / Sleep ----

#[test]
fn timeout_halts_a_child_that_runs_too_long() {
    let mut h = harness(r#"<Timeout msec="100"><A/></Timeout>"#, &[("A", &running(1000))]);
    assert_eq!(h.tick(), Running);
    h.advance_ms(99);
    assert_eq!(h.tick(), Running);
    h.advance_ms(1);
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.halts("A"), 1);
}

#[test]
fn timeout_returns_the_child_result_when_it_finishes_in_time() {
    let mut h = harness(r#"<Timeout msec="100"><A/></Timeout>"#, &[("A", &running(2))]);
    assert_eq!(h.ticks(3), [Running, Running, Success]);
    assert_eq!(h.halts("A"), 0);
}

#[test]
fn timeout_restarts_its_timer_on_the_next_activation() {
    let mut h = harness(r#"<Timeout msec="100"><A/></Timeout>"#, &[("A", &running(1000))]);
    h.tick();
    h.advance_ms(100);
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.tick(), Running);
    h.advance_ms(50);
    assert_eq!(h.tick(), Running);
}

#[test]
fn tick_while_running_wakes_up_at_the_timeout_deadline() {
    let mut h = harness(r#"<Timeout msec="100"><A/></Timeout>"#, &[("A", &running(1000))]);
    // The sleep between ticks (1 s) is cut short by the timer: the tree ends at exactly 100 ms.
    assert_eq!(h.tree.tick_while_running(Duration::from_secs(1)).unwrap(), Failure);
    assert_eq!(h.tree.clock().now(), Duration::from_millis(100));
    assert_eq!(h.tree.tick_count(), 2);
}

#[test]
fn delay_waits_before_ticking_the_child() {
    let mut h = harness(r#"<Delay delay_msec="100"><A/></Delay>"#, &[("A", S)]);
    assert_eq!(h.tick(), Running);
    h.advance_ms(60);
    assert_eq!(h.tick(), Running);
    assert_eq!(h.activations("A"), 0);
    h.advance_ms(40);
    assert_eq!(h.tick(), Success);
    assert_eq!(h.activations("A"), 1);
}

#[test]
fn delay_restarts_after_halt() {
    let mut h = harness(r#"<Delay delay_msec="100"><A/></Delay>"#, &[("A", S)]);
    h.tick();
    h.advance_ms(80);
    h.tree.halt();
    h.advance_ms(30);
    assert_eq!(h.tick(), Running, "the delay starts over after a halt");
}

#[test]
fn sleep_runs_for_msec_and_tick_while_running_sleeps_exactly_that_long() {
    let mut h = harness(r#"<Sleep msec="250"/>"#, &[]);
    assert_eq!(h.tree.tick_while_running(Duration::from_secs(10)).unwrap(), Success);
    assert_eq!(h.tree.clock().now(), Duration::from_millis(250));
}

#[test]
fn sleep_zero_succeeds_at_once() {
    let mut h = harness(r#"<Sleep msec="0"/>"#, &[]);
    assert_eq!(h.tick(), Success);
}

#[test]
fn sleep_is_interruptible_by_halt() {
    let mut h = harness(r#"<Sleep name="nap" msec="500"/>"#, &[]);
    assert_eq!(h.tick(), Running);
    h.tree.halt();
    assert_eq!(h.halts("nap"), 1);
    h.advance_ms(400);
    assert_eq!(h.tick(), Running, "a halted Sleep starts a fresh 500 ms");
}

#[test]
fn wake_up_signal_cuts_a_real_sleep_short() {
    let mut h = harness(r#"<Sleep msec="0"/>"#, &[]);
    let signal = h.tree.wake_up_signal();
    signal.notify();
    // A raised signal makes the wait return at once instead of after 10 s.
    assert!(signal.wait_for(Duration::from_secs(10)));
    assert!(!signal.take());
    assert_eq!(h.tick(), Success);
}

// ---- RunOnce ----

#[test]
fn run_once_then_skips() {
    let mut h = harness("<RunOnce><A/></RunOnce>", &[("A", S)]);
    assert_eq!(h.ticks(3), [Success, Skipped, Skipped]);
    assert_eq!(h.activations("A"), 1);
}

#[test]
fn run_once_without_skip_repeats_the_first_result() {
    let mut h = harness(r#"<RunOnce then_skip="false"><A/></RunOnce>"#, &[("A", F)]);
    assert_eq!(h.ticks(2), [Failure, Failure]);
    assert_eq!(h.activations("A"), 1);
}

// ---- Precondition ----

#[test]
fn precondition_ticks_the_child_when_true() {
    let mut h = harness(r#"<Precondition if="battery > 20"><A/></Precondition>"#, &[("A", S)]);
    h.tree.blackboard().set("battery", 50i64.into()).unwrap();
    assert_eq!(h.tick(), Success);
}

#[test]
fn precondition_returns_else_when_false() {
    let mut h = harness(r#"<Precondition if="battery > 20"><A/></Precondition>"#, &[("A", S)]);
    h.tree.blackboard().set("battery", 5i64.into()).unwrap();
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.activations("A"), 0);
}

#[test]
fn precondition_else_can_be_success() {
    let mut h = harness(r#"<Precondition if="false" else="SUCCESS"><A/></Precondition>"#, &[("A", F)]);
    assert_eq!(h.tick(), Success);
}

#[test]
fn precondition_is_not_re_checked_while_the_child_runs() {
    let mut h = harness(r#"<Precondition if="go"><A/></Precondition>"#, &[("A", &running(2))]);
    h.tree.blackboard().set("go", true.into()).unwrap();
    assert_eq!(h.tick(), Running);
    h.tree.blackboard().set("go", false.into()).unwrap();
    assert_eq!(h.ticks(2), [Running, Success]);
}

// ---- SkipUnlessUpdated / WaitValueUpdate / WasEntryUpdated ----

#[test]
fn skip_unless_updated_skips_until_the_entry_is_written() {
    let mut h = harness(r#"<SkipUnlessUpdated entry="{goal}"><A/></SkipUnlessUpdated>"#, &[("A", S)]);
    assert_eq!(h.tick(), Skipped);
    h.tree.blackboard().set("goal", "kitchen".into()).unwrap();
    assert_eq!(h.tick(), Success);
    assert_eq!(h.tick(), Skipped);
    h.tree.blackboard().set("goal", "kitchen".into()).unwrap();
    assert_eq!(h.tick(), Success, "a write counts even with the same value");
}

#[test]
fn wait_value_update_runs_until_the_entry_is_written() {
    let mut h = harness(r#"<WaitValueUpdate entry="{goal}"><A/></WaitValueUpdate>"#, &[("A", S)]);
    assert_eq!(h.ticks(2), [Running, Running]);
    h.tree.blackboard().set("goal", 1i64.into()).unwrap();
    assert_eq!(h.tick(), Success);
}

#[test]
fn was_entry_updated_reports_each_write_once() {
    let mut h = harness(r#"<WasEntryUpdated entry="goal"/>"#, &[]);
    assert_eq!(h.tick(), Failure);
    h.tree.blackboard().set("goal", 1i64.into()).unwrap();
    assert_eq!(h.ticks(2), [Success, Failure]);
}

// ---- Loop nodes ----

#[test]
fn loop_int_pops_a_static_queue_one_element_per_tick() {
    let mut h = harness(
        r#"<Sequence><Script code="sum := 0"/><LoopInt queue="1;2;3" value="{v}"><Script code="sum += v"/></LoopInt></Sequence>"#,
        &[],
    );
    assert_eq!(h.ticks(4), [Running, Running, Running, Success]);
    assert_eq!(h.bb::<i64>("sum"), Some(6));
}

#[test]
fn loop_double_consumes_a_blackboard_queue() {
    let mut h = harness(r#"<LoopDouble queue="{q}" value="{x}"><A/></LoopDouble>"#, &[("A", S)]);
    let queue: SharedQueue = std::sync::Arc::new(std::sync::Mutex::new([Value::Double(0.5), Value::Int(2)].into()));
    h.tree.blackboard().set("q", Value::Queue(queue.clone())).unwrap();
    assert_eq!(h.ticks(3), [Running, Running, Success]);
    assert_eq!(h.bb::<f64>("x"), Some(2.0));
    assert!(queue.lock().unwrap().is_empty());
}

#[test]
fn loop_string_returns_if_empty_for_an_empty_queue() {
    let mut h = harness(r#"<LoopString queue="" if_empty="FAILURE" value="{s}"><A/></LoopString>"#, &[("A", S)]);
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.activations("A"), 0);
}

#[test]
fn loop_stops_when_the_child_fails() {
    let mut h = harness(
        r#"<LoopBool queue="true;false;true" value="{b}"><A/></LoopBool>"#,
        &[("A", r#"["SUCCESS", "FAILURE"]"#)],
    );
    assert_eq!(h.ticks(2), [Running, Failure]);
    assert_eq!(h.bb::<bool>("b"), Some(false));
}

#[test]
fn loop_rejects_a_queue_element_of_the_wrong_type() {
    let mut h = harness(r#"<LoopInt queue="1;two" value="{v}"><A/></LoopInt>"#, &[("A", S)]);
    let error = h.tree.tick_once().unwrap_err().to_string();
    assert!(error.contains("`two` is not a int"), "{error}");
}
