//! Plain-language robot tasks: "put the red ball in the red bin" parsed into a [`TaskSpec`],
//! resolved against a [`WorldModel`] into a [`Plan`], turned into a behavior tree of skills and
//! executed in the simulator under a safety monitor, with recovery and metrics.
//!
//! The task layer drives any robot behind ferrobot-core's [`Robot`](ferrobot_core::robot::Robot)
//! seam; here the simulator's:
//!
//! ```
//! use ferrobot_sim::{SimulatedRobot, home_world};
//! use ferrobot_task::{ClarificationKind, NoObserver, RunOptions, Session};
//!
//! let mut session = Session::new(Box::new(SimulatedRobot::new(home_world(7)?, 0)?));
//! let command = "put the red ball in the red bin";
//! let spec = session.parse(command).expect("understood");
//! let report = session.run(command, &spec, &RunOptions::default(), &mut NoObserver);
//! assert!(report.success, "{:?}", report.failure_reason);
//! assert_eq!(report.safety_violations, 0);
//! assert!(report.tree_xml.contains("<BehaviorTree")); // what ran, as BT.CPP v4 XML
//!
//! // A command it cannot do gets an answer, not a guess.
//! let answer = session.parse("lift the wall").unwrap_err();
//! assert_eq!(answer.kind, ClarificationKind::Impossible);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Commands go through [`parse_command`] (English → [`TaskSpec`], with [`Context`] for
//! "it"/"them"/"there") or the optional [`LlmPlanner`]; [`resolve`] grounds them in a
//! [`WorldModel`]; [`run_plan`] builds the behavior tree and runs it under the
//! [`SafetyMonitor`]. [`run_bench`] measures completion over randomized worlds.
//!
//! The world model's source is explicit in every report (`model_source`). With
//! [`Detector::Perception`] the task layer does not read the simulator's object list: objects
//! start unknown ([`Session::perception_model`]), Find looks through a top-down camera from
//! viewpoint after viewpoint, and ferrobot-perception's detections (colour, shape class,
//! position projected with the robot's pose) fill the model. The robot's pose, the map (walls,
//! bins, places) and what the gripper holds still come from the simulator; Pick and Place act
//! through the simulator on the simulated object nearest the detection (the actuator, not the
//! model).
#![deny(missing_docs)]

mod bench;
mod error;
mod exec;
mod faults;
mod goal;
mod grounded_plan;
mod guarded;
mod lang;
mod library;
mod llm;
mod matching;
mod metrics;
mod navigate;
mod order;
mod perceive;
mod planning_map;
mod question;
mod recovery;
mod report;
mod resolve;
mod run_state;
mod safety;
mod session;
mod skills;
mod spec;
mod tree;
mod understand;
mod world_model;
// (module list: add `mod <name>;` above this line)

pub use bench::{
    BenchReport, BenchRun, BenchWatch, Instruction, KindReport, Miss, RobotFactory, parse_instructions,
    read_instructions, run_bench, run_bench_watched,
};
pub use error::{Result, TaskError};
pub use exec::run_plan;
pub use faults::Faults;
pub use goal::{
    AT_PLACE_M, AT_THING_M, Condition, FOUND_M, Goal, MOVED_M, ON_PLACE_M, ObjRef, Outcome, Pick, PlaceRef, STILL_M,
    Start, Verdict, judge_run,
};
pub use grounded_plan::{Action, Delivery, Destination, Plan};
pub use guarded::{GuardedRobot, SendOutcome};
pub use lang::{Context, known_words, parse_command, vocabulary};
pub use library::{TitlesAbout, titles_about};
pub use llm::LlmPlanner;
pub use metrics::{Aggregate, TaskMetrics, aggregate, percentile};
pub use order::{DISCOUNT, EXACT_MAX, OrderProblem, object_value};
pub use question::answer_question;
pub use report::{EStop, NoObserver, Observer, TaskEvent, TaskReport};
pub use resolve::{NEAR_MAX_M, NEAR_SLACK_M, NEXT_TO_OFFSET_M, resolve};
pub use run_state::{Detector, RunOptions};
pub use safety::{
    ESTOP_DECEL_MPS2, Intervention, RobotState, SafetyLimits, SafetyMonitor, check_command, check_grip_force,
};
pub use session::Session;
pub use spec::schema::{spec_from_json, spec_schema};
pub use spec::{Clarification, ClarificationKind, Location, ObjectQuery, Selector, Size, Step, TaskSpec};
pub use understand::{Understood, understand};
pub use world_model::{BinInfo, ModelSource, ObjectInfo, PlaceInfo, PlaceKind, RobotInfo, SolidInfo, WorldModel};
// (re-exports: add `pub use <name>::…;` above this line)
