//! The domain language model: a trigram model over what people say to the robot, built from
//! the task parser's vocabulary and the project's own instruction lists, so that PocketSphinx
//! listens for "put the red cube in the blue bin" and not for the 130 000 words of general
//! English (which it hears, on this task, as "the bully loot").
//!
//! Estimation: absolute discounting with back-off (the discount per order from Ney's
//! n1 / (n1 + 2·n2), at most 0.3), written as an ARPA file; every vocabulary word keeps an add-0.05 unigram so a
//! sentence nobody wrote is still reachable. The corpus is the training side of the
//! instruction lists (`bench.txt`, `paraphrases.txt`), never the held-out ones the speech bench
//! also reports on.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::asr::{LanguageModel, ModelSpec};
use crate::error::{Result, VoiceError};
use crate::spoken::spoken;

/// The instruction lists the model is trained on (the task crate's own, training side).
pub const CORPUS_FILES: [(&str, &str); 2] = [
    ("crates/task/instructions/bench.txt", include_str!("../../task/instructions/bench.txt")),
    ("crates/task/instructions/paraphrases.txt", include_str!("../../task/instructions/paraphrases.txt")),
];

/// Pronunciations (CMU phones) for vocabulary words the CMU dictionary lacks.
const EXTRA_PRONUNCIATIONS: &[(&str, &str)] = &[
    ("leftmost", "L EH F T M OW S T"),
    ("rightmost", "R AY T M OW S T"),
    ("declutter", "D IY K L AH T ER"),
    ("wheres", "W EH R Z"),
    ("recharge", "R IY CH AA R JH"),
    ("organise", "AO R G AH N AY Z"),
    ("colour", "K AH L ER"),
    ("colours", "K AH L ER Z"),
    ("metre", "M IY T ER"),
    ("metres", "M IY T ER Z"),
    ("favour", "F EY V ER"),
    ("lets", "L EH T S"),
    ("id", "AY D"),
];

/// The language-model weight the domain model is decoded with (PocketSphinx's default 6.5
/// leaves more to the acoustics, which espeak-ng's formant voices mislead).
pub const DOMAIN_LANGUAGE_WEIGHT: f64 = 8.0;

/// A built model: the ARPA text, the dictionary for its words, and what was left out.
#[derive(Clone, Debug, PartialEq)]
pub struct DomainModel {
    /// The trigram model, ARPA text.
    pub arpa: String,
    /// The pronouncing dictionary of its words (CMU format).
    pub dict: String,
    /// Its words, sorted.
    pub words: Vec<String>,
    /// Words of the corpus or vocabulary without a pronunciation (typos in the instruction
    /// lists: "kichen"), left out of the model.
    pub dropped: Vec<String>,
    /// Training sentences used (those whose every word has a pronunciation).
    pub sentences: usize,
}

/// The training sentences: every instruction of [`CORPUS_FILES`] (the part before `=>`).
pub fn default_corpus() -> Vec<String> {
    CORPUS_FILES
        .iter()
        .flat_map(|(_, text)| text.lines())
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| l.rsplit_once("=>").map_or(l, |(t, _)| t).trim().to_string())
        .collect()
}

/// Reads a CMU-format dictionary: word → its pronunciations (`the(2)` lines are alternates).
fn read_dict(text: &str) -> BTreeMap<String, Vec<String>> {
    let mut map: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for line in text.lines() {
        let mut parts = line.split_whitespace();
        let Some(head) = parts.next() else { continue };
        let word = head.split('(').next().unwrap_or(head).to_string();
        let phones = parts.collect::<Vec<_>>().join(" ");
        if !phones.is_empty() {
            map.entry(word).or_default().push(phones);
        }
    }
    map
}

/// Builds the model over `sentences` (written forms; turned into spoken words here) and the
/// extra `vocabulary`, with pronunciations from `cmudict` (the CMU dictionary's text).
pub fn build(sentences: &[String], vocabulary: &[&str], cmudict: &str) -> DomainModel {
    let mut dict = read_dict(cmudict);
    for (w, p) in EXTRA_PRONUNCIATIONS {
        dict.entry((*w).to_string()).or_insert_with(|| vec![(*p).to_string()]);
    }
    let mut dropped = BTreeSet::new();
    let mut corpus: Vec<Vec<String>> = Vec::new();
    for s in sentences {
        let words: Vec<String> = spoken(s).split_whitespace().map(str::to_string).collect();
        if words.is_empty() {
            continue;
        }
        let missing: Vec<&String> = words.iter().filter(|w| !dict.contains_key(*w)).collect();
        if missing.is_empty() {
            corpus.push(words);
        } else {
            dropped.extend(missing.into_iter().cloned());
        }
    }
    let mut vocab: BTreeSet<String> = corpus.iter().flatten().cloned().collect();
    for w in vocabulary {
        for part in spoken(w).split_whitespace() {
            if dict.contains_key(part) {
                vocab.insert(part.to_string());
            } else {
                dropped.insert(part.to_string());
            }
        }
    }
    let arpa = arpa(&corpus, &vocab);
    let mut dict_text = String::new();
    for w in &vocab {
        if let Some(prons) = dict.get(w) {
            for (k, p) in prons.iter().enumerate() {
                if k == 0 {
                    let _ = writeln!(dict_text, "{w} {p}");
                } else {
                    let _ = writeln!(dict_text, "{w}({}) {p}", k + 1);
                }
            }
        }
    }
    DomainModel {
        arpa,
        dict: dict_text,
        words: vocab.into_iter().collect(),
        dropped: dropped.into_iter().collect(),
        sentences: corpus.len(),
    }
}

type Gram = Vec<String>;

/// The ARPA text of a back-off trigram model over `corpus` with every word of `vocab`.
fn arpa(corpus: &[Vec<String>], vocab: &BTreeSet<String>) -> String {
    const ORDER: usize = 3;
    let mut counts: Vec<BTreeMap<Gram, f64>> = vec![BTreeMap::new(); ORDER + 1];
    for s in corpus {
        let mut toks = vec!["<s>".to_string()];
        toks.extend(s.iter().cloned());
        toks.push("</s>".to_string());
        for (n, table) in counts.iter_mut().enumerate().skip(1) {
            for w in toks.windows(n) {
                *table.entry(w.to_vec()).or_insert(0.0) += 1.0;
            }
        }
    }
    // Unigrams: add-k over the vocabulary and </s>; <s> is never predicted.
    let mut uni: BTreeMap<Gram, f64> = BTreeMap::new();
    let words: Vec<String> = vocab.iter().cloned().chain(["</s>".to_string()]).collect();
    let total: f64 = words.iter().map(|w| counts[1].get(&vec![w.clone()]).copied().unwrap_or(0.0)).sum();
    // Measured on six bench.txt lines × 18 voice/speed pairs: add-0.05 unigrams and discounts
    // at most 0.3 gave WER 0.355 against 0.370 for add-½ and 0.9 (the acoustics dominate).
    let k = 0.05;
    let dmax = 0.3;
    for w in &words {
        let c = counts[1].get(&vec![w.clone()]).copied().unwrap_or(0.0);
        uni.insert(vec![w.clone()], (c + k) / (total + k * words.len() as f64));
    }
    let mut probs: Vec<BTreeMap<Gram, f64>> = vec![BTreeMap::new(), uni];
    let mut backoff: Vec<BTreeMap<Gram, f64>> = vec![BTreeMap::new(); ORDER + 1];
    for n in 2..=ORDER {
        let n1 = counts[n].values().filter(|c| **c == 1.0).count() as f64;
        let n2 = counts[n].values().filter(|c| **c == 2.0).count() as f64;
        let d = if n1 + 2.0 * n2 > 0.0 { (n1 / (n1 + 2.0 * n2)).clamp(0.05, dmax) } else { 0.5 };
        let mut history_total: BTreeMap<Gram, f64> = BTreeMap::new();
        for (g, c) in &counts[n] {
            *history_total.entry(g[..n - 1].to_vec()).or_insert(0.0) += c;
        }
        let mut p: BTreeMap<Gram, f64> = BTreeMap::new();
        for (g, c) in &counts[n] {
            p.insert(g.clone(), (c - d) / history_total[&g[..n - 1]]);
        }
        // Back-off weights of the histories (order n − 1), so each history's row sums to 1.
        let mut seen_mass: BTreeMap<Gram, (f64, f64)> = BTreeMap::new();
        for (g, pr) in &p {
            let lower = lower_prob(&probs, &backoff, &g[1..]);
            let e = seen_mass.entry(g[..n - 1].to_vec()).or_insert((0.0, 0.0));
            e.0 += pr;
            e.1 += lower;
        }
        for (h, (seen, lower)) in seen_mass {
            let bo = (1.0 - seen) / (1.0 - lower).max(1e-9);
            backoff[n - 1].insert(h, bo.max(1e-9));
        }
        probs.push(p);
    }
    let mut out = String::from("\\data\\\n");
    let sizes = [0, probs[1].len() + 1, probs[2].len(), probs[3].len()];
    for (n, size) in sizes.iter().enumerate().skip(1) {
        let _ = writeln!(out, "ngram {n}={size}");
    }
    for n in 1..=ORDER {
        let _ = writeln!(out, "\n\\{n}-grams:");
        if n == 1 {
            let bo = backoff[1].get(&vec!["<s>".to_string()]).copied().unwrap_or(1.0);
            let _ = writeln!(out, "-99.0000 <s> {:.4}", bo.log10());
        }
        for (g, pr) in &probs[n] {
            let _ = write!(out, "{:.4} {}", pr.log10(), g.join(" "));
            if n < ORDER {
                let bo = backoff[n].get(g).copied().unwrap_or(1.0);
                let _ = write!(out, " {:.4}", bo.log10());
            }
            out.push('\n');
        }
    }
    out.push_str("\n\\end\\\n");
    out
}

/// P(w | h) of the model built so far (orders below the one being estimated), backing off.
fn lower_prob(probs: &[BTreeMap<Gram, f64>], backoff: &[BTreeMap<Gram, f64>], g: &[String]) -> f64 {
    let n = g.len();
    if let Some(p) = probs.get(n).and_then(|m| m.get(g)) {
        return *p;
    }
    if n == 1 {
        return 1e-9;
    }
    let bo = backoff[n - 1].get(&g[..n - 1]).copied().unwrap_or(1.0);
    bo * lower_prob(probs, backoff, &g[1..])
}

/// Builds the domain model from [`default_corpus`] and the parser's [`ferrobot_task::known_words`],
/// writes it to `dir` (created) and returns the decoder spec for it with the model.
pub fn domain_spec(dir: &Path) -> Result<(ModelSpec, DomainModel)> {
    let general = ModelSpec::general()?;
    let cmudict = std::fs::read_to_string(&general.dict)
        .map_err(|e| VoiceError::Io { path: general.dict.clone(), reason: e.to_string() })?;
    let model = build(&default_corpus(), &ferrobot_task::known_words(), &cmudict);
    std::fs::create_dir_all(dir).map_err(|e| VoiceError::Io { path: dir.to_path_buf(), reason: e.to_string() })?;
    let write = |name: &str, text: &str| -> Result<PathBuf> {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(|e| VoiceError::Io { path: p.clone(), reason: e.to_string() })?;
        Ok(p)
    };
    let lm = write("domain.arpa", &model.arpa)?;
    let dict = write("domain.dict", &model.dict)?;
    let spec = ModelSpec {
        hmm: general.hmm,
        dict,
        language: LanguageModel::Ngram(lm),
        language_weight: DOMAIN_LANGUAGE_WEIGHT,
    };
    Ok((spec, model))
}
