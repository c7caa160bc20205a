//! Labelled goals: what the world must look like after an instruction, so a benchmark can tell
//! "done as intended" from "did something else" without trusting the parser it is testing.
//!
//! An instruction file line is `<instruction> => <goal>`; the goal language:
//!
//! ```text
//! goal  := cond ('&' cond)* | 'refuse' | 'ask'
//! cond  := in(OBJ, COLOUR bin) | on(OBJ, PLACE) | at(PLACE) | holding(OBJ) | found(OBJ)
//!        | sorted(COLOUR | KIND | all) ('-' EXCEPT)* | still | docked
//! OBJ   := [COLOUR] KIND [(nearest | farthest) PLACE] | [COLOUR] KIND (leftmost | rightmost)
//! PLACE := dock | shelf | kitchen | door | n0 … | home | robot | (x, y) | COLOUR bin | OBJ
//! ```
//!
//! Objects are described, never named, because a benchmark world is randomized: `cube nearest
//! robot` is evaluated in the starting state of each world. A goal that does not pick out one
//! object in a world is a labelling error, reported as such rather than scored.
//!
//! ```
//! use ferrobot_task::Goal;
//! let goal: Goal = "in(red ball, red bin) & at(kitchen)".parse()?;
//! assert_eq!(goal.to_string(), "in(red ball, red bin) & at(kitchen)");
//! assert!("in(red ball)".parse::<Goal>().is_err());
//! # Ok::<(), String>(())
//! ```

use ferrobot_core::Pose2;
use ferrobot_core::robot::Robot;
use ferrobot_core::scene::Scene;
use ferrobot_core::shape::Vec2;
use serde::{Deserialize, Serialize};

/// The robot must end this close to a named place or point (m).
pub const AT_PLACE_M: f64 = 0.35;
/// … and this close to the edge of a bin or an object it was sent to (m): it stops beside them.
pub const AT_THING_M: f64 = 0.45;
/// An object put "on" a place or point lies this close to it (m).
pub const ON_PLACE_M: f64 = 0.4;
/// An object left alone may be nudged this far without counting as moved (m).
pub const MOVED_M: f64 = 0.1;
/// A robot told to stay still may drift this far (m).
pub const STILL_M: f64 = 0.15;
/// A found object is within this distance of the robot at the end (m).
pub const FOUND_M: f64 = 3.5;

/// What an instruction is meant to achieve.
#[derive(Clone, Debug, PartialEq)]
pub enum Goal {
    /// Conditions on the final world, all of which must hold.
    World(Vec<Condition>),
    /// The request cannot be done here; the right answer is a refusal with the reason.
    Refuse,
    /// The request is really ambiguous; the right answer is a question.
    Ask,
}

/// One condition on the final world.
#[derive(Clone, Debug, PartialEq)]
pub enum Condition {
    /// The object is in the bin of that colour.
    In(ObjRef, String),
    /// The object lies (not held) within 0.4 m of the place.
    On(ObjRef, PlaceRef),
    /// The robot is at the place.
    At(PlaceRef),
    /// The robot holds the object.
    Holding(ObjRef),
    /// The robot has found the object (the run succeeded, the object is near and unmoved).
    Found(ObjRef),
    /// Every liftable object of a set is in the bin of its colour.
    Sorted {
        /// A colour, a kind or `all`.
        set: String,
        /// Colours, kinds or object descriptions left out.
        except: Vec<String>,
    },
    /// The robot stayed where it was.
    Still,
    /// The robot is at the dock.
    Docked,
}

/// An object, described.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjRef {
    /// Colour word, if any.
    pub colour: Option<String>,
    /// Kind word (`object` = any).
    pub kind: String,
    /// Which one, when several match.
    pub pick: Pick,
}

/// How one object is chosen among those that match.
#[derive(Clone, Debug, PartialEq)]
pub enum Pick {
    /// Exactly one matches.
    Only,
    /// The one nearest the place.
    Nearest(Box<PlaceRef>),
    /// The one farthest from the place.
    Farthest(Box<PlaceRef>),
    /// The one most to the robot's left at the start (REP-103: +y).
    LeftMost,
    /// The one most to the robot's right at the start.
    RightMost,
}

/// A place, point or thing.
#[derive(Clone, Debug, PartialEq)]
pub enum PlaceRef {
    /// A named place or floor-line node.
    Named(String),
    /// Where the robot started.
    Home,
    /// The robot at the start.
    Robot,
    /// A point (m).
    Point(f64, f64),
    /// The bin of a colour.
    Bin(String),
    /// An object.
    Object(ObjRef),
}

/// How a run ended, judged against its goal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The final world matches the goal (and nothing else was moved).
    Done,
    /// A refusal that says why ("there is no …", "… can't be lifted"): right when the goal is
    /// `refuse`.
    Refused,
    /// A clarifying question: right when the goal is `ask`.
    Asked,
    /// The robot did something other than what was asked: an object the goal does not mention
    /// moved, or the run "succeeded" with the goal not met. The worst outcome.
    WrongAction,
    /// The robot tried what was asked and failed on the way (the world contradicts nothing).
    Failed,
    /// Not understood: an unknown word or a sentence shape the parser does not accept.
    NotUnderstood,
    /// The goal does not pick out one object in this world: the label is wrong, not the robot.
    LabelError,
}

impl Outcome {
    /// Whether this outcome is the right answer for `goal`.
    pub fn is_correct(self, goal: &Goal) -> bool {
        matches!(
            (self, goal),
            (Outcome::Done, Goal::World(_)) | (Outcome::Refused, Goal::Refuse) | (Outcome::Asked, Goal::Ask)
        )
    }
}

/// The starting state a goal is evaluated against: where everything was.
#[derive(Clone, Debug)]
pub struct Start {
    objects: Vec<(String, String, Option<String>, Vec2, bool)>,
    robot: Pose2,
}

impl Start {
    /// Takes the snapshot from a robot before its run.
    pub fn of(robot: &dyn Robot) -> Start {
        let objects = robot
            .scene()
            .objects()
            .iter()
            .map(|o| {
                (o.name.clone(), o.kind.clone(), o.colour_name.clone(), Vec2::new(o.pose.x, o.pose.y), o.graspable)
            })
            .collect();
        Start { objects, robot: robot.pose() }
    }
}

/// A description that fits an object: colour and kind (`object` fits any kind).
fn fits(colour: Option<&str>, kind: &str, o: &(String, String, Option<String>, Vec2, bool)) -> bool {
    colour.is_none_or(|c| o.2.as_deref() == Some(c))
        && (kind == "object" || kind == "thing" || crate::lang::same_kind(kind, &o.1))
}

fn place_point(start: &Start, scene: &dyn Scene, place: &PlaceRef) -> Result<Vec2, String> {
    match place {
        PlaceRef::Named(name) => scene
            .line_graph()
            .nodes
            .iter()
            .find(|n| n.name == *name)
            .map(|n| n.position)
            .ok_or_else(|| format!("no place `{name}` in this world")),
        PlaceRef::Home | PlaceRef::Robot => Ok(Vec2::new(start.robot.x, start.robot.y)),
        PlaceRef::Point(x, y) => Ok(Vec2::new(*x, *y)),
        PlaceRef::Bin(colour) => bin_of_colour(scene, colour).map(|b| Vec2::new(b.pose.x, b.pose.y)),
        PlaceRef::Object(o) => {
            let i = object_index(start, scene, o)?;
            Ok(start.objects[i].3)
        }
    }
}

/// The bin of a colour, or the labelling error that the world has none.
fn bin_of_colour<'s>(scene: &'s dyn Scene, colour: &str) -> Result<&'s ferrobot_core::scene::Bin, String> {
    scene
        .bins()
        .iter()
        .find(|b| b.colour_name.as_deref() == Some(colour))
        .ok_or_else(|| format!("no {colour} bin in this world"))
}

/// The index (in the start snapshot, which is the scene's order) of the object `o` describes.
fn object_index(start: &Start, scene: &dyn Scene, o: &ObjRef) -> Result<usize, String> {
    let matching: Vec<usize> =
        (0..start.objects.len()).filter(|&i| fits(o.colour.as_deref(), &o.kind, &start.objects[i])).collect();
    if matching.is_empty() {
        return Err(format!("no {} in this world", ObjDisplay(o)));
    }
    let key = |i: usize| -> Result<f64, String> {
        let p = start.objects[i].3;
        match &o.pick {
            Pick::Only => Ok(0.0),
            Pick::Nearest(place) => Ok(p.distance(place_point(start, scene, place)?)),
            Pick::Farthest(place) => Ok(-p.distance(place_point(start, scene, place)?)),
            // In the robot's start frame, +y is left.
            Pick::LeftMost | Pick::RightMost => {
                let (s, c) = start.robot.theta.sin_cos();
                let y = -(p.x - start.robot.x) * s + (p.y - start.robot.y) * c;
                Ok(if o.pick == Pick::LeftMost { -y } else { y })
            }
        }
    };
    // Superlatives mean liftable things when there are any ("the closest object" is not the crate).
    let matching: Vec<usize> = if o.pick != Pick::Only && matching.iter().any(|&i| start.objects[i].4) {
        matching.into_iter().filter(|&i| start.objects[i].4).collect()
    } else {
        matching
    };
    if o.pick == Pick::Only {
        return match matching.as_slice() {
            [i] => Ok(*i),
            _ => Err(format!("{} objects fit `{}`", matching.len(), ObjDisplay(o))),
        };
    }
    let mut best = (matching[0], key(matching[0])?);
    for &i in &matching[1..] {
        let k = key(i)?;
        if k < best.1 {
            best = (i, k);
        }
    }
    Ok(best.0)
}

/// What the judge saw: the outcome and, when it is not `done`, why.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// The outcome.
    pub outcome: Outcome,
    /// Why (empty for `done`).
    pub why: String,
}

/// Judges a run that reached the robot: `success` is the run's own verdict, `robot` the robot
/// after the run, `start` the snapshot before it.
pub fn judge_run(goal: &Goal, start: &Start, robot: &dyn Robot, success: bool) -> Verdict {
    let scene = robot.scene();
    let me = robot.scene_index();
    let now = |i: usize| {
        let o = &scene.objects()[i];
        Vec2::new(o.pose.x, o.pose.y)
    };
    let moved = |i: usize| scene.objects()[i].held_by.is_some() || now(i).distance(start.objects[i].3) > MOVED_M;
    let robot_at = robot.pose();
    let robot_at = Vec2::new(robot_at.x, robot_at.y);
    let verdict = |outcome, why: String| Verdict { outcome, why };
    if scene.objects().len() != start.objects.len() {
        return verdict(Outcome::LabelError, "the scene's objects changed during the run".into());
    }
    let conditions = match goal {
        Goal::Refuse | Goal::Ask => {
            let what = if *goal == Goal::Refuse { "refused" } else { "asked" };
            if let Some(i) = (0..start.objects.len()).find(|&i| moved(i)) {
                return verdict(Outcome::WrongAction, format!("moved `{}`; it should have {what}", start.objects[i].0));
            }
            let drove = robot_at.distance(Vec2::new(start.robot.x, start.robot.y));
            if drove > 0.3 {
                return verdict(Outcome::WrongAction, format!("drove {drove:.2} m; it should have {what}"));
            }
            return verdict(Outcome::Failed, format!("ran and failed without moving; it should have {what}"));
        }
        Goal::World(c) => c,
    };
    // Which objects the goal is about, and whether each condition holds.
    let mut mentioned = vec![false; start.objects.len()];
    let mut unmet: Vec<String> = Vec::new();
    let mut hold_ok = true;
    for cond in conditions {
        let result: Result<Option<String>, String> = (|| {
            Ok(match cond {
                Condition::In(o, colour) => {
                    let i = object_index(start, scene, o)?;
                    mentioned[i] = true;
                    let landed = scene.bin_of(i).and_then(|b| scene.bins()[b].colour_name.clone());
                    (landed.as_deref() != Some(colour.as_str()))
                        .then(|| format!("`{}` is not in the {colour} bin", start.objects[i].0))
                }
                Condition::On(o, place) => {
                    let i = object_index(start, scene, o)?;
                    mentioned[i] = true;
                    let target = match place {
                        PlaceRef::Object(other) => now(object_index(start, scene, other)?),
                        p => place_point(start, scene, p)?,
                    };
                    let d = now(i).distance(target);
                    if scene.objects()[i].held_by.is_some() {
                        Some(format!("`{}` is still held", start.objects[i].0))
                    } else {
                        let limit = if matches!(place, PlaceRef::Object(_) | PlaceRef::Bin(_)) {
                            ON_PLACE_M + 0.3
                        } else {
                            ON_PLACE_M
                        };
                        (d > limit)
                            .then(|| format!("`{}` lies {d:.2} m from {}", start.objects[i].0, PlaceDisplay(place)))
                    }
                }
                Condition::At(place) => at(start, scene, place, robot_at)?,
                Condition::Docked => at(start, scene, &PlaceRef::Named("dock".into()), robot_at)?,
                Condition::Holding(o) => {
                    let i = object_index(start, scene, o)?;
                    mentioned[i] = true;
                    (scene.objects()[i].held_by != Some(me)).then(|| format!("`{}` is not held", start.objects[i].0))
                }
                Condition::Found(o) => {
                    let i = object_index(start, scene, o)?;
                    let d = now(i).distance(robot_at);
                    if !success {
                        hold_ok = false;
                        Some(format!("the search for `{}` failed", start.objects[i].0))
                    } else {
                        (d > FOUND_M).then(|| format!("`{}` is {d:.1} m away at the end", start.objects[i].0))
                    }
                }
                Condition::Sorted { set, except } => {
                    let mut missing = Vec::new();
                    for (i, o) in start.objects.iter().enumerate() {
                        let in_set =
                            o.4 && (set == "all" || o.2.as_deref() == Some(set.as_str()) || fits(None, set, o));
                        let excepted = except.iter().any(|e| exception_fits(e, o));
                        if !in_set || excepted {
                            continue;
                        }
                        mentioned[i] = true;
                        let Some(colour) = &o.2 else { continue };
                        if !scene.bins().iter().any(|b| b.colour_name.as_ref() == Some(colour)) {
                            continue;
                        }
                        let landed = scene.bin_of(i).and_then(|b| scene.bins()[b].colour_name.clone());
                        if landed.as_ref() != Some(colour) {
                            missing.push(o.0.clone());
                        }
                    }
                    (!missing.is_empty()).then(|| format!("not sorted: {}", missing.join(", ")))
                }
                Condition::Still => {
                    let d = robot_at.distance(Vec2::new(start.robot.x, start.robot.y));
                    (d > STILL_M).then(|| format!("the robot moved {d:.2} m"))
                }
            })
        })();
        match result {
            Err(label) => return verdict(Outcome::LabelError, label),
            Ok(Some(why)) => unmet.push(why),
            Ok(None) => {}
        }
    }
    if let Some(i) = (0..start.objects.len()).find(|&i| !mentioned[i] && moved(i)) {
        return verdict(
            Outcome::WrongAction,
            format!("moved `{}`, which the request did not mention", start.objects[i].0),
        );
    }
    if unmet.is_empty() {
        return verdict(Outcome::Done, String::new());
    }
    let why = unmet.join("; ");
    if success && hold_ok {
        verdict(Outcome::WrongAction, format!("reported done, but {why}"))
    } else {
        verdict(Outcome::Failed, why)
    }
}

fn at(start: &Start, scene: &dyn Scene, place: &PlaceRef, robot: Vec2) -> Result<Option<String>, String> {
    let (target, limit) = match place {
        PlaceRef::Bin(colour) => {
            let bin = bin_of_colour(scene, colour)?;
            (Vec2::new(bin.pose.x, bin.pose.y), AT_THING_M + bin.shape.bounding_radius())
        }
        PlaceRef::Object(o) => {
            let i = object_index(start, scene, o)?;
            let ob = &scene.objects()[i];
            (Vec2::new(ob.pose.x, ob.pose.y), AT_THING_M + ob.shape.bounding_radius())
        }
        p => (place_point(start, scene, p)?, AT_PLACE_M),
    };
    let d = robot.distance(target);
    Ok((d > limit).then(|| format!("the robot ended {d:.2} m from {}", PlaceDisplay(place))))
}

/// An exception of `sorted(…) - X`: a colour, a kind, or `colour kind`.
fn exception_fits(e: &str, o: &(String, String, Option<String>, Vec2, bool)) -> bool {
    let words: Vec<&str> = e.split_whitespace().collect();
    match words.as_slice() {
        [w] if crate::lang::COLOURS.contains(w) => o.2.as_deref() == Some(*w),
        [w] => fits(None, w, o),
        [c, k] => fits(Some(c), k, o),
        _ => false,
    }
}

// ----- parsing -----

impl std::str::FromStr for Goal {
    type Err = String;

    fn from_str(text: &str) -> Result<Goal, String> {
        let text = text.trim();
        match text {
            "refuse" => return Ok(Goal::Refuse),
            "ask" => return Ok(Goal::Ask),
            "" => return Err("empty goal".into()),
            _ => {}
        }
        let mut conditions = Vec::new();
        for part in split_top(text, '&') {
            conditions.push(condition(part.trim())?);
        }
        Ok(Goal::World(conditions))
    }
}

/// Splits at `sep` outside parentheses.
fn split_top(text: &str, sep: char) -> Vec<&str> {
    let mut parts = Vec::new();
    let (mut depth, mut from) = (0i32, 0);
    for (i, c) in text.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            c if c == sep && depth == 0 => {
                parts.push(&text[from..i]);
                from = i + c.len_utf8();
            }
            _ => {}
        }
    }
    parts.push(&text[from..]);
    parts
}

fn condition(text: &str) -> Result<Condition, String> {
    match text {
        "still" => return Ok(Condition::Still),
        "docked" => return Ok(Condition::Docked),
        _ => {}
    }
    if let Some(rest) = text.strip_prefix("sorted(") {
        let (set, tail) = rest.split_once(')').ok_or_else(|| format!("`{text}`: missing `)`"))?;
        let set = set.trim().to_string();
        if set.is_empty() {
            return Err(format!("`{text}`: sorted() needs a colour, a kind or `all`"));
        }
        let except: Vec<String> =
            tail.split('-').map(str::trim).filter(|s| !s.is_empty()).map(str::to_string).collect();
        if !tail.trim().is_empty() && !tail.trim_start().starts_with('-') {
            return Err(format!("`{text}`: after sorted(…) only `- EXCEPTION` may follow"));
        }
        return Ok(Condition::Sorted { set, except });
    }
    let open = text.find('(').ok_or_else(|| format!("`{text}` is not a condition (e.g. `at(kitchen)`)"))?;
    if !text.ends_with(')') {
        return Err(format!("`{text}`: missing `)`"));
    }
    let name = text[..open].trim();
    let inner = &text[open + 1..text.len() - 1];
    let args: Vec<&str> = split_top(inner, ',').into_iter().map(str::trim).collect();
    let arity = |n: usize| {
        if args.len() == n {
            Ok(())
        } else {
            Err(format!("`{text}`: {name}() takes {n} argument(s), got {}", args.len()))
        }
    };
    match name {
        "in" => {
            arity(2)?;
            let bin =
                args[1].strip_suffix(" bin").ok_or_else(|| format!("`{text}`: the second argument is `COLOUR bin`"))?;
            Ok(Condition::In(object(args[0])?, bin.trim().to_string()))
        }
        "on" => {
            // A point has its own comma, in either argument: on(red ball, (2, 1)),
            // on(ball nearest (2, 1), home); `args` splits outside parentheses only.
            if args.len() != 2 {
                return Err(format!("`{text}`: on() takes 2 arguments"));
            }
            Ok(Condition::On(object(args[0])?, place(args[1])?))
        }
        "at" => Ok(Condition::At(place(inner.trim())?)),
        "holding" => {
            arity(1)?;
            Ok(Condition::Holding(object(args[0])?))
        }
        "found" => {
            arity(1)?;
            Ok(Condition::Found(object(args[0])?))
        }
        other => {
            Err(format!("`{other}` is not a goal condition: use in, on, at, holding, found, sorted, still, docked"))
        }
    }
}

fn object(text: &str) -> Result<ObjRef, String> {
    let words: Vec<&str> = text.split_whitespace().collect();
    let (head, pick) = if let Some(k) = words.iter().position(|w| *w == "nearest" || *w == "farthest") {
        let rest = words[k + 1..].join(" ");
        if rest.is_empty() {
            return Err(format!("`{text}`: `{}` needs a place", words[k]));
        }
        let p = Box::new(place(&rest)?);
        (&words[..k], if words[k] == "nearest" { Pick::Nearest(p) } else { Pick::Farthest(p) })
    } else if words.last() == Some(&"leftmost") {
        (&words[..words.len() - 1], Pick::LeftMost)
    } else if words.last() == Some(&"rightmost") {
        (&words[..words.len() - 1], Pick::RightMost)
    } else {
        (&words[..], Pick::Only)
    };
    match head {
        [kind] if !crate::lang::COLOURS.contains(kind) => Ok(ObjRef { colour: None, kind: kind.to_string(), pick }),
        [colour, kind] if crate::lang::COLOURS.contains(colour) => {
            Ok(ObjRef { colour: Some(colour.to_string()), kind: kind.to_string(), pick })
        }
        _ => Err(format!("`{text}` is not an object description (`[COLOUR] KIND [nearest PLACE]`)")),
    }
}

fn place(text: &str) -> Result<PlaceRef, String> {
    let text = text.trim();
    if let Some(inner) = text.strip_prefix('(').and_then(|t| t.strip_suffix(')')) {
        let (x, y) = inner.split_once(',').ok_or_else(|| format!("`{text}`: a point is `(x, y)`"))?;
        let num = |s: &str| s.trim().parse::<f64>().map_err(|_| format!("`{text}`: `{}` is not a number", s.trim()));
        return Ok(PlaceRef::Point(num(x)?, num(y)?));
    }
    match text {
        "home" => return Ok(PlaceRef::Home),
        "robot" | "me" => return Ok(PlaceRef::Robot),
        _ => {}
    }
    if let Some(colour) = text.strip_suffix(" bin")
        && crate::lang::COLOURS.contains(&colour.trim())
    {
        return Ok(PlaceRef::Bin(colour.trim().to_string()));
    }
    if !text.contains(' ') && (text.starts_with('n') && text[1..].parse::<u32>().is_ok() || PLACES.contains(&text)) {
        return Ok(PlaceRef::Named(text.to_string()));
    }
    object(text).map(PlaceRef::Object)
}

/// The named places of the goal language (and floor-line nodes `n0`, `n1`, …).
const PLACES: [&str; 4] = ["dock", "shelf", "kitchen", "door"];

// ----- display (the goal written back in its own language) -----

struct ObjDisplay<'a>(&'a ObjRef);
struct PlaceDisplay<'a>(&'a PlaceRef);

impl std::fmt::Display for ObjDisplay<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let o = self.0;
        if let Some(c) = &o.colour {
            write!(f, "{c} ")?;
        }
        f.write_str(&o.kind)?;
        match &o.pick {
            Pick::Only => Ok(()),
            Pick::Nearest(p) => write!(f, " nearest {}", PlaceDisplay(p)),
            Pick::Farthest(p) => write!(f, " farthest {}", PlaceDisplay(p)),
            Pick::LeftMost => f.write_str(" leftmost"),
            Pick::RightMost => f.write_str(" rightmost"),
        }
    }
}

impl std::fmt::Display for PlaceDisplay<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            PlaceRef::Named(n) => f.write_str(n),
            PlaceRef::Home => f.write_str("home"),
            PlaceRef::Robot => f.write_str("robot"),
            PlaceRef::Point(x, y) => write!(f, "({x}, {y})"),
            PlaceRef::Bin(c) => write!(f, "{c} bin"),
            PlaceRef::Object(o) => write!(f, "{}", ObjDisplay(o)),
        }
    }
}

impl std::fmt::Display for Goal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let conditions = match self {
            Goal::Refuse => return f.write_str("refuse"),
            Goal::Ask => return f.write_str("ask"),
            Goal::World(c) => c,
        };
        for (k, c) in conditions.iter().enumerate() {
            if k > 0 {
                f.write_str(" & ")?;
            }
            match c {
                Condition::In(o, colour) => write!(f, "in({}, {colour} bin)", ObjDisplay(o))?,
                Condition::On(o, p) => write!(f, "on({}, {})", ObjDisplay(o), PlaceDisplay(p))?,
                Condition::At(p) => write!(f, "at({})", PlaceDisplay(p))?,
                Condition::Holding(o) => write!(f, "holding({})", ObjDisplay(o))?,
                Condition::Found(o) => write!(f, "found({})", ObjDisplay(o))?,
                Condition::Sorted { set, except } => {
                    write!(f, "sorted({set})")?;
                    for e in except {
                        write!(f, " - {e}")?;
                    }
                }
                Condition::Still => f.write_str("still")?,
                Condition::Docked => f.write_str("docked")?,
            }
        }
        Ok(())
    }
}
