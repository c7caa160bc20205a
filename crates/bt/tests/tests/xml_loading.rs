//! XML loading: forms, validation errors with file and line, repair of sloppy files, writing back.

use super::common::{factory_for, wrap};
use ferrobot_bt::{BehaviorTreeFactory, BtError, NodeKind, NodeStatus};

fn load_error(xml: &str) -> BtError {
    let (mut f, _) = factory_for(&[("A", r#"["SUCCESS"]"#)]);
    match f.register_behavior_tree_from_text(xml) {
        Err(e) => e,
        Ok(_) => f.check().expect_err("the tree should not load"),
    }
}

#[test]
fn typo_gets_a_did_you_mean() {
    let e = load_error(&wrap("<Sequense><A/></Sequense>"));
    assert_eq!(e.to_string(), "<text 1>:1: node not recognized: `Sequense` (did you mean Sequence?)");
}

#[test]
fn case_mistake_gets_the_right_case() {
    let e = load_error(
        "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"T\">\n  <inverter><A/></inverter>\n</BehaviorTree></root>",
    );
    assert!(matches!(&e, BtError::UnknownNode { line: 3, suggestion: Some(s), .. } if s == "Inverter"), "{e}");
}

#[test]
fn unknown_node_without_a_close_match_has_no_suggestion() {
    let e = load_error(&wrap("<CompletelyDifferent/>"));
    assert!(matches!(e, BtError::UnknownNode { suggestion: None, .. }), "{e}");
}

#[test]
fn decorator_with_two_children_is_rejected() {
    let e = load_error(
        "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"T\">\n<Inverter><A/><A/></Inverter></BehaviorTree></root>",
    );
    assert_eq!(e.to_string(), "<text 1>:3: `Inverter` must have exactly 1 child but has 2");
}

#[test]
fn action_with_children_is_rejected() {
    let e = load_error(&wrap("<AlwaysSuccess><A/></AlwaysSuccess>"));
    assert!(matches!(e, BtError::ChildCount { found: 1, .. }), "{e}");
}

#[test]
fn control_without_children_is_rejected() {
    let e = load_error(&wrap("<Sequence/>"));
    assert!(e.to_string().contains("must have at least 1 child but has 0"), "{e}");
}

#[test]
fn if_then_else_needs_two_or_three_children() {
    let e = load_error(&wrap("<IfThenElse><A/></IfThenElse>"));
    assert!(e.to_string().contains("must have 2 or 3 children"), "{e}");
}

#[test]
fn switch_needs_cases_plus_default() {
    let e = load_error(&wrap(r#"<Switch2 variable="x"><A/><A/></Switch2>"#));
    assert!(e.to_string().contains("exactly 3 children"), "{e}");
}

#[test]
fn unknown_port_is_rejected_with_the_known_ports() {
    let e = load_error(&wrap(r#"<Timeout timeout_ms="10"><A/></Timeout>"#));
    assert_eq!(e.to_string(), "<text 1>:1: `Timeout` has no port named `timeout_ms` (ports: msec)");
}

#[test]
fn bad_literal_for_a_typed_port_is_rejected() {
    let e = load_error(&wrap(r#"<Repeat num_cycles="three"><A/></Repeat>"#));
    assert_eq!(e.to_string(), "<text 1>:1: port `num_cycles` of `Repeat` expects int, got `three`");
}

#[test]
fn script_syntax_error_names_line_and_attribute() {
    let e = load_error(
        "<root BTCPP_format=\"4\"><BehaviorTree ID=\"T\">\n\n<Script code=\"a := := 1\"/></BehaviorTree></root>",
    );
    assert_eq!(e.to_string(), "<text 1>:3: script in `code`: column 6: unexpected `:=`");
}

#[test]
fn condition_attribute_syntax_error_is_reported_at_load() {
    let e = load_error(&wrap(r#"<A _skipIf="a &lt;"/>"#));
    assert!(matches!(e, BtError::ScriptSyntax { ref attribute, .. } if attribute == "_skipIf"), "{e}");
}

#[test]
fn malformed_xml_reports_the_line() {
    let e = load_error("<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"T\">\n<A>\n</BehaviorTree></root>");
    assert!(matches!(e, BtError::Xml { line: 4, .. }), "{e}");
}

/// Issue 17: a file cut off inside its tree was reported at line 1 ("the root node was opened
/// but never closed"); it is now reported where it ends, with the elements left open.
#[test]
fn issue_17_truncated_xml_is_reported_where_it_ends() {
    let truncated = "<root BTCPP_format=\"4\">\n  <!-- a <comment> -->\n  <BehaviorTree ID=\"T\">\n    <Sequence name=\"a > b\">\n      <A/>\n      <A\n         x=\"1\"/>\n";
    assert_eq!(
        load_error(truncated).to_string(),
        "<text 1>:7: XML error: the file ends with <Sequence> (line 4) inside <BehaviorTree> (line 3) inside <root> (line 1) still open; is it truncated?"
    );
}

#[test]
fn first_element_must_be_root() {
    let e = load_error("<tree/>");
    assert!(e.to_string().contains("the first element must be <root>"), "{e}");
}

#[test]
fn behavior_tree_must_have_exactly_one_child() {
    let e = load_error(r#"<root BTCPP_format="4"><BehaviorTree ID="T"><A/><A/></BehaviorTree></root>"#);
    assert!(e.to_string().contains("must have exactly 1 child, found 2"), "{e}");
}

#[test]
fn duplicate_tree_ids_are_rejected() {
    let e = load_error(
        r#"<root BTCPP_format="4"><BehaviorTree ID="T"><A/></BehaviorTree><BehaviorTree ID="T"><A/></BehaviorTree></root>"#,
    );
    assert!(e.to_string().contains("defined twice"), "{e}");
}

#[test]
fn subtree_recursion_is_rejected() {
    let e = load_error(r#"<root BTCPP_format="4"><BehaviorTree ID="T"><SubTree ID="T"/></BehaviorTree></root>"#);
    assert!(e.to_string().contains("includes itself"), "{e}");
}

#[test]
fn unknown_subtree_is_rejected_with_a_suggestion() {
    let e = load_error(
        r#"<root BTCPP_format="4"><BehaviorTree ID="Main"><SubTree ID="Chid"/></BehaviorTree><BehaviorTree ID="Child"><A/></BehaviorTree></root>"#,
    );
    assert!(e.to_string().contains("SubTree `Chid` is not a registered BehaviorTree (did you mean Child?)"), "{e}");
}

#[test]
fn referencing_a_tree_as_a_node_suggests_subtree() {
    let e = load_error(
        r#"<root BTCPP_format="4"><BehaviorTree ID="Main"><Child/></BehaviorTree><BehaviorTree ID="Child"><A/></BehaviorTree></root>"#,
    );
    assert!(e.to_string().contains("write <SubTree ID=\"Child\"/>"), "{e}");
}

#[test]
fn missing_include_names_the_including_file_and_line() {
    let e = load_error("<root BTCPP_format=\"4\">\n<include path=\"nowhere.xml\"/></root>");
    assert!(e.to_string().starts_with("<text 1>:2: cannot read included `./nowhere.xml`"), "{e}");
}

#[test]
fn explicit_and_compact_forms_are_equivalent() {
    let (mut f, _) = factory_for(&[("A", r#"["SUCCESS"]"#)]);
    f.register_behavior_tree_from_text(
        r#"<root BTCPP_format="4" main_tree_to_execute="E">
        <BehaviorTree ID="E"><Control ID="Sequence"><Action ID="A"/><Decorator ID="Inverter"><Condition ID="AlwaysFailure"/></Decorator></Control></BehaviorTree>
        <BehaviorTree ID="C"><Sequence><A/><Inverter><AlwaysFailure/></Inverter></Sequence></BehaviorTree></root>"#,
    )
    .unwrap();
    let ids = |t: &ferrobot_bt::Tree| t.nodes().iter().map(|n| n.meta.id.clone()).collect::<Vec<_>>();
    let mut explicit = f.create_tree("E").unwrap();
    let compact = f.create_tree("C").unwrap();
    assert_eq!(ids(&explicit), ids(&compact));
    assert_eq!(explicit.tick_once().unwrap(), NodeStatus::Success);
}

#[test]
fn explicit_form_needs_an_id() {
    let e = load_error(&wrap("<Action/>"));
    assert!(e.to_string().contains("<Action> needs an ID attribute"), "{e}");
}

#[test]
fn main_tree_to_execute_picks_the_tree() {
    let (mut f, _) = factory_for(&[]);
    f.register_behavior_tree_from_text(
        r#"<root BTCPP_format="4" main_tree_to_execute="Second"><BehaviorTree ID="First"><AlwaysFailure/></BehaviorTree><BehaviorTree ID="Second"><AlwaysSuccess/></BehaviorTree></root>"#,
    )
    .unwrap();
    assert_eq!(f.main_tree_id().as_deref(), Some("Second"));
    assert_eq!(f.create_main_tree().unwrap().tick_once().unwrap(), NodeStatus::Success);
}

#[test]
fn unknown_tree_lists_the_registered_ones() {
    let (mut f, _) = factory_for(&[]);
    f.register_behavior_tree_from_text(&wrap("<AlwaysSuccess/>")).unwrap();
    assert_eq!(f.create_tree("Nope").unwrap_err().to_string(), "no BehaviorTree with ID `Nope` (registered: T)");
}

#[test]
fn bare_ampersands_are_accepted_with_a_warning_and_lines_are_kept() {
    let xml = "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"T\">\n<Sequence>\n<Script code=\"a := 1; b := 2\"/>\n<ScriptCondition code=\"a == 1 && b == 2\"/>\n</Sequence>\n</BehaviorTree>\n</root>";
    let (mut f, _) = factory_for(&[]);
    f.register_behavior_tree_from_text(xml).unwrap();
    assert_eq!(f.warnings().len(), 1);
    assert!(f.warnings()[0].starts_with("<text 1>:5: bare `&`"), "{:?}", f.warnings());
    assert_eq!(f.create_tree("T").unwrap().tick_once().unwrap(), NodeStatus::Success);
    let tree = f.create_tree("T").unwrap();
    let condition = tree.nodes().into_iter().find(|n| n.meta.id == "ScriptCondition").unwrap();
    assert_eq!(condition.meta.line, 5);
}

#[test]
fn less_than_inside_an_attribute_is_accepted() {
    let (mut f, _) = factory_for(&[]);
    f.register_behavior_tree_from_text(&wrap(r#"<ScriptCondition code="1 < 2 && 2 <= 2"/>"#)).unwrap();
    assert_eq!(f.create_tree("T").unwrap().tick_once().unwrap(), NodeStatus::Success);
}

#[test]
fn proper_entities_are_left_alone() {
    let (mut f, _) = factory_for(&[]);
    f.register_behavior_tree_from_text(&wrap(r#"<ScriptCondition code="1 &lt; 2 &amp;&amp; 'a' == 'a'"/>"#)).unwrap();
    assert!(f.warnings().is_empty(), "{:?}", f.warnings());
    assert_eq!(f.create_tree("T").unwrap().tick_once().unwrap(), NodeStatus::Success);
}

#[test]
fn ampersands_in_comments_are_not_touched() {
    let (mut f, _) = factory_for(&[]);
    f.register_behavior_tree_from_text(&format!("<!-- a && b -->{}", wrap("<AlwaysSuccess/>"))).unwrap();
    assert!(f.warnings().is_empty(), "{:?}", f.warnings());
}

#[test]
fn missing_format_attribute_is_a_warning() {
    let (mut f, _) = factory_for(&[]);
    f.register_behavior_tree_from_text(r#"<root><BehaviorTree ID="T"><AlwaysSuccess/></BehaviorTree></root>"#).unwrap();
    assert!(f.warnings()[0].contains("no BTCPP_format attribute"));
}

#[test]
fn declared_but_unimplemented_nodes_need_auto_stub() {
    let mut f = BehaviorTreeFactory::new();
    f.register_node_models_from_text(
        r#"<root BTCPP_format="4"><TreeNodesModel><Action ID="Dock"/><Decorator ID="Gate"/><Control ID="Pipeline"/></TreeNodesModel></root>"#,
        std::path::Path::new("models.xml"),
    )
    .unwrap();
    f.register_behavior_tree_from_text(&wrap("<Pipeline><Gate><Dock/></Gate></Pipeline>")).unwrap();
    assert!(f.check().unwrap_err().to_string().contains("declared in a <TreeNodesModel> but has no implementation"));
    f.set_auto_stub(true);
    let report = f.check().unwrap();
    assert!(
        report.warnings.iter().any(|w| w.contains("control `Pipeline` has no implementation; stubbed as a Sequence"))
    );
    assert_eq!(f.create_tree("T").unwrap().tick_once().unwrap(), NodeStatus::Success);
}

#[test]
fn tree_nodes_model_reads_kinds_ports_and_defaults() {
    let mut f = BehaviorTreeFactory::new();
    let n = f
        .register_node_models_from_text(
            r#"<root BTCPP_format="4"><TreeNodesModel>
                 <Condition ID="Near"><input_port name="d" type="double" default="1.0">metres</input_port>
                 <output_port name="o" type="std::string"/><inout_port name="io"/></Condition>
               </TreeNodesModel></root>"#,
            std::path::Path::new("m.xml"),
        )
        .unwrap();
    assert_eq!(n, 1);
    let m = f.model("Near").unwrap();
    assert_eq!(m.kind, NodeKind::Condition);
    assert_eq!(m.ports.len(), 3);
    assert_eq!(m.ports[0].default.as_deref(), Some("1.0"));
    assert_eq!(m.ports[0].description, "metres");
}

#[test]
fn trees_written_back_to_xml_load_again_identically() {
    let (mut f, _) = factory_for(&[("A", r#"["SUCCESS"]"#)]);
    let text = r#"<root BTCPP_format="4" main_tree_to_execute="M">
      <BehaviorTree ID="M"><Sequence name="top"><SubTree ID="S" v="{k}"/><A x="{k}" _skipIf="k == 'x'"/></Sequence></BehaviorTree>
      <BehaviorTree ID="S"><Script code="v := 'a &amp; b'"/></BehaviorTree></root>"#;
    f.register_behavior_tree_from_text(text).unwrap();
    let written = f.to_xml();
    let (mut g, _) = factory_for(&[("A", r#"["SUCCESS"]"#)]);
    g.register_behavior_tree_from_text(&written).unwrap();
    assert_eq!(g.to_xml(), written);
    let snapshot = |f: &BehaviorTreeFactory| {
        f.create_main_tree()
            .unwrap()
            .nodes()
            .iter()
            .map(|n| (n.meta.path.clone(), n.meta.attributes.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(snapshot(&f), snapshot(&g));
    let mut t = g.create_main_tree().unwrap();
    assert_eq!(t.tick_once().unwrap(), NodeStatus::Success);
    assert_eq!(t.blackboard().get_as::<String>("k").as_deref(), Some("a & b"));
}

#[test]
fn node_models_export_reads_back() {
    let (f, _) = factory_for(&[("Dock", r#"["SUCCESS"]"#)]);
    let xml = f.node_models_xml();
    assert!(xml.contains("<Action ID=\"Dock\"/>"), "{xml}");
    let mut g = BehaviorTreeFactory::new();
    assert_eq!(g.register_node_models_from_text(&xml, std::path::Path::new("x")).unwrap(), 1);
}

#[test]
fn dot_export_draws_every_node_and_edge() {
    let (mut f, _) = factory_for(&[("A", r#"["SUCCESS"]"#)]);
    f.register_behavior_tree_from_text(&wrap(r#"<Sequence><A/><Inverter name="not"><A/></Inverter></Sequence>"#))
        .unwrap();
    let dot = f.create_tree("T").unwrap().to_dot();
    assert!(dot.starts_with("digraph BehaviorTree {"));
    assert_eq!(dot.matches(" -> ").count(), 3);
    assert!(dot.contains("label=\"Inverter\\nnot\""));
}

#[test]
fn check_reports_trees_nodes_and_main_tree() {
    let (mut f, _) = factory_for(&[("A", r#"["SUCCESS"]"#)]);
    f.register_behavior_tree_from_text(&wrap("<Sequence><A/><A/></Sequence>")).unwrap();
    let report = f.check().unwrap();
    assert_eq!(report.main_tree.as_deref(), Some("T"));
    assert_eq!(report.nodes, 3);
    assert_eq!(report.node_ids, ["A", "Sequence"]);
    assert_eq!(report.trees[0].line, 1);
}

fn typed_factory() -> BehaviorTreeFactory {
    let mut f = BehaviorTreeFactory::new();
    f.register_simple_action("SetInt", [ferrobot_bt::PortModel::output::<i64>("out")], |ctx| {
        ctx.set_output("out", 1i64)?;
        Ok(NodeStatus::Success)
    });
    f.register_simple_condition("IsTrue", [ferrobot_bt::PortModel::input::<bool>("flag")], |ctx| ctx.get_input("flag"));
    f.register_simple_action("Say", [ferrobot_bt::PortModel::input::<String>("text")], |_| Ok(NodeStatus::Success));
    f
}

#[test]
fn ports_sharing_an_entry_must_agree_on_its_type() {
    let mut f = typed_factory();
    f.register_behavior_tree_from_text("<root BTCPP_format=\"4\"><BehaviorTree ID=\"T\"><Sequence>\n<SetInt out=\"{x}\"/>\n<IsTrue flag=\"{x}\"/></Sequence></BehaviorTree></root>").unwrap();
    let e = f.check().unwrap_err().to_string();
    assert_eq!(
        e,
        "<text 1>:3: port `flag` of `IsTrue` uses blackboard entry `x` as bool, but `SetInt` (<text 1>:2) uses it as int"
    );
}

#[test]
fn type_agreement_is_checked_through_subtree_remapping() {
    let mut f = typed_factory();
    f.register_behavior_tree_from_text(
        r#"<root BTCPP_format="4" main_tree_to_execute="M">
        <BehaviorTree ID="M"><Sequence><SetInt out="{x}"/><SubTree ID="S" inner="{x}"/></Sequence></BehaviorTree>
        <BehaviorTree ID="S"><IsTrue flag="{inner}"/></BehaviorTree></root>"#,
    )
    .unwrap();
    assert!(f.check().unwrap_err().to_string().contains("uses blackboard entry `inner` as bool"));
}

#[test]
fn string_ports_may_share_any_entry() {
    let mut f = typed_factory();
    f.register_behavior_tree_from_text(&wrap(r#"<Sequence><SetInt out="{x}"/><Say text="{x}"/></Sequence>"#)).unwrap();
    assert_eq!(f.create_tree("T").unwrap().tick_once().unwrap(), NodeStatus::Success);
}

#[test]
fn trees_are_send() {
    fn assert_send<T: Send>() {}
    assert_send::<ferrobot_bt::Tree>();
    assert_send::<BehaviorTreeFactory>();
}
