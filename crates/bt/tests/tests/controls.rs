//! Control nodes, each test pinned to BT.CPP 4.x's documented behaviour.

use super::common::harness;
use ferrobot_bt::NodeStatus::{self, Failure, Idle, Running, Skipped, Success};

const S: &str = r#"["SUCCESS"]"#;
const F: &str = r#"["FAILURE"]"#;

fn running(ticks: u32) -> String {
    format!(r#"[{{"running_ticks": {ticks}, "status": "SUCCESS"}}]"#)
}

// ---- Sequence ----

#[test]
fn sequence_succeeds_when_all_children_succeed() {
    let mut h = harness("<Sequence><A/><B/><C/></Sequence>", &[("A", S), ("B", S), ("C", S)]);
    assert_eq!(h.tick(), Success);
    assert_eq!((h.activations("A"), h.activations("B"), h.activations("C")), (1, 1, 1));
}

#[test]
fn sequence_stops_at_the_first_failure() {
    let mut h = harness("<Sequence><A/><B/><C/></Sequence>", &[("A", S), ("B", F), ("C", S)]);
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.activations("C"), 0);
}

#[test]
fn sequence_resumes_from_the_running_child() {
    let r = running(2);
    let mut h = harness("<Sequence><A/><B/></Sequence>", &[("A", S), ("B", &r)]);
    assert_eq!(h.ticks(3), [Running, Running, Success]);
    // A is not re-ticked while B runs (BT.CPP: "the sequence resumes from the running child").
    assert_eq!(h.activations("A"), 1);
}

#[test]
fn sequence_restarts_from_the_first_child_after_a_failure() {
    let mut h = harness("<Sequence><A/><B/></Sequence>", &[("A", S), ("B", F)]);
    assert_eq!(h.ticks(2), [Failure, Failure]);
    assert_eq!(h.activations("A"), 2);
}

#[test]
fn sequence_resets_its_children_when_it_finishes() {
    let mut h = harness("<Sequence><A/><B/></Sequence>", &[("A", S), ("B", S)]);
    h.tick();
    assert_eq!(h.status_of("A"), Idle);
    assert_eq!(h.status_of("B"), Idle);
    assert_eq!(h.events(&["A"]), ["A:SUCCESS", "A:IDLE"]);
}

#[test]
fn sequence_sets_itself_running_before_ticking_children() {
    let mut h = harness(r#"<Sequence name="seq"><A/></Sequence>"#, &[("A", S)]);
    h.tick();
    assert_eq!(h.events(&["seq", "A"]), ["seq:RUNNING", "A:SUCCESS", "A:IDLE", "seq:SUCCESS", "seq:IDLE"]);
}

#[test]
fn sequence_ignores_skipped_children() {
    let mut h = harness(r#"<Sequence><A _skipIf="true"/><B/></Sequence>"#, &[("A", S), ("B", S)]);
    assert_eq!(h.tick(), Success);
    assert_eq!(h.activations("A"), 0);
}

#[test]
fn sequence_of_only_skipped_children_is_skipped() {
    let mut h = harness(r#"<Sequence><A _skipIf="true"/><B _skipIf="true"/></Sequence>"#, &[("A", S), ("B", S)]);
    assert_eq!(h.tick(), Skipped);
}

// ---- SequenceWithMemory ----

#[test]
fn sequence_with_memory_does_not_re_tick_succeeded_children_after_a_failure() {
    let mut h = harness(
        "<SequenceWithMemory><A/><B/><C/></SequenceWithMemory>",
        &[("A", S), ("B", r#"["FAILURE", "SUCCESS"]"#), ("C", S)],
    );
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.tick(), Success);
    assert_eq!((h.activations("A"), h.activations("B"), h.activations("C")), (1, 2, 1));
}

#[test]
fn sequence_with_memory_resumes_the_running_child() {
    let r = running(1);
    let mut h = harness("<SequenceWithMemory><A/><B/></SequenceWithMemory>", &[("A", S), ("B", &r)]);
    assert_eq!(h.ticks(2), [Running, Success]);
    assert_eq!(h.activations("A"), 1);
}

#[test]
fn sequence_with_memory_starts_over_after_success() {
    let mut h = harness("<SequenceWithMemory><A/><B/></SequenceWithMemory>", &[("A", S), ("B", S)]);
    assert_eq!(h.ticks(2), [Success, Success]);
    assert_eq!(h.activations("A"), 2);
}

// ---- ReactiveSequence ----

#[test]
fn reactive_sequence_re_ticks_earlier_children_every_tick() {
    let r = running(2);
    let mut h = harness("<ReactiveSequence><Check/><B/></ReactiveSequence>", &[("Check", S), ("B", &r)]);
    assert_eq!(h.ticks(3), [Running, Running, Success]);
    assert_eq!(h.activations("Check"), 3);
}

#[test]
fn reactive_sequence_halts_the_running_child_when_an_earlier_child_fails() {
    let r = running(5);
    let mut h = harness(
        "<ReactiveSequence><Check/><B/></ReactiveSequence>",
        &[("Check", r#"["SUCCESS", "FAILURE"]"#), ("B", &r)],
    );
    assert_eq!(h.ticks(2), [Running, Failure]);
    assert_eq!(h.halts("B"), 1);
    assert_eq!(h.status_of("B"), Idle);
}

#[test]
fn reactive_sequence_halts_a_later_running_child_when_an_earlier_one_runs() {
    let mut h = harness(
        "<ReactiveSequence><A/><B/></ReactiveSequence>",
        &[("A", r#"["SUCCESS", {"running_ticks": 3}]"#), ("B", &running(5))],
    );
    assert_eq!(h.ticks(2), [Running, Running]);
    assert_eq!(h.halts("B"), 1);
    assert_eq!(h.status_of("A"), Running);
}

#[test]
fn reactive_sequence_of_skipped_children_is_skipped() {
    let mut h = harness(r#"<ReactiveSequence><A _skipIf="true"/></ReactiveSequence>"#, &[("A", S)]);
    assert_eq!(h.tick(), Skipped);
}

#[test]
fn reactive_sequence_resets_a_skipped_child_so_it_can_be_skipped_again() {
    let mut h =
        harness(r#"<ReactiveSequence><A _skipIf="true"/><B/></ReactiveSequence>"#, &[("A", S), ("B", &running(3))]);
    assert_eq!(h.ticks(2), [Running, Running]);
    assert_eq!(h.status_of("A"), Idle);
    assert_eq!(h.activations("A"), 0);
}

#[test]
fn reactive_sequence_fails_on_first_failure_without_ticking_later_children() {
    let mut h = harness("<ReactiveSequence><A/><B/></ReactiveSequence>", &[("A", F), ("B", S)]);
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.activations("B"), 0);
}

// ---- AsyncSequence ----

#[test]
fn async_sequence_yields_after_each_child_success() {
    let mut h = harness("<AsyncSequence><A/><B/><C/></AsyncSequence>", &[("A", S), ("B", S), ("C", S)]);
    assert_eq!(h.ticks(3), [Running, Running, Success]);
}

#[test]
fn async_sequence_completes_in_one_tick_once_call_thanks_to_the_wake_up() {
    let mut h = harness("<AsyncSequence><A/><B/><C/></AsyncSequence>", &[("A", S), ("B", S), ("C", S)]);
    assert_eq!(h.tree.tick_once().unwrap(), Success);
    assert_eq!(h.tree.tick_count(), 3);
}

// ---- Fallback ----

#[test]
fn fallback_returns_the_first_success() {
    let mut h = harness("<Fallback><A/><B/><C/></Fallback>", &[("A", F), ("B", S), ("C", S)]);
    assert_eq!(h.tick(), Success);
    assert_eq!(h.activations("C"), 0);
}

#[test]
fn fallback_fails_when_every_child_fails() {
    let mut h = harness("<Fallback><A/><B/></Fallback>", &[("A", F), ("B", F)]);
    assert_eq!(h.tick(), Failure);
}

#[test]
fn fallback_resumes_the_running_child() {
    let mut h = harness("<Fallback><A/><B/></Fallback>", &[("A", F), ("B", &running(1))]);
    assert_eq!(h.ticks(2), [Running, Success]);
    assert_eq!(h.activations("A"), 1);
}

#[test]
fn fallback_of_skipped_children_is_skipped() {
    let mut h = harness(r#"<Fallback><A _skipIf="true"/><B _skipIf="true"/></Fallback>"#, &[("A", S), ("B", S)]);
    assert_eq!(h.tick(), Skipped);
}

#[test]
fn fallback_skips_a_skipped_child_and_tries_the_next() {
    let mut h = harness(r#"<Fallback><A _skipIf="true"/><B/></Fallback>"#, &[("A", S), ("B", F)]);
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.activations("B"), 1);
}

#[test]
fn fallback_resets_children_after_success() {
    let mut h = harness("<Fallback><A/><B/></Fallback>", &[("A", F), ("B", S)]);
    h.tick();
    assert_eq!((h.status_of("A"), h.status_of("B")), (Idle, Idle));
}

// ---- ReactiveFallback ----

#[test]
fn reactive_fallback_halts_the_running_child_when_an_earlier_child_succeeds() {
    let mut h = harness(
        "<ReactiveFallback><Check/><B/></ReactiveFallback>",
        &[("Check", r#"["FAILURE", "FAILURE", "SUCCESS"]"#), ("B", &running(5))],
    );
    assert_eq!(h.ticks(3), [Running, Running, Success]);
    assert_eq!(h.halts("B"), 1);
}

#[test]
fn reactive_fallback_fails_when_all_fail() {
    let mut h = harness("<ReactiveFallback><A/><B/></ReactiveFallback>", &[("A", F), ("B", F)]);
    assert_eq!(h.tick(), Failure);
}

#[test]
fn reactive_fallback_re_ticks_the_first_child_each_tick() {
    let mut h = harness("<ReactiveFallback><A/><B/></ReactiveFallback>", &[("A", F), ("B", &running(2))]);
    h.ticks(3);
    assert_eq!(h.activations("A"), 3);
}

// ---- AsyncFallback ----

#[test]
fn async_fallback_yields_after_each_child_failure() {
    let mut h = harness("<AsyncFallback><A/><B/><C/></AsyncFallback>", &[("A", F), ("B", F), ("C", S)]);
    assert_eq!(h.ticks(3), [Running, Running, Success]);
}

// ---- Parallel ----

#[test]
fn parallel_default_needs_every_child_to_succeed() {
    let mut h = harness("<Parallel><A/><B/></Parallel>", &[("A", S), ("B", &running(2))]);
    assert_eq!(h.ticks(3), [Running, Running, Success]);
}

#[test]
fn parallel_does_not_re_tick_completed_children() {
    let mut h = harness("<Parallel><A/><B/></Parallel>", &[("A", S), ("B", &running(2))]);
    h.ticks(3);
    assert_eq!(h.activations("A"), 1);
}

#[test]
fn parallel_success_count_one_halts_the_others() {
    let mut h =
        harness(r#"<Parallel success_count="1"><A/><B/></Parallel>"#, &[("A", &running(1)), ("B", &running(5))]);
    assert_eq!(h.ticks(2), [Running, Success]);
    assert_eq!(h.halts("B"), 1);
}

#[test]
fn parallel_failure_count_one_fails_on_first_failure_and_halts_the_rest() {
    let mut h = harness(r#"<Parallel><A/><B/></Parallel>"#, &[("A", &running(5)), ("B", F)]);
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.halts("A"), 1);
}

#[test]
fn parallel_failure_count_two_tolerates_one_failure() {
    let mut h = harness(
        r#"<Parallel success_count="1" failure_count="2"><A/><B/><C/></Parallel>"#,
        &[("A", F), ("B", &running(1)), ("C", &running(3))],
    );
    assert_eq!(h.ticks(2), [Running, Success]);
}

#[test]
fn parallel_negative_success_count_counts_from_the_end() {
    // success_count=-2 with 3 children means 3 - 2 + 1 = 2 successes.
    let mut h = harness(
        r#"<Parallel success_count="-2" failure_count="3"><A/><B/><C/></Parallel>"#,
        &[("A", S), ("B", &running(1)), ("C", &running(9))],
    );
    assert_eq!(h.ticks(2), [Running, Success]);
}

#[test]
fn parallel_negative_failure_count_minus_one_needs_every_child_to_fail() {
    let mut h = harness(
        r#"<Parallel success_count="1" failure_count="-1"><A/><B/></Parallel>"#,
        &[("A", F), ("B", r#"[{"running_ticks": 1, "status": "FAILURE"}]"#)],
    );
    assert_eq!(h.ticks(2), [Running, Failure]);
}

#[test]
fn parallel_fails_early_when_success_becomes_impossible() {
    let mut h = harness(
        r#"<Parallel success_count="3" failure_count="3"><A/><B/><C/></Parallel>"#,
        &[("A", F), ("B", &running(5)), ("C", &running(5))],
    );
    // After A fails only 2 children can still succeed: FAILURE at once (thresholds are
    // checked after every child), so B and C are never ticked.
    assert_eq!(h.tick(), Failure);
    assert_eq!((h.activations("B"), h.activations("C")), (0, 0));
}

#[test]
fn parallel_threshold_above_child_count_is_an_error() {
    let mut h = harness(r#"<Parallel success_count="3"><A/><B/></Parallel>"#, &[("A", S), ("B", S)]);
    let error = h.tree.tick_once().unwrap_err().to_string();
    assert!(error.contains("can never succeed"), "{error}");
}

#[test]
fn parallel_counts_skipped_children_toward_success_with_negative_threshold() {
    let mut h = harness(r#"<Parallel><A _skipIf="true"/><B/></Parallel>"#, &[("A", S), ("B", S)]);
    assert_eq!(h.tick(), Success);
}

#[test]
fn parallel_of_skipped_children_is_skipped() {
    let mut h = harness(
        r#"<Parallel success_count="2"><A _skipIf="true"/><B _skipIf="true"/></Parallel>"#,
        &[("A", S), ("B", S)],
    );
    assert_eq!(h.tick(), Skipped);
}

// ---- ParallelAll ----

#[test]
fn parallel_all_waits_for_every_child_then_applies_max_failures() {
    let mut h = harness("<ParallelAll><A/><B/><C/></ParallelAll>", &[("A", S), ("B", F), ("C", &running(1))]);
    assert_eq!(h.ticks(2), [Running, Failure]);
}

#[test]
fn parallel_all_with_max_failures_two_tolerates_one() {
    let mut h = harness(r#"<ParallelAll max_failures="2"><A/><B/></ParallelAll>"#, &[("A", S), ("B", F)]);
    assert_eq!(h.tick(), Success);
}

#[test]
fn parallel_all_does_not_re_tick_completed_children() {
    let mut h = harness("<ParallelAll><A/><B/></ParallelAll>", &[("A", S), ("B", &running(2))]);
    assert_eq!(h.ticks(3), [Running, Running, Success]);
    assert_eq!(h.activations("A"), 1);
}

// ---- IfThenElse / WhileDoElse ----

#[test]
fn if_then_else_true_runs_the_then_branch() {
    let mut h = harness("<IfThenElse><C/><T/><E/></IfThenElse>", &[("C", S), ("T", S), ("E", S)]);
    assert_eq!(h.tick(), Success);
    assert_eq!((h.activations("T"), h.activations("E")), (1, 0));
}

#[test]
fn if_then_else_false_runs_the_else_branch() {
    let mut h = harness("<IfThenElse><C/><T/><E/></IfThenElse>", &[("C", F), ("T", S), ("E", F)]);
    assert_eq!(h.tick(), Failure);
    assert_eq!((h.activations("T"), h.activations("E")), (0, 1));
}

#[test]
fn if_then_else_false_without_else_fails() {
    let mut h = harness("<IfThenElse><C/><T/></IfThenElse>", &[("C", F), ("T", S)]);
    assert_eq!(h.tick(), Failure);
}

#[test]
fn if_then_else_does_not_re_check_the_condition_while_a_branch_runs() {
    let mut h = harness("<IfThenElse><C/><T/></IfThenElse>", &[("C", S), ("T", &running(2))]);
    assert_eq!(h.ticks(3), [Running, Running, Success]);
    assert_eq!(h.activations("C"), 1);
}

#[test]
fn while_do_else_re_checks_the_condition_and_halts_the_other_branch() {
    let mut h = harness(
        "<WhileDoElse><C/><Do/><Else/></WhileDoElse>",
        &[("C", r#"["SUCCESS", "FAILURE"]"#), ("Do", &running(5)), ("Else", &running(5))],
    );
    assert_eq!(h.ticks(2), [Running, Running]);
    assert_eq!(h.halts("Do"), 1);
    assert_eq!(h.status_of("Else"), Running);
}

#[test]
fn while_do_else_with_two_children_fails_when_the_condition_fails() {
    let mut h = harness("<WhileDoElse><C/><Do/></WhileDoElse>", &[("C", F), ("Do", S)]);
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.activations("Do"), 0);
}

#[test]
fn while_do_else_returns_the_do_branch_result() {
    let mut h = harness("<WhileDoElse><C/><Do/><Else/></WhileDoElse>", &[("C", S), ("Do", F), ("Else", S)]);
    assert_eq!(h.tick(), Failure);
}

// ---- Switch ----

fn switch_tree(variable: &str) -> String {
    format!(
        r#"<Sequence><Script code="{variable}"/><Switch2 variable="{{mode}}" case_1="walk" case_2="1"><Walk/><One/><Default/></Switch2></Sequence>"#
    )
}

#[test]
fn switch_ticks_the_matching_case() {
    let mut h = harness(&switch_tree("mode := 'walk'"), &[("Walk", S), ("One", S), ("Default", S)]);
    assert_eq!(h.tick(), Success);
    assert_eq!((h.activations("Walk"), h.activations("Default")), (1, 0));
}

#[test]
fn switch_compares_numbers_numerically() {
    let mut h = harness(&switch_tree("mode := 1.0"), &[("Walk", S), ("One", S), ("Default", S)]);
    h.tick();
    assert_eq!(h.activations("One"), 1);
}

#[test]
fn switch_falls_back_to_the_default_child() {
    let mut h = harness(&switch_tree("mode := 'fly'"), &[("Walk", S), ("One", S), ("Default", F)]);
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.activations("Default"), 1);
}

#[test]
fn switch_halts_the_running_case_when_the_variable_changes() {
    let mut h = harness(
        r#"<Switch2 variable="{mode}" case_1="a" case_2="b"><A/><B/><D/></Switch2>"#,
        &[("A", &running(5)), ("B", &running(5)), ("D", S)],
    );
    h.tree.blackboard().set("mode", "a".into()).unwrap();
    assert_eq!(h.tick(), Running);
    h.tree.blackboard().set("mode", "b".into()).unwrap();
    assert_eq!(h.tick(), Running);
    assert_eq!(h.halts("A"), 1);
    assert_eq!(h.status_of("B"), Running);
}

#[test]
fn switch_matches_enum_names() {
    let mut h = harness(
        r#"<Switch2 variable="{color}" case_1="RED" case_2="BLUE"><R/><B/><D/></Switch2>"#,
        &[("R", S), ("B", S), ("D", S)],
    );
    h.tree.blackboard().set("color", 2i64.into()).unwrap();
    // Enums are registered by the mock spec only when asked; without them "BLUE" ≠ 2.
    h.tick();
    assert_eq!(h.activations("D"), 1);
}

// ---- TryCatch ----

#[test]
fn try_catch_succeeds_when_the_try_block_succeeds() {
    let mut h = harness("<TryCatch><A/><B/><Catch/></TryCatch>", &[("A", S), ("B", S), ("Catch", S)]);
    assert_eq!(h.tick(), Success);
    assert_eq!(h.activations("Catch"), 0);
}

#[test]
fn try_catch_runs_the_catch_and_fails_even_if_the_catch_succeeds() {
    let mut h = harness("<TryCatch><A/><B/><Catch/></TryCatch>", &[("A", S), ("B", F), ("Catch", S)]);
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.activations("Catch"), 1);
}

#[test]
fn try_catch_waits_for_a_running_catch() {
    let mut h = harness("<TryCatch><A/><Catch/></TryCatch>", &[("A", F), ("Catch", &running(1))]);
    assert_eq!(h.ticks(2), [Running, Failure]);
}

#[test]
fn try_catch_with_catch_on_halt_cleans_up_when_halted() {
    let mut h =
        harness(r#"<TryCatch catch_on_halt="true"><A/><Catch/></TryCatch>"#, &[("A", &running(5)), ("Catch", S)]);
    assert_eq!(h.tick(), Running);
    h.tree.halt();
    assert_eq!(h.activations("Catch"), 1);
    assert_eq!(h.halts("A"), 1);
}

#[test]
fn try_catch_without_catch_on_halt_does_not_clean_up() {
    let mut h = harness("<TryCatch><A/><Catch/></TryCatch>", &[("A", &running(5)), ("Catch", S)]);
    h.tick();
    h.tree.halt();
    assert_eq!(h.activations("Catch"), 0);
}

#[test]
fn status_enum_round_trips_through_text() {
    for s in [Idle, Running, Success, Failure, Skipped] {
        assert_eq!(NodeStatus::parse(s.as_str()), Some(s));
    }
    assert_eq!(NodeStatus::parse("success"), Some(Success));
    assert!(Success.is_completed() && !Running.is_completed() && Running.is_active() && !Skipped.is_active());
}

#[test]
fn switch_matches_registered_enum_names() {
    let (mut f, spec) = super::common::factory_for(&[("R", S), ("B", S), ("D", S)]);
    f.register_enum_value("RED", 1);
    f.register_enum_value("BLUE", 2);
    f.register_behavior_tree_from_text(&super::common::wrap(
        r#"<Sequence><Script code="color := BLUE"/><Switch2 variable="{color}" case_1="RED" case_2="BLUE"><R/><B/><D/></Switch2></Sequence>"#,
    ))
    .unwrap();
    let mut t = f.create_tree("T").unwrap();
    assert_eq!(t.tick_once().unwrap(), Success);
    assert_eq!(spec.activations().get("B"), Some(&1));
}
