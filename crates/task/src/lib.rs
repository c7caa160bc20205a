//! Plain-language robot tasks: "put the red ball in the red bin" parsed into a [`TaskSpec`],
//! resolved against a [`WorldModel`] into a [`Plan`], turned into a behavior tree of skills and
//! executed in the simulator under a safety monitor, with recovery and metrics.
#![deny(missing_docs)]

mod error;
mod model;
mod plan;
mod report;
mod spec;
// (module list: add `mod <name>;` above this line)

pub use error::{Result, TaskError};
pub use model::{BinInfo, ModelSource, ObjectInfo, PlaceInfo, PlaceKind, RobotInfo, WorldModel};
pub use plan::{Action, Delivery, Destination, Plan};
pub use report::{EStop, NoObserver, Observer, TaskEvent, TaskReport};
pub use spec::{Clarification, ClarificationKind, Location, ObjectQuery, Selector, Size, Step, TaskSpec};
// (re-exports: add `pub use <name>::…;` above this line)
