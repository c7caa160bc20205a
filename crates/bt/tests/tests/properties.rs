//! Property tests: invariants over generated trees and scripts.

use super::common::{factory_for, wrap};
use ferrobot_bt::{Blackboard, Clock, NodeStatus, Script, ScriptEnums, TransitionRecorder, Value};
use proptest::prelude::*;
use std::time::Duration;

const MOCKS: [(&str, &str); 2] = [
    ("R", r#"[{"running_ticks": 1, "status": "SUCCESS"}]"#),
    ("Q", r#"[{"running_ticks": 2, "status": "FAILURE"}, "SUCCESS"]"#),
];

fn tree_xml() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        Just("<AlwaysSuccess/>".to_string()),
        Just("<AlwaysFailure/>".to_string()),
        Just("<R/>".to_string()),
        Just("<Q/>".to_string()),
    ];
    leaf.prop_recursive(4, 40, 4, |inner| {
        (0usize..12, prop::collection::vec(inner, 1..4)).prop_map(|(kind, children)| {
            let pad = |mut c: Vec<String>, n: usize| {
                while c.len() < n {
                    c.push("<AlwaysSuccess/>".into());
                }
                c.truncate(n);
                c.concat()
            };
            let (tag, body) = match kind {
                0 => ("Sequence", children.concat()),
                1 => ("Fallback", children.concat()),
                2 => ("ReactiveSequence", children.concat()),
                3 => ("ReactiveFallback", children.concat()),
                4 => ("Parallel", children.concat()),
                5 => ("ParallelAll", children.concat()),
                6 => ("AsyncSequence", children.concat()),
                7 => ("Inverter", pad(children, 1)),
                8 => ("ForceSuccess", pad(children, 1)),
                9 => ("ForceFailure", pad(children, 1)),
                10 => ("IfThenElse", pad(children, 3)),
                _ => ("WhileDoElse", pad(children, 3)),
            };
            format!("<{tag}>{body}</{tag}>")
        })
    })
}

fn run(body: &str) -> (NodeStatus, Vec<NodeStatus>, String) {
    let (mut factory, _) = factory_for(&MOCKS);
    factory.register_behavior_tree_from_text(&wrap(body)).unwrap();
    let mut tree = factory.create_tree_with("T", Blackboard::new(), Clock::manual()).unwrap();
    let log = TransitionRecorder::new();
    tree.add_logger(Box::new(log.clone()));
    let status = tree.tick_while_running_limited(Duration::from_millis(10), 200).unwrap();
    let statuses = tree.nodes().iter().map(|n| n.status).collect();
    (status, statuses, log.to_jsonl())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Controls reset their children when they finish, so a finished tree is all IDLE.
    #[test]
    fn a_finished_tree_is_entirely_idle(body in tree_xml()) {
        let (status, statuses, _) = run(&body);
        if status != NodeStatus::Running {
            prop_assert!(status.is_completed());
            prop_assert!(statuses.iter().all(|s| *s == NodeStatus::Idle), "{body}: {statuses:?}");
        }
    }

    /// Same tree, same mocks, same clock: byte-identical transition logs.
    #[test]
    fn runs_are_deterministic(body in tree_xml()) {
        prop_assert_eq!(run(&body).2, run(&body).2);
    }

    /// Integer arithmetic in scripts matches Rust's.
    #[test]
    fn script_integer_arithmetic_matches_rust(a in -1000i64..1000, b in -1000i64..1000, c in -1000i64..1000) {
        let bb = Blackboard::new();
        let code = format!("a := {a}; b := {b}; c := {c}; a + b * c - (a - c)");
        let value = Script::parse(&code).unwrap().run(&bb, &ScriptEnums::new()).unwrap();
        prop_assert_eq!(value, Value::Int(a + b * c - (a - c)));
        let ordered = Script::parse("a < b && b < c").unwrap().run(&bb, &ScriptEnums::new()).unwrap();
        let chained = Script::parse("a < b < c").unwrap().run(&bb, &ScriptEnums::new()).unwrap();
        prop_assert_eq!(ordered.clone(), chained);
        prop_assert_eq!(ordered, Value::Bool(a < b && b < c));
    }

    /// The bare-`&` repair never moves a node to another line.
    #[test]
    fn line_numbers_survive_the_ampersand_repair(before in 0usize..20, between in 0usize..20, amps in 1usize..4) {
        let condition = vec!["true"; amps + 1].join(" && ");
        let xml = format!(
            "<root BTCPP_format=\"4\"><BehaviorTree ID=\"T\">{}<Sequence>\n<ScriptCondition code=\"{condition}\"/>{}<AlwaysSuccess/></Sequence></BehaviorTree></root>",
            "\n".repeat(before),
            "\n".repeat(between),
        );
        let (mut factory, _) = factory_for(&[]);
        factory.register_behavior_tree_from_text(&xml).unwrap();
        let tree = factory.create_tree("T").unwrap();
        let lines: Vec<usize> = tree.nodes().iter().map(|n| n.meta.line).collect();
        prop_assert_eq!(lines, vec![before + 1, before + 2, before + 2 + between]);
    }
}
