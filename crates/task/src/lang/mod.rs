//! The command language: English robot commands → [`TaskSpec`], with no network service.
//!
//! [`parse_command`] is pure language: it knows verbs, colours, object types, sizes, quantifiers,
//! superlatives and location forms, but not the world. Names it cannot know (`red_ball`,
//! `kitchen`, `shelf_a`) are accepted where a name fits and checked by [`crate::resolve`].
//! [`Context`] carries "it", "them" and "there" from one clause and one command to the next.

mod clause;
mod context;
mod grammar;
mod lexicon;
mod location;
mod normalize;
mod object;
mod parser;
mod sentence;
mod spelling;
mod synonyms;
mod tokenizer;

pub use context::Context;

pub(crate) use clause::DEFAULT_WAIT_S;
pub(crate) use lexicon::{COLOURS, same_kind};
pub(crate) use object::describe;
pub(crate) use parser::{capitalize, i_can};
pub(crate) use spelling::correct as correct_spelling;

/// Whether `word` is a type word the language knows ("ball", "cubes").
pub(crate) fn is_kind_word(word: &str) -> bool {
    lexicon::kind(word).is_some()
}

use crate::spec::{Clarification, TaskSpec};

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

/// Every word the parser's lexicon lists (verbs, colours, kinds, function words, places,
/// numbers), sorted: the vocabulary a speech recognizer is built over.
pub fn known_words() -> Vec<&'static str> {
    lexicon::all_words()
}

/// The verbs the parser knows, for "I can: pick up, put, …".
pub fn vocabulary() -> Vec<&'static str> {
    lexicon::VOCABULARY.to_vec()
}
