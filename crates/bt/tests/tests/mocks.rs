//! The mock specification format and robustness against hostile input.

use super::common::harness;
use ferrobot_bt::NodeStatus::{Running, Success};
use ferrobot_bt::{MockSpec, Value};

#[test]
fn mock_steps_repeat_the_last_one() {
    let mut h = harness("<A/>", &[("A", r#"["FAILURE", "SUCCESS"]"#)]);
    let results: Vec<_> = (0..4).map(|_| h.tick()).collect();
    assert_eq!(results[1..], [Success, Success, Success]);
    assert_eq!(h.activations("A"), 4);
}

#[test]
fn mock_writes_go_through_ports_and_to_the_blackboard() {
    let mut h = harness(
        r#"<A out="{dest}"/>"#,
        &[("A", r#"[{"status": "SUCCESS", "writes": {"out": 7, "note": "direct", "list": [1, 2]}}]"#)],
    );
    h.tick();
    assert_eq!(h.bb::<i64>("dest"), Some(7));
    assert_eq!(h.bb::<String>("note").as_deref(), Some("direct"));
    assert!(matches!(h.tree.blackboard().get("list"), Some(Value::Queue(_))));
}

#[test]
fn mock_running_ticks_count_ticks_spent_running() {
    let mut h = harness("<A/>", &[("A", r#"[{"running_ticks": 3}]"#)]);
    assert_eq!(h.ticks(4), [Running, Running, Running, Success]);
}

#[test]
fn mock_spec_rejects_running_as_a_status() {
    let e = MockSpec::from_json(r#"{"nodes": {"A": "RUNNING"}}"#).unwrap_err();
    assert_eq!(
        e.to_string(),
        "mock spec: node `A`: status `RUNNING` must be SUCCESS or FAILURE (use running_ticks for RUNNING)"
    );
}

#[test]
fn mock_spec_rejects_an_empty_step_list() {
    assert!(MockSpec::from_json(r#"{"nodes": {"A": []}}"#).unwrap_err().to_string().contains("empty"));
}

#[test]
fn mock_spec_rejects_unknown_fields() {
    assert!(MockSpec::from_json(r#"{"tick_period": 5}"#).is_err());
}

#[test]
fn mock_spec_reads_period_limits_enums_and_blackboard() {
    let spec = MockSpec::from_json(
        r#"{"tick_period_ms": 250, "max_ticks": 9, "default_status": "FAILURE", "enums": {"RED": 1}, "blackboard": {"x": 1.5}}"#,
    )
    .unwrap();
    assert_eq!((spec.tick_period_s, spec.max_ticks), (0.25, 9));
    assert_eq!(spec.enums["RED"], 1);
    assert_eq!(spec.blackboard, [("x".to_string(), Value::Double(1.5))]);
}

#[test]
fn unused_mock_keys_are_reported() {
    let mut h = harness("<A/>", &[("A", r#"["SUCCESS"]"#), ("Typo", r#"["SUCCESS"]"#)]);
    h.tick();
    assert_eq!(h.spec.unused_keys(), ["Typo"]);
}

#[test]
fn a_name_match_wins_over_an_id_match() {
    let spec =
        MockSpec::from_json(r#"{"nodes": {"A": {"kind": "Action", "status": "FAILURE"}, "special": "SUCCESS"}}"#)
            .unwrap();
    let mut f = ferrobot_bt::BehaviorTreeFactory::new();
    spec.install(&mut f);
    f.register_behavior_tree_from_text(&super::common::wrap(r#"<Sequence><A name="special"/><A/></Sequence>"#))
        .unwrap();
    let mut t = f.create_tree("T").unwrap();
    assert_eq!(t.tick_once().unwrap(), ferrobot_bt::NodeStatus::Failure);
    assert_eq!(spec.activations(), [("A".to_string(), 1), ("special".to_string(), 1)].into());
}

#[test]
fn huge_timer_values_mean_never_not_a_panic() {
    let mut h = harness(r#"<Timeout msec="9223372036854775807"><A/></Timeout>"#, &[("A", r#"[{"running_ticks": 2}]"#)]);
    h.advance_ms(u64::MAX);
    assert_eq!(h.ticks(3), [Running, Running, Success]);
    let mut h = harness(r#"<Sleep msec="9223372036854775807"/>"#, &[]);
    assert_eq!(h.tick(), Running);
}

#[test]
fn non_ascii_and_garbage_scripts_fail_cleanly() {
    for code in ["ä := 1", "a := 'é", "a := 1 $ 2", "((((", ")", "a ? b", "1 +"] {
        assert!(ferrobot_bt::Script::parse(code).is_err(), "{code}");
    }
}
