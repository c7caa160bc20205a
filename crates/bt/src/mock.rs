//! Scripted leaves for dry runs: a [`MockSpec`] (usually JSON) says, per node name or ID, what
//! each activation returns. The format is documented in the crate docs.

use crate::{
    BehaviorTreeFactory, BtError, ControlContext, CustomNode, NodeImpl, NodeKind, NodeModel, NodeStatus, PortModel,
    PortType, Tree, Value,
};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, Mutex};

#[derive(Deserialize)]
#[serde(untagged)]
enum StepJson {
    Status(String),
    Step(StepObject),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StepObject {
    status: Option<String>,
    running_ticks: Option<u32>,
    writes: Option<BTreeMap<String, serde_json::Value>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NodeObject {
    kind: Option<String>,
    ports: Option<BTreeMap<String, String>>,
    steps: Option<Vec<StepJson>>,
    status: Option<String>,
    running_ticks: Option<u32>,
    writes: Option<BTreeMap<String, serde_json::Value>>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum NodeJson {
    Status(String),
    Steps(Vec<StepJson>),
    Object(NodeObject),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecJson {
    tick_period_ms: Option<u64>,
    max_ticks: Option<u64>,
    default_status: Option<String>,
    #[serde(default)]
    enums: BTreeMap<String, i64>,
    #[serde(default)]
    blackboard: BTreeMap<String, serde_json::Value>,
    #[serde(default)]
    nodes: BTreeMap<String, NodeJson>,
}

/// One scripted activation.
#[derive(Clone, Debug, PartialEq)]
pub struct MockStep {
    /// The status returned when the step completes (SUCCESS or FAILURE).
    pub status: NodeStatus,
    /// Ticks spent RUNNING before `status` is returned (0: synchronous).
    pub running_ticks: u32,
    /// Port names or blackboard keys written when the step completes.
    pub writes: Vec<(String, Value)>,
}

/// The script of one node name or ID.
#[derive(Clone, Debug, PartialEq)]
pub struct MockNode {
    /// Steps, one per activation; the last repeats.
    pub steps: Vec<MockStep>,
    /// A model to declare if no model knows the ID.
    pub model: Option<NodeModel>,
}

/// A parsed mock specification (see the crate docs for the JSON format).
#[derive(Clone, Debug)]
pub struct MockSpec {
    /// Simulated time per root tick (s).
    pub tick_period_s: f64,
    /// Tick limit of a run.
    pub max_ticks: u64,
    /// What unscripted leaves return.
    pub default_status: NodeStatus,
    /// Script enums to register.
    pub enums: BTreeMap<String, i64>,
    /// Root blackboard entries written before the first tick.
    pub blackboard: Vec<(String, Value)>,
    /// Scripts by node name or ID.
    pub nodes: BTreeMap<String, MockNode>,
    activations: Arc<Mutex<HashMap<String, usize>>>,
}

fn status_of(text: &str, key: &str) -> Result<NodeStatus, BtError> {
    match NodeStatus::parse(text) {
        Some(s @ (NodeStatus::Success | NodeStatus::Failure)) => Ok(s),
        _ => Err(BtError::Mock {
            message: format!(
                "node `{key}`: status `{text}` must be SUCCESS or FAILURE (use running_ticks for RUNNING)"
            ),
        }),
    }
}

fn writes_of(writes: Option<BTreeMap<String, serde_json::Value>>) -> Vec<(String, Value)> {
    writes.unwrap_or_default().into_iter().map(|(k, v)| (k, Value::from_json(&v))).collect()
}

fn step_of(step: StepJson, key: &str, default: NodeStatus) -> Result<MockStep, BtError> {
    Ok(match step {
        StepJson::Status(s) => MockStep { status: status_of(&s, key)?, running_ticks: 0, writes: Vec::new() },
        StepJson::Step(o) => MockStep {
            status: o.status.as_deref().map(|s| status_of(s, key)).transpose()?.unwrap_or(default),
            running_ticks: o.running_ticks.unwrap_or(0),
            writes: writes_of(o.writes),
        },
    })
}

impl MockSpec {
    /// Parses the JSON format; errors name the node.
    pub fn from_json(text: &str) -> Result<MockSpec, BtError> {
        let json: SpecJson = serde_json::from_str(text).map_err(|e| BtError::Mock { message: e.to_string() })?;
        let default_status = match &json.default_status {
            Some(s) => status_of(s, "default_status")?,
            None => NodeStatus::Success,
        };
        let mut nodes = BTreeMap::new();
        for (key, node) in json.nodes {
            let mock = match node {
                NodeJson::Status(s) => MockNode {
                    steps: vec![MockStep { status: status_of(&s, &key)?, running_ticks: 0, writes: Vec::new() }],
                    model: None,
                },
                NodeJson::Steps(steps) => MockNode {
                    steps: steps.into_iter().map(|s| step_of(s, &key, default_status)).collect::<Result<_, _>>()?,
                    model: None,
                },
                NodeJson::Object(o) => {
                    let mut steps: Vec<MockStep> = match o.steps {
                        Some(s) => s.into_iter().map(|s| step_of(s, &key, default_status)).collect::<Result<_, _>>()?,
                        None => Vec::new(),
                    };
                    if steps.is_empty() {
                        steps.push(MockStep {
                            status: o
                                .status
                                .as_deref()
                                .map(|s| status_of(s, &key))
                                .transpose()?
                                .unwrap_or(default_status),
                            running_ticks: o.running_ticks.unwrap_or(0),
                            writes: writes_of(o.writes),
                        });
                    }
                    let model = if o.kind.is_some() || o.ports.is_some() {
                        let kind = match o.kind.as_deref().unwrap_or("Action") {
                            "Action" => NodeKind::Action,
                            "Condition" => NodeKind::Condition,
                            other => {
                                return Err(BtError::Mock {
                                    message: format!(
                                        "node `{key}`: kind `{other}` cannot be mocked (Action or Condition)"
                                    ),
                                });
                            }
                        };
                        let mut model = NodeModel::new(&key, kind);
                        match o.ports {
                            Some(ports) => {
                                for (name, direction) in ports {
                                    let dir = PortModel::direction_from_str(&direction).ok_or_else(|| BtError::Mock {
                                        message: format!("node `{key}`: port `{name}` direction `{direction}` (input, output, inout)"),
                                    })?;
                                    model.ports.push(PortModel::new(&name, dir, PortType::Any));
                                }
                            }
                            None => model.any_ports = true,
                        }
                        Some(model)
                    } else {
                        None
                    };
                    MockNode { steps, model }
                }
            };
            if mock.steps.is_empty() {
                return Err(BtError::Mock { message: format!("node `{key}`: the list of steps is empty") });
            }
            nodes.insert(key, mock);
        }
        Ok(MockSpec {
            tick_period_s: json.tick_period_ms.unwrap_or(100) as f64 / 1000.0,
            max_ticks: json.max_ticks.unwrap_or(10_000),
            default_status,
            enums: json.enums,
            blackboard: json.blackboard.into_iter().map(|(k, v)| (k, Value::from_json(&v))).collect(),
            nodes,
            activations: Arc::new(Mutex::new(HashMap::new())),
        })
    }

    /// Declares the mock-only models, registers the enums and makes every stubbed leaf follow
    /// this spec (auto stubs are switched on).
    pub fn install(&self, factory: &mut BehaviorTreeFactory) {
        for (name, value) in &self.enums {
            factory.register_enum_value(name, *value);
        }
        for node in self.nodes.values() {
            if let Some(model) = &node.model {
                if factory.model(&model.id).is_none() {
                    factory.register_model(model.clone());
                }
            }
        }
        factory.set_auto_stub(true);
        let nodes = self.nodes.clone();
        let activations = self.activations.clone();
        let default = self.default_status;
        factory.set_stub_builder(move |info| {
            if !matches!(info.model.kind, NodeKind::Action | NodeKind::Condition) {
                return None;
            }
            let (key, steps) = match nodes.get(info.name).or_else(|| nodes.get(info.id)) {
                Some(node) => {
                    let key = if nodes.contains_key(info.name) { info.name } else { info.id };
                    (key.to_string(), node.steps.clone())
                }
                None => (info.id.to_string(), vec![MockStep { status: default, running_ticks: 0, writes: Vec::new() }]),
            };
            Some(NodeImpl::Custom(Box::new(MockLeaf {
                key,
                steps,
                activations: activations.clone(),
                current: None,
                remaining: 0,
            })))
        });
    }

    /// Writes the spec's blackboard entries into the tree's root blackboard.
    pub fn prepare(&self, tree: &Tree) -> Result<(), BtError> {
        for (key, value) in &self.blackboard {
            tree.blackboard().set(key, value.clone())?;
        }
        Ok(())
    }

    /// Keys of `nodes` that no node has activated (a typo in a node name shows up here).
    pub fn unused_keys(&self) -> Vec<String> {
        let activations = self.activations();
        self.nodes.keys().filter(|k| !activations.contains_key(*k)).cloned().collect()
    }

    /// How many activations each key has had so far.
    pub fn activations(&self) -> BTreeMap<String, usize> {
        self.activations.lock().unwrap_or_else(|p| p.into_inner()).iter().map(|(k, v)| (k.clone(), *v)).collect()
    }
}

struct MockLeaf {
    key: String,
    steps: Vec<MockStep>,
    activations: Arc<Mutex<HashMap<String, usize>>>,
    current: Option<usize>,
    remaining: u32,
}

impl MockLeaf {
    fn complete(&mut self, ctx: &mut ControlContext<'_, '_>) -> Result<NodeStatus, BtError> {
        let step = &self.steps[self.current.take().unwrap_or(0)];
        for (key, value) in &step.writes {
            if ctx.port_key(key).is_some() {
                ctx.set_output_value(key, value.clone())?;
            } else {
                ctx.blackboard().set(key, value.clone())?;
            }
        }
        Ok(step.status)
    }

    fn start(&mut self, ctx: &mut ControlContext<'_, '_>) -> Result<NodeStatus, BtError> {
        let index = {
            let mut map = self.activations.lock().unwrap_or_else(|p| p.into_inner());
            let count = map.entry(self.key.clone()).or_insert(0);
            *count += 1;
            (*count - 1).min(self.steps.len().saturating_sub(1))
        };
        self.current = Some(index);
        self.remaining = self.steps[index].running_ticks;
        if self.remaining == 0 {
            return self.complete(ctx);
        }
        Ok(NodeStatus::Running)
    }
}

/// A mock leaf is ticked like a synchronous node when not RUNNING: re-ticking a completed mock
/// (Nav2's PipelineSequence re-ticks its finished children) starts a new activation.
impl CustomNode for MockLeaf {
    fn tick(&mut self, ctx: &mut ControlContext<'_, '_>) -> Result<NodeStatus, BtError> {
        if ctx.status() != NodeStatus::Running || self.current.is_none() {
            return self.start(ctx);
        }
        self.remaining = self.remaining.saturating_sub(1);
        if self.remaining == 0 {
            return self.complete(ctx);
        }
        Ok(NodeStatus::Running)
    }

    fn halt(&mut self) {
        self.current = None;
        self.remaining = 0;
    }
}
