//! The AI System Planner: a robot's AI stack written down as a [`SystemSpec`] (YAML or JSON),
//! checked against what this build of ferrobot actually has, and exported as a document.
//!
//! Every choice a spec makes — the robot, its sensors, the detector, the decision framework,
//! the planners, the RL algorithm and environment, the safety limits, the deployment — is a row
//! of this build's [`catalogue`], which names the module or command that implements it and the
//! figure it was measured at (with where that figure is written down). [`read_spec`] parses and
//! validates; each problem names its field (`perception.detectors[0]`) and, for YAML, its line.
//! [`launches`] says what a valid spec starts (tasks on a robot, a fleet, a formation, a
//! training run, a tree, a state machine); `ferrobot spec run` and the server's Run start them.
//! [`export`] writes DOCX, XLSX, PDF (DejaVu Sans embedded), YAML or JSON.
//!
//! ```
//! use ferrobot_sysplan::{Format, SysplanError, read_spec};
//!
//! let text = "name: Delivery robot\nrobot:\n  kind: mobile\nperception:\n  detectors: [yolo]\ndecision:\n  framework: tasks\n  tasks: [go to the kitchen]\n";
//! match read_spec(text, Format::Yaml, "spec.yaml") {
//!     Err(SysplanError::Invalid { problems, .. }) => {
//!         assert_eq!(problems[0].field, "perception.detectors[0]");
//!         assert_eq!(problems[0].line, 5);
//!         assert!(problems[0].message.starts_with("`yolo` is not available; choose one of `ground-truth` or `colour-shape`"));
//!     }
//!     other => panic!("expected a problem, got {other:?}"),
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod catalogue;
mod error;
mod export;
mod launch;
mod spec;
mod validate;

pub use catalogue::{Catalogue, Choice, EnvChoice, LimitRange, SensorChoice, catalogue};
pub use error::SysplanError;
pub use export::{COLUMNS, Document, ExportFormat, Row, Section, export};
pub use launch::{Launch, Sight, TreeSource, launches};
pub use spec::{
    BehaviorTreeSpec, DecisionSection, DeploymentSection, FsmSpec, FsmTransitionSpec, LearningSection,
    PerceptionSection, PlanningSection, RobotSection, SafetySection, SensorSpec, SwarmSection, SystemSpec,
};
pub use validate::{Format, Problem, locate_problems, parse_spec, read_spec, validate};
