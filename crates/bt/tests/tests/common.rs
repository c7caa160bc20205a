//! Shared helpers: a tree over scripted leaves, a manual clock and a transition recorder.

#![allow(dead_code)]

use ferrobot_bt::{
    BehaviorTreeFactory, Blackboard, Clock, MockSpec, NodeStatus, PortValue, Transition, TransitionRecorder, Tree,
};
use std::path::PathBuf;

pub fn data(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(path)
}

pub struct Harness {
    pub tree: Tree,
    pub log: TransitionRecorder,
    pub spec: MockSpec,
}

/// Builds `mocks` (id → steps JSON) into a spec whose nodes are declared Actions with free ports.
pub fn spec_for(mocks: &[(&str, &str)]) -> MockSpec {
    let nodes: Vec<String> =
        mocks.iter().map(|(id, steps)| format!("\"{id}\": {{\"kind\": \"Action\", \"steps\": {steps}}}")).collect();
    MockSpec::from_json(&format!("{{\"nodes\": {{{}}}}}", nodes.join(","))).expect("mock spec")
}

/// A factory with the mocks installed.
pub fn factory_for(mocks: &[(&str, &str)]) -> (BehaviorTreeFactory, MockSpec) {
    let spec = spec_for(mocks);
    let mut factory = BehaviorTreeFactory::new();
    spec.install(&mut factory);
    (factory, spec)
}

pub fn wrap(body: &str) -> String {
    format!("<root BTCPP_format=\"4\"><BehaviorTree ID=\"T\">{body}</BehaviorTree></root>")
}

/// A tree `T` whose body is `body`, over scripted leaves, on a manual clock.
pub fn harness(body: &str, mocks: &[(&str, &str)]) -> Harness {
    let (mut factory, spec) = factory_for(mocks);
    factory.register_behavior_tree_from_text(&wrap(body)).expect("xml");
    let mut tree = factory.create_tree_with("T", Blackboard::new(), Clock::manual()).expect("tree");
    let log = TransitionRecorder::new();
    tree.add_logger(Box::new(log.clone()));
    Harness { tree, log, spec }
}

impl Harness {
    pub fn tick(&mut self) -> NodeStatus {
        self.tree.tick_exactly_once().expect("tick")
    }

    pub fn ticks(&mut self, n: usize) -> Vec<NodeStatus> {
        (0..n).map(|_| self.tick()).collect()
    }

    pub fn advance_ms(&mut self, ms: u64) {
        self.tree.clock().advance(std::time::Duration::from_millis(ms));
    }

    pub fn transitions(&self) -> Vec<Transition> {
        self.log.transitions()
    }

    /// `name:TO` for every transition of the named nodes, in order.
    pub fn events(&self, names: &[&str]) -> Vec<String> {
        self.transitions()
            .iter()
            .filter(|t| names.contains(&t.name.as_str()))
            .map(|t| format!("{}:{}", t.name, t.to))
            .collect()
    }

    /// Times `name` was halted (RUNNING → IDLE).
    pub fn halts(&self, name: &str) -> usize {
        self.transitions()
            .iter()
            .filter(|t| t.name == name && t.from == NodeStatus::Running && t.to == NodeStatus::Idle)
            .count()
    }

    /// Activations of mock key `key`.
    pub fn activations(&self, key: &str) -> usize {
        self.spec.activations().get(key).copied().unwrap_or(0)
    }

    pub fn bb<T: PortValue>(&self, key: &str) -> Option<T> {
        self.tree.blackboard().get_as::<T>(key)
    }

    pub fn status_of(&self, name: &str) -> NodeStatus {
        self.tree.status_of(name).expect("node")
    }
}
