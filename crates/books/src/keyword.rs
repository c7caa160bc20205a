//! Okapi BM25 over the catalogue's fields (k1 = 1.2, b = 0.75, the textbook values; not tuned).
//! A book's document is its title and author three times, its subject twice and its
//! description once, so a word in the title outweighs the same word in passing. Words are
//! lower-cased, accents folded, common English function words dropped and plurals reduced.

use std::collections::HashMap;

use unicode_normalization::UnicodeNormalization;

use crate::catalogue::Book;

const K1: f64 = 1.2;
const B: f64 = 0.75;

/// English function words that carry no subject (the common core of the SMART and NLTK lists).
const STOPWORDS: &[&str] = &[
    "a",
    "about",
    "an",
    "and",
    "any",
    "are",
    "as",
    "at",
    "be",
    "book",
    "books",
    "by",
    "can",
    "do",
    "does",
    "for",
    "from",
    "has",
    "have",
    "i",
    "in",
    "into",
    "is",
    "it",
    "its",
    "me",
    "my",
    "of",
    "on",
    "one",
    "or",
    "s",
    "some",
    "something",
    "t",
    "that",
    "the",
    "their",
    "them",
    "there",
    "these",
    "this",
    "those",
    "to",
    "was",
    "were",
    "what",
    "which",
    "who",
    "with",
    "you",
    "your",
];

/// The words BM25 counts in `text`.
pub fn terms(text: &str) -> Vec<String> {
    let folded: String =
        text.nfd().filter(|&c| !unicode_normalization::char::is_combining_mark(c)).collect::<String>().to_lowercase();
    folded.split(|c: char| !c.is_alphanumeric()).filter(|w| !w.is_empty() && !STOPWORDS.contains(w)).map(stem).collect()
}

/// Plural to singular, the S-stemmer of Harman (1991): `-ies` → `-y`, `-es` → `-e`, `-s` → ``,
/// leaving `-aes`, `-eies`, `-oes`, `-ss` and `-us` alone.
fn stem(word: &str) -> String {
    let w = word;
    if w.len() > 4 && w.ends_with("ies") && !w.ends_with("eies") && !w.ends_with("aies") {
        return format!("{}y", &w[..w.len() - 3]);
    }
    if w.len() > 3 && w.ends_with("es") && !(w.ends_with("aes") || w.ends_with("ees") || w.ends_with("oes")) {
        return w[..w.len() - 1].to_string();
    }
    if w.len() > 3 && w.ends_with('s') && !(w.ends_with("us") || w.ends_with("ss")) {
        return w[..w.len() - 1].to_string();
    }
    w.to_string()
}

/// A BM25 index over books.
#[derive(Clone, Debug, Default)]
pub struct Bm25 {
    /// Per book: term → count.
    counts: Vec<HashMap<String, u32>>,
    lengths: Vec<f64>,
    mean_length: f64,
    /// Term → how many books hold it.
    document_frequency: HashMap<String, u32>,
}

fn document(book: &Book) -> Vec<String> {
    // Its year and decade ("1984", "1980s"), so "a novel from the 1980s" matches.
    let mut words = terms(&format!("{} {}s", book.year, book.year.div_euclid(10) * 10));
    for _ in 0..3 {
        words.extend(terms(&book.title));
        words.extend(terms(&book.author));
    }
    for _ in 0..2 {
        words.extend(terms(&book.subject));
    }
    words.extend(terms(&book.description));
    words
}

impl Bm25 {
    /// Indexes the books.
    pub fn new(books: &[Book]) -> Bm25 {
        let mut index = Bm25::default();
        for book in books {
            let words = document(book);
            let mut counts: HashMap<String, u32> = HashMap::new();
            for w in &words {
                *counts.entry(w.clone()).or_default() += 1;
            }
            for term in counts.keys() {
                *index.document_frequency.entry(term.clone()).or_default() += 1;
            }
            index.lengths.push(words.len() as f64);
            index.counts.push(counts);
        }
        index.mean_length = index.lengths.iter().sum::<f64>() / index.lengths.len().max(1) as f64;
        index
    }

    /// The catalogue's own word for a query word it lacks: the closest within the typo
    /// allowance of search engines' "fuzziness: AUTO" (none up to 2 letters, 1 edit up to 5, 2
    /// beyond; a swap of neighbours is one edit), the commonest on a tie. "reinforcment" →
    /// "reinforcement", "behaviour" → "behavior".
    fn nearest_term(&self, term: &str) -> Option<String> {
        let allowed = match term.chars().count() {
            0..=2 => return None,
            3..=5 => 1,
            _ => 2,
        };
        self.document_frequency
            .iter()
            .filter(|(t, _)| t.len().abs_diff(term.len()) <= allowed)
            .map(|(t, &df)| (ferrobot_core::suggest::edit_distance(term, t), std::cmp::Reverse(df), t))
            .filter(|(d, _, _)| *d <= allowed)
            .min()
            .map(|(_, _, t)| t.clone())
    }

    /// Every book's score for the query, in catalogue order (0 where no term matches). A query
    /// word no book has is read as its nearest catalogue word.
    pub fn scores(&self, query: &str) -> Vec<f64> {
        let n = self.counts.len() as f64;
        let mut query_terms: Vec<String> = terms(query)
            .into_iter()
            .filter_map(|t| if self.document_frequency.contains_key(&t) { Some(t) } else { self.nearest_term(&t) })
            .collect();
        query_terms.sort();
        query_terms.dedup();
        self.counts
            .iter()
            .zip(&self.lengths)
            .map(|(counts, &length)| {
                query_terms
                    .iter()
                    .filter_map(|t| {
                        let tf = *counts.get(t)? as f64;
                        let df = self.document_frequency[t] as f64;
                        // The BM25+ style floor (idf ≥ 0) keeps a term in most books from counting against them.
                        let idf = ((n - df + 0.5) / (df + 0.5) + 1.0).ln();
                        Some(idf * tf * (K1 + 1.0) / (tf + K1 * (1.0 - B + B * length / self.mean_length)))
                    })
                    .sum()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terms_fold_case_accents_plurals_and_drop_function_words() {
        assert_eq!(terms("The Libraries of Ögren's robots, and swarms"), ["library", "ogren", "robot", "swarm"]);
        assert_eq!(terms("glasses bus heroes"), ["glasse", "bus", "heroe"]);
    }
}
