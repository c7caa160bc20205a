//! A grounded plan: a [`TaskSpec`](crate::TaskSpec) resolved against a
//! [`WorldModel`](crate::WorldModel), so every reference names a real object or point. This is
//! what skills and behavior trees are built from.

use serde::{Deserialize, Serialize};

use crate::spec::ObjectQuery;

/// The resolved steps, in order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Actions, run in order.
    pub actions: Vec<Action>,
}

/// Where to drive or put something.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Destination {
    /// For people and logs (`red_bin`, `(3, 4)`, `home`).
    pub label: String,
    /// The point (m).
    pub point: [f64; 2],
    /// The bin, when the destination is one.
    pub bin: Option<String>,
}

/// Move one object somewhere: drive to it, pick it, drive to the destination, place it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Delivery {
    /// The object's name.
    pub object: String,
    /// Where it goes.
    pub to: Destination,
}

/// One grounded action.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "action", rename_all = "snake_case")]
pub enum Action {
    /// Deliver objects; with more than one, the executor orders them to maximize
    /// value − distance.
    Deliver {
        /// The deliveries.
        items: Vec<Delivery>,
    },
    /// Drive to the object and pick it up, keeping it.
    Pick {
        /// The object's name.
        object: String,
    },
    /// Put down what the robot holds.
    PlaceHeld {
        /// Where.
        to: Destination,
    },
    /// Drive somewhere: planned on the grid, or along the floor lines.
    GoTo {
        /// Where.
        to: Destination,
        /// Follow the floor-line graph instead of planning freely.
        follow_line: bool,
    },
    /// Look for an object: scan and move between viewpoints until it is detected.
    Find {
        /// What is looked for.
        query: ObjectQuery,
        /// Objects of the world model that match, nearest first (may be empty when the model
        /// has not seen one yet).
        candidates: Vec<String>,
    },
    /// Stay still.
    Wait {
        /// Seconds.
        seconds: f64,
    },
    /// Stop all motion.
    Stop,
    /// Drive to the dock and dock.
    Dock {
        /// The dock.
        at: Destination,
    },
}
