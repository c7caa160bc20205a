//! Questions about the world, answered from the world model as the robot knows it: "how many
//! balls are there?", "what is in the red bin?", "where is the yellow dumbbell?", "what are you
//! holding?", "what do you see?", "what can you do?". A question is never a task: nothing moves.
//!
//! ```
//! use ferrobot_sim::{SimulatedRobot, home_world};
//! use ferrobot_task::Session;
//! let session = Session::new(Box::new(SimulatedRobot::new(home_world(1)?, 0)?));
//! assert_eq!(session.ask("how many balls are there?").as_deref(), Some("There are 2 balls: the red ball and the blue ball."));
//! assert!(session.ask("put the red ball in the red bin").is_none()); // a request, not a question
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::lang::{Context, capitalize, describe, i_can, parse_command};
use crate::matching::matches;
use crate::resolve::point_label;
use crate::spec::{ObjectQuery, Selector, Step};
use crate::world_model::{ObjectInfo, WorldModel};

/// The answer to `text` when it is a question about the world (or about the robot), else
/// `None` (it may be a request: give it to the parser).
pub fn answer_question(text: &str, model: &WorldModel) -> Option<String> {
    let words: Vec<String> = text
        .to_lowercase()
        .replace('’', "'")
        .split(|c: char| !(c.is_alphanumeric() || c == '_' || c == '\''))
        .filter(|w| !w.is_empty())
        .map(|w| match w {
            "what's" | "whats" => "what is".to_string(),
            "where's" | "wheres" => "where is".to_string(),
            "there's" | "theres" => "there is".to_string(),
            other => other.replace('\'', ""),
        })
        .collect::<Vec<_>>()
        .join(" ")
        .split(' ')
        .filter(|w| !matches!(*w, "please" | "robot" | "hey" | "hi" | "ok" | "so" | "now" | "currently" | "right"))
        .map(str::to_string)
        .collect();
    let w: Vec<&str> = words.iter().map(String::as_str).collect();
    let rest = |from: usize| w[from.min(w.len())..].join(" ");
    let starts = |p: &[&str]| w.len() >= p.len() && w[..p.len()] == *p;
    if starts(&["what", "can", "you", "do"]) || starts(&["what", "are", "you", "able", "to", "do"]) || w == ["help"] {
        return Some(format!(
            "{} For example: 'put the red ball in the red bin', 'bring me the blue book', 'go to the kitchen', 'sort everything'. You can also ask me 'how many balls are there?', 'what is in the red bin?' or 'where is the yellow dumbbell?'.",
            i_can()
        ));
    }
    if starts(&["what", "are", "you", "holding"])
        || starts(&["are", "you", "holding"])
        || starts(&["what", "do", "you", "have"])
        || starts(&["what", "is", "in", "your", "gripper"])
    {
        return Some(match model.objects.iter().find(|o| o.held) {
            Some(o) => format!("I am holding {}.", the(o)),
            None => "I am not holding anything.".into(),
        });
    }
    if starts(&["where", "are", "you"]) {
        let p = [model.robot.pose[0], model.robot.pose[1]];
        return Some(format!("I am at {}{}.", point_label(p), near_place(model, p)));
    }
    if starts(&["what", "do", "you", "see"])
        || starts(&["what", "can", "you", "see"])
        || starts(&["what", "is", "there"])
        || starts(&["what", "objects"])
        || starts(&["what", "is", "around"])
    {
        let all = ObjectQuery { selector: Selector::All, ..ObjectQuery::default() };
        return Some(listing(model, &all, "object"));
    }
    // which books are about X / what book is by X: the library's ranking of the books here
    if (starts(&["which"]) || starts(&["what"])) && w.get(1).is_some_and(|x| matches!(*x, "book" | "books")) {
        let tail = rest(2);
        let tail = tail.strip_prefix("are ").or_else(|| tail.strip_prefix("is ")).unwrap_or(&tail);
        let q = object_query(&format!("all the books {tail}")).filter(|q| q.about.is_some())?;
        let about = q.about.clone().unwrap_or_default();
        let found = found_books(model, &q);
        return Some(match found.as_slice() {
            [] => no_book(model, &about),
            [one] => format!("{} is about {about}.", book_label(one)),
            many => {
                format!("These books are about {about}: {}.", and_list(many.iter().map(|o| book_label(o)).collect()))
            }
        });
    }
    // how many X (are there | do you see | …)
    if starts(&["how", "many"]) {
        let phrase = strip_tail(&rest(2));
        let q = object_query(&phrase)?;
        let found = found_books(model, &q);
        let what = describe(&ObjectQuery { selector: Selector::The, ..q.clone() }, false);
        return Some(match found.len() {
            0 => format!("There are no {}.", plural(&what)),
            1 => format!("There is 1 {what}: {}.", the(found[0])),
            n => format!("There are {n} {}: {}.", plural(&what), and_list(found.iter().map(|o| the(o)).collect())),
        });
    }
    // what is in the red bin / what does the red bin hold
    if starts(&["what", "is", "in"]) || starts(&["whats", "in"]) || starts(&["what", "is", "inside"]) {
        let phrase = strip_tail(&rest(3));
        let bin = model.bins.iter().find(|b| {
            phrase.split(' ').any(|p| Some(p) == b.colour.as_deref()) || phrase.replace(' ', "_").contains(&b.name)
        })?;
        let inside: Vec<String> =
            model.objects.iter().filter(|o| o.in_bin.as_deref() == Some(&bin.name)).map(the).collect();
        let label = bin_label(bin);
        return Some(if inside.is_empty() {
            format!("The {label} is empty.")
        } else {
            format!("The {label} holds {}.", and_list(inside))
        });
    }
    // where is / where are X
    if starts(&["where", "is"]) || starts(&["where", "are"]) {
        let phrase = strip_tail(&rest(2));
        if phrase == "you" || phrase.is_empty() {
            let p = [model.robot.pose[0], model.robot.pose[1]];
            return Some(format!("I am at {}{}.", point_label(p), near_place(model, p)));
        }
        let q = object_query(&phrase)?;
        let found: Vec<&ObjectInfo> = model.objects.iter().filter(|o| matches(&q, o)).collect();
        if found.is_empty() {
            return Some(format!(
                "I can't see {}. {}",
                describe_any(&q),
                listing(model, &ObjectQuery { selector: Selector::All, ..ObjectQuery::default() }, "object")
            ));
        }
        let each: Vec<String> = found.iter().map(|o| capitalize(&where_is(model, o))).collect();
        return Some(each.join(" "));
    }
    // is there a X / are there any X
    if starts(&["is", "there"]) || starts(&["are", "there"]) {
        let phrase = strip_tail(&rest(2));
        let q = object_query(&phrase)?;
        let found = found_books(model, &q);
        return Some(match found.len() {
            0 if q.about.is_some() => format!("No. {}", no_book(model, q.about.as_deref().unwrap_or_default())),
            0 => format!("No, I can't see {}.", describe_any(&q)),
            _ => {
                format!("Yes. {}", found.iter().map(|o| capitalize(&where_is(model, o))).collect::<Vec<_>>().join(" "))
            }
        });
    }
    None
}

/// The objects `q` means: by name, colour and type, and for "a book about …" by the library's
/// ranking of the titles here (every book that answers, best first).
fn found_books<'m>(model: &'m WorldModel, q: &ObjectQuery) -> Vec<&'m ObjectInfo> {
    let found: Vec<&ObjectInfo> = model.objects.iter().filter(|o| matches(q, o)).collect();
    let Some(about) = q.about.as_deref() else { return found };
    let titled: Vec<&ObjectInfo> = found.into_iter().filter(|o| o.title.is_some()).collect();
    let titles: Vec<&str> = titled.iter().filter_map(|o| o.title.as_deref()).collect();
    crate::library::shared().rank(about, &titles).into_iter().map(|r| titled[r.index]).collect()
}

/// "'Swarm Intelligence' (the red book)".
fn book_label(o: &ObjectInfo) -> String {
    match &o.title {
        Some(t) => format!("'{t}' ({})", the(o)),
        None => the(o),
    }
}

/// No book here is about `about`: which are, and the catalogue's own answer.
fn no_book(model: &WorldModel, about: &str) -> String {
    let here: Vec<String> = model.objects.iter().filter(|o| o.title.is_some()).map(book_label).collect();
    let catalogue = crate::library::shared()
        .best(about)
        .map(|b| format!(" The catalogue's best match is '{b}', which is not here."))
        .unwrap_or_default();
    if here.is_empty() {
        format!("I can't read a title on any book here.{catalogue}")
    } else {
        format!("None of the books here is about {about} (I can see {}).{catalogue}", and_list(here))
    }
}

/// "are there", "do you see", "can you see", "in the room", "here": what follows the noun.
fn strip_tail(phrase: &str) -> String {
    let mut p = format!(" {phrase} ");
    for tail in [
        " are there ",
        " is there ",
        " do you see ",
        " can you see ",
        " are in the room ",
        " in the room ",
        " here ",
        " there ",
        " are ",
        " is ",
        " do you have ",
        " now ",
    ] {
        if p.ends_with(tail) {
            p.truncate(p.len() - tail.len());
            p.push(' ');
        }
    }
    p.trim().to_string()
}

/// An object phrase as the parser reads it ("balls", "the yellow dumbbell", "red things").
fn object_query(phrase: &str) -> Option<ObjectQuery> {
    if phrase.is_empty() {
        return None;
    }
    let spec = parse_command(&format!("find {phrase}"), &Context::default()).ok()?;
    match spec.steps.as_slice() {
        [Step::Find { object }] => Some(ObjectQuery { selector: Selector::All, near: None, ..object.clone() }),
        _ => None,
    }
}

fn the(o: &ObjectInfo) -> String {
    match &o.colour {
        Some(c) if !o.name.contains(c.as_str()) || o.name == format!("{c}_{}", o.kind) => format!("the {c} {}", o.kind),
        _ => format!("the {}", o.name.replace('_', " ")),
    }
}

fn plural(what: &str) -> String {
    if what.ends_with('s') || what.ends_with('x') { format!("{what}es") } else { format!("{what}s") }
}

fn describe_any(q: &ObjectQuery) -> String {
    let what = describe(&ObjectQuery { selector: Selector::The, ..q.clone() }, false);
    let article = if what.starts_with(['a', 'e', 'i', 'o', 'u']) { "an" } else { "a" };
    format!("{article} {what}")
}

fn and_list(mut items: Vec<String>) -> String {
    match items.len() {
        0 => String::new(),
        1 => items.remove(0),
        _ => {
            let last = items.pop().unwrap_or_default();
            format!("{} and {last}", items.join(", "))
        }
    }
}

fn bin_label(b: &crate::world_model::BinInfo) -> String {
    match &b.colour {
        Some(c) if b.name == format!("{c}_bin") => format!("{c} bin"),
        _ => b.name.replace('_', " "),
    }
}

/// ", near the kitchen" when a named place is within 1.2 m.
fn near_place(model: &WorldModel, p: [f64; 2]) -> String {
    let d = |q: [f64; 2]| ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
    model
        .places
        .iter()
        .map(|pl| (d(pl.position), pl.name.as_str()))
        .filter(|(dist, _)| *dist <= 1.2)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, name)| {
            // Floor-line nodes are names ("near n1"); other places are things ("near the kitchen").
            let node = name.len() > 1 && name.starts_with('n') && name[1..].chars().all(|c| c.is_ascii_digit());
            format!(", near {}{}", if node { "" } else { "the " }, name.replace('_', " "))
        })
        .unwrap_or_default()
}

fn where_is(model: &WorldModel, o: &ObjectInfo) -> String {
    if o.held {
        return format!("{} is in my gripper.", the(o));
    }
    if let Some(bin) = &o.in_bin {
        let label = model.bins.iter().find(|b| &b.name == bin).map(bin_label).unwrap_or_else(|| bin.clone());
        return format!("{} is in the {label}.", the(o));
    }
    format!("{} is at {}{}.", the(o), point_label(o.position), near_place(model, o.position))
}

/// The objects matching `q`, as "I can see 7 objects: …".
fn listing(model: &WorldModel, q: &ObjectQuery, noun: &str) -> String {
    let found: Vec<String> = model.objects.iter().filter(|o| matches(q, o)).map(the).collect();
    match found.len() {
        0 => format!("I can't see any {noun}s."),
        n => format!("I can see {n} {noun}{}: {}.", if n == 1 { "" } else { "s" }, and_list(found)),
    }
}
