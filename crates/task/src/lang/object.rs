//! Object phrases: "the red ball", "the two biggest cubes", "it", "them", "red_ball_2", and
//! lists joined by "and". What may follow the noun ("near the box") is a location, read by the
//! layer above through [`Modifiers`]; this module knows only the parser below it.

use super::lexicon;
use super::parser::{
    Fail, MAX_DEPTH, PResult, Parser, Phrase, Role, examples, is_determiner, is_identifier, is_line_node,
    is_superlative, no_context, superlative, syntax,
};
use super::tokenizer::Tok;
use crate::spec::{Clarification, ClarificationKind, ObjectQuery, Selector, Size};

/// What may follow an object phrase's noun ("near the box", "on the left"): the layer above
/// (locations) supplies it, so object phrases need not know locations.
type Modifiers = fn(&mut Parser, &mut ObjectQuery) -> PResult<()>;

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
    if let Some(about) = &q.about {
        out.push_str(" about ");
        out.push_str(about);
    }
    out
}

impl Parser {
    pub(super) fn starts_object(&self) -> bool {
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
    pub(super) fn next_starts_noun(&self, offset: usize) -> bool {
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

    pub(super) fn context_one(&self, word: &str) -> PResult<ObjectQuery> {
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
    pub(super) fn objects_with(&mut self, role: Role, modifiers: Modifiers) -> PResult<Option<Phrase>> {
        let Some(mut phrase) = self.object_phrase_with(role, modifiers)? else {
            return Ok(None);
        };
        // Queries still waiting for a noun ("the red" in "the red and the blue balls").
        let mut bare: Vec<usize> = if phrase.bare { vec![0] } else { Vec::new() };
        loop {
            let and =
                self.is("and") && !self.word_at(1).is_some_and(|w| lexicon::VERB_WORDS.contains(&w) || w == "then");
            // "the red ball, the blue cube and the green cube": a comma list of object phrases.
            let comma = self.toks.get(self.pos) == Some(&Tok::Comma)
                && self.word_at(1).is_some_and(|w| super::parser::is_determiner(w) || lexicon::colour(w).is_some())
                && !self.word_at(1).is_some_and(|w| lexicon::VERB_WORDS.contains(&w));
            if !and && !comma {
                break;
            }
            // "put the blue cube next to the crate and the red cube next to the door": a
            // relation on a thing to be moved is its target, so the list ends there.
            if role == Role::Move && phrase.queries.last().is_some_and(|q| q.near.is_some()) {
                break;
            }
            let m = self.mark();
            self.pos += 1;
            self.eat("and");
            let more = match self.object_phrase_with(role, modifiers) {
                Ok(more) => more,
                Err(_) if comma => {
                    self.reset(m);
                    break;
                }
                Err(e) => return Err(e),
            };
            match more {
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

    /// What follows a book's noun to say which book: "about swarms", "on planning", "by Asimov",
    /// "called Dune", "titled …", "written by …", "that is about …". "on" and "by" followed by a
    /// determiner are places ("on the table", "by the door") and left to the caller. The words
    /// run to the clause's end: a comma, "then", a verb after "and", or a preposition of place
    /// followed by a determiner ("… to the top shelf").
    ///
    /// After a word that is not "book" ("the one about …") only the unmistakable leads count
    /// ("about", "called", "written by"); "by colour", "by size" are orderings, not authors.
    fn book_about(&mut self, q: &mut ObjectQuery, is_book: bool) {
        let m = self.mark();
        let _ = self.eat_seq(&["that", "is"]) || self.eat_seq(&["which", "is"]) || self.eat_seq(&["that's"]);
        let ordering = |w: &str| {
            matches!(
                w,
                "colour"
                    | "color"
                    | "colours"
                    | "colors"
                    | "size"
                    | "height"
                    | "weight"
                    | "title"
                    | "author"
                    | "name"
                    | "type"
                    | "kind"
                    | "shape"
                    | "year"
            )
        };
        let lead = self.eat_seq(&["written", "by"])
            || self.eat_any(&["about", "called", "titled", "named", "entitled", "concerning"])
            || (is_book
                && self.is_any(&["on", "by"])
                && !self.word_at(1).is_some_and(|w| is_determiner(w) || ordering(w))
                && {
                    self.pos += 1;
                    true
                });
        if !lead {
            self.reset(m);
            return;
        }
        let mut words: Vec<String> = Vec::new();
        while let Some(Tok::Word(w)) = self.toks.get(self.pos) {
            let w = w.clone();
            let next_is_determiner = self.word_at(1).is_some_and(is_determiner);
            let ends = w == "then"
                || w == "please"
                || (w == "and" && self.word_at(1).is_some_and(|x| lexicon::VERB_WORDS.contains(&x) || x == "then"))
                || (matches!(
                    w.as_str(),
                    "to" | "onto" | "into" | "in" | "on" | "at" | "from" | "off" | "next" | "near" | "beside" | "back"
                ) && (next_is_determiner
                    || matches!(self.word_at(1), Some("to" | "top" | "here" | "there" | "me"))))
                || (w == "and"
                    && next_is_determiner
                    && !words.is_empty()
                    && self.word_at(2).is_some_and(|x| lexicon::kind(x).is_some() || lexicon::colour(x).is_some()));
            if ends {
                break;
            }
            words.push(w);
            self.pos += 1;
        }
        if words.is_empty() {
            self.reset(m);
            return;
        }
        q.kind.get_or_insert_with(|| "book".to_string());
        q.about = Some(words.join(" "));
    }

    /// One object phrase; `modifiers` reads what may follow its noun ("near the box").
    pub(super) fn object_phrase_with(&mut self, role: Role, modifiers: Modifiers) -> PResult<Option<Phrase>> {
        if self.depth >= MAX_DEPTH {
            return syntax("That description is nested too deeply for me; say it more simply.");
        }
        self.depth += 1;
        let r = self.object_phrase_inner(role, modifiers);
        self.depth -= 1;
        r
    }

    fn object_phrase_inner(&mut self, role: Role, modifiers: Modifiers) -> PResult<Option<Phrase>> {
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
            || (self.is_any(&["each", "both"]) && !self.next_starts_noun(1) && !self.is_any_at(1, &["of", "the"]) && {
                self.pos += 1;
                self.eat("one");
                true
            })
        {
            self.eat_any(&["both", "all"]);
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
            modifiers(self, &mut q)?;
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
            } else if self.eat_any(&["the", "my", "your", "that", "this", "whichever", "whatever"]) {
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
                // "the blue one" after "the red ball": a ball.
                if matches!(w.as_str(), "one" | "ones") && q.kind.is_none() {
                    let kinds: Vec<&String> = self.ctx.objects.iter().filter_map(|o| o.kind.as_ref()).collect();
                    if let Some(k) = kinds.first()
                        && kinds.iter().all(|x| x == k)
                        && self.ctx.objects.iter().all(|o| o.name.is_none())
                    {
                        q.kind = Some((*k).clone());
                    }
                }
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
                // "bring me the laptop": after a determiner, a noun the lexicon lacks is a type
                // of thing the world may not have (the resolver answers with what is there) —
                // unless it is one typo away from a word the language knows ("the bal").
                if any_word
                    && lexicon::nearest_known(&w).is_none()
                    && !is_line_node(&w)
                    && w.chars().all(|c| c.is_ascii_alphabetic())
                    && w.len() > 2
                {
                    q.kind = Some(w.trim_end_matches('s').to_string());
                    self.names.push(self.pos);
                    noun = true;
                    // "a cup of coffee": the rest of the noun.
                    if self.word_at(1) == Some("of") && self.word_at(2).is_some_and(|x| !lexicon::is_known(x)) {
                        self.names.push(self.pos + 2);
                        self.pos += 2;
                    }
                } else {
                    return Err(self.unknown_here());
                }
            }
        }
        if noun {
            self.pos += 1;
            if q.kind.as_deref() == Some("book") || (q.kind.is_none() && q.name.is_none()) {
                let is_book = q.kind.is_some();
                self.book_about(&mut q, is_book);
            }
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
        modifiers(self, &mut q)?;
        Ok(Some(Phrase { queries: vec![q], plural, bare: !noun }))
    }
}
