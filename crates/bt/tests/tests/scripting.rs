//! BT.CPP's scripting language and the pre/post condition attributes.

use super::common::harness;
use ferrobot_bt::NodeStatus::{Failure, Running, Skipped, Success};
use ferrobot_bt::{Blackboard, Script, ScriptEnums, Value};

fn eval(code: &str) -> Result<Value, String> {
    let bb = Blackboard::new();
    Script::parse(code)?.run(&bb, &ScriptEnums::new())
}

fn eval_in(code: &str, bb: &Blackboard) -> Result<Value, String> {
    let mut enums = ScriptEnums::new();
    enums.insert("RED".into(), 1);
    enums.insert("BLUE".into(), 2);
    Script::parse(code)?.run(bb, &enums)
}

#[test]
fn multiplication_binds_tighter_than_addition() {
    assert_eq!(eval("1 + 2 * 3"), Ok(Value::Int(7)));
}

#[test]
fn parentheses_group() {
    assert_eq!(eval("(1 + 2) * 3"), Ok(Value::Int(9)));
}

#[test]
fn division_is_real() {
    assert_eq!(eval("7 / 2"), Ok(Value::Double(3.5)));
}

#[test]
fn division_by_zero_is_an_error() {
    assert_eq!(eval("1 / 0"), Err("division by zero".into()));
}

#[test]
fn unary_minus_and_reals() {
    assert_eq!(eval("-2.5 * 2"), Ok(Value::Double(-5.0)));
    assert_eq!(eval("1e3"), Ok(Value::Double(1000.0)));
}

#[test]
fn hex_literals_and_bitwise_operators() {
    assert_eq!(eval("0x0F & 6"), Ok(Value::Int(6)));
    assert_eq!(eval("4 | 1"), Ok(Value::Int(5)));
    assert_eq!(eval("5 ^ 1"), Ok(Value::Int(4)));
    assert_eq!(eval("~0"), Ok(Value::Int(-1)));
}

#[test]
fn strings_concatenate_with_dot_dot() {
    assert_eq!(eval("'ab' .. 'cd' .. 3"), Ok(Value::Str("abcd3".into())));
}

#[test]
fn comparisons_chain() {
    assert_eq!(eval("1 < 2 < 3"), Ok(Value::Bool(true)));
    assert_eq!(eval("1 < 3 < 2"), Ok(Value::Bool(false)));
}

#[test]
fn comparison_converts_a_numeric_string() {
    assert_eq!(eval("'3' == 3"), Ok(Value::Bool(true)));
    assert_eq!(eval("'abc' == 'abc'"), Ok(Value::Bool(true)));
    assert_eq!(eval("'abc' != 'abd'"), Ok(Value::Bool(true)));
}

#[test]
fn logic_short_circuits() {
    // `missing` is never evaluated, so no "variable not found".
    assert_eq!(eval("false && missing"), Ok(Value::Bool(false)));
    assert_eq!(eval("true || missing"), Ok(Value::Bool(true)));
    assert_eq!(eval("!false && 1 >= 1"), Ok(Value::Bool(true)));
}

#[test]
fn ternary_picks_a_branch() {
    assert_eq!(eval("2 > 1 ? 'big' : 'small'"), Ok(Value::Str("big".into())));
}

#[test]
fn colon_equals_creates_an_entry() {
    let bb = Blackboard::new();
    eval_in("speed := 0.5; name := 'r2'", &bb).unwrap();
    assert_eq!(bb.get("speed"), Some(Value::Double(0.5)));
    assert_eq!(bb.get_as::<String>("name").as_deref(), Some("r2"));
}

#[test]
fn equals_requires_an_existing_entry() {
    let error = eval("x = 1").unwrap_err();
    assert_eq!(error, "entry `x` doesn't exist: use `:=` to create it, `=` only assigns");
}

#[test]
fn compound_assignments() {
    let bb = Blackboard::new();
    eval_in("a := 10; a += 5; a -= 3; a *= 2; b := a; b /= 4", &bb).unwrap();
    assert_eq!(bb.get_as::<i64>("a"), Some(24));
    assert_eq!(bb.get_as::<f64>("b"), Some(6.0));
}

#[test]
fn plus_equals_on_strings_concatenates() {
    let bb = Blackboard::new();
    eval_in("s := 'ab'; s += 'c'", &bb).unwrap();
    assert_eq!(bb.get_as::<String>("s").as_deref(), Some("abc"));
}

#[test]
fn enums_resolve_to_integers() {
    let bb = Blackboard::new();
    assert_eq!(eval_in("c := BLUE; c == 2 && c != RED", &bb), Ok(Value::Bool(true)));
}

#[test]
fn enums_cannot_be_assigned() {
    assert!(eval_in("RED := 3", &Blackboard::new()).unwrap_err().contains("is an enum"));
}

#[test]
fn unknown_variables_are_reported() {
    assert_eq!(eval("y + 1"), Err("variable not found: `y`".into()));
}

#[test]
fn typed_entries_keep_their_type() {
    let bb = Blackboard::new();
    eval_in("n := 1", &bb).unwrap();
    assert!(eval_in("n = 'x'", &bb).unwrap_err().contains("cannot hold"));
    eval_in("n = '5'", &bb).unwrap();
    assert_eq!(bb.get("n"), Some(Value::Int(5)));
}

#[test]
fn syntax_errors_name_the_column() {
    assert_eq!(Script::parse("a := (1 + ").unwrap_err(), "column 11: expression expected, found end of script");
    assert_eq!(Script::parse("a := 1 2").unwrap_err(), "column 8: expected `;` or end of script");
    assert_eq!(Script::parse("a := 'open").unwrap_err(), "column 6: unterminated string");
}

#[test]
fn empty_statements_are_allowed() {
    assert_eq!(eval(";; 1;"), Ok(Value::Int(1)));
    assert!(Script::parse("").unwrap().is_empty());
}

#[test]
fn root_blackboard_is_reachable_with_at() {
    let root = Blackboard::new();
    let child = Blackboard::child(&root, Default::default(), false);
    eval_in("@mission := 'rescue'", &child).unwrap();
    assert_eq!(root.get_as::<String>("mission").as_deref(), Some("rescue"));
    assert_eq!(eval_in("@mission == 'rescue'", &child), Ok(Value::Bool(true)));
}

// ---- Script / ScriptCondition nodes ----

#[test]
fn script_node_runs_and_succeeds() {
    let mut h = harness(r#"<Script code="a := 2; b := a * 21"/>"#, &[]);
    assert_eq!(h.tick(), Success);
    assert_eq!(h.bb::<i64>("b"), Some(42));
}

#[test]
fn script_condition_is_true_or_false() {
    let mut h = harness(r#"<Sequence><Script code="x := 3"/><ScriptCondition code="x > 5"/></Sequence>"#, &[]);
    assert_eq!(h.tick(), Failure);
}

#[test]
fn script_runtime_error_names_the_node() {
    let mut h = harness(r#"<Script name="boom" code="y = 1"/>"#, &[]);
    let error = h.tree.tick_once().unwrap_err().to_string();
    assert!(error.starts_with("node `boom`: script error: entry `y` doesn't exist"), "{error}");
}

// ---- pre-conditions ----

const S: &str = r#"["SUCCESS"]"#;

#[test]
fn skip_if_true_skips_without_ticking() {
    let mut h = harness(r#"<A _skipIf="1 == 1"/>"#, &[("A", S)]);
    assert_eq!(h.tick(), Skipped);
    assert_eq!(h.activations("A"), 0);
}

#[test]
fn failure_if_true_fails_without_ticking() {
    let mut h = harness(r#"<A _failureIf="true"/>"#, &[("A", S)]);
    assert_eq!(h.tick(), Failure);
    assert_eq!(h.activations("A"), 0);
}

#[test]
fn success_if_true_succeeds_without_ticking() {
    let mut h = harness(r#"<A _successIf="true"/>"#, &[("A", r#"["FAILURE"]"#)]);
    assert_eq!(h.tick(), Success);
}

#[test]
fn failure_if_is_checked_before_success_if() {
    let mut h = harness(r#"<A _successIf="true" _failureIf="true"/>"#, &[("A", S)]);
    assert_eq!(h.tick(), Failure);
}

#[test]
fn success_if_is_checked_before_skip_if() {
    let mut h = harness(r#"<A _skipIf="true" _successIf="true"/>"#, &[("A", S)]);
    assert_eq!(h.tick(), Success);
}

#[test]
fn while_false_at_start_skips() {
    let mut h = harness(r#"<A _while="false"/>"#, &[("A", S)]);
    assert_eq!(h.tick(), Skipped);
}

#[test]
fn while_turning_false_halts_a_running_node() {
    let mut h = harness(r#"<A _while="go" _onHalted="halted := true"/>"#, &[("A", r#"[{"running_ticks": 9}]"#)]);
    h.tree.blackboard().set("go", true.into()).unwrap();
    assert_eq!(h.tick(), Running);
    h.tree.blackboard().set("go", false.into()).unwrap();
    assert_eq!(h.tick(), Skipped);
    // BT.CPP halts the node (its _onHalted runs) and then reports SKIPPED.
    assert_eq!(h.events(&["A"]), ["A:RUNNING", "A:SKIPPED"]);
    assert_eq!(h.bb::<bool>("halted"), Some(true));
}

#[test]
fn pre_conditions_are_only_checked_when_idle() {
    let mut h = harness(r#"<A _skipIf="stop"/>"#, &[("A", r#"[{"running_ticks": 2}]"#)]);
    h.tree.blackboard().set("stop", false.into()).unwrap();
    assert_eq!(h.tick(), Running);
    h.tree.blackboard().set("stop", true.into()).unwrap();
    assert_eq!(h.ticks(2), [Running, Success], "_skipIf is not re-evaluated while RUNNING");
}

#[test]
fn skipped_node_keeps_being_evaluated_next_time() {
    let mut h = harness(r#"<A _skipIf="stop"/>"#, &[("A", S)]);
    h.tree.blackboard().set("stop", true.into()).unwrap();
    assert_eq!(h.tick(), Skipped);
    h.tree.blackboard().set("stop", false.into()).unwrap();
    assert_eq!(h.tick(), Success);
}

// ---- post-conditions ----

#[test]
fn on_success_runs_after_success() {
    let mut h = harness(r#"<A _onSuccess="done := 1" _onFailure="done := 2"/>"#, &[("A", S)]);
    h.tick();
    assert_eq!(h.bb::<i64>("done"), Some(1));
}

#[test]
fn on_failure_runs_after_failure() {
    let mut h = harness(r#"<A _onSuccess="done := 1" _onFailure="done := 2"/>"#, &[("A", r#"["FAILURE"]"#)]);
    h.tick();
    assert_eq!(h.bb::<i64>("done"), Some(2));
}

#[test]
fn post_runs_after_on_success() {
    let mut h = harness(r#"<A _onSuccess="v := 1" _post="v := v * 10 + 2"/>"#, &[("A", S)]);
    h.tick();
    assert_eq!(h.bb::<i64>("v"), Some(12));
}

#[test]
fn post_does_not_run_while_running() {
    let mut h = harness(r#"<A _post="n := 1"/>"#, &[("A", r#"[{"running_ticks": 1}]"#)]);
    assert_eq!(h.tick(), Running);
    assert_eq!(h.bb::<i64>("n"), None);
    h.tick();
    assert_eq!(h.bb::<i64>("n"), Some(1));
}

#[test]
fn on_halted_runs_when_a_parent_halts_the_node() {
    let mut h = harness(
        r#"<ReactiveSequence><Check/><A _onHalted="halted := true"/></ReactiveSequence>"#,
        &[("Check", r#"["SUCCESS", "FAILURE"]"#), ("A", r#"[{"running_ticks": 9}]"#)],
    );
    h.ticks(2);
    assert_eq!(h.bb::<bool>("halted"), Some(true));
}

#[test]
fn post_conditions_see_the_pre_condition_result() {
    let mut h = harness(r#"<A _successIf="true" _onSuccess="forced := true"/>"#, &[("A", r#"["FAILURE"]"#)]);
    h.tick();
    assert_eq!(h.bb::<bool>("forced"), Some(true));
}
