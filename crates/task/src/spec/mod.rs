//! `TaskSpec`: what a command means, independent of how it was said (parser or language model)
//! and of the world it will run in. Serializes to JSON; the LLM planner's output is validated by
//! deserializing into these types and then [`TaskSpec::validate`].

pub(crate) mod schema;
mod validate;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A parsed command: one or more steps, run in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// The steps, in the order they were said ("…, then …").
    #[schemars(length(min = 1))]
    pub steps: Vec<Step>,
}

/// One thing to do.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "action", rename_all = "snake_case", deny_unknown_fields)]
pub enum Step {
    /// Pick up an object (pick up / grab / take / lift).
    Pick {
        /// What to pick.
        object: ObjectQuery,
    },
    /// Put what the robot holds (or `object`, picking it first) somewhere (put / place / drop).
    Place {
        /// The object; `None` means whatever the robot holds.
        object: Option<ObjectQuery>,
        /// Where to put it.
        target: Location,
    },
    /// Bring / fetch an object to a place (default: where the robot started, "here").
    Bring {
        /// What to bring.
        object: ObjectQuery,
        /// Where to bring it.
        target: Location,
    },
    /// Drive somewhere (go / move / drive / navigate).
    Navigate {
        /// Where.
        target: Location,
    },
    /// Find / look for an object: drive until it is seen.
    Find {
        /// What to find.
        object: ObjectQuery,
    },
    /// Sort / organize / tidy: every matching object into the bin of its colour.
    Sort {
        /// Which objects (a query with selector `all` by default).
        objects: ObjectQuery,
    },
    /// Follow the floor line to a node or place.
    FollowLine {
        /// Where the line should take the robot.
        target: Location,
    },
    /// Stop now.
    Stop,
    /// Wait.
    Wait {
        /// For how long (s).
        #[schemars(range(min = 0.0))]
        seconds: f64,
    },
    /// Come back / return to where the robot started.
    Return,
    /// Charge: drive to the dock and dock.
    Charge,
}

/// Which objects a phrase refers to.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectQuery {
    /// Exact object name, when the command named one (`red_ball`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Colour word (`red`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub colour: Option<String>,
    /// Type word, singular (`ball`, `cube`, `book`); `None` = any object.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// Size word.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<Size>,
    /// How many / which one.
    #[serde(default)]
    pub selector: Selector,
    /// A spatial relation to something else ("the ball next to the blue box"). With the
    /// selector `nearest` or `farthest` it is what distance is measured from instead ("the
    /// ball closest to the dock", "the cube farthest from the door").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub near: Option<Box<Location>>,
    /// Objects left out ("everything except the red ones"): an object matching any of these
    /// (by name, colour and type) is not meant.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub except: Vec<ObjectQuery>,
    /// What a book is about, its title or its author, as said ("swarms", "Asimov", "Dune"):
    /// the resolver ranks the world's books by it through the library's search (title, author,
    /// subject and description, by meaning and by keyword).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub about: Option<String>,
}

/// Size words.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Size {
    /// small / little / tiny
    Small,
    /// big / large
    Large,
}

/// Quantifiers and superlatives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Selector {
    /// "the …": exactly one must match, otherwise ask.
    #[default]
    The,
    /// "a / any …": any one, the nearest.
    Any,
    /// "the nearest / closest …".
    Nearest,
    /// "the farthest …".
    Farthest,
    /// "the left-most …" (smallest y in the robot's start frame is right; REP-103: +y is left).
    LeftMost,
    /// "the right-most …".
    RightMost,
    /// "all / every / each …".
    All,
}

/// Where something should go.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Location {
    /// A bin: by name, or by colour ("the red bin"); `colour: None, name: None` = the bin that
    /// matches the object's colour ("in its bin", "in the matching bin").
    Bin {
        /// Bin name.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Bin colour.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        colour: Option<String>,
    },
    /// A named place of the world (`kitchen`, `shelf_a`, a floor-line node `n4`).
    Place {
        /// Its name.
        name: String,
    },
    /// A point in the world frame (m).
    Point {
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// Next to an object.
    NextTo {
        /// The object.
        object: ObjectQuery,
    },
    /// Where the robot started ("here", "back", "home").
    Home,
    /// The charging dock.
    Dock,
    /// "there": resolved by the parser's context to the last place mentioned; never left in a
    /// finished spec, so not in the schema either.
    #[schemars(skip)]
    There,
}

/// A command the parser could not turn into a spec, with what it can do instead. Serializes as
/// the `task parse --json` failure object: `{"error", "kind", "suggestions"}`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Clarification {
    /// The answer to show the person, as a sentence ("There are 2 red balls — …?").
    pub error: String,
    /// Why.
    pub kind: ClarificationKind,
    /// What the person could say instead, or the choices of an ambiguous reference.
    pub suggestions: Vec<String>,
}

/// Why a command was not understood or cannot be done.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClarificationKind {
    /// Empty or only filler words.
    Empty,
    /// A word the parser does not know.
    UnknownWord,
    /// The sentence has known words in a shape the grammar does not accept.
    Unparsed,
    /// More than one thing matches "the …".
    Ambiguous,
    /// Nothing in the world matches.
    NotFound,
    /// Physically impossible or not allowed ("lift the wall").
    Impossible,
    /// "it" / "them" / "there" with nothing said before.
    NoContext,
    /// It cannot be done as said, but something close can: the suggestion is the offer ("(1.3,
    /// 3.5) is inside the table; shall I go next to it, to (1.3, 3.1)?").
    Confirm,
}

impl std::fmt::Display for Clarification {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.error)
    }
}

/// A number as a person writes it: at most two decimals, no trailing zeros.
fn number(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

impl std::fmt::Display for ObjectQuery {
    /// The phrase a person would say: "the red ball", "all blue objects", "red_ball".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(name) = &self.name {
            return f.write_str(name);
        }
        let plural = self.selector == Selector::All;
        let lead = match self.selector {
            Selector::The => "the ",
            Selector::Any => "a ",
            Selector::Nearest => "the nearest ",
            Selector::Farthest => "the farthest ",
            Selector::LeftMost => "the left-most ",
            Selector::RightMost => "the right-most ",
            Selector::All => "all ",
        };
        let mut words: Vec<String> = Vec::new();
        match self.size {
            Some(Size::Small) => words.push("small".into()),
            Some(Size::Large) => words.push("large".into()),
            None => {}
        }
        if let Some(c) = &self.colour {
            words.push(c.clone());
        }
        let kind = self.kind.clone().unwrap_or_else(|| "object".into());
        words.push(if plural && !kind.ends_with('s') { format!("{kind}s") } else { kind });
        let measured_from = matches!(self.selector, Selector::Nearest | Selector::Farthest) && self.near.is_some();
        let lead = if measured_from { "the " } else { lead };
        write!(f, "{lead}{}", words.join(" "))?;
        if let Some(about) = &self.about {
            write!(f, " about {about}")?;
        }
        if !self.except.is_empty() {
            let except: Vec<String> = self.except.iter().map(ToString::to_string).collect();
            write!(f, " except {}", except.join(" and "))?;
        }
        if measured_from && let Some(from) = self.near.as_deref() {
            let word = if self.selector == Selector::Nearest { "closest to" } else { "farthest from" };
            return match from {
                Location::Place { name } => write!(f, " {word} {name}"),
                Location::Point { x, y } => write!(f, " {word} ({}, {})", number(*x), number(*y)),
                Location::Bin { name: Some(name), .. } => write!(f, " {word} {name}"),
                Location::Bin { name: None, colour: Some(c) } => write!(f, " {word} the {c} bin"),
                Location::NextTo { object } => write!(f, " {word} {object}"),
                Location::Dock => write!(f, " {word} the dock"),
                Location::Home => write!(f, " {word} home"),
                other => write!(f, " {word} {other}"),
            };
        }
        match self.near.as_deref() {
            None => Ok(()),
            Some(Location::NextTo { object }) => write!(f, " next to {object}"),
            Some(Location::Place { name }) => write!(f, " near {name}"),
            Some(Location::Point { x, y }) => write!(f, " near ({}, {})", number(*x), number(*y)),
            Some(Location::Bin { name: Some(name), .. }) => write!(f, " near {name}"),
            Some(Location::Bin { name: None, colour: Some(c) }) => write!(f, " near the {c} bin"),
            Some(other) => write!(f, " {other}"),
        }
    }
}

impl std::fmt::Display for Location {
    /// The phrase after a verb: "in the red bin", "to (2, 1)", "next to the blue box".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Location::Bin { name: Some(name), .. } => write!(f, "in {name}"),
            Location::Bin { name: None, colour: Some(c) } => write!(f, "in the {c} bin"),
            Location::Bin { name: None, colour: None } => f.write_str("in the matching bin"),
            Location::Place { name } => write!(f, "to {name}"),
            Location::Point { x, y } => write!(f, "to ({}, {})", number(*x), number(*y)),
            Location::NextTo { object } => write!(f, "next to {object}"),
            Location::Home => f.write_str("home"),
            Location::Dock => f.write_str("to the dock"),
            Location::There => f.write_str("there"),
        }
    }
}

/// A location after a verb of motion: "to the red bin", "to (2, 1)", "home".
fn towards(target: &Location) -> String {
    match target {
        Location::Bin { name: Some(name), .. } => format!("to {name}"),
        Location::Bin { name: None, colour: Some(c) } => format!("to the {c} bin"),
        Location::Bin { name: None, colour: None } => "to the matching bin".into(),
        other => other.to_string(),
    }
}

impl std::fmt::Display for TaskSpec {
    /// The spec as a command a person could have typed: "go to (2, 1), then wait 3 seconds".
    /// Tasks submitted as a spec show this as their command.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let steps: Vec<String> = self
            .steps
            .iter()
            .map(|step| match step {
                Step::Pick { object } => format!("pick up {object}"),
                Step::Place { object: Some(o), target } => format!("put {o} {target}"),
                Step::Place { object: None, target } => format!("put it {target}"),
                Step::Bring { object, target: Location::Home } => format!("bring {object} here"),
                Step::Bring { object, target } => format!("bring {object} {target}"),
                Step::Navigate { target: Location::Home } => "go home".into(),
                Step::Navigate { target } => format!("go {}", towards(target)),
                Step::Find { object } => format!("find {object}"),
                Step::Sort { objects } if objects.kind.is_none() && objects.colour.is_none() => {
                    "sort everything".into()
                }
                Step::Sort { objects } => format!("sort {objects}"),
                Step::FollowLine { target } => format!("follow the line {}", towards(target)),
                Step::Stop => "stop".into(),
                Step::Wait { seconds } => format!("wait {} seconds", number(*seconds)),
                Step::Return => "come back".into(),
                Step::Charge => "charge".into(),
            })
            .collect();
        f.write_str(&steps.join(", then "))
    }
}
