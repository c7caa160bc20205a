//! A hand-written recursive-descent grammar over the tokens: clauses (one verb phrase each)
//! separated by commas, sentence ends, "then", "and", "after that"; each verb phrase is a verb
//! with its object phrase(s) and location. Backtracking is by saved positions, so every
//! alternative is tried in the order written here and the first that fits wins.

use super::context::Context;
use super::lexicon::{self, VOCABULARY};
use super::tokenizer::{Tok, tokenize};
use crate::spec::{Clarification, ClarificationKind, Location, ObjectQuery, Selector, Size, Step, TaskSpec};

/// How long "wait" waits when no duration is said (s).
pub(crate) const DEFAULT_WAIT_S: f64 = 1.0;

/// Nesting limit for phrases inside phrases ("the ball near the box near the ball …"), so
/// adversarial input cannot exhaust the stack.
const MAX_DEPTH: usize = 8;

/// Why a parse attempt failed.
enum Fail {
    /// A finished answer (unknown noun, impossible object, missing context).
    Clar(Clarification),
    /// The words do not fit; turned into UnknownWord when an unknown word is present, else
    /// Unparsed with this message.
    Syntax(String),
}

type PResult<T> = Result<T, Fail>;

/// Which verb an object phrase belongs to, for "I can't lift the wall".
#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    Pick,
    Move,
    Bring,
    Find,
    Sort,
    /// A landmark inside a location ("next to the table"): fixtures are fine there.
    Landmark,
}

impl Role {
    fn verb(self) -> &'static str {
        match self {
            Role::Pick => "lift",
            Role::Move => "move",
            Role::Bring => "bring",
            Role::Find => "look for",
            Role::Sort => "sort",
            Role::Landmark => "use",
        }
    }
}

/// An object phrase: its queries (more than one for "them" or "the red ball and the blue ball")
/// and whether it was plural ("balls"), which makes "the" mean "all" for sorting.
struct Phrase {
    queries: Vec<ObjectQuery>,
    plural: bool,
    /// Adjectives without a noun ("the red" in "the red and blue balls"): the noun of a later
    /// phrase in the same list applies.
    bare: bool,
}

struct Parser {
    toks: Vec<Tok>,
    pos: usize,
    /// The context as it stands at this point of the command: objects and places mentioned by
    /// earlier clauses replace those of earlier commands.
    ctx: Context,
    /// Indices of unknown words accepted as place or object names.
    names: Vec<usize>,
    depth: usize,
}

type Mark = (usize, usize);

/// Parses one command. See [`crate::parse_command`].
pub(crate) fn parse(text: &str, context: &Context) -> Result<TaskSpec, Clarification> {
    let toks = tokenize(text);
    let mut parser = Parser { toks, pos: 0, ctx: context.clone(), names: Vec::new(), depth: 0 };
    if let Some((spec, query)) = &context.pending
        && let Some(answer) = parser.answer()
    {
        let chosen = merge_answer(query, answer);
        let mut spec = spec.clone();
        for step in &mut spec.steps {
            replace_query(step, query, &chosen);
        }
        return Ok(spec);
    }
    parser.reset((0, 0));
    match parser.command() {
        Ok(steps) if steps.is_empty() => Err(empty()),
        Ok(steps) => Ok(TaskSpec { steps }),
        Err(Fail::Clar(c)) => Err(c),
        Err(Fail::Syntax(message)) => Err(parser.unknown_word().unwrap_or_else(|| Clarification {
            error: message,
            kind: ClarificationKind::Unparsed,
            suggestions: examples(),
        })),
    }
}

/// What the answer to "which one?" says, combined with the question's query.
fn merge_answer(question: &ObjectQuery, answer: ObjectQuery) -> ObjectQuery {
    if answer.name.is_some() {
        return ObjectQuery { name: answer.name, ..ObjectQuery::default() };
    }
    let mut q = question.clone();
    if answer.colour.is_some() {
        q.colour = answer.colour;
    }
    if answer.kind.is_some() {
        q.kind = answer.kind;
    }
    if answer.size.is_some() {
        q.size = answer.size;
    }
    if answer.near.is_some() {
        q.near = answer.near;
    }
    if answer.selector != Selector::The {
        q.selector = answer.selector;
    }
    q
}

/// Replaces `from` by `to` wherever a step refers to it (also inside "near"/"next to").
fn replace_query(step: &mut Step, from: &ObjectQuery, to: &ObjectQuery) {
    fn in_query(q: &mut ObjectQuery, from: &ObjectQuery, to: &ObjectQuery) {
        if q == from {
            *q = to.clone();
        } else if let Some(near) = q.near.as_deref_mut() {
            in_location(near, from, to);
        }
    }
    fn in_location(l: &mut Location, from: &ObjectQuery, to: &ObjectQuery) {
        if let Location::NextTo { object } = l {
            in_query(object, from, to);
        }
    }
    match step {
        Step::Pick { object } | Step::Find { object } | Step::Sort { objects: object } => in_query(object, from, to),
        Step::Place { object, target } => {
            if let Some(o) = object {
                in_query(o, from, to);
            }
            in_location(target, from, to);
        }
        Step::Bring { object, target } => {
            in_query(object, from, to);
            in_location(target, from, to);
        }
        Step::Navigate { target } | Step::FollowLine { target } => in_location(target, from, to),
        Step::Stop | Step::Wait { .. } | Step::Return | Step::Charge => {}
    }
}

/// "I can: pick up, put, …."
pub(crate) fn i_can() -> String {
    format!("I can: {}.", VOCABULARY.join(", "))
}

fn examples() -> Vec<String> {
    ["pick up the red ball", "put it in the red bin", "bring me the blue ball", "go to n4", "sort everything"]
        .into_iter()
        .map(String::from)
        .collect()
}

fn empty() -> Clarification {
    Clarification {
        error: format!("Tell me what to do. {}", i_can()),
        kind: ClarificationKind::Empty,
        suggestions: examples(),
    }
}

fn syntax<T>(message: impl Into<String>) -> PResult<T> {
    Err(Fail::Syntax(message.into()))
}

fn no_context(word: &str) -> Fail {
    let (error, suggestions) = if word == "there" {
        (
            "I don't know where 'there' is yet: name a place first, e.g. 'go to n4'.".to_string(),
            vec!["go to n4".to_string(), "put it in the red bin".to_string()],
        )
    } else {
        (
            format!("I don't know what '{word}' means yet: say which object, e.g. 'pick up the red ball'."),
            vec!["pick up the red ball".to_string(), "find the blue ball".to_string()],
        )
    };
    Fail::Clar(Clarification { error, kind: ClarificationKind::NoContext, suggestions })
}

/// "red ball", "small objects", "red_ball".
pub(crate) fn describe(q: &ObjectQuery, plural: bool) -> String {
    if let Some(name) = &q.name {
        return name.clone();
    }
    let mut parts: Vec<&str> = Vec::new();
    match q.size {
        Some(Size::Small) => parts.push("small"),
        Some(Size::Large) => parts.push("big"),
        None => {}
    }
    if let Some(c) = &q.colour {
        parts.push(c);
    }
    let noun = match &q.kind {
        Some(k) if plural => {
            lexicon::KINDS.iter().find(|(s, _)| s == k).map_or_else(|| format!("{k}s"), |(_, p)| p.to_string())
        }
        Some(k) => k.clone(),
        None if plural => "objects".to_string(),
        None => "object".to_string(),
    };
    let mut out = parts.join(" ");
    if !out.is_empty() {
        out.push(' ');
    }
    out.push_str(&noun);
    out
}

fn is_identifier(w: &str) -> bool {
    w.contains('_') || (w.chars().any(|c| c.is_ascii_digit()) && w.chars().any(char::is_alphabetic))
}

fn is_line_node(w: &str) -> bool {
    w.len() > 1 && w.starts_with('n') && w[1..].chars().all(|c| c.is_ascii_digit())
}

fn is_determiner(w: &str) -> bool {
    matches!(w, "the" | "a" | "an" | "any" | "some" | "all" | "every" | "each" | "both" | "my" | "your")
}

fn is_superlative(w: &str) -> bool {
    matches!(w, "nearest" | "closest" | "farthest" | "furthest" | "leftmost" | "rightmost")
}

fn superlative(w: &str) -> Option<Selector> {
    match w {
        "nearest" | "closest" => Some(Selector::Nearest),
        "farthest" | "furthest" => Some(Selector::Farthest),
        "leftmost" => Some(Selector::LeftMost),
        "rightmost" => Some(Selector::RightMost),
        _ => None,
    }
}

/// Words that introduce a target location.
const TARGET_PREPS: &[&str] = &["into", "inside", "in", "onto", "on", "to", "at", "toward", "towards"];

impl Parser {
    // ----- token access -----

    fn word_at(&self, offset: usize) -> Option<&str> {
        match self.toks.get(self.pos + offset) {
            Some(Tok::Word(w)) => Some(w.as_str()),
            _ => None,
        }
    }

    fn word(&self) -> Option<&str> {
        self.word_at(0)
    }

    fn is(&self, w: &str) -> bool {
        self.word() == Some(w)
    }

    fn is_any(&self, ws: &[&str]) -> bool {
        self.word().is_some_and(|w| ws.contains(&w))
    }

    fn eat(&mut self, w: &str) -> bool {
        if self.is(w) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn eat_any(&mut self, ws: &[&str]) -> bool {
        if self.is_any(ws) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn eat_seq(&mut self, ws: &[&str]) -> bool {
        if ws.iter().enumerate().all(|(i, w)| self.word_at(i) == Some(*w)) {
            self.pos += ws.len();
            true
        } else {
            false
        }
    }

    fn at_end(&self) -> bool {
        self.pos >= self.toks.len()
    }

    fn mark(&self) -> Mark {
        (self.pos, self.names.len())
    }

    fn reset(&mut self, mark: Mark) {
        self.pos = mark.0;
        self.names.truncate(mark.1);
    }

    fn num(&self) -> Option<f64> {
        match self.toks.get(self.pos) {
            Some(Tok::Num(v)) => Some(*v),
            _ => None,
        }
    }

    fn eat_tok(&mut self, tok: &Tok) -> bool {
        if self.toks.get(self.pos) == Some(tok) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    /// The rest of the command from `pos`, for error messages.
    fn rest(&self) -> String {
        let mut out = String::new();
        for t in &self.toks[self.pos.min(self.toks.len())..] {
            let s = match t {
                Tok::Word(w) => w.clone(),
                Tok::Num(v) => format!("{v}"),
                Tok::Comma => ",".into(),
                Tok::Stop => ".".into(),
                Tok::Open => "(".into(),
                Tok::Close => ")".into(),
                Tok::Equals => "=".into(),
            };
            if !out.is_empty() && !matches!(t, Tok::Comma | Tok::Stop | Tok::Close) {
                out.push(' ');
            }
            out.push_str(&s);
        }
        out
    }

    /// The first word that is neither in the lexicon nor accepted as a name.
    fn unknown_word(&self) -> Option<Clarification> {
        self.toks.iter().enumerate().find_map(|(i, t)| match t {
            Tok::Word(w) if !lexicon::is_known(w) && !self.names.contains(&i) && !is_identifier(w) => {
                Some(self.unknown_clarification(i, w))
            }
            _ => None,
        })
    }

    fn unknown_clarification(&self, index: usize, word: &str) -> Clarification {
        match lexicon::nearest_known(word) {
            Some(near) => {
                let corrected: Vec<String> = self
                    .toks
                    .iter()
                    .enumerate()
                    .filter_map(|(i, t)| match t {
                        Tok::Word(_) if i == index => Some(near.to_string()),
                        Tok::Word(w) => Some(w.clone()),
                        Tok::Num(v) => Some(format!("{v}")),
                        _ => None,
                    })
                    .collect();
                Clarification {
                    error: format!("I don't know the word '{word}' — did you mean '{near}'? {}", i_can()),
                    kind: ClarificationKind::UnknownWord,
                    suggestions: vec![corrected.join(" ")],
                }
            }
            None => Clarification {
                error: format!("I don't know the word '{word}'; {}", i_can()),
                kind: ClarificationKind::UnknownWord,
                suggestions: examples(),
            },
        }
    }

    fn unknown_here(&self) -> Fail {
        let word = self.word().unwrap_or_default().to_string();
        Fail::Clar(self.unknown_clarification(self.pos, &word))
    }

    /// The whole text as a reply to "which one?": an object phrase ("the one near n2",
    /// "the red ball near red_bin", "red_ball_2") or just a relation ("near n2").
    fn answer(&mut self) -> Option<ObjectQuery> {
        while self.eat_tok(&Tok::Comma) || self.eat_tok(&Tok::Stop) {}
        self.eat_seq(&["i", "mean"]);
        self.eat_any(&["no", "yes"]);
        while self.eat_tok(&Tok::Comma) {}
        let mut q = if self.is_any(&["near", "next", "beside", "by", "at", "close", "from"]) {
            let mut q = ObjectQuery::default();
            self.post_modifiers(&mut q).ok()?;
            q.near.as_ref()?;
            q
        } else {
            let phrase = self.object_phrase(Role::Find).ok()??;
            if phrase.queries.len() != 1 {
                return None;
            }
            phrase.queries.into_iter().next()?
        };
        while self.eat_tok(&Tok::Comma) || self.eat_tok(&Tok::Stop) {}
        self.eat("please");
        if !self.at_end() {
            return None;
        }
        if q.selector == Selector::All {
            q.selector = Selector::The;
        }
        Some(q)
    }

    // ----- sentence level -----

    fn command(&mut self) -> PResult<Vec<Step>> {
        let mut steps = Vec::new();
        loop {
            self.skip_separators();
            if self.at_end() {
                break;
            }
            self.skip_openers();
            if self.at_end() {
                break;
            }
            let clause = self.clause()?;
            steps.extend(clause);
            if !self.at_end() && !self.at_boundary() {
                if let Some(w) = self.word()
                    && !lexicon::is_known(w)
                    && !is_identifier(w)
                {
                    return Err(self.unknown_here());
                }
                return syntax(format!("I understood the start but not '{}'. {}", self.rest(), i_can()));
            }
        }
        Ok(steps)
    }

    fn skip_separators(&mut self) {
        loop {
            if self.eat_tok(&Tok::Comma) || self.eat_tok(&Tok::Stop) {
                continue;
            }
            if self.eat_seq(&["after", "that"]) || self.eat_seq(&["after", "this"]) || self.eat_seq(&["once", "done"]) {
                continue;
            }
            if self.is("next") && self.word_at(1) != Some("to") {
                self.pos += 1;
                continue;
            }
            if self.eat_any(&["then", "and", "afterwards", "afterward", "finally", "first", "lastly"]) {
                continue;
            }
            break;
        }
    }

    fn at_boundary(&self) -> bool {
        matches!(self.toks.get(self.pos), Some(Tok::Comma | Tok::Stop))
            || self.is_any(&["then", "and", "after", "afterwards", "afterward", "finally", "next", "lastly"])
            || self.starts_verb()
    }

    fn starts_verb(&self) -> bool {
        self.word().is_some_and(|w| lexicon::VERB_WORDS.contains(&w))
            && !(self.is("line") && self.word_at(1) != Some("follow"))
            && (!self.is("hold") || matches!(self.word_at(1), Some("on" | "still")))
    }

    /// Politeness at the start of a clause: "could you", "I want you to", "go ahead and".
    fn skip_openers(&mut self) {
        loop {
            if self.is_any(&["could", "can", "would", "will"]) && self.word_at(1) == Some("you") {
                self.pos += 2;
                continue;
            }
            if self.is_any(&["should", "must", "needs", "need", "will", "shall"]) && self.word_at(1).is_some() {
                self.pos += 1;
                self.eat("to");
                continue;
            }
            if self.eat("you") {
                self.eat_any(&["should", "must", "need", "have", "can", "could", "will"]);
                self.eat("to");
                continue;
            }
            if self.is_any(&["i", "id", "we"]) {
                let m = self.mark();
                self.pos += 1;
                self.eat_any(&["would", "want", "need", "wish"]);
                self.eat("like");
                self.eat_any(&["you", "it"]);
                if self.eat("to") || self.starts_verb() {
                    continue;
                }
                self.reset(m);
            }
            if self.eat_seq(&["go", "ahead", "and"]) || self.eat_seq(&["let", "us"]) || self.eat("lets") {
                continue;
            }
            if self.eat_seq(&["try", "to"]) || self.eat_seq(&["try", "and"]) {
                continue;
            }
            break;
        }
    }

    fn clause(&mut self) -> PResult<Vec<Step>> {
        // "go and get", "go find": a clause may hold one more; "go go go …" must not recurse deeply.
        if self.depth >= MAX_DEPTH {
            return syntax("That is too many verbs in a row for me; say it more simply.");
        }
        self.depth += 1;
        let r = self.clause_inner();
        self.depth -= 1;
        r
    }

    fn clause_inner(&mut self) -> PResult<Vec<Step>> {
        if self.eat_seq(&["what", "can", "you", "do"]) || self.eat_seq(&["what", "do", "you", "do"]) {
            return syntax(format!("{} Try 'pick up the red ball' or 'sort everything'.", i_can()));
        }
        let Some(w) = self.word().map(str::to_string) else {
            return syntax(format!("I need a verb first, not '{}'. {}", self.rest(), i_can()));
        };
        match w.as_str() {
            "pick" | "grab" | "grasp" | "seize" | "collect" | "lift" | "take" => {
                self.pos += 1;
                self.eat("up");
                self.pick_family(&w)
            }
            "get" => {
                self.pos += 1;
                if self.is_any(&["me", "us"]) {
                    return self.bring_family("get");
                }
                if self.eat("back") {
                    return Ok(vec![Step::Return]);
                }
                if self.is_any(&["to", "over", "near", "next"]) {
                    return self.navigate_rest("get");
                }
                self.eat("up");
                self.pick_family("get")
            }
            "put" | "place" | "drop" | "set" | "deposit" | "leave" | "dump" | "toss" | "throw" | "stash" => {
                self.pos += 1;
                self.place_family(&w)
            }
            "move" | "carry" | "transport" | "shift" => {
                self.pos += 1;
                if self.is_any(&[
                    "to", "toward", "towards", "over", "into", "near", "next", "there", "here", "home", "back",
                ]) || self.eat("yourself")
                {
                    return self.navigate_rest(&w);
                }
                if self.is_any(&["forward", "forwards", "backward", "backwards", "left", "right", "around"]) {
                    return syntax(format!(
                        "I can't {w} by direction ('{}'); say where, e.g. 'go to n4' or 'go to (3, 4)'.",
                        self.rest()
                    ));
                }
                self.place_family(&w)
            }
            "bring" | "fetch" | "deliver" | "hand" | "give" | "pass" | "retrieve" => {
                self.pos += 1;
                self.bring_family(&w)
            }
            "go" | "drive" | "navigate" | "head" | "travel" | "proceed" | "walk" | "roll" | "ride" => {
                self.pos += 1;
                self.go_family(&w)
            }
            "visit" | "reach" | "approach" => {
                self.pos += 1;
                self.navigate_rest(&w)
            }
            "come" => {
                self.pos += 1;
                if self.eat("back") || self.eat("home") || self.eat("here") {
                    if self.eat("to") {
                        let loc = self.required_location("come back to")?;
                        return Ok(vec![navigate(loc)]);
                    }
                    self.eat_any(&["home", "here"]);
                    return Ok(vec![Step::Return]);
                }
                if self.at_end() || self.at_boundary() {
                    return Ok(vec![Step::Return]);
                }
                self.navigate_rest("come")
            }
            "return" => {
                self.pos += 1;
                self.return_family()
            }
            "find" | "locate" | "seek" | "spot" | "detect" => {
                self.pos += 1;
                self.eat_any(&["me", "us"]);
                self.find_rest(&w)
            }
            "search" | "look" | "scan" => {
                self.pos += 1;
                // "search the kitchen for the red ball", "look in the kitchen for …": go there first.
                let mut steps = Vec::new();
                let asks_directly = self.is("for") || (self.is("around") && self.word_at(1) == Some("for"));
                if !asks_directly {
                    self.eat_any(&["in", "around", "at", "through"]);
                    let m = self.mark();
                    match self.location()? {
                        Some(loc) if self.is("for") => {
                            self.remember_place(&loc);
                            steps.push(navigate(loc));
                        }
                        _ => self.reset(m),
                    }
                }
                self.eat("around");
                if !self.eat("for") {
                    return syntax(format!("{} for what? Say e.g. 'look for the red ball'.", capitalize(&w)));
                }
                steps.extend(self.find_rest(&format!("{w} for"))?);
                Ok(steps)
            }
            "help" => {
                self.pos = self.toks.len();
                syntax(format!(
                    "{} Try 'pick up the red ball', 'put it in the red bin', 'bring me the blue ball', 'go to n4', 'sort everything', 'follow the line to n2', 'wait 3 seconds' or 'charge'.",
                    i_can()
                ))
            }
            "where" | "wheres" => {
                self.pos += 1;
                self.eat_any(&["is", "are"]);
                self.find_rest("find")
            }
            "sort" | "organize" | "organise" | "tidy" | "arrange" | "clean" | "declutter" => {
                self.pos += 1;
                self.sort_rest()
            }
            "follow" | "line" => {
                self.pos += 1;
                if w == "line" && !self.eat("follow") {
                    return syntax("Say 'follow the line to n4'.");
                }
                self.follow_rest()
            }
            "stop" | "halt" | "freeze" | "abort" | "cancel" => {
                self.pos += 1;
                self.eat_any(&["moving", "everything", "motion", "all", "it", "driving"]);
                Ok(vec![Step::Stop])
            }
            "emergency" => {
                self.pos += 1;
                if self.eat_any(&["stop", "halt"]) {
                    Ok(vec![Step::Stop])
                } else {
                    syntax("Say 'stop' or 'emergency stop'.")
                }
            }
            "wait" | "pause" | "sleep" | "rest" | "hold" | "stay" => {
                self.pos += 1;
                if w == "hold" {
                    self.eat_any(&["on", "still"]);
                }
                if w == "stay" {
                    self.eat_any(&["here", "put", "still", "there"]);
                }
                self.eat_any(&["here", "there"]);
                self.wait_rest()
            }
            "charge" | "recharge" | "dock" => {
                self.pos += 1;
                self.charge_rest()
            }
            other => {
                if !lexicon::is_known(other) && !is_identifier(other) {
                    return Err(self.unknown_here());
                }
                let what = self.rest();
                syntax(format!("What should I do with '{what}'? {}", i_can()))
            }
        }
    }

    // ----- verb phrases -----

    fn pick_family(&mut self, verb: &str) -> PResult<Vec<Step>> {
        // "take it to the red bin" with nothing said before: whatever the robot holds.
        if self.ctx.objects.is_empty() && self.is("it") {
            let m = self.mark();
            self.pos += 1;
            if let Some(target) = self.target()? {
                self.remember_place(&target);
                return Ok(vec![Step::Place { object: None, target }]);
            }
            self.reset(m);
        }
        let Some(phrase) = self.objects(Role::Pick)? else {
            return syntax(format!("{} what? Say e.g. '{verb} the red ball'.", capitalize(verb_with_particle(verb))));
        };
        self.eat("up");
        if let Some(target) = self.target()? {
            self.remember_place(&target);
            return Ok(phrase
                .queries
                .into_iter()
                .map(|o| Step::Place { object: Some(o), target: target.clone() })
                .collect());
        }
        Ok(phrase.queries.into_iter().map(|object| Step::Pick { object }).collect())
    }

    fn place_family(&mut self, verb: &str) -> PResult<Vec<Step>> {
        let mut away = false;
        if self.eat("away") {
            away = true;
        }
        self.eat_any(&["down", "off"]);
        // "put it in the bin" with nothing said before: whatever the robot holds.
        let mut phrase =
            if self.ctx.objects.is_empty() && self.is_any(&["it", "that", "this"]) && !self.next_starts_noun(1) {
                self.pos += 1;
                None
            } else {
                self.objects(Role::Move)?
            };
        if self.eat("away") {
            away = true;
        }
        self.eat_any(&["down", "off", "back"]);
        let mut target = self.target()?;
        if target.is_none() && away {
            target = Some(Location::Bin { name: None, colour: None });
        }
        // "put the ball next to the blue box": the relation was read as part of the object
        // phrase, but a put needs a target, so it is the target.
        if target.is_none()
            && let Some(p) = phrase.as_mut()
            && let Some(last) = p.queries.last_mut()
            && let Some(near) = last.near.take()
        {
            target = Some(beside_bin(*near));
        }
        let Some(target) = target else {
            let what = match &phrase {
                Some(p) if p.queries.len() == 1 => describe(&p.queries[0], p.plural),
                Some(_) => "them".to_string(),
                None => "it".to_string(),
            };
            let article = if phrase.as_ref().is_some_and(|p| p.queries.len() == 1 && p.queries[0].name.is_none()) {
                "the "
            } else {
                ""
            };
            return syntax(format!(
                "Where should I {verb} {article}{what}? Say e.g. '{verb} it in the red bin' or '{verb} it at n4'."
            ));
        };
        self.remember_place(&target);
        Ok(match phrase {
            None => vec![Step::Place { object: None, target }],
            Some(p) => p.queries.into_iter().map(|o| Step::Place { object: Some(o), target: target.clone() }).collect(),
        })
    }

    fn bring_family(&mut self, verb: &str) -> PResult<Vec<Step>> {
        // "bring me X", "bring X back/over/here": the person is where the robot started.
        self.eat_any(&["me", "us"]);
        let Some(phrase) = self.objects(Role::Bring)? else {
            return syntax(format!("{} what? Say e.g. '{verb} me the blue ball'.", capitalize(verb)));
        };
        self.eat_any(&["back", "over", "here"]);
        let target = self.target()?.unwrap_or(Location::Home);
        self.remember_place(&target);
        Ok(phrase.queries.into_iter().map(|object| Step::Bring { object, target: target.clone() }).collect())
    }

    fn go_family(&mut self, verb: &str) -> PResult<Vec<Step>> {
        // "go and get the ball", "go find the ball", "go charge".
        if self.is("and") && self.word_at(1).is_some_and(|w| lexicon::VERB_WORDS.contains(&w)) {
            self.pos += 1;
            return self.clause();
        }
        if self.is("to") && self.word_at(1).is_some_and(|w| matches!(w, "charge" | "recharge")) {
            self.pos += 2;
            return self.charge_rest();
        }
        if self.starts_verb() && !self.is_any(&["dock", "line", "back", "home"]) {
            return self.clause();
        }
        if self.is("dock") && !self.is_any(&["to"]) {
            self.pos += 1;
            return self.charge_rest();
        }
        if self.eat_seq(&["back", "home"]) || self.eat("home") {
            return Ok(vec![Step::Return]);
        }
        if self.is("back") {
            self.pos += 1;
            if self.is("to") {
                return self.navigate_rest(verb);
            }
            return Ok(vec![Step::Return]);
        }
        self.navigate_rest(verb)
    }

    /// After a motion verb: an optional preposition and a required location.
    fn navigate_rest(&mut self, verb: &str) -> PResult<Vec<Step>> {
        self.eat_seq(&["over", "to"]);
        self.eat_seq(&["up", "to"]);
        self.eat_seq(&["back", "to"]);
        self.eat_any(&["to", "toward", "towards", "into", "onto"]);
        if self.is_any(&["near", "beside", "by", "next", "close"])
            && let Some(loc) = self.landmark()?
        {
            self.remember_place(&loc);
            return Ok(vec![navigate(loc)]);
        }
        let loc = self.required_location(verb)?;
        Ok(vec![navigate(loc)])
    }

    fn required_location(&mut self, verb: &str) -> PResult<Location> {
        match self.location()? {
            Some(loc) => {
                self.remember_place(&loc);
                Ok(loc)
            }
            None => {
                if let Some(w) = self.word()
                    && !lexicon::is_known(w)
                    && !is_identifier(w)
                {
                    return Err(self.unknown_here());
                }
                syntax(format!("{} where? Say e.g. '{verb} to n4', '{verb} to (3, 4)' or 'go home'.", capitalize(verb)))
            }
        }
    }

    fn return_family(&mut self) -> PResult<Vec<Step>> {
        if self.at_end() || self.at_boundary() {
            return Ok(vec![Step::Return]);
        }
        if self.eat_any(&["home", "back", "here"]) {
            self.eat("home");
            return Ok(vec![Step::Return]);
        }
        if self.is("to") {
            return self.navigate_rest("return");
        }
        // "return the ball to the red bin"
        self.place_family("return")
    }

    fn find_rest(&mut self, verb: &str) -> PResult<Vec<Step>> {
        let Some(phrase) = self.objects(Role::Find)? else {
            return syntax(format!("{} what? Say e.g. 'find the red ball'.", capitalize(verb)));
        };
        Ok(phrase.queries.into_iter().map(|object| Step::Find { object }).collect())
    }

    fn sort_rest(&mut self) -> PResult<Vec<Step>> {
        self.eat("up");
        let everything = ObjectQuery { selector: Selector::All, ..ObjectQuery::default() };
        let mut phrase = if self.eat_seq(&["the", "room"])
            || self.eat_any(&["room", "everything"])
            || (self.is("all")
                && !self.next_starts_noun(1)
                && !self.word_at(1).is_some_and(|w| matches!(w, "the" | "of" | "my" | "your" | "these" | "those"))
                && {
                    self.pos += 1;
                    true
                })
            || self.eat_seq(&["the", "floor"])
            || self.eat_seq(&["the", "area"])
            || self.eat_seq(&["the", "mess"])
            || self.eat_seq(&["the", "place"])
            || self.eat_seq(&["the", "house"])
            || self.eat_seq(&["up"])
        {
            // "everything red" keeps its colour
            let mut q = everything.clone();
            if let Some(c) = self.word().and_then(lexicon::colour) {
                self.pos += 1;
                q.colour = Some(c.to_string());
            }
            Phrase { queries: vec![q], plural: true, bare: false }
        } else {
            match self.objects(Role::Sort)? {
                Some(p) => p,
                None => Phrase { queries: vec![everything], plural: true, bare: false },
            }
        };
        self.eat("up");
        for q in &mut phrase.queries {
            if q.selector == Selector::The && (phrase.plural || (q.kind.is_none() && q.name.is_none())) {
                q.selector = Selector::All;
            }
        }
        // "into their bins", "by colour": the default meaning of sorting.
        let m = self.mark();
        if self.eat_any(&["into", "in", "to", "by", "according"]) {
            self.eat("to");
            while self.eat_any(&[
                "their",
                "its",
                "the",
                "matching",
                "right",
                "correct",
                "proper",
                "own",
                "respective",
                "same",
                "colour",
                "color",
                "colours",
                "colors",
            ]) {}
            if self.eat_any(&["bins", "bin", "baskets", "places", "spots", "colour", "color"])
                || self.at_end()
                || self.at_boundary()
            {
                return Ok(phrase.queries.into_iter().map(|objects| Step::Sort { objects }).collect());
            }
            self.reset(m);
        }
        if let Some(target) = self.target()? {
            self.remember_place(&target);
            if matches!(target, Location::Bin { name: None, colour: None }) {
                return Ok(phrase.queries.into_iter().map(|objects| Step::Sort { objects }).collect());
            }
            return Ok(phrase
                .queries
                .into_iter()
                .map(|o| Step::Place { object: Some(o), target: target.clone() })
                .collect());
        }
        Ok(phrase.queries.into_iter().map(|objects| Step::Sort { objects }).collect())
    }

    fn follow_rest(&mut self) -> PResult<Vec<Step>> {
        self.eat_any(&["the", "a"]);
        self.eat_any(&["yellow", "floor", "black", "white"]);
        if !self.eat_any(&["line", "lines", "track", "tape", "path"]) {
            return syntax(format!(
                "I can only follow the floor line, not '{}'; say e.g. 'follow the line to n4'.",
                self.rest()
            ));
        }
        self.eat_seq(&["as", "far", "as"]);
        self.eat_seq(&["up", "to"]);
        self.eat_seq(&["back", "to"]);
        self.eat_any(&["to", "until", "till", "toward", "towards"]);
        self.eat_seq(&["you", "reach"]);
        self.eat_any(&["reaching", "reach"]);
        match self.location()? {
            Some(loc) => {
                self.remember_place(&loc);
                Ok(vec![Step::FollowLine { target: loc }])
            }
            None => syntax("Follow the line to where? Say e.g. 'follow the line to n4'."),
        }
    }

    fn wait_rest(&mut self) -> PResult<Vec<Step>> {
        self.eat("for");
        let mut seconds = DEFAULT_WAIT_S;
        if let Some(n) = self.num() {
            self.pos += 1;
            let unit = self.word().and_then(lexicon::time_unit);
            if unit.is_some() {
                self.pos += 1;
            }
            seconds = n * unit.unwrap_or(1.0);
        } else if let Some(n) = self.spelled_duration() {
            seconds = n;
        }
        if seconds < 0.0 {
            return syntax(format!("I can't wait a negative time ({seconds} s)."));
        }
        if !seconds.is_finite() {
            return syntax("That wait is too long to count.");
        }
        Ok(vec![Step::Wait { seconds }])
    }

    /// "five seconds", "a moment", "half a minute", "a couple of seconds", "twenty five s".
    fn spelled_duration(&mut self) -> Option<f64> {
        let m = self.mark();
        let value;
        let mut article = false;
        if self.eat("half") {
            self.eat_any(&["a", "an"]);
            value = 0.5;
        } else if self.eat_any(&["a", "an"]) {
            article = true;
            value = if self.eat("few") {
                3.0
            } else if self.eat("couple") {
                self.eat("of");
                2.0
            } else {
                1.0
            };
        } else {
            let mut total = 0.0;
            let mut any = false;
            // "twenty five": tens then ones add up.
            while let Some(n) = self.word().and_then(lexicon::number_word) {
                self.pos += 1;
                total += n;
                any = true;
            }
            if !any {
                return None;
            }
            value = total;
        }
        match self.word().and_then(lexicon::time_unit) {
            Some(unit) => {
                self.pos += 1;
                Some(value * unit)
            }
            None if self.is("while") => {
                self.pos += 1;
                Some(5.0)
            }
            // "wait five" means seconds; "wait a" alone is not a duration.
            None if !article => Some(value),
            None => {
                self.reset(m);
                None
            }
        }
    }

    fn charge_rest(&mut self) -> PResult<Vec<Step>> {
        self.eat_any(&["up", "yourself"]);
        self.eat_seq(&["your", "battery"]);
        self.eat_seq(&["the", "battery"]);
        if self.is_any(&["at", "on", "in"]) {
            let m = self.mark();
            self.pos += 1;
            if !matches!(self.location()?, Some(Location::Dock)) {
                self.reset(m);
            }
        }
        Ok(vec![Step::Charge])
    }

    // ----- locations -----

    /// An optional target: a preposition and a location, or "here"/"there"/"back"/"away".
    fn target(&mut self) -> PResult<Option<Location>> {
        let m = self.mark();
        if self.eat_seq(&["over", "to"])
            || self.eat_seq(&["in", "to"])
            || self.eat_seq(&["on", "to"])
            || self.eat_seq(&["up", "to"])
            || self.eat_seq(&["back", "to"])
            || self.eat_seq(&["back", "in"])
            || self.eat_seq(&["back", "on"])
            || self.eat_seq(&["inside", "of"])
            || self.eat_any(TARGET_PREPS)
        {
            if let Some(loc) = self.location()? {
                return Ok(Some(loc));
            }
            if let Some(w) = self.word()
                && !lexicon::is_known(w)
                && !is_identifier(w)
            {
                return Err(self.unknown_here());
            }
            self.reset(m);
            return syntax(format!(
                "I don't understand the place '{}'. Say e.g. 'in the red bin', 'to n4' or 'to (3, 4)'.",
                self.rest()
            ));
        }
        if self.is_any(&["near", "beside", "by", "next", "close"]) {
            if let Some(loc) = self.landmark()? {
                return Ok(Some(beside_bin(loc)));
            }
            self.reset(m);
            return Ok(None);
        }
        if self.eat("away") {
            return Ok(Some(Location::Bin { name: None, colour: None }));
        }
        if self.eat_any(&["here", "back"]) {
            self.eat("home");
            return Ok(Some(Location::Home));
        }
        if self.is_any(&["there", "home", "where"]) {
            return self.location();
        }
        Ok(None)
    }

    /// "near/next to/beside/by/close to X": X as a location (objects become `NextTo`).
    fn landmark(&mut self) -> PResult<Option<Location>> {
        let m = self.mark();
        if !(self.eat_seq(&["next", "to"])
            || self.eat_seq(&["close", "to"])
            || self.eat_seq(&["nearest", "to"])
            || self.eat_seq(&["closest", "to"])
            || self.eat_any(&["near", "beside", "by", "from", "at"]))
        {
            return Ok(None);
        }
        if self.is_any(&["colour", "color", "colours", "colors", "size", "type", "kind"]) {
            self.reset(m);
            return Ok(None);
        }
        match self.location()? {
            Some(loc) => Ok(Some(loc)),
            None => {
                self.reset(m);
                Ok(None)
            }
        }
    }

    fn location(&mut self) -> PResult<Option<Location>> {
        if self.depth >= MAX_DEPTH {
            return syntax("That description is nested too deeply for me; say it more simply.");
        }
        self.depth += 1;
        let r = self.location_inner();
        self.depth -= 1;
        r
    }

    fn location_inner(&mut self) -> PResult<Option<Location>> {
        let m = self.mark();
        // context
        if self.eat("there") || self.eat_seq(&["that", "place"]) || self.eat_seq(&["the", "same", "place"]) {
            return match self.ctx.place.clone() {
                Some(p) => Ok(Some(p)),
                None => Err(no_context("there")),
            };
        }
        // home
        if self.eat_any(&["here", "me", "us", "home", "base"])
            || self.eat_seq(&["back", "home"])
            || self.eat("back")
            || self.eat_seq(&["where", "you", "started"])
            || self.eat_seq(&["the", "start"])
            || self.eat("start")
            || self.eat_seq(&["the", "starting", "point"])
            || self.eat_seq(&["the", "starting", "position"])
            || self.eat_seq(&["your", "start"])
        {
            return Ok(Some(Location::Home));
        }
        // dock
        {
            let m2 = self.mark();
            self.eat_any(&["the", "your"]);
            self.eat_any(&["charging", "docking", "base"]);
            if self.eat_any(&["dock", "charger", "station", "pad"]) {
                return Ok(Some(Location::Dock));
            }
            self.reset(m2);
        }
        // the matching bin
        if self.eat_seq(&["where", "it", "belongs"])
            || self.eat_seq(&["where", "they", "belong"])
            || self.eat_seq(&["where", "it", "goes"])
            || self.eat_seq(&["where", "they", "go"])
        {
            return Ok(Some(Location::Bin { name: None, colour: None }));
        }
        {
            let m2 = self.mark();
            let possessive = self.eat_any(&["its", "their"]);
            if !possessive {
                self.eat("the");
            }
            let mut matching = false;
            while self.eat_any(&[
                "own",
                "matching",
                "right",
                "correct",
                "proper",
                "corresponding",
                "respective",
                "same",
                "colour",
                "color",
                "coloured",
                "colored",
            ]) {
                matching = true;
            }
            let colour = if !possessive && !matching {
                self.word().and_then(lexicon::colour).inspect(|_| self.pos += 1)
            } else {
                None
            };
            if self.word().is_some_and(lexicon::is_bin_word) {
                self.pos += 1;
                // "the bin of its colour"
                self.eat_seq(&["of", "its", "colour"]);
                self.eat_seq(&["of", "its", "color"]);
                return Ok(Some(Location::Bin { name: None, colour: colour.map(str::to_string) }));
            }
            if possessive && (matching || self.eat_any(&["place", "places", "spot", "spots"])) {
                return Ok(Some(Location::Bin { name: None, colour: None }));
            }
            self.reset(m2);
        }
        // "the nearest bin": bins are chosen by colour or name, not by distance
        if self.is("the")
            && self.word_at(1).is_some_and(is_superlative)
            && self.word_at(2).is_some_and(lexicon::is_bin_word)
        {
            return syntax(
                "I choose bins by colour or name, not by distance: say e.g. 'the red bin', 'red_bin' or 'its bin'.",
            );
        }
        // coordinates
        if let Some((x, y)) = self.coordinates() {
            return Ok(Some(Location::Point { x, y }));
        }
        {
            let m2 = self.mark();
            self.eat("the");
            if self.eat_any(&["point", "position", "coordinates", "coordinate", "location"]) {
                if let Some((x, y)) = self.coordinates() {
                    return Ok(Some(Location::Point { x, y }));
                }
                return syntax("Which point? Say e.g. 'the point (1.5, 2)' or 'x 3 y 4'.");
            }
            self.reset(m2);
        }
        // line nodes and names
        {
            let m2 = self.mark();
            self.eat("the");
            if self.eat("node") {
                if let Some(n) = self.num().filter(|n| n.fract() == 0.0 && *n >= 0.0) {
                    self.pos += 1;
                    return Ok(Some(Location::Place { name: format!("n{n}") }));
                }
                if let Some(w) = self.word().filter(|w| is_line_node(w)).map(str::to_string) {
                    self.pos += 1;
                    return Ok(Some(Location::Place { name: w }));
                }
                return syntax("Which node? Say e.g. 'node 4' or 'n4'.");
            }
            if let Some(w) = self.word().filter(|w| is_identifier(w)).map(str::to_string) {
                self.names.push(self.pos);
                self.pos += 1;
                return Ok(Some(if w.contains("bin") {
                    Location::Bin { name: Some(w), colour: None }
                } else {
                    Location::Place { name: w }
                }));
            }
            if self.eat_any(&["shelf", "shelves"]) {
                // "shelf b", "shelf 2" name one shelf; a lone "a" after "shelf" is the letter.
                let letter = self.word().filter(|w| {
                    w.len() == 1
                        && w.chars().all(|c| c.is_ascii_alphabetic())
                        && (*w != "a" || self.word_at(1).is_none())
                });
                let suffix = match (letter, self.num()) {
                    (Some(w), _) => Some(w.to_string()),
                    (None, Some(n)) if n.fract() == 0.0 && n >= 0.0 => Some(format!("{n}")),
                    _ => None,
                };
                if let Some(s) = suffix {
                    self.pos += 1;
                    return Ok(Some(Location::Place { name: format!("shelf_{s}") }));
                }
                return Ok(Some(Location::Place { name: "shelf".into() }));
            }
            self.reset(m2);
        }
        // "go to it"
        if self.is_any(&["it", "them", "that", "this"]) && !self.next_starts_noun(1) {
            let w = self.word().unwrap_or_default().to_string();
            self.pos += 1;
            self.eat("one");
            let q = self.context_one(&w)?;
            return Ok(Some(Location::NextTo { object: q }));
        }
        // an object: "go to the red ball", "next to the blue box"
        if self.starts_object() {
            let m2 = self.mark();
            if let Some(p) = self.object_phrase(Role::Landmark)? {
                if p.queries.len() == 1 {
                    let object = p.queries.into_iter().next().unwrap_or_default();
                    return Ok(Some(Location::NextTo { object }));
                }
                return Err(Fail::Clar(Clarification {
                    error: "Next to which one? Name one object, e.g. 'next to the blue box'.".into(),
                    kind: ClarificationKind::Ambiguous,
                    suggestions: p.queries.iter().map(|q| format!("next to {}", describe(q, false))).collect(),
                }));
            }
            self.reset(m2);
        }
        // a named place: "the kitchen", "the loading dock area"
        {
            self.eat("the");
            let start = self.pos;
            let mut parts = Vec::new();
            while parts.len() < 3 {
                let Some(w) = self.word() else { break };
                let usable = !lexicon::VERB_WORDS.contains(&w)
                    && (!lexicon::is_known(w)
                        || lexicon::fixture_reason(w).is_some()
                        || matches!(w, "area" | "place" | "spot"));
                if !usable {
                    break;
                }
                parts.push(w.to_string());
                self.pos += 1;
            }
            if !parts.is_empty() {
                self.names.extend(start..self.pos);
                return Ok(Some(Location::Place { name: parts.join("_") }));
            }
        }
        self.reset(m);
        Ok(None)
    }

    /// "(3, 4)", "3, 4", "3 4", "x 3 y 4", "x=3, y=4", "y 4 x 3", each number optionally in m.
    fn coordinates(&mut self) -> Option<(f64, f64)> {
        let m = self.mark();
        let paren = self.eat_tok(&Tok::Open);
        if let Some(x) = self.metres() {
            self.eat_tok(&Tok::Comma);
            self.eat_any(&["and", "by"]);
            if let Some(y) = self.metres() {
                if !paren || self.eat_tok(&Tok::Close) {
                    return Some((x, y));
                }
            }
            self.reset(m);
            return None;
        }
        // axis-named
        let mut x = None;
        let mut y = None;
        for _ in 0..2 {
            let axis_is_x = match self.word() {
                Some("x") => true,
                Some("y") => false,
                _ => break,
            };
            self.pos += 1;
            self.eat_tok(&Tok::Equals);
            self.eat_any(&["is", "of", "equals"]);
            let Some(v) = self.metres() else { break };
            if axis_is_x {
                x = Some(v);
            } else {
                y = Some(v);
            }
            self.eat_tok(&Tok::Comma);
            if self.is("and") && self.word_at(1).is_some_and(|w| w == "x" || w == "y") {
                self.pos += 1;
            }
        }
        if let (Some(x), Some(y)) = (x, y)
            && (!paren || self.eat_tok(&Tok::Close))
        {
            return Some((x, y));
        }
        self.reset(m);
        None
    }

    fn metres(&mut self) -> Option<f64> {
        let v = self.num()?;
        self.pos += 1;
        let unit = self.word().and_then(lexicon::length_unit);
        if unit.is_some() {
            self.pos += 1;
        }
        Some(v * unit.unwrap_or(1.0))
    }

    fn remember_place(&mut self, loc: &Location) {
        if !matches!(loc, Location::There) {
            self.ctx.place = Some(loc.clone());
        }
    }

    // ----- objects -----

    fn starts_object(&self) -> bool {
        self.word().is_some_and(|w| {
            is_determiner(w)
                || lexicon::colour(w).is_some()
                || lexicon::size(w).is_some()
                || is_superlative(w)
                || lexicon::kind(w).is_some()
                || lexicon::generic_noun(w).is_some()
                || is_identifier(w)
                || matches!(
                    w,
                    "everything" | "anything" | "left" | "right" | "it" | "them" | "those" | "these" | "that" | "this"
                )
        })
    }

    /// Whether the word at `offset` continues a noun phrase ("that ball" vs "that").
    fn next_starts_noun(&self, offset: usize) -> bool {
        self.word_at(offset).is_some_and(|w| {
            lexicon::colour(w).is_some()
                || lexicon::size(w).is_some()
                || is_superlative(w)
                || lexicon::kind(w).is_some()
                || (lexicon::generic_noun(w).is_some() && w != "one")
                || lexicon::is_bin_word(w)
                || lexicon::fixture_reason(w).is_some()
        })
    }

    fn context_one(&self, word: &str) -> PResult<ObjectQuery> {
        match self.ctx.objects.len() {
            0 => Err(no_context(word)),
            1 => Ok(self.ctx.objects[0].clone()),
            n => Err(Fail::Clar(Clarification {
                error: format!(
                    "'{word}' could mean any of {n} objects ({}); which one?",
                    self.ctx.objects.iter().map(|q| describe(q, false)).collect::<Vec<_>>().join(", ")
                ),
                kind: ClarificationKind::Ambiguous,
                suggestions: self.ctx.objects.iter().map(|q| format!("the {}", describe(q, false))).collect(),
            })),
        }
    }

    /// One or more object phrases joined by "and"; records them as the context's objects.
    fn objects(&mut self, role: Role) -> PResult<Option<Phrase>> {
        let Some(mut phrase) = self.object_phrase(role)? else {
            return Ok(None);
        };
        // Queries still waiting for a noun ("the red" in "the red and the blue balls").
        let mut bare: Vec<usize> = if phrase.bare { vec![0] } else { Vec::new() };
        while self.is("and") && !self.word_at(1).is_some_and(|w| lexicon::VERB_WORDS.contains(&w) || w == "then") {
            let m = self.mark();
            self.pos += 1;
            match self.object_phrase(role)? {
                Some(more) => {
                    let start = phrase.queries.len();
                    phrase.queries.extend(more.queries);
                    phrase.plural = true;
                    if more.bare {
                        bare.push(start);
                    } else if let Some(last) = phrase.queries.last().cloned() {
                        for i in bare.drain(..) {
                            let q = &mut phrase.queries[i];
                            q.kind.clone_from(&last.kind);
                            if more.plural && q.selector == Selector::The {
                                q.selector = Selector::All;
                            }
                        }
                    }
                }
                None => {
                    self.reset(m);
                    break;
                }
            }
        }
        if role != Role::Landmark {
            self.ctx.objects = phrase.queries.clone();
        }
        Ok(Some(phrase))
    }

    fn object_phrase(&mut self, role: Role) -> PResult<Option<Phrase>> {
        if self.depth >= MAX_DEPTH {
            return syntax("That description is nested too deeply for me; say it more simply.");
        }
        self.depth += 1;
        let r = self.object_phrase_inner(role);
        self.depth -= 1;
        r
    }

    fn object_phrase_inner(&mut self, role: Role) -> PResult<Option<Phrase>> {
        let m = self.mark();
        // pronouns
        if self.is_any(&["it", "that", "this"]) && !self.next_starts_noun(1) {
            let w = self.word().unwrap_or_default().to_string();
            self.pos += 1;
            self.eat("one");
            let q = self.context_one(&w)?;
            return Ok(Some(Phrase { queries: vec![q], plural: false, bare: false }));
        }
        if self.eat_seq(&["the", "same", "one"])
            || self.eat_seq(&["the", "same", "thing"])
            || self.eat_seq(&["the", "same", "object"])
        {
            let q = self.context_one("the same one")?;
            return Ok(Some(Phrase { queries: vec![q], plural: false, bare: false }));
        }
        if self.eat_seq(&["all", "of", "them"])
            || self.eat_seq(&["both", "of", "them"])
            || self.eat_seq(&["each", "of", "them"])
            || self.eat_seq(&["all", "of", "those"])
            || (self.is_any(&["them", "those", "these", "they"]) && !self.next_starts_noun(1) && {
                self.pos += 1;
                true
            })
        {
            if self.ctx.objects.is_empty() {
                return Err(no_context("them"));
            }
            return Ok(Some(Phrase { queries: self.ctx.objects.clone(), plural: true, bare: false }));
        }
        let mut q = ObjectQuery::default();
        let mut determiner: Option<Selector> = None;
        let mut superl: Option<Selector> = None;
        let mut plural = false;
        let mut any_word = false;
        // "everything", "anything"
        if self.eat("everything") || self.eat("anything") {
            let all = self.toks.get(self.pos - 1) == Some(&Tok::Word("everything".into()));
            q.selector = if all { Selector::All } else { Selector::Any };
            if let Some(c) = self.word().and_then(lexicon::colour) {
                self.pos += 1;
                q.colour = Some(c.to_string());
            }
            self.post_modifiers(&mut q)?;
            return Ok(Some(Phrase { queries: vec![q], plural: all, bare: false }));
        }
        // determiners
        loop {
            let all = self.eat_seq(&["all", "of", "the"])
                || self.eat_seq(&["all", "the"])
                || self.eat_seq(&["all", "of"])
                || self.eat("all")
                || self.eat_seq(&["every", "single"])
                || self.eat_seq(&["each", "of", "the"])
                || self.eat_any(&["every", "each"])
                || self.eat_seq(&["both", "of", "the"])
                || self.eat_seq(&["both", "the"])
                || self.eat("both");
            if all {
                determiner = Some(Selector::All);
            } else if self.eat_any(&["the", "my", "your", "that", "this"]) {
                determiner = determiner.or(Some(Selector::The));
            } else if self.eat_any(&["these", "those"]) {
                determiner = determiner.or(Some(Selector::All));
            } else if self.eat_any(&["a", "an", "any", "some"]) {
                determiner = Some(Selector::Any);
            } else if self.is("one") && self.next_starts_noun(1) {
                self.pos += 1;
                determiner = Some(Selector::Any);
            } else {
                break;
            }
            any_word = true;
        }
        // adjectives
        while let Some(w) = self.word().map(str::to_string) {
            if let Some(c) = lexicon::colour(&w) {
                if let Some(prev) = &q.colour
                    && prev != c
                {
                    return syntax(format!(
                        "Something can't be both {prev} and {c}; name one colour (or say 'the {prev} one and the {c} one')."
                    ));
                }
                q.colour = Some(c.to_string());
            } else if let Some(s) = lexicon::size(&w) {
                q.size = Some(s);
            } else if let Some(s) = superlative(&w) {
                superl = Some(s);
            } else if (w == "left" || w == "right") && (self.word_at(1) == Some("most") || self.next_starts_noun(1)) {
                superl = Some(if w == "left" { Selector::LeftMost } else { Selector::RightMost });
                if self.word_at(1) == Some("most") {
                    self.pos += 1;
                }
            } else {
                break;
            }
            self.pos += 1;
            any_word = true;
        }
        // noun
        let mut noun = false;
        if let Some(w) = self.word().map(str::to_string) {
            if let Some((k, pl)) = lexicon::kind(&w) {
                q.kind = Some(k.to_string());
                plural = pl;
                noun = true;
            } else if let Some(pl) = lexicon::generic_noun(&w) {
                plural = pl;
                noun = true;
            } else if is_identifier(&w) && !is_line_node(&w) && !w.contains("bin") {
                q.name = Some(w.clone());
                self.names.push(self.pos);
                noun = true;
            } else if lexicon::is_bin_word(&w)
                || lexicon::fixture_reason(&w).is_some()
                || w.contains("bin")
                || is_line_node(&w)
            {
                if role == Role::Landmark {
                    self.reset(m);
                    return Ok(None);
                }
                let reason = if lexicon::is_bin_word(&w) || w.contains("bin") {
                    "bins stay where they are"
                } else if is_line_node(&w) {
                    "it is a place on the floor line"
                } else {
                    lexicon::fixture_reason(&w).unwrap_or("it is fixed")
                };
                let colour = q.colour.as_deref().map(|c| format!("{c} ")).unwrap_or_default();
                let the = if is_identifier(&w) { "" } else { "the " };
                return Err(Fail::Clar(Clarification {
                    error: format!("I can't {} {the}{colour}{w}: {reason}.", role.verb()),
                    kind: ClarificationKind::Impossible,
                    suggestions: examples(),
                }));
            } else if !lexicon::is_known(&w) && (any_word || role != Role::Landmark) {
                if role == Role::Landmark {
                    // "next to the kitchen": a place name, handled by the caller.
                    self.reset(m);
                    return Ok(None);
                }
                return Err(self.unknown_here());
            }
        }
        if noun {
            self.pos += 1;
        } else if !any_word {
            self.reset(m);
            return Ok(None);
        } else if q.colour.is_none() && q.size.is_none() && superl.is_none() {
            // only "the" / "a": not a phrase
            self.reset(m);
            return Ok(None);
        }
        q.selector = superl.or(determiner).unwrap_or(Selector::The);
        if plural && q.selector == Selector::The {
            q.selector = Selector::All;
        }
        self.post_modifiers(&mut q)?;
        Ok(Some(Phrase { queries: vec![q], plural, bare: !noun }))
    }

    /// "on the left", "near n2", "next to the blue box", "from the shelf", "at (3, 4)".
    fn post_modifiers(&mut self, q: &mut ObjectQuery) -> PResult<()> {
        loop {
            let m = self.mark();
            if self.is_any(&["on", "to", "at"]) {
                self.pos += 1;
                self.eat_any(&["the", "your", "my"]);
                if self.eat("left") {
                    self.eat("side");
                    q.selector = Selector::LeftMost;
                    continue;
                }
                if self.eat("right") {
                    self.eat("side");
                    q.selector = Selector::RightMost;
                    continue;
                }
                self.reset(m);
            }
            if q.near.is_none()
                && self.is_any(&["near", "next", "beside", "by", "close", "from", "at", "nearest", "closest"])
            {
                // "at" only introduces points and names, never "at the red bin" (a target).
                if self.is("at")
                    && !(matches!(self.toks.get(self.pos + 1), Some(Tok::Num(_) | Tok::Open))
                        || self.word_at(1).is_some_and(|w| is_identifier(w) || w == "x"))
                {
                    break;
                }
                if let Some(loc) = self.landmark()? {
                    q.near = Some(Box::new(loc));
                    continue;
                }
                self.reset(m);
            }
            break;
        }
        Ok(())
    }
}

/// "next to the red bin" as a target is beside the bin, not in it.
fn beside_bin(loc: Location) -> Location {
    match loc {
        Location::Bin { name, colour } => Location::NextTo {
            object: ObjectQuery { name, colour, kind: Some("bin".into()), ..ObjectQuery::default() },
        },
        other => other,
    }
}

fn navigate(loc: Location) -> Step {
    match loc {
        Location::Home => Step::Return,
        target => Step::Navigate { target },
    }
}

fn verb_with_particle(verb: &str) -> &str {
    match verb {
        "pick" => "pick up",
        other => other,
    }
}

fn capitalize(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}
