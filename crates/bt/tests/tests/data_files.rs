//! Every XML file of the shared corpus loads and runs to a sensible end with mocks.

use super::common::data;
use ferrobot_bt::{
    BehaviorTreeFactory, Blackboard, Clock, MockSpec, NodeStatus, TransitionRecorder, register_nav2_nodes,
};
use std::time::Duration;

fn nav2_factory() -> BehaviorTreeFactory {
    let mut factory = BehaviorTreeFactory::new();
    register_nav2_nodes(&mut factory);
    factory.register_node_models_from_file(&data("navigation2__nav2_tree_nodes.xml")).expect("models");
    factory
}

fn run(factory: &mut BehaviorTreeFactory, spec: &str) -> (NodeStatus, TransitionRecorder, u64, MockSpec) {
    let spec = MockSpec::from_json(spec).expect("spec");
    spec.install(factory);
    let mut tree = factory
        .create_tree_with(&factory.main_tree_id().expect("main"), Blackboard::new(), Clock::manual())
        .expect("tree");
    spec.prepare(&tree).expect("blackboard");
    let log = TransitionRecorder::new();
    tree.add_logger(Box::new(log.clone()));
    let status =
        tree.tick_while_running_limited(Duration::from_secs_f64(spec.tick_period_s), spec.max_ticks).expect("run");
    (status, log, tree.tick_count(), spec)
}

#[test]
fn nav2_tree_nodes_catalogue_declares_81_models() {
    let mut factory = BehaviorTreeFactory::new();
    let n = factory.register_node_models_from_file(&data("navigation2__nav2_tree_nodes.xml")).expect("models");
    assert_eq!(n, 81);
    let backup = factory.model("BackUp").expect("BackUp");
    assert_eq!(backup.ports.len(), 8);
    assert_eq!(backup.port("backup_dist").and_then(|p| p.default.as_deref()), Some("0.15"));
}

#[test]
fn every_nav2_tree_checks() {
    for file in [
        "navigation2__navigate_to_pose_w_replanning_and_recovery.xml",
        "navigation2__navigate_w_replanning_and_recovery.xml",
        "navigation2__navigate_w_replanning_distance.xml",
        "navigation2__navigate_w_replanning_speed.xml",
        "navigation2__follow_point.xml",
    ] {
        let mut factory = nav2_factory();
        factory.set_auto_stub(true);
        factory.register_behavior_tree_from_file(&data(file)).expect(file);
        let report = factory.check().expect(file);
        assert!(report.nodes > 3, "{file}");
    }
}

#[test]
fn nav2_navigate_to_pose_runs_with_default_mocks() {
    let mut factory = nav2_factory();
    factory
        .register_behavior_tree_from_file(&data("navigation2__navigate_to_pose_w_replanning_and_recovery.xml"))
        .unwrap();
    let (status, log, ticks, _) =
        run(&mut factory, r#"{"nodes": {"GoalUpdated": "FAILURE", "FollowPath": {"running_ticks": 3}}}"#);
    assert_eq!(status, NodeStatus::Success);
    assert!(ticks >= 4, "{ticks}");
    assert!(!log.transitions().is_empty());
}

/// A `Write` whose bytes the test can read after the tree took the logger.
#[derive(Clone, Default)]
struct SharedBuffer(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);

impl std::io::Write for SharedBuffer {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

const NAV2_LEAVES: [&str; 12] = [
    "GlobalUpdatedGoal",
    "IsGoalNearby",
    "ComputePathToPose",
    "WouldAPlannerRecoveryHelp",
    "WouldAControllerRecoveryHelp",
    "ClearEntireCostmap",
    "GoalUpdated",
    "FollowPath",
    "Spin",
    "Wait",
    "BackUp",
    "TruncatePathLocal",
];

/// Runs Nav2's main tree with a JSONL logger and returns the leaves' completed/RUNNING events
/// read back from the JSONL text.
fn nav2_jsonl_run(spec: &str) -> (NodeStatus, Vec<String>) {
    let mut factory = nav2_factory();
    factory
        .register_behavior_tree_from_file(&data("navigation2__navigate_to_pose_w_replanning_and_recovery.xml"))
        .unwrap();
    let spec = MockSpec::from_json(spec).expect("spec");
    spec.install(&mut factory);
    let mut tree =
        factory.create_tree_with("NavigateToPoseWReplanningAndRecovery", Blackboard::new(), Clock::manual()).unwrap();
    spec.prepare(&tree).unwrap();
    let buffer = SharedBuffer::default();
    tree.add_logger(Box::new(ferrobot_bt::JsonlLogger::new(buffer.clone())));
    let status = tree.tick_while_running_limited(Duration::from_millis(100), 1000).unwrap();
    tree.flush_loggers();
    let text = String::from_utf8(buffer.0.lock().unwrap().clone()).unwrap();
    let transitions = ferrobot_bt::parse_jsonl(&text).unwrap();
    let events = transitions
        .iter()
        .filter(|t| NAV2_LEAVES.contains(&t.id.as_str()) && t.to != NodeStatus::Idle)
        .map(|t| format!("{}:{}", t.name, t.to))
        .collect();
    (status, events)
}

#[test]
fn nav2_planner_fails_twice_then_recovers_in_documented_order() {
    let spec = std::fs::read_to_string(data("mocks/nav2_planner_fails_twice.json")).unwrap();
    let (status, events) = nav2_jsonl_run(&spec);
    assert_eq!(status, NodeStatus::Success);
    let expected = [
        // First planning attempt fails; the planner's context recovery clears the global costmap.
        "GlobalUpdatedGoal:SUCCESS",
        "ComputePathToPose:FAILURE",
        "WouldAPlannerRecoveryHelp:SUCCESS",
        "ClearGlobalCostmap-Context:SUCCESS",
        // Its one retry fails too, so the whole navigation fails into the system recovery:
        "GlobalUpdatedGoal:SUCCESS",
        "ComputePathToPose:FAILURE",
        "WouldAControllerRecoveryHelp:SUCCESS",
        "GoalUpdated:FAILURE",
        // RoundRobin's first action: clear local, then global costmap.
        "ClearLocalCostmap-Subtree:SUCCESS",
        "ClearGlobalCostmap-Subtree:SUCCESS",
        // Navigation restarts; the third plan succeeds and the controller follows it.
        "GlobalUpdatedGoal:SUCCESS",
        "ComputePathToPose:SUCCESS",
        "FollowPath:RUNNING",
        "FollowPath:SUCCESS",
    ];
    assert_eq!(events, expected);
}

#[test]
fn nav2_round_robin_tries_each_recovery_in_turn_until_retries_run_out() {
    let spec = r#"{"nodes": {"GoalUpdated": "FAILURE", "ComputePathToPose": "FAILURE", "WouldAPlannerRecoveryHelp": "FAILURE"}}"#;
    let (status, events) = nav2_jsonl_run(spec);
    assert_eq!(status, NodeStatus::Failure);
    let recoveries: Vec<&str> = events
        .iter()
        .filter(|e| e.ends_with(":SUCCESS"))
        .map(|e| e.trim_end_matches(":SUCCESS"))
        .filter(|e| ["ClearLocalCostmap-Subtree", "Spin", "Wait", "BackUp"].contains(e))
        .collect();
    // number_of_retries="6": six recoveries, RoundRobin resuming after the last one each time.
    assert_eq!(
        recoveries,
        ["ClearLocalCostmap-Subtree", "Spin", "Wait", "BackUp", "ClearLocalCostmap-Subtree", "Spin"]
    );
    assert_eq!(events.iter().filter(|e| *e == "ComputePathToPose:FAILURE").count(), 7);
}

#[test]
fn nav2_replanning_trees_run_to_success() {
    for file in [
        "navigation2__navigate_w_replanning_and_recovery.xml",
        "navigation2__navigate_w_replanning_distance.xml",
        "navigation2__navigate_w_replanning_speed.xml",
    ] {
        let mut factory = nav2_factory();
        factory.register_behavior_tree_from_file(&data(file)).unwrap();
        let spec = std::fs::read_to_string(data("mocks/nav2_default.json")).unwrap();
        let (status, log, ticks, _) = run(&mut factory, &spec);
        assert_eq!(status, NodeStatus::Success, "{file}");
        assert!(ticks >= 3, "{file}: {ticks}");
        assert!(log.transitions().iter().any(|t| t.id == "FollowPath" && t.to == NodeStatus::Success), "{file}");
    }
}

#[test]
fn nav2_follow_point_keeps_running_until_the_controller_fails() {
    let mut factory = nav2_factory();
    factory.register_behavior_tree_from_file(&data("navigation2__follow_point.xml")).unwrap();
    let spec = std::fs::read_to_string(data("mocks/nav2_follow_point.json")).unwrap();
    let (status, _, ticks, spec) = run(&mut factory, &spec);
    // KeepRunningUntilFailure turns the controller's successes into RUNNING; its failure ends it.
    assert_eq!(status, NodeStatus::Failure);
    assert_eq!(spec.activations()["FollowPath"], 3);
    // 3 ticks per successful activation (2 RUNNING + the success), 2 for the failing one.
    assert_eq!(ticks, 8);
}

#[test]
fn nav2_docking_example_lowercase_inverter_is_rejected_with_a_suggestion() {
    let mut factory = nav2_factory();
    factory.set_auto_stub(true);
    factory.register_behavior_tree_from_file(&data("navigation2__application_example.xml")).unwrap();
    let error = factory.check().unwrap_err().to_string();
    assert!(
        error.ends_with(
            "navigation2__application_example.xml:22: node not recognized: `inverter` (did you mean Inverter?)"
        ),
        "{error}"
    );
}

#[test]
fn nav2_docking_example_runs_once_inverter_is_aliased() {
    let mut factory = nav2_factory();
    factory.register_alias("inverter", "Inverter").unwrap();
    factory.register_behavior_tree_from_file(&data("navigation2__application_example.xml")).unwrap();
    let spec = std::fs::read_to_string(data("mocks/nav2_docking.json")).unwrap();
    let (status, log, _, spec) = run(&mut factory, &spec);
    assert_eq!(status, NodeStatus::Success);
    // On the dock (charging) → undock, two navigations, two waits, dock.
    let activations = spec.activations();
    assert_eq!(activations["UndockRobot"], 1);
    assert_eq!(activations["NavigateToPose"], 2);
    assert_eq!(activations["Wait"], 2);
    assert_eq!(activations["DockRobot"], 1);
    assert!(log.transitions().iter().any(|t| t.name == "ApplicationTaskWithDocking" && t.to == NodeStatus::Success));
}

fn bt_cpp_factory(spec: &str) -> (BehaviorTreeFactory, MockSpec) {
    let mut factory = BehaviorTreeFactory::new();
    let spec = MockSpec::from_json(spec).unwrap();
    spec.install(&mut factory);
    (factory, spec)
}

#[test]
fn bt_cpp_t09_scripting_with_bare_ampersands_and_enums() {
    let spec = std::fs::read_to_string(data("mocks/say_something.json")).unwrap();
    let (mut factory, _) = bt_cpp_factory(&spec);
    factory.register_behavior_tree_from_file(&data("BehaviorTree.CPP__t09_scripting.xml")).unwrap();
    assert!(factory.warnings().iter().any(|w| w.contains("t09_scripting.xml:6: bare `&`")), "{:?}", factory.warnings());
    let mut tree = factory.create_main_tree().unwrap();
    let log = TransitionRecorder::new();
    tree.add_logger(Box::new(log.clone()));
    assert_eq!(tree.tick_while_running(Duration::ZERO).unwrap(), NodeStatus::Success);
    assert_eq!(tree.blackboard().get_as::<i64>("A"), Some(42));
    // The tutorial's literal is 3.14 (not π): compare the text that was stored.
    assert_eq!(tree.blackboard().get_as::<String>("B").as_deref(), Some("3.14"));
    assert_eq!(tree.blackboard().get_as::<i64>("color"), Some(1));
    assert_eq!(tree.blackboard().get_as::<String>("msg").as_deref(), Some("hello world"));
    let said = log.transitions().iter().filter(|t| t.id == "SaySomething" && t.to == NodeStatus::Success).count();
    assert_eq!(said, 4);
}

#[test]
fn bt_cpp_t14_subtree_model_defaults_and_remapping() {
    let (mut factory, _) = bt_cpp_factory("{}");
    factory.register_behavior_tree_from_file(&data("BehaviorTree.CPP__t14_subtree_model.xml_subtree.xml")).unwrap();
    factory.register_behavior_tree_from_file(&data("BehaviorTree.CPP__t14_subtree_model.xml_maintree.xml")).unwrap();
    let mut tree = factory.create_tree("MainTree").unwrap();
    // BT.CPP's expected result: the ScriptCondition sees out_result==69 via the model's default remap.
    assert_eq!(tree.tick_while_running(Duration::ZERO).unwrap(), NodeStatus::Success);
    assert_eq!(tree.blackboard().get_as::<i64>("out_result"), Some(69));
    assert_eq!(tree.blackboard().get_as::<String>("out_state").as_deref(), Some("ACTIVE"));
    assert!(!tree.blackboard().contains("sub_in_value"), "the literal default lives in the SubTree's blackboard");
}

#[test]
fn bt_cpp_t17_explicit_remap_plus_autoremap() {
    let spec = std::fs::read_to_string(data("mocks/say_something.json")).unwrap();
    let (mut factory, _) = bt_cpp_factory(&spec);
    factory.register_behavior_tree_from_file(&data("BehaviorTree.CPP__t17_blackboard_backup.xml")).unwrap();
    let mut tree = factory.create_tree("MainTree").unwrap();
    assert_eq!(tree.tick_while_running(Duration::ZERO).unwrap(), NodeStatus::Success);
    // `reply` was created inside Sub and, with _autoremap, lives in the parent blackboard.
    assert_eq!(tree.blackboard().get_as::<String>("reply").as_deref(), Some("done"));
}

#[test]
fn bt_cpp_nested_includes_resolve_relative_to_the_including_file() {
    let mut factory = BehaviorTreeFactory::new();
    let ids = factory
        .register_behavior_tree_from_file(&data("BehaviorTree.CPP__tests_trees/parent_include_child_include_child.xml"))
        .unwrap();
    assert_eq!(ids, ["ChildChildNoInclude", "ChildIncludeChild", "ParentIncludeChildIncludeChild"]);
    // Only the top-level document's main_tree_to_execute counts.
    assert_eq!(factory.main_tree_id().as_deref(), Some("ParentIncludeChildIncludeChild"));
    let mut tree = factory.create_main_tree().unwrap();
    assert_eq!(tree.tick_while_running(Duration::ZERO).unwrap(), NodeStatus::Success);
    assert_eq!(tree.node_count(), 7);
}

#[test]
fn bt_cpp_example_trees_check_with_the_example_node_model() {
    for file in ["BehaviorTree.CPP__t09_scripting.xml", "BehaviorTree.CPP__t17_blackboard_backup.xml"] {
        let mut factory = BehaviorTreeFactory::new();
        factory.register_node_models_from_file(&data("mocks/bt_cpp_example_nodes.xml")).unwrap();
        factory.set_auto_stub(true);
        factory.register_behavior_tree_from_file(&data(file)).unwrap();
        let report = factory.check().unwrap();
        assert!(report.node_ids.contains(&"SaySomething".to_string()), "{file}");
    }
}

fn xml_files(dir: &std::path::Path, out: &mut Vec<String>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            if path.file_name().is_some_and(|n| n != "mocks") {
                xml_files(&path, out);
            }
        } else if path.extension().is_some_and(|e| e == "xml") {
            out.push(path.strip_prefix(data("")).unwrap().display().to_string());
        }
    }
}

#[test]
fn every_corpus_file_loads() {
    // How a user loads each file: with Nav2's catalogue, BT.CPP's example node, an alias for the
    // lower-case `inverter`, or together with its companion document.
    let mut covered = Vec::new();
    let mut check = |files: &[&str], configure: &dyn Fn(&mut BehaviorTreeFactory)| {
        let mut factory = nav2_factory();
        factory.register_node_models_from_file(&data("mocks/bt_cpp_example_nodes.xml")).unwrap();
        factory.set_auto_stub(true);
        configure(&mut factory);
        for f in files {
            factory.register_behavior_tree_from_file(&data(f)).unwrap_or_else(|e| panic!("{e}"));
            covered.push(f.to_string());
        }
        let report = factory.check().unwrap_or_else(|e| panic!("{files:?}: {e}"));
        assert!(report.nodes > 0 || files[0].ends_with("nav2_tree_nodes.xml"), "{files:?}");
    };
    let none: &dyn Fn(&mut BehaviorTreeFactory) = &|_| {};
    for f in [
        "navigation2__navigate_to_pose_w_replanning_and_recovery.xml",
        "navigation2__navigate_w_replanning_and_recovery.xml",
        "navigation2__navigate_w_replanning_distance.xml",
        "navigation2__navigate_w_replanning_speed.xml",
        "navigation2__follow_point.xml",
        "navigation2__nav2_tree_nodes.xml",
        "BehaviorTree.CPP__t09_scripting.xml",
        "BehaviorTree.CPP__t17_blackboard_backup.xml",
        "BehaviorTree.CPP__t14_subtree_model.xml_subtree.xml",
        "BehaviorTree.CPP__tests_trees/child/child/child_child_no_include.xml",
        "BehaviorTree.CPP__tests_trees/child/child_include_child.xml",
        "BehaviorTree.CPP__tests_trees/parent_include_child_include_child.xml",
    ] {
        check(&[f], none);
    }
    check(
        &[
            "BehaviorTree.CPP__t14_subtree_model.xml_maintree.xml",
            "BehaviorTree.CPP__t14_subtree_model.xml_subtree.xml",
        ],
        none,
    );
    check(&["navigation2__application_example.xml"], &|f| f.register_alias("inverter", "Inverter").unwrap());
    let mut all = Vec::new();
    xml_files(&data(""), &mut all);
    for file in all {
        assert!(covered.contains(&file), "{file} is not covered by this test");
    }
}
