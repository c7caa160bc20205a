//! The command language: English robot commands → [`TaskSpec`], with no network service.
//!
//! [`parse_command`] is pure language: it knows verbs, colours, object types, sizes, quantifiers,
//! superlatives and location forms, but not the world. Names it cannot know (`red_ball`,
//! `kitchen`, `shelf_a`) are accepted where a name fits and checked by [`crate::resolve`].
//! [`Context`] carries "it", "them" and "there" from one clause and one command to the next.

mod grammar;
mod lexicon;
mod tokenizer;

pub(crate) use grammar::{DEFAULT_WAIT_S, describe, i_can};
pub(crate) use lexicon::{COLOURS, edit_distance, same_kind};

/// Whether `word` is a type word the language knows ("ball", "cubes").
pub(crate) fn is_kind_word(word: &str) -> bool {
    lexicon::kind(word).is_some()
}

use crate::spec::{Clarification, Location, ObjectQuery, TaskSpec};

/// What earlier clauses and commands referred to, so "it", "them", "that one" and "there" can be
/// understood. The parser reads it; [`crate::resolve`] writes it with the grounded names, so keep
/// one `Context` per conversation (the REPL and the server do).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Context {
    /// The objects referred to last, as queries: by name once [`crate::resolve`] has grounded
    /// them, as said ("the red ball") within a command that is still being parsed. "it" needs
    /// exactly one; "them" takes all.
    pub objects: Vec<ObjectQuery>,
    /// The place referred to last, in a form that needs no context (never
    /// [`Location::There`]): what "there" means.
    pub place: Option<Location>,
    /// A command waiting for the answer to "which one?": the spec and the query that matched
    /// more than one object. Set by [`crate::resolve`]; a reply that is only an object phrase
    /// ("the one near n2", "the red ball near red_bin") is read as that answer.
    pub pending: Option<(TaskSpec, ObjectQuery)>,
}

impl Context {
    /// An empty context: "it" and "there" mean nothing yet.
    pub fn new() -> Context {
        Context::default()
    }

    /// Remembers grounded objects by name: what "it"/"them" mean from now on.
    pub fn remember_objects<S: AsRef<str>>(&mut self, names: &[S]) {
        self.objects = names
            .iter()
            .map(|n| ObjectQuery { name: Some(n.as_ref().to_string()), ..ObjectQuery::default() })
            .collect();
    }

    /// Remembers a place: what "there" means from now on. `There` itself is ignored.
    pub fn remember_place(&mut self, place: Location) {
        if place != Location::There {
            self.place = Some(place);
        }
    }

    /// Forgets everything.
    pub fn clear(&mut self) {
        *self = Context::default();
    }
}

/// Parses an English command into a [`TaskSpec`], or explains why it can't.
///
/// Case, punctuation and politeness ("please", "could you", "the robot", "now") are ignored.
/// "it"/"them"/"that one"/"there" come from `context` and from earlier clauses of the same
/// command; nothing is guessed: an unknown word, an impossible object ("the wall") or a pronoun
/// with nothing to refer to gives a [`Clarification`]. Never panics, whatever `text` is.
///
/// ```
/// use ferrobot_task::{Context, Location, ObjectQuery, Step, parse_command};
/// let spec = parse_command("Please pick up the red ball, then put it in the red bin", &Context::default())?;
/// let ball = ObjectQuery { colour: Some("red".into()), kind: Some("ball".into()), ..ObjectQuery::default() };
/// assert_eq!(spec.steps, vec![
///     Step::Pick { object: ball.clone() },
///     Step::Place { object: Some(ball), target: Location::Bin { name: None, colour: Some("red".into()) } },
/// ]);
/// # Ok::<(), ferrobot_task::Clarification>(())
/// ```
pub fn parse_command(text: &str, context: &Context) -> Result<TaskSpec, Clarification> {
    grammar::parse(text, context)
}

/// The verbs the parser knows, for "I can: pick up, put, …".
pub fn vocabulary() -> Vec<&'static str> {
    lexicon::VOCABULARY.to_vec()
}
