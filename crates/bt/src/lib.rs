//! Behavior trees that load BehaviorTree.CPP v4 and Nav2 XML unchanged and tick them with
//! BT.CPP's semantics: statuses with SKIPPED, halting that reaches only RUNNING nodes, typed
//! blackboards with SubTree remapping, BT.CPP's scripting language, pre/post conditions, async
//! actions, loggers, and a small typed finite-state machine.
//!
//! ```
//! use ferrobot_bt::{BehaviorTreeFactory, NodeStatus, PortModel};
//!
//! let mut factory = BehaviorTreeFactory::new();
//! factory.register_simple_condition("BatteryOk", [PortModel::input::<f64>("level")], |ctx| {
//!     Ok(ctx.get_input::<f64>("level")? > 0.2)
//! });
//! factory.register_behavior_tree_from_text(r#"
//! <root BTCPP_format="4" main_tree_to_execute="Main">
//!   <BehaviorTree ID="Main">
//!     <Fallback>
//!       <Sequence>
//!         <BatteryOk level="{battery}"/>
//!         <Script code="state := 'delivering'"/>
//!       </Sequence>
//!       <Script code="state := 'charging'"/>
//!     </Fallback>
//!   </BehaviorTree>
//! </root>"#)?;
//! let mut tree = factory.create_main_tree()?;
//! tree.blackboard().set("battery", 0.1.into())?;
//! assert_eq!(tree.tick_once()?, NodeStatus::Success);
//! assert_eq!(tree.blackboard().get_as::<String>("state").as_deref(), Some("charging"));
//! # Ok::<(), ferrobot_bt::BtError>(())
//! ```
//!
//! # What is here
//!
//! - **Statuses** IDLE, RUNNING, SUCCESS, FAILURE, SKIPPED ([`NodeStatus`]) with BT.CPP v4's
//!   rules: controls set themselves RUNNING before ticking children and reset them (halt if
//!   RUNNING, then IDLE) when they finish; a halt reaches only RUNNING nodes; a completed root is
//!   reset so the next tick starts over.
//! - **Built-in nodes** of BT.CPP 4.x with their ports and defaults: Sequence,
//!   SequenceWithMemory, ReactiveSequence, AsyncSequence, Fallback, ReactiveFallback,
//!   AsyncFallback, Parallel (`success_count`/`failure_count`, negative = from the end),
//!   ParallelAll, IfThenElse, WhileDoElse, Switch2–Switch6, TryCatch; Inverter, ForceSuccess,
//!   ForceFailure, Repeat, RetryUntilSuccessful, KeepRunningUntilFailure, Timeout, Delay,
//!   RunOnce, Precondition, SkipUnlessUpdated, WaitValueUpdate, LoopInt/Bool/Double/String;
//!   AlwaysSuccess, AlwaysFailure, Script, ScriptCondition, SetBlackboard, UnsetBlackboard,
//!   WasEntryUpdated, Sleep; SubTree. Repeat, RetryUntilSuccessful and the Async controls yield
//!   (RUNNING plus a wake-up) between iterations, as BT.CPP 4 does, so [`Tree::tick_once`]
//!   finishes them in one call while [`Tree::tick_exactly_once`] shows each step.
//! - **Leaves** from closures ([`BehaviorTreeFactory::register_simple_action`],
//!   [`BehaviorTreeFactory::register_simple_condition`]), asynchronous actions
//!   ([`StatefulAction`]), custom controls and decorators ([`CustomNode`]); Nav2's own controls
//!   ([`register_nav2_nodes`]); models read from a `<TreeNodesModel>` and auto-stubbed for dry runs.
//! - **Blackboard** ([`Blackboard`]) with typed entries, `{key}`, `{=}`, `{@key}` (root), SubTree
//!   remapping, `_autoremap`, model defaults for SubTree ports, and [`PortValue`] conversions.
//! - **Scripting** ([`Script`]) and the `_failureIf`, `_successIf`, `_skipIf`, `_while`
//!   pre-conditions (checked in that order, only when the node is IDLE, `_while` also while
//!   RUNNING) and the `_onSuccess`/`_onFailure`, `_post` and `_onHalted` post-conditions.
//! - **Time**: a [`Clock`] (wall or manual); timers register their deadline so that
//!   [`Tree::tick_while_running`] sleeps exactly until the next one, or until the
//!   [`WakeUpSignal`] is raised.
//! - **XML**: several trees per file, `main_tree_to_execute`, `<include path>` relative to the
//!   including file, compact and explicit forms, child-count and port checks (unknown ports,
//!   bad literals, conflicting entry types), bare `&`/`<` repaired with a warning,
//!   "did you mean" for unknown IDs, file and line in every error; writing back
//!   ([`BehaviorTreeFactory::to_xml`], [`BehaviorTreeFactory::node_models_xml`]) and DOT
//!   ([`Tree::to_dot`]).
//! - **Loggers**: [`ConsoleLogger`], [`JsonlLogger`] (read back with [`parse_jsonl`], replay
//!   with [`replay`]), [`TransitionRecorder`], [`StatisticsLogger`].
//! - **State machines**: [`StateMachine`] with guarded transitions, entry/exit actions, a
//!   printable and drawable table, and unhandled events reported.
//!
//! # Command line
//!
//! `ferrobot bt check FILE.xml… [--nodes MODEL.xml] [--alias a=B] --json` validates every tree
//! (declared-only nodes are stubbed) and prints `{"trees", "nodes", "main_tree", "node_ids",
//! "stubbed", "warnings"}`; `ferrobot bt run FILE.xml… --mock SPEC.json [--dot out.dot|out.svg]
//! [--jsonl log.jsonl] --json` ticks the tree on simulated time with scripted leaves;
//! `ferrobot bt export` writes the trees and the node models back; `ferrobot bt bench --json`
//! measures ns per node tick against py_trees (`benches/py_trees_baseline.py`).
//!
//! # Mock specifications (`ferrobot bt run --mock SPEC.json`)
//!
//! A mock spec scripts the leaves a tree uses, so a tree can be run without a robot. Keys of
//! `nodes` are node names (the `name` attribute) or node IDs; a name wins over an ID. Each
//! *activation* of a node (a tick from IDLE until it finishes) takes the next step; after the
//! last step the last one repeats. Counters are shared by all nodes matching the same key.
//!
//! ```json
//! {
//!   "tick_period_ms": 100,
//!   "max_ticks": 10000,
//!   "default_status": "SUCCESS",
//!   "enums": { "RED": 1, "BLUE": 2 },
//!   "blackboard": { "goal": "1.0;2.0;0.0", "battery": 0.8 },
//!   "nodes": {
//!     "GoalUpdated": "FAILURE",
//!     "ComputePathToPose": ["FAILURE", "FAILURE", {"status": "SUCCESS", "writes": {"path": "p1"}}],
//!     "FollowPath": {"running_ticks": 3, "status": "SUCCESS"},
//!     "SaySomething": {"kind": "Action", "ports": {"message": "input"}, "status": "SUCCESS"}
//!   }
//! }
//! ```
//!
//! - a step is a status (`"SUCCESS"`/`"FAILURE"`) or an object with `status`, `running_ticks`
//!   (ticks spent RUNNING before the status is returned) and `writes` (port or blackboard key →
//!   JSON value, written when the step completes; a port name writes through its remapping);
//! - a node entry is a step, a list of steps, or an object with `steps` (or one step's fields)
//!   plus `kind` (`Action`, `Condition`, …) and `ports` (name → `input`/`output`/`inout`) to
//!   declare a node no model declares;
//! - leaves without an entry return `default_status`; `enums` are registered for scripts;
//!   `blackboard` is written into the root blackboard before the first tick;
//! - time is simulated: every root tick advances the clock by `tick_period_ms`.

mod blackboard;
mod builtins;
mod clock;
mod error;
mod factory;
mod fsm;
mod logger;
mod meta;
mod mock;
mod model;
mod nav2;
mod node;
mod port;
mod script;
mod status;
mod tree;
mod value;
mod xml;

pub use blackboard::{Blackboard, Entry};
pub use clock::{Clock, WakeUpSignal};
pub use error::BtError;
pub use factory::{BehaviorTreeFactory, CheckReport, NodeBuildInfo, NodeImpl, TreeSummary};
pub use fsm::{FsmTableRow, FsmTransition, StateMachine, Unhandled};
pub use logger::{
    ConsoleLogger, JsonlLogger, NodeStatistics, StatisticsLogger, Transition, TransitionRecorder, TreeLogger,
    parse_jsonl, replay,
};
pub use meta::NodeMeta;
pub use mock::{MockNode, MockSpec, MockStep};
pub use model::{NodeKind, NodeModel, PortDirection, PortModel};
pub use nav2::register_nav2_nodes;
pub use node::{ControlContext, CustomNode, NodeContext, StatefulAction, SyncAction};
pub use script::Script;
pub use status::NodeStatus;
pub use tree::{NodeSnapshot, Tree};
pub use value::{PortType, PortValue, ScriptEnums, SharedQueue, Value, parse_bool};
