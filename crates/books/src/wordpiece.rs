//! BERT's uncased WordPiece tokenizer, as Hugging Face `tokenizers` runs it for
//! all-MiniLM-L6-v2 (`BertNormalizer` with clean_text, Chinese characters spaced, accents
//! stripped, lower case; `BertPreTokenizer`; greedy longest-match WordPiece with `##`
//! continuations and words over 100 characters as `[UNK]`; `[CLS] … [SEP]`). Its ids are
//! checked against the reference tokenizer's in the tests.

use std::collections::HashMap;

use unicode_normalization::UnicodeNormalization;

use crate::error::{BooksError, Result};

/// Words longer than this many characters become `[UNK]`, as in the reference.
const MAX_CHARS_PER_WORD: usize = 100;

/// A WordPiece vocabulary and the special tokens' ids.
#[derive(Clone, Debug)]
pub struct WordPiece {
    ids: HashMap<String, u32>,
    unk: u32,
    cls: u32,
    sep: u32,
}

impl WordPiece {
    /// Reads `vocab.txt` (one token a line; the line number is the id).
    pub fn from_vocab(text: &str) -> Result<WordPiece> {
        let ids: HashMap<String, u32> =
            text.lines().enumerate().map(|(i, token)| (token.to_string(), i as u32)).collect();
        let special = |name: &str| {
            ids.get(name).copied().ok_or_else(|| BooksError::Model(format!("vocab.txt has no `{name}` token")))
        };
        Ok(WordPiece { unk: special("[UNK]")?, cls: special("[CLS]")?, sep: special("[SEP]")?, ids })
    }

    /// The ids of `text` with `[CLS]` before and `[SEP]` after, at most `max_len` in all (the
    /// word pieces are cut, the special tokens kept).
    pub fn encode(&self, text: &str, max_len: usize) -> Vec<u32> {
        let mut out = vec![self.cls];
        for word in pre_tokenize(&normalize(text)) {
            self.word_pieces(&word, &mut out);
        }
        out.truncate(max_len.max(2) - 1);
        out.push(self.sep);
        out
    }

    fn word_pieces(&self, word: &str, out: &mut Vec<u32>) {
        let chars: Vec<char> = word.chars().collect();
        if chars.len() > MAX_CHARS_PER_WORD {
            out.push(self.unk);
            return;
        }
        let mut pieces = Vec::new();
        let mut start = 0;
        while start < chars.len() {
            let mut end = chars.len();
            let mut found = None;
            while start < end {
                let mut piece: String = chars[start..end].iter().collect();
                if start > 0 {
                    piece.insert_str(0, "##");
                }
                if let Some(&id) = self.ids.get(&piece) {
                    found = Some(id);
                    break;
                }
                end -= 1;
            }
            match found {
                Some(id) => pieces.push(id),
                None => {
                    out.push(self.unk);
                    return;
                }
            }
            start = end;
        }
        out.extend(pieces);
    }
}

/// `BertNormalizer`: control characters dropped, whitespace made a space, CJK ideographs
/// spaced, accents stripped (NFD without nonspacing marks), lower case.
fn normalize(text: &str) -> String {
    let mut cleaned = String::with_capacity(text.len());
    for c in text.chars() {
        if c == '\0' || c == '\u{fffd}' || is_control(c) {
            continue;
        }
        if is_whitespace(c) {
            cleaned.push(' ');
        } else if is_cjk(c) {
            cleaned.push(' ');
            cleaned.push(c);
            cleaned.push(' ');
        } else {
            cleaned.push(c);
        }
    }
    let stripped: String = cleaned.nfd().filter(|&c| !unicode_normalization::char::is_combining_mark(c)).collect();
    stripped.to_lowercase()
}

/// `BertPreTokenizer`: split on whitespace, and every punctuation character is a word alone.
fn pre_tokenize(text: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    for c in text.chars() {
        if c.is_whitespace() {
            if !word.is_empty() {
                words.push(std::mem::take(&mut word));
            }
        } else if is_punctuation(c) {
            if !word.is_empty() {
                words.push(std::mem::take(&mut word));
            }
            words.push(c.to_string());
        } else {
            word.push(c);
        }
    }
    if !word.is_empty() {
        words.push(word);
    }
    words
}

fn is_whitespace(c: char) -> bool {
    matches!(c, ' ' | '\t' | '\n' | '\r') || (c.is_whitespace() && !c.is_control())
}

fn is_control(c: char) -> bool {
    !matches!(c, '\t' | '\n' | '\r')
        && (c.is_control() || matches!(c, '\u{ad}' | '\u{200b}'..='\u{200f}' | '\u{2060}'..='\u{2064}' | '\u{feff}'))
}

/// BERT's punctuation: every non-alphanumeric printable ASCII character, and the Unicode
/// punctuation blocks a catalogue meets (general punctuation, Latin-1's `¡ « · » ¿`, CJK
/// symbols and full-width forms). Without a Unicode category table this is the practical
/// subset of category P.
fn is_punctuation(c: char) -> bool {
    c.is_ascii_punctuation()
        || matches!(c, '¡' | '§' | '«' | '¶' | '·' | '»' | '¿' | '\u{2010}'..='\u{2027}' | '\u{2030}'..='\u{205e}')
        || matches!(c, '\u{3001}'..='\u{3003}' | '\u{3008}'..='\u{3011}' | '\u{ff01}'..='\u{ff0f}')
}

fn is_cjk(c: char) -> bool {
    matches!(c as u32,
        0x4E00..=0x9FFF | 0x3400..=0x4DBF | 0x20000..=0x2A6DF | 0x2A700..=0x2B73F
        | 0x2B740..=0x2B81F | 0x2B820..=0x2CEAF | 0xF900..=0xFAFF | 0x2F800..=0x2FA1F)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vocab() -> WordPiece {
        let tokens = ["[PAD]", "[UNK]", "[CLS]", "[SEP]", "un", "##aff", "##able", "robot", "##s", ",", "cafe", "!"];
        WordPiece::from_vocab(&tokens.join("\n")).unwrap()
    }

    #[test]
    fn longest_match_first_with_continuations_unknown_words_whole_and_accents_stripped() {
        let wp = vocab();
        assert_eq!(wp.encode("Unaffable robots, CAFÉ!", 32), vec![2, 4, 5, 6, 7, 8, 9, 10, 11, 3]);
        assert_eq!(wp.encode("unaffablex robot", 32), vec![2, 1, 7, 3]);
        assert_eq!(wp.encode("robot robot robot", 4), vec![2, 7, 7, 3]);
    }
}
