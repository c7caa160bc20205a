//! The factory: registry of node types and tree definitions, and instantiation with load-time
//! validation (unknown IDs with suggestions, child counts, strict ports, scripts).

use crate::builtins::{
    ChildRule, Sequence, SubTree, builtin_behavior, builtin_child_rule, builtin_models, builtin_script_port,
};
use crate::node::{Behavior, Conditions, CustomBehavior, Node, StatefulBehavior, SyncBehavior};
use crate::port::{PortBinding, PortSource, blackboard_key};
use crate::xml::{TreeDefinition, XmlElement, parse_document, write_document};
use crate::{
    Blackboard, BtError, Clock, ControlContext, CustomNode, NodeContext, NodeKind, NodeMeta, NodeModel, NodeStatus,
    PortDirection, PortModel, PortType, Script, ScriptEnums, StatefulAction, SyncAction, Tree, Value, WakeUpSignal,
};
use std::collections::{BTreeSet, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The implementation a builder returns for one node instance.
pub enum NodeImpl {
    /// A synchronous action or condition.
    Sync(Box<dyn SyncAction>),
    /// An asynchronous action.
    Stateful(Box<dyn StatefulAction>),
    /// A control or decorator.
    Custom(Box<dyn CustomNode>),
}

/// What a builder knows about the instance it is building.
#[derive(Clone, Debug)]
pub struct NodeBuildInfo<'a> {
    /// Registration ID.
    pub id: &'a str,
    /// Instance name.
    pub name: &'a str,
    /// Path from the root.
    pub path: &'a str,
    /// The node's model.
    pub model: &'a NodeModel,
}

type Builder = Arc<dyn Fn(&NodeBuildInfo<'_>) -> NodeImpl + Send + Sync>;
type StubBuilder = Arc<dyn Fn(&NodeBuildInfo<'_>) -> Option<NodeImpl> + Send + Sync>;

struct SharedSync<F>(Arc<F>);

impl<F> SyncAction for SharedSync<F>
where
    F: Fn(&mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> + Send + Sync,
{
    fn tick(&mut self, ctx: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        (self.0)(ctx)
    }
}

/// The default stub for a declared-but-unimplemented decorator: tick the child, pass its status.
struct PassThrough;

impl CustomNode for PassThrough {
    fn tick(&mut self, ctx: &mut ControlContext<'_, '_>) -> Result<NodeStatus, BtError> {
        ctx.set_running();
        let status = ctx.tick_child(0)?;
        if status.is_completed() {
            ctx.halt_child(0);
        }
        Ok(status)
    }
}

/// What [`BehaviorTreeFactory::check`] found.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CheckReport {
    /// Every registered tree: ID, file, line, node count once instantiated.
    pub trees: Vec<TreeSummary>,
    /// Nodes in the main tree (SubTrees expanded), 0 when there is no main tree.
    pub nodes: usize,
    /// The tree `create_main_tree` builds.
    pub main_tree: Option<String>,
    /// Distinct node IDs used by the trees, sorted.
    pub node_ids: Vec<String>,
    /// Everything worth telling the user (format, bare `&`, auto-stubbed nodes).
    pub warnings: Vec<String>,
}

/// One tree in a [`CheckReport`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TreeSummary {
    /// Tree ID.
    pub id: String,
    /// File it was defined in.
    pub file: String,
    /// Line of its `<BehaviorTree>`.
    pub line: usize,
    /// Nodes once instantiated (SubTrees expanded).
    pub nodes: usize,
}

/// Registers node types and XML trees, then builds [`Tree`]s.
///
/// ```
/// use ferrobot_bt::{BehaviorTreeFactory, NodeStatus, PortModel};
/// let mut factory = BehaviorTreeFactory::new();
/// factory.register_simple_action("Say", [PortModel::input::<String>("text")], |ctx| {
///     let text: String = ctx.get_input("text")?;
///     ctx.blackboard().set("said", text.into())?;
///     Ok(NodeStatus::Success)
/// });
/// factory.register_behavior_tree_from_text(r#"
///   <root BTCPP_format="4"><BehaviorTree ID="Main"><Say text="hi"/></BehaviorTree></root>"#)?;
/// let mut tree = factory.create_tree("Main")?;
/// assert_eq!(tree.tick_once()?, NodeStatus::Success);
/// # Ok::<(), ferrobot_bt::BtError>(())
/// ```
pub struct BehaviorTreeFactory {
    models: HashMap<String, NodeModel>,
    builders: HashMap<String, Builder>,
    trees: Vec<TreeDefinition>,
    subtree_models: HashMap<String, NodeModel>,
    aliases: HashMap<String, String>,
    enums: ScriptEnums,
    main_tree: Option<String>,
    auto_stub: bool,
    stub_builder: Option<StubBuilder>,
    warnings: Vec<String>,
    loaded_files: HashSet<PathBuf>,
    text_documents: usize,
}

impl Default for BehaviorTreeFactory {
    fn default() -> Self {
        BehaviorTreeFactory::new()
    }
}

impl From<NodeStatus> for Value {
    fn from(status: NodeStatus) -> Value {
        Value::Str(status.as_str().to_string())
    }
}

impl From<String> for Value {
    fn from(s: String) -> Value {
        Value::Str(s)
    }
}

impl From<&str> for Value {
    fn from(s: &str) -> Value {
        Value::Str(s.to_string())
    }
}

impl From<f64> for Value {
    fn from(v: f64) -> Value {
        Value::Double(v)
    }
}

impl From<i64> for Value {
    fn from(v: i64) -> Value {
        Value::Int(v)
    }
}

impl From<bool> for Value {
    fn from(v: bool) -> Value {
        Value::Bool(v)
    }
}

/// Edit distance, for "did you mean" suggestions.
fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut previous = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let current = row[j + 1];
            row[j + 1] = (previous + usize::from(ca != *cb)).min(row[j] + 1).min(row[j + 1] + 1);
            previous = current;
        }
    }
    row[b.len()]
}

fn suggest<'a>(id: &str, candidates: impl Iterator<Item = &'a String>) -> Option<String> {
    let mut best: Option<(usize, &String)> = None;
    for candidate in candidates {
        let distance = if candidate.eq_ignore_ascii_case(id) { 0 } else { levenshtein(id, candidate) };
        if distance <= 2.max(id.len() / 5) && best.is_none_or(|(d, c)| distance < d || (distance == d && candidate < c))
        {
            best = Some((distance, candidate));
        }
    }
    best.map(|(_, c)| c.clone())
}

/// Where a strongly typed port first used a blackboard entry: type, node ID, file, line.
type FirstUse = (PortType, String, Arc<PathBuf>, usize);

struct BuildState<'a> {
    uid: u32,
    stack: Vec<String>,
    warnings: &'a mut Vec<String>,
    /// Strongly typed ports seen per blackboard entry: (type, node ID, file, line).
    entry_types: HashMap<(usize, String), FirstUse>,
}

const CONDITION_ATTRIBUTES: [&str; 8] =
    ["_failureIf", "_successIf", "_skipIf", "_while", "_onHalted", "_onFailure", "_onSuccess", "_post"];

impl BehaviorTreeFactory {
    /// A factory knowing every BT.CPP built-in node.
    pub fn new() -> BehaviorTreeFactory {
        let models = builtin_models().into_iter().map(|m| (m.id.clone(), m)).collect();
        BehaviorTreeFactory {
            models,
            builders: HashMap::new(),
            trees: Vec::new(),
            subtree_models: HashMap::new(),
            aliases: HashMap::new(),
            enums: ScriptEnums::new(),
            main_tree: None,
            auto_stub: false,
            stub_builder: None,
            warnings: Vec::new(),
            loaded_files: HashSet::new(),
            text_documents: 0,
        }
    }

    fn insert(&mut self, model: NodeModel, builder: Builder) {
        self.builders.insert(model.id.clone(), builder);
        self.models.insert(model.id.clone(), model);
    }

    /// Registers a node type with its own model and builder (custom controls and decorators).
    pub fn register_node(
        &mut self,
        model: NodeModel,
        builder: impl Fn(&NodeBuildInfo<'_>) -> NodeImpl + Send + Sync + 'static,
    ) {
        self.insert(model, Arc::new(builder));
    }

    /// Registers a synchronous action from a closure.
    pub fn register_simple_action<F>(&mut self, id: &str, ports: impl IntoIterator<Item = PortModel>, action: F)
    where
        F: Fn(&mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> + Send + Sync + 'static,
    {
        let shared = Arc::new(action);
        let model = NodeModel::new(id, NodeKind::Action).with_ports(ports);
        self.insert(model, Arc::new(move |_| NodeImpl::Sync(Box::new(SharedSync(shared.clone())))));
    }

    /// Registers a condition from a closure returning `true` (SUCCESS) or `false` (FAILURE).
    pub fn register_simple_condition<F>(&mut self, id: &str, ports: impl IntoIterator<Item = PortModel>, condition: F)
    where
        F: Fn(&mut NodeContext<'_, '_>) -> Result<bool, BtError> + Send + Sync + 'static,
    {
        let shared = Arc::new(condition);
        let model = NodeModel::new(id, NodeKind::Condition).with_ports(ports);
        self.insert(
            model,
            Arc::new(move |_| {
                let c = shared.clone();
                NodeImpl::Sync(Box::new(move |ctx: &mut NodeContext<'_, '_>| {
                    Ok(if c(ctx)? { NodeStatus::Success } else { NodeStatus::Failure })
                }))
            }),
        );
    }

    /// Registers an asynchronous action; `make` builds one instance per node in the tree.
    pub fn register_stateful_action<T, M>(&mut self, id: &str, ports: impl IntoIterator<Item = PortModel>, make: M)
    where
        T: StatefulAction + 'static,
        M: Fn() -> T + Send + Sync + 'static,
    {
        let model = NodeModel::new(id, NodeKind::Action).with_ports(ports);
        self.insert(model, Arc::new(move |_| NodeImpl::Stateful(Box::new(make()))));
    }

    /// Declares a model without an implementation (an auto-stub candidate). A model already
    /// registered with an implementation is kept.
    pub fn register_model(&mut self, model: NodeModel) {
        if model.kind == NodeKind::SubTree {
            self.subtree_models.insert(model.id.clone(), model);
            return;
        }
        let keep = self.models.get(&model.id).is_some_and(|m| m.builtin || self.builders.contains_key(&m.id));
        if !keep {
            self.models.insert(model.id.clone(), model);
        }
    }

    /// Reads a `<TreeNodesModel>` (Nav2's `nav2_tree_nodes.xml`, a Groot2 palette); returns how
    /// many models it declared. Trees in the same document are ignored here.
    pub fn register_node_models_from_text(&mut self, text: &str, file: &Path) -> Result<usize, BtError> {
        let doc = parse_document(text, file)?;
        let count = doc.models.len();
        for model in doc.models {
            self.register_model(model);
        }
        Ok(count)
    }

    /// [`BehaviorTreeFactory::register_node_models_from_text`] from a file.
    pub fn register_node_models_from_file(&mut self, path: &Path) -> Result<usize, BtError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| BtError::Io { path: path.to_path_buf(), message: e.to_string() })?;
        self.register_node_models_from_text(&text, path)
    }

    /// Stubs every declared-but-unimplemented node (dry runs): actions and conditions return
    /// SUCCESS, decorators pass their child's status through, controls behave as a Sequence.
    pub fn set_auto_stub(&mut self, enabled: bool) {
        self.auto_stub = enabled;
    }

    /// Overrides the default stubs (mocks use this); `None` from the closure keeps the default.
    pub fn set_stub_builder(
        &mut self,
        builder: impl Fn(&NodeBuildInfo<'_>) -> Option<NodeImpl> + Send + Sync + 'static,
    ) {
        self.stub_builder = Some(Arc::new(builder));
    }

    /// Makes `alias` an extra ID for the registered node `target` (BT.CPP users register
    /// `inverter` this way for Nav2's docking example).
    pub fn register_alias(&mut self, alias: &str, target: &str) -> Result<(), BtError> {
        if !self.models.contains_key(target) {
            return Err(BtError::UnknownNode {
                file: PathBuf::from("<alias>"),
                line: 0,
                id: target.to_string(),
                suggestion: suggest(target, self.models.keys()),
            });
        }
        self.aliases.insert(alias.to_string(), target.to_string());
        Ok(())
    }

    /// Registers a script enum constant (`RED` → 1).
    pub fn register_enum_value(&mut self, name: &str, value: i64) {
        self.enums.insert(name.to_string(), value);
    }

    /// The registered script enums.
    pub fn enums(&self) -> &ScriptEnums {
        &self.enums
    }

    /// Registers the trees (and node models) of an XML text. Includes resolve relative to the
    /// current directory. Returns the IDs of the trees it defined.
    pub fn register_behavior_tree_from_text(&mut self, text: &str) -> Result<Vec<String>, BtError> {
        self.text_documents += 1;
        let name = PathBuf::from(format!("<text {}>", self.text_documents));
        self.register_document(text, &name, Path::new("."), true)
    }

    /// Registers the trees of an XML file, following `<include path>` relative to it.
    pub fn register_behavior_tree_from_file(&mut self, path: &Path) -> Result<Vec<String>, BtError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| BtError::Io { path: path.to_path_buf(), message: e.to_string() })?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        self.register_document(&text, path, &dir, true)
    }

    fn register_document(
        &mut self,
        text: &str,
        file: &Path,
        dir: &Path,
        top_level: bool,
    ) -> Result<Vec<String>, BtError> {
        let canonical = std::fs::canonicalize(file).unwrap_or_else(|_| file.to_path_buf());
        if !self.loaded_files.insert(canonical) {
            return Ok(Vec::new());
        }
        let doc = parse_document(text, file)?;
        self.warnings.extend(doc.warnings);
        for model in doc.models {
            self.register_model(model);
        }
        let mut ids = Vec::new();
        for (include, line) in &doc.includes {
            let path = dir.join(include);
            let text = std::fs::read_to_string(&path).map_err(|e| BtError::Format {
                file: file.to_path_buf(),
                line: *line,
                message: format!("cannot read included `{}`: {e}", path.display()),
            })?;
            let include_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
            ids.extend(self.register_document(&text, &path, &include_dir, false)?);
        }
        for tree in doc.trees {
            if let Some(existing) = self.trees.iter().find(|t| t.id == tree.id) {
                return Err(BtError::Format {
                    file: tree.file.to_path_buf(),
                    line: tree.line,
                    message: format!(
                        "BehaviorTree `{}` already registered from {}:{}",
                        tree.id,
                        existing.file.display(),
                        existing.line
                    ),
                });
            }
            ids.push(tree.id.clone());
            self.trees.push(tree);
        }
        // Only the top-level document's main_tree_to_execute counts (BT.CPP's rule for includes);
        // among several top-level documents the first one that names a main tree wins.
        if top_level && self.main_tree.is_none() {
            self.main_tree = doc.main_tree;
        }
        Ok(ids)
    }

    /// IDs of the registered trees, in registration order.
    pub fn tree_ids(&self) -> Vec<String> {
        self.trees.iter().map(|t| t.id.clone()).collect()
    }

    /// The model of a node ID.
    pub fn model(&self, id: &str) -> Option<&NodeModel> {
        self.models.get(id)
    }

    /// Every model, sorted by ID.
    pub fn models(&self) -> Vec<&NodeModel> {
        let mut models: Vec<_> = self.models.values().collect();
        models.sort_by(|a, b| a.id.cmp(&b.id));
        models
    }

    /// `true` when `id` has an implementation (built-in or registered), not just a model.
    pub fn is_implemented(&self, id: &str) -> bool {
        self.builders.contains_key(id) || self.models.get(id).is_some_and(|m| m.builtin)
    }

    /// Warnings gathered while loading.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The ID `create_main_tree` uses: `main_tree_to_execute`, else the only tree, else `MainTree`.
    pub fn main_tree_id(&self) -> Option<String> {
        if let Some(main) = &self.main_tree {
            return Some(main.clone());
        }
        if self.trees.len() == 1 {
            return Some(self.trees[0].id.clone());
        }
        self.trees.iter().find(|t| t.id == "MainTree").map(|t| t.id.clone())
    }

    /// Builds the main tree (see [`BehaviorTreeFactory::main_tree_id`]).
    pub fn create_main_tree(&self) -> Result<Tree, BtError> {
        let id = self
            .main_tree_id()
            .ok_or_else(|| BtError::UnknownTree { id: "(main tree)".into(), available: self.tree_ids().join(", ") })?;
        self.create_tree(&id)
    }

    /// Builds tree `id` with a fresh root blackboard and the wall clock.
    pub fn create_tree(&self, id: &str) -> Result<Tree, BtError> {
        self.create_tree_with(id, Blackboard::new(), Clock::real())
    }

    /// Builds tree `id` on a given root blackboard and clock.
    pub fn create_tree_with(&self, id: &str, blackboard: Blackboard, clock: Clock) -> Result<Tree, BtError> {
        let mut warnings = Vec::new();
        let root = self.instantiate(id, &blackboard, &mut warnings)?;
        Ok(Tree {
            root,
            blackboard,
            clock,
            wake: WakeUpSignal::default(),
            loggers: Vec::new(),
            enums: Arc::new(self.enums.clone()),
            ticks: 0,
            wake_requested: false,
            next_deadline: None,
            last_status: NodeStatus::Idle,
        })
    }

    fn instantiate(&self, id: &str, blackboard: &Blackboard, warnings: &mut Vec<String>) -> Result<Node, BtError> {
        let tree = self
            .trees
            .iter()
            .find(|t| t.id == id)
            .ok_or_else(|| BtError::UnknownTree { id: id.to_string(), available: self.tree_ids().join(", ") })?;
        let mut state = BuildState { uid: 0, stack: vec![id.to_string()], warnings, entry_types: HashMap::new() };
        self.build(&tree.root, &tree.file, blackboard, "", 0, &mut state)
    }

    /// Instantiates every tree to validate it, and reports what was loaded.
    pub fn check(&self) -> Result<CheckReport, BtError> {
        let mut warnings = self.warnings.clone();
        let mut trees = Vec::new();
        let mut ids = BTreeSet::new();
        for def in &self.trees {
            let node = self.instantiate(&def.id, &Blackboard::new(), &mut warnings)?;
            let mut count = 0;
            node.visit(&mut |n| {
                count += 1;
                ids.insert(n.meta.id.clone());
            });
            trees.push(TreeSummary {
                id: def.id.clone(),
                file: def.file.display().to_string(),
                line: def.line,
                nodes: count,
            });
        }
        let main_tree = self.main_tree_id();
        let nodes = main_tree.as_ref().and_then(|m| trees.iter().find(|t| &t.id == m)).map_or(0, |t| t.nodes);
        if let Some(main) = &main_tree {
            if !trees.iter().any(|t| &t.id == main) {
                return Err(BtError::UnknownTree { id: main.clone(), available: self.tree_ids().join(", ") });
            }
        }
        let mut seen = HashSet::new();
        warnings.retain(|w| seen.insert(w.clone()));
        Ok(CheckReport { trees, nodes, main_tree, node_ids: ids.into_iter().collect(), warnings })
    }

    /// Writes every registered tree back as one format-4 XML document, with a `<TreeNodesModel>`
    /// for the non-built-in nodes the trees use.
    pub fn to_xml(&self) -> String {
        let mut used = BTreeSet::new();
        fn collect(e: &XmlElement, used: &mut BTreeSet<String>) {
            let id = match e.tag.as_str() {
                "Action" | "Condition" | "Control" | "Decorator" => e.attribute("ID").unwrap_or("").to_string(),
                other => other.to_string(),
            };
            used.insert(id);
            for c in &e.children {
                collect(c, used);
            }
        }
        for t in &self.trees {
            collect(&t.root, &mut used);
        }
        let models: Vec<&NodeModel> = used
            .iter()
            .filter_map(|id| self.models.get(id))
            // Mock declarations without ports say nothing a reader could check.
            .filter(|m| !m.builtin && !m.any_ports)
            .collect();
        let trees: Vec<&TreeDefinition> = self.trees.iter().collect();
        write_document(&trees, self.main_tree.as_deref(), &models)
    }

    /// The `<TreeNodesModel>` of every non-built-in node (what Groot2 imports).
    pub fn node_models_xml(&self) -> String {
        let mut out =
            String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<root BTCPP_format=\"4\">\n  <TreeNodesModel>\n");
        for model in self.models().into_iter().filter(|m| !m.builtin) {
            out.push_str(&model.to_xml("    "));
        }
        out.push_str("  </TreeNodesModel>\n</root>\n");
        out
    }

    fn format_error(file: &Path, line: usize, message: String) -> BtError {
        BtError::Format { file: file.to_path_buf(), line, message }
    }

    fn build(
        &self,
        element: &XmlElement,
        file: &Arc<PathBuf>,
        blackboard: &Blackboard,
        parent_path: &str,
        depth: usize,
        state: &mut BuildState<'_>,
    ) -> Result<Node, BtError> {
        let line = element.line;
        let explicit = matches!(element.tag.as_str(), "Action" | "Condition" | "Control" | "Decorator");
        let id = if explicit {
            element
                .attribute("ID")
                .ok_or_else(|| Self::format_error(file, line, format!("<{}> needs an ID attribute", element.tag)))?
                .to_string()
        } else {
            element.tag.clone()
        };
        let id = self.aliases.get(&id).cloned().unwrap_or(id);
        let model = match self.models.get(&id) {
            Some(m) => m,
            None => {
                if self.trees.iter().any(|t| t.id == id) {
                    return Err(Self::format_error(
                        file,
                        line,
                        format!("`{id}` is a BehaviorTree, not a node: write <SubTree ID=\"{id}\"/>"),
                    ));
                }
                return Err(BtError::UnknownNode {
                    file: file.to_path_buf(),
                    line,
                    suggestion: suggest(&id, self.models.keys().chain(self.aliases.keys())),
                    id,
                });
            }
        };
        let name = element.attribute("name").unwrap_or(&id).to_string();
        let path = if parent_path.is_empty() { name.clone() } else { format!("{parent_path}/{name}") };
        let rule = builtin_child_rule(&id).filter(|_| model.builtin).unwrap_or_else(|| ChildRule::for_kind(model.kind));
        if !rule.accepts(element.children.len()) {
            return Err(BtError::ChildCount {
                file: file.to_path_buf(),
                line,
                id,
                expected: rule.describe(),
                found: element.children.len(),
            });
        }

        // Attributes: `_` conditions, ports, and the few attributes every node has.
        let mut conditions = Conditions::default();
        let mut has_conditions = false;
        let mut attributes = Vec::new();
        let mut given: Vec<(&str, &str)> = Vec::new();
        for (key, value) in &element.attributes {
            if key == "name" || (explicit && key == "ID") || (model.kind == NodeKind::SubTree && key == "ID") {
                continue;
            }
            attributes.push((key.clone(), value.clone()));
            if let Some(index) = CONDITION_ATTRIBUTES.iter().position(|c| c == key) {
                let script = Script::parse(value).map_err(|message| BtError::ScriptSyntax {
                    file: file.to_path_buf(),
                    line,
                    attribute: key.clone(),
                    message,
                })?;
                let slot = match index {
                    0 => &mut conditions.failure_if,
                    1 => &mut conditions.success_if,
                    2 => &mut conditions.skip_if,
                    3 => &mut conditions.while_true,
                    4 => &mut conditions.on_halted,
                    5 => &mut conditions.on_failure,
                    6 => &mut conditions.on_success,
                    _ => &mut conditions.post,
                };
                *slot = Some(script);
                has_conditions = true;
                continue;
            }
            if model.kind == NodeKind::SubTree {
                given.push((key, value));
                continue;
            }
            if key.starts_with('_') && model.port(key).is_none() {
                if !matches!(key.as_str(), "_description" | "_uid" | "_fullpath") {
                    state.warnings.push(format!("{}:{line}: attribute `{key}` of `{id}` ignored", file.display()));
                }
                continue;
            }
            if model.port(key).is_none() && !model.any_ports {
                return Err(BtError::UnknownPort {
                    file: file.to_path_buf(),
                    line,
                    id,
                    port: key.clone(),
                    known: model.ports.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(", "),
                });
            }
            given.push((key, value));
        }
        let conditions = has_conditions.then(|| Box::new(conditions));
        let uid = state.uid;
        state.uid += 1;
        let meta = Arc::new(NodeMeta {
            uid,
            id: id.clone(),
            name: name.clone(),
            path: path.clone(),
            kind: model.kind,
            attributes,
            file: file.clone(),
            line,
            depth,
        });

        if model.kind == NodeKind::SubTree {
            return self.build_subtree(element, file, blackboard, meta, conditions, &given, depth, state);
        }

        // Port bindings: the XML value, else the model's default, else unset.
        let mut ports = Vec::with_capacity(model.ports.len());
        for port in &model.ports {
            let written = given.iter().find(|(k, _)| *k == port.name).map(|(_, v)| *v);
            // Model defaults are checked when read: catalogues hold C++ expressions such as
            // `numeric_limits<double>::infinity()`, which BT.CPP never parses either.
            let text = written.or(port.default.as_deref());
            let source = match text {
                None => PortSource::Unset,
                Some(t) => match blackboard_key(t, &port.name) {
                    Some(key) => {
                        self.check_entry_type(&key, port, blackboard, &id, file, line, state)?;
                        PortSource::Key(key)
                    }
                    None => {
                        if written.is_some()
                            && port.direction == PortDirection::Input
                            && matches!(
                                port.port_type,
                                PortType::Bool | PortType::Int | PortType::Double | PortType::Status
                            )
                            && port.port_type.parse_literal(t, &self.enums).is_none()
                        {
                            return Err(BtError::PortValue {
                                file: file.to_path_buf(),
                                line,
                                id,
                                port: port.name.clone(),
                                value: t.to_string(),
                                expected: match port.port_type {
                                    PortType::Bool => "bool",
                                    PortType::Int => "int",
                                    PortType::Double => "double",
                                    _ => "NodeStatus",
                                },
                            });
                        }
                        PortSource::Literal(t.to_string())
                    }
                },
            };
            ports.push(PortBinding {
                name: port.name.clone(),
                direction: port.direction,
                port_type: port.port_type.clone(),
                source,
            });
        }
        if model.any_ports {
            for (key, value) in &given {
                if model.port(key).is_none() {
                    let source = match blackboard_key(value, key) {
                        Some(k) => PortSource::Key(k),
                        None => PortSource::Literal(value.to_string()),
                    };
                    ports.push(PortBinding {
                        name: key.to_string(),
                        direction: PortDirection::InOut,
                        port_type: PortType::Any,
                        source,
                    });
                }
            }
        }

        let behavior = if model.builtin {
            let script = match builtin_script_port(&id) {
                Some(port) => match ports.iter().find(|p| p.name == port).map(|p| &p.source) {
                    Some(PortSource::Literal(code)) => Some(Script::parse(code).map_err(|message| {
                        BtError::ScriptSyntax { file: file.to_path_buf(), line, attribute: port.to_string(), message }
                    })?),
                    Some(PortSource::Key(_)) => None,
                    _ => {
                        return Err(Self::format_error(file, line, format!("`{id}` needs the `{port}` port")));
                    }
                },
                None => None,
            };
            builtin_behavior(&id, script)
                .ok_or_else(|| Self::format_error(file, line, format!("built-in `{id}` has no implementation")))?
        } else {
            let info = NodeBuildInfo { id: &id, name: &name, path: &path, model };
            let implementation = match self.builders.get(&id) {
                Some(builder) => builder(&info),
                None if self.auto_stub => {
                    let custom = self.stub_builder.as_ref().and_then(|b| b(&info));
                    match custom {
                        Some(i) => i,
                        None => match model.kind {
                            NodeKind::Decorator => NodeImpl::Custom(Box::new(PassThrough)),
                            NodeKind::Control => {
                                state.warnings.push(format!(
                                    "{}:{line}: control `{id}` has no implementation; stubbed as a Sequence",
                                    file.display()
                                ));
                                return self.finish(
                                    meta,
                                    ports,
                                    blackboard,
                                    conditions,
                                    Box::new(Sequence::new(false, false)),
                                    element,
                                    file,
                                    &path,
                                    depth,
                                    state,
                                );
                            }
                            _ => NodeImpl::Sync(Box::new(|_: &mut NodeContext<'_, '_>| Ok(NodeStatus::Success))),
                        },
                    }
                }
                None => {
                    return Err(Self::format_error(
                        file,
                        line,
                        format!(
                            "`{id}` is declared in a <TreeNodesModel> but has no implementation (register it, or enable auto stubs for a dry run)"
                        ),
                    ));
                }
            };
            match implementation {
                NodeImpl::Sync(a) => Box::new(SyncBehavior(a)) as Box<dyn Behavior>,
                NodeImpl::Stateful(a) => Box::new(StatefulBehavior(a)),
                NodeImpl::Custom(c) => Box::new(CustomBehavior(c)),
            }
        };
        self.finish(meta, ports, blackboard, conditions, behavior, element, file, &path, depth, state)
    }

    /// BT.CPP refuses a tree where two ports connect the same entry with different strong types
    /// ("port was initially created with type int and later bool"); strings and unknown types
    /// convert, so only bool/int/double/NodeStatus are compared.
    #[allow(clippy::too_many_arguments)]
    fn check_entry_type(
        &self,
        key: &str,
        port: &PortModel,
        blackboard: &Blackboard,
        id: &str,
        file: &Arc<PathBuf>,
        line: usize,
        state: &mut BuildState<'_>,
    ) -> Result<(), BtError> {
        if !matches!(port.port_type, PortType::Bool | PortType::Int | PortType::Double | PortType::Status) {
            return Ok(());
        }
        let canonical = blackboard.canonical(key);
        match state.entry_types.get(&canonical) {
            Some((other, other_id, other_file, other_line)) if *other != port.port_type => Err(Self::format_error(
                file,
                line,
                format!(
                    "port `{}` of `{id}` uses blackboard entry `{key}` as {}, but `{other_id}` ({}:{other_line}) uses it as {}",
                    port.name,
                    port.port_type.cpp_name(),
                    other_file.display(),
                    other.cpp_name()
                ),
            )),
            Some(_) => Ok(()),
            None => {
                state.entry_types.insert(canonical, (port.port_type.clone(), id.to_string(), file.clone(), line));
                Ok(())
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn finish(
        &self,
        meta: Arc<NodeMeta>,
        ports: Vec<PortBinding>,
        blackboard: &Blackboard,
        conditions: Option<Box<Conditions>>,
        behavior: Box<dyn Behavior>,
        element: &XmlElement,
        file: &Arc<PathBuf>,
        path: &str,
        depth: usize,
        state: &mut BuildState<'_>,
    ) -> Result<Node, BtError> {
        let mut children = Vec::with_capacity(element.children.len());
        for child in &element.children {
            children.push(self.build(child, file, blackboard, path, depth + 1, state)?);
        }
        Ok(Node {
            status: NodeStatus::Idle,
            meta,
            ports,
            blackboard: blackboard.clone(),
            conditions,
            behavior,
            children,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn build_subtree(
        &self,
        element: &XmlElement,
        file: &Arc<PathBuf>,
        blackboard: &Blackboard,
        meta: Arc<NodeMeta>,
        conditions: Option<Box<Conditions>>,
        given: &[(&str, &str)],
        depth: usize,
        state: &mut BuildState<'_>,
    ) -> Result<Node, BtError> {
        let line = element.line;
        let tree_id = element
            .attribute("ID")
            .ok_or_else(|| Self::format_error(file, line, "<SubTree> needs an ID attribute".into()))?;
        let tree = self.trees.iter().find(|t| t.id == tree_id).ok_or_else(|| {
            let hint = suggest(tree_id, self.trees.iter().map(|t| &t.id))
                .map(|s| format!(" (did you mean {s}?)"))
                .unwrap_or_default();
            Self::format_error(
                file,
                line,
                format!(
                    "SubTree `{tree_id}` is not a registered BehaviorTree{hint}; registered: {}",
                    self.tree_ids().join(", ")
                ),
            )
        })?;
        if state.stack.iter().any(|s| s == tree_id) {
            return Err(Self::format_error(
                file,
                line,
                format!("SubTree `{tree_id}` includes itself (recursion: {} -> {tree_id})", state.stack.join(" -> ")),
            ));
        }
        let mut autoremap = false;
        let mut remap = HashMap::new();
        let mut literals = Vec::new();
        let mut seen = HashSet::new();
        for (key, value) in given {
            match *key {
                "_autoremap" => {
                    autoremap = crate::value::parse_bool(value).ok_or_else(|| BtError::PortValue {
                        file: file.to_path_buf(),
                        line,
                        id: "SubTree".into(),
                        port: "_autoremap".into(),
                        value: value.to_string(),
                        expected: "bool",
                    })?;
                }
                "__shared_blackboard" => {
                    // BT.CPP 3's shared blackboard is closest to BT.CPP 4's autoremap.
                    autoremap = crate::value::parse_bool(value).unwrap_or(false);
                    state.warnings.push(format!(
                        "{}:{line}: __shared_blackboard is BT.CPP 3 syntax; treated as _autoremap",
                        file.display()
                    ));
                }
                port => {
                    seen.insert(port.to_string());
                    match blackboard_key(value, port) {
                        Some(outer) => {
                            remap.insert(port.to_string(), outer);
                        }
                        None => literals.push((port.to_string(), value.to_string())),
                    }
                }
            }
        }
        if let Some(model) = self.subtree_models.get(tree_id) {
            for port in &model.ports {
                if seen.contains(&port.name) {
                    continue;
                }
                if let Some(default) = &port.default {
                    match blackboard_key(default, &port.name) {
                        Some(outer) => {
                            remap.insert(port.name.clone(), outer);
                        }
                        None => literals.push((port.name.clone(), default.clone())),
                    }
                }
            }
        }
        let child_blackboard = Blackboard::child(blackboard, remap, autoremap);
        for (key, value) in literals {
            child_blackboard.set_local_untyped(&key, Value::Str(value));
        }
        state.stack.push(tree_id.to_string());
        let path = meta.path.clone();
        let root = self.build(&tree.root, &tree.file, &child_blackboard, &path, depth + 1, state)?;
        state.stack.pop();
        Ok(Node {
            status: NodeStatus::Idle,
            meta,
            ports: Vec::new(),
            blackboard: blackboard.clone(),
            conditions,
            behavior: Box::new(SubTree),
            children: vec![root],
        })
    }
}

impl PortModel {
    /// Parses `"input"`, `"output"`, `"inout"` for mock specs.
    pub(crate) fn direction_from_str(text: &str) -> Option<PortDirection> {
        match text {
            "input" | "in" => Some(PortDirection::Input),
            "output" | "out" => Some(PortDirection::Output),
            "inout" | "bidirectional" => Some(PortDirection::InOut),
            _ => None,
        }
    }
}
