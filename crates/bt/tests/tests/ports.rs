//! Blackboard, ports, SubTree remapping, and leaves registered from Rust.

use ferrobot_bt::NodeStatus::{Failure, Running, Success};
use ferrobot_bt::{
    BehaviorTreeFactory, Blackboard, BtError, NodeContext, NodeStatus, PortModel, PortType, PortValue, StatefulAction,
    Value,
};
use std::sync::{Arc, Mutex};

fn tree(xml: &str) -> ferrobot_bt::Tree {
    let mut f = io_factory();
    f.register_behavior_tree_from_text(xml).unwrap();
    f.create_main_tree().unwrap()
}

/// `Copy` copies `in` to `out`; `Add` writes `a + b` to `sum` (typed f64 ports with defaults).
fn io_factory() -> BehaviorTreeFactory {
    let mut f = BehaviorTreeFactory::new();
    f.register_simple_action("Copy", [PortModel::input::<String>("in"), PortModel::output::<String>("out")], |ctx| {
        let v: String = ctx.get_input("in")?;
        ctx.set_output("out", v)?;
        Ok(NodeStatus::Success)
    });
    f.register_simple_action(
        "Add",
        [
            PortModel::input::<f64>("a"),
            PortModel::input::<f64>("b").with_default("10"),
            PortModel::output::<f64>("sum"),
        ],
        |ctx| {
            let a: f64 = ctx.get_input("a")?;
            let b: f64 = ctx.get_input("b")?;
            ctx.set_output("sum", a + b)?;
            Ok(NodeStatus::Success)
        },
    );
    f.register_simple_action("WriteInput", [PortModel::input::<i64>("x")], |ctx| {
        ctx.set_output("x", 1i64)?;
        Ok(NodeStatus::Success)
    });
    f
}

fn main(body: &str) -> String {
    format!(
        r#"<root BTCPP_format="4" main_tree_to_execute="Main"><BehaviorTree ID="Main">{body}</BehaviorTree></root>"#
    )
}

#[test]
fn input_port_reads_a_blackboard_reference() {
    let mut t = tree(&main(r#"<Copy in="{src}" out="{dst}"/>"#));
    t.blackboard().set("src", "hello".into()).unwrap();
    assert_eq!(t.tick_once().unwrap(), Success);
    assert_eq!(t.blackboard().get_as::<String>("dst").as_deref(), Some("hello"));
}

#[test]
fn literal_input_is_converted_to_the_port_type() {
    let mut t = tree(&main(r#"<Add a="1.5" b="2" sum="{s}"/>"#));
    t.tick_once().unwrap();
    assert_eq!(t.blackboard().get_as::<f64>("s"), Some(3.5));
}

#[test]
fn omitted_port_uses_the_model_default() {
    let mut t = tree(&main(r#"<Add a="1" sum="{s}"/>"#));
    t.tick_once().unwrap();
    assert_eq!(t.blackboard().get_as::<f64>("s"), Some(11.0));
}

#[test]
fn string_entry_converts_to_a_number_on_read() {
    let mut t = tree(&main(r#"<Add a="{a}" sum="{s}"/>"#));
    t.blackboard().set("a", "2.25".into()).unwrap();
    t.tick_once().unwrap();
    assert_eq!(t.blackboard().get_as::<f64>("s"), Some(12.25));
}

#[test]
fn same_name_remapping_with_equals() {
    let mut t = tree(&main(r#"<Copy in="{=}" out="{=}"/>"#));
    t.blackboard().set("in", "x".into()).unwrap();
    t.tick_once().unwrap();
    assert_eq!(t.blackboard().get_as::<String>("out").as_deref(), Some("x"));
}

#[test]
fn missing_blackboard_entry_is_an_error_naming_node_and_port() {
    let mut t = tree(&main(r#"<Copy name="copier" in="{nothing}" out="{dst}"/>"#));
    let error = t.tick_once().unwrap_err();
    assert_eq!(error.to_string(), "node `copier`: port `in`: blackboard entry `nothing` is not set");
}

#[test]
fn writing_an_input_port_is_an_error() {
    let mut t = tree(&main(r#"<WriteInput x="{x}"/>"#));
    assert!(t.tick_once().unwrap_err().to_string().contains("is an input port"));
}

#[test]
fn output_port_with_a_literal_is_an_error() {
    let mut t = tree(&main(r#"<Copy in="a" out="b"/>"#));
    assert!(t.tick_once().unwrap_err().to_string().contains("holds the literal `b`"));
}

const SUBTREES: &str = r#"
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="outer := 'O'; secret := 's'; _private := 1"/>
      <SubTree ID="Inner" input="{outer}" result="{answer}" fixed="literal"/>
      <SubTree ID="Auto" _autoremap="true"/>
      <SubTree ID="Root"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Inner">
    <Sequence>
      <Copy in="{input}" out="{result}"/>
      <Copy in="{fixed}" out="{local_only}"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Auto">
    <Sequence>
      <Copy in="{secret}" out="{seen_by_auto}"/>
      <Script code="private_visible := _private == 1"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Root">
    <Copy in="{@outer}" out="{@from_root}"/>
  </BehaviorTree>
</root>"#;

#[test]
fn subtree_remapping_reads_and_writes_through_the_parent() {
    let mut f = io_factory();
    f.register_behavior_tree_from_text(SUBTREES).unwrap();
    let mut t = f.create_main_tree().unwrap();
    let status = t.tick_once();
    // `_private` is not auto-remapped, so the Auto subtree's script fails to find it.
    assert!(status.unwrap_err().to_string().contains("variable not found: `_private`"));
    assert_eq!(t.blackboard().get_as::<String>("answer").as_deref(), Some("O"));
    assert_eq!(t.blackboard().get_as::<String>("seen_by_auto").as_deref(), Some("s"));
    // Entries created in a SubTree without remapping stay inside it.
    assert!(!t.blackboard().contains("local_only"));
}

#[test]
fn at_prefix_reaches_the_root_blackboard_from_a_subtree() {
    let mut f = io_factory();
    f.register_behavior_tree_from_text(&SUBTREES.replace("_private == 1", "true")).unwrap();
    let mut t = f.create_main_tree().unwrap();
    assert_eq!(t.tick_once().unwrap(), Success);
    assert_eq!(t.blackboard().get_as::<String>("from_root").as_deref(), Some("O"));
}

#[test]
fn subtree_without_remapping_is_isolated() {
    let mut f = io_factory();
    f.register_behavior_tree_from_text(
        r#"<root BTCPP_format="4" main_tree_to_execute="M">
             <BehaviorTree ID="M"><Sequence><Script code="x := 1"/><SubTree ID="S"/></Sequence></BehaviorTree>
             <BehaviorTree ID="S"><ScriptCondition code="x == 1"/></BehaviorTree></root>"#,
    )
    .unwrap();
    let mut t = f.create_main_tree().unwrap();
    assert!(t.tick_once().unwrap_err().to_string().contains("variable not found: `x`"));
}

#[test]
fn blackboard_entries_are_typed_and_counted() {
    let bb = Blackboard::new();
    bb.set("n", Value::Int(1)).unwrap();
    bb.set("n", Value::Double(2.0)).unwrap();
    assert_eq!(bb.get("n"), Some(Value::Int(2)));
    assert!(bb.set("n", Value::Double(2.5)).is_err(), "an int entry does not silently truncate");
    let entry = bb.entry("n").unwrap();
    assert_eq!((entry.port_type, entry.sequence_id), (PortType::Int, 2));
    assert!(bb.unset("n"));
    assert!(!bb.contains("n"));
}

#[test]
fn declared_entry_takes_its_type_from_the_declaration() {
    let bb = Blackboard::new();
    bb.declare("speed", PortType::Double);
    bb.set("speed", "0.3".into()).unwrap();
    assert_eq!(bb.get("speed"), Some(Value::Double(0.3)));
    assert!(matches!(bb.set("speed", "fast".into()), Err(BtError::Blackboard { .. })));
}

#[derive(Clone, Debug, PartialEq)]
struct Pose {
    x: f64,
    y: f64,
}

impl PortValue for Pose {
    fn parse(text: &str) -> Result<Self, String> {
        let (x, y) = text.split_once(';').ok_or("expected x;y")?;
        Ok(Pose { x: x.trim().parse().map_err(|_| "bad x")?, y: y.trim().parse().map_err(|_| "bad y")? })
    }
}

#[test]
fn user_types_convert_from_strings_and_travel_as_any() {
    let mut f = BehaviorTreeFactory::new();
    f.register_simple_action("Goto", [PortModel::input::<Pose>("goal"), PortModel::output::<Pose>("reached")], |ctx| {
        let goal: Pose = ctx.get_input("goal")?;
        ctx.set_output("reached", Pose { x: goal.x * 2.0, y: goal.y })?;
        Ok(NodeStatus::Success)
    });
    f.register_behavior_tree_from_text(&main(r#"<Goto goal="1.5;2" reached="{p}"/>"#)).unwrap();
    let mut t = f.create_main_tree().unwrap();
    t.tick_once().unwrap();
    assert_eq!(t.blackboard().get_as::<Pose>("p"), Some(Pose { x: 3.0, y: 2.0 }));
}

#[test]
fn sync_action_returning_running_is_a_logic_error() {
    let mut f = BehaviorTreeFactory::new();
    f.register_simple_action("Bad", std::iter::empty(), |_| Ok(NodeStatus::Running));
    f.register_behavior_tree_from_text(&main("<Bad/>")).unwrap();
    let mut t = f.create_main_tree().unwrap();
    assert!(t.tick_once().unwrap_err().to_string().contains("must never return RUNNING"));
}

#[test]
fn condition_closures_map_bool_to_status() {
    let mut f = BehaviorTreeFactory::new();
    f.register_simple_condition("Even", [PortModel::input::<i64>("n")], |ctx| Ok(ctx.get_input::<i64>("n")? % 2 == 0));
    f.register_behavior_tree_from_text(&main(r#"<Sequence><Even n="4"/><Even n="3"/></Sequence>"#)).unwrap();
    let mut t = f.create_main_tree().unwrap();
    assert_eq!(t.tick_once().unwrap(), Failure);
}

/// Records its protocol calls.
struct Recorder {
    calls: Arc<Mutex<Vec<String>>>,
    ticks_left: u32,
}

impl StatefulAction for Recorder {
    fn on_start(&mut self, _: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        self.calls.lock().unwrap().push("start".into());
        self.ticks_left = 2;
        Ok(NodeStatus::Running)
    }
    fn on_running(&mut self, _: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        self.calls.lock().unwrap().push("running".into());
        self.ticks_left -= 1;
        Ok(if self.ticks_left == 0 { NodeStatus::Success } else { NodeStatus::Running })
    }
    fn on_halted(&mut self, _: &mut NodeContext<'_, '_>) {
        self.calls.lock().unwrap().push("halted".into());
    }
}

fn recorder_factory(calls: &Arc<Mutex<Vec<String>>>) -> BehaviorTreeFactory {
    let mut f = BehaviorTreeFactory::new();
    let c = calls.clone();
    f.register_stateful_action("Work", std::iter::empty(), move || Recorder { calls: c.clone(), ticks_left: 0 });
    f
}

#[test]
fn stateful_action_follows_start_running_protocol() {
    let calls = Arc::new(Mutex::new(Vec::new()));
    let mut f = recorder_factory(&calls);
    f.register_behavior_tree_from_text(&main("<Work/>")).unwrap();
    let mut t = f.create_main_tree().unwrap();
    assert_eq!(t.tick_exactly_once().unwrap(), Running);
    assert_eq!(t.tick_exactly_once().unwrap(), Running);
    assert_eq!(t.tick_exactly_once().unwrap(), Success);
    assert_eq!(*calls.lock().unwrap(), ["start", "running", "running"]);
}

#[test]
fn halt_reaches_only_running_nodes() {
    let calls = Arc::new(Mutex::new(Vec::new()));
    let mut f = recorder_factory(&calls);
    f.register_behavior_tree_from_text(&main(r#"<Sequence><Work name="a"/><Work name="b"/></Sequence>"#)).unwrap();
    let mut t = f.create_main_tree().unwrap();
    t.tick_exactly_once().unwrap();
    t.halt();
    // Only `a` was running: `b` (IDLE) is not halted.
    assert_eq!(*calls.lock().unwrap(), ["start", "halted"]);
    assert_eq!(t.status_of("a"), Some(NodeStatus::Idle));
    t.halt();
    assert_eq!(calls.lock().unwrap().len(), 2, "halting an idle tree does nothing");
}

/// Succeeds once another thread has set the flag.
struct WaitForFlag(Arc<std::sync::atomic::AtomicBool>);

impl StatefulAction for WaitForFlag {
    fn on_start(&mut self, ctx: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        self.on_running(ctx)
    }
    fn on_running(&mut self, _: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        Ok(if self.0.load(std::sync::atomic::Ordering::SeqCst) { NodeStatus::Success } else { NodeStatus::Running })
    }
    fn on_halted(&mut self, _: &mut NodeContext<'_, '_>) {}
}

#[test]
fn another_thread_wakes_a_sleeping_tree_up() {
    let flag = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let mut f = BehaviorTreeFactory::new();
    let shared = flag.clone();
    f.register_stateful_action("WaitForFlag", std::iter::empty(), move || WaitForFlag(shared.clone()));
    f.register_behavior_tree_from_text(&main("<WaitForFlag/>")).unwrap();
    let mut t = f.create_main_tree().unwrap();
    let signal = t.wake_up_signal();
    let worker = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(20));
        flag.store(true, std::sync::atomic::Ordering::SeqCst);
        signal.notify();
    });
    // The tree would sleep an hour between ticks; the signal ends the sleep early.
    assert_eq!(t.tick_while_running(std::time::Duration::from_secs(3600)).unwrap(), Success);
    assert!(t.tick_count() <= 2, "one tick before the flag, at most one after");
    worker.join().unwrap();
}
