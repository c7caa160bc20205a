//! Search quality against a labelled query set: recall@1, recall@5 and mean reciprocal rank
//! per mode, by kind of query, with every miss listed. A query counts as found at k when any of
//! its relevant books is among the first k.
//!
//! Query files are CSV with the columns `id,query,relevant,kind`; `relevant` holds book ids
//! separated by spaces. Every fifth query (the 5th, 10th, …) is the held-out split, kept aside
//! until the end; the rest is the development split.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use crate::catalogue::Catalogue;
use crate::csv;
use crate::error::{BooksError, Result};
use crate::minilm::SentenceModel;
use crate::search::{BookIndex, Mode};

/// The bundled query set (written before the search was tuned; see `data/SOURCE.txt`).
pub const QUERIES_CSV: &str = include_str!("../data/queries.csv");

/// One labelled query.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Query {
    /// Its id.
    pub id: String,
    /// What a person typed.
    pub query: String,
    /// The books that answer it.
    pub relevant: Vec<String>,
    /// What kind of request it is ("subject", "author", "paraphrase", …).
    pub kind: String,
    /// Its 1-based position in the file (every fifth is held out).
    pub number: usize,
}

/// Which part of the query set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// Four queries in five: the ones looked at while building.
    Dev,
    /// Every fifth query, looked at only at the end.
    Holdout,
    /// Both.
    All,
}

impl Split {
    /// Whether the query belongs to this split.
    pub fn holds(self, q: &Query) -> bool {
        match self {
            Split::Dev => q.number % 5 != 0,
            Split::Holdout => q.number % 5 == 0,
            Split::All => true,
        }
    }

    /// Reads `dev`, `holdout` or `all`.
    pub fn parse(s: &str) -> Result<Split> {
        match s {
            "dev" => Ok(Split::Dev),
            "holdout" => Ok(Split::Holdout),
            "all" => Ok(Split::All),
            _ => Err(BooksError::Invalid(format!("unknown split `{s}` (known: dev, holdout, all)"))),
        }
    }
}

/// Reads a query file, checking that every relevant id is in the catalogue.
pub fn load_queries(text: &str, path: &Path, catalogue: &Catalogue) -> Result<Vec<Query>> {
    let bad = |line: usize, message: String| BooksError::Parse { path: path.to_path_buf(), line, message };
    let records = csv::records(text).map_err(|(line, m)| bad(line, m))?;
    let Some((header, rows)) = records.split_first() else {
        return Err(bad(1, "empty: the first line is `id,query,relevant,kind`".into()));
    };
    if header.fields != ["id", "query", "relevant", "kind"] {
        return Err(bad(
            header.line,
            format!("the header is `{}`, expected `id,query,relevant,kind`", header.fields.join(",")),
        ));
    }
    let mut out: Vec<Query> = Vec::new();
    for (i, row) in rows.iter().enumerate() {
        let [id, query, relevant, kind] = row.fields.as_slice() else {
            return Err(bad(row.line, format!("{} fields, expected 4", row.fields.len())));
        };
        if query.trim().is_empty() {
            return Err(bad(row.line, "`query` is empty".into()));
        }
        let relevant: Vec<String> = relevant.split_whitespace().map(str::to_string).collect();
        if relevant.is_empty() {
            return Err(bad(row.line, "`relevant` names no book".into()));
        }
        if let Some(unknown) = relevant.iter().find(|r| catalogue.get(r).is_none()) {
            return Err(bad(row.line, format!("`relevant`: no book `{unknown}` in the catalogue")));
        }
        if out.iter().any(|q| q.id == *id) {
            return Err(bad(row.line, format!("`id` `{id}` repeats")));
        }
        out.push(Query { id: id.clone(), query: query.clone(), relevant, kind: kind.clone(), number: i + 1 });
    }
    Ok(out)
}

/// A query the mode did not answer at rank 1.
#[derive(Clone, Debug, Serialize)]
pub struct Miss {
    /// The query's id.
    pub id: String,
    /// Its text.
    pub query: String,
    /// The books that answer it.
    pub relevant: Vec<String>,
    /// What came first, with its title.
    pub first: Option<(String, String)>,
    /// Rank of the best relevant book (1-based), when in the first 20.
    pub rank: Option<usize>,
}

/// One mode's figures.
#[derive(Clone, Debug, Serialize)]
pub struct ModeScore {
    /// The mode.
    pub mode: Mode,
    /// Queries scored.
    pub queries: usize,
    /// Share answered at rank 1.
    pub recall_at_1: f64,
    /// Share answered in the first five.
    pub recall_at_5: f64,
    /// Mean of 1/rank (0 beyond rank 20).
    pub mrr: f64,
    /// Mean time to rank one query (ms), its embedding excluded.
    pub rank_ms: f64,
    /// Recall@1 by kind of query: (queries, recall@1).
    pub by_kind: BTreeMap<String, (usize, f64)>,
    /// The queries missed at rank 1.
    pub misses: Vec<Miss>,
}

/// What [`evaluate`] measured.
#[derive(Clone, Debug, Serialize)]
pub struct Evaluation {
    /// Which split.
    pub split: Split,
    /// Per mode.
    pub modes: Vec<ModeScore>,
    /// Mean time to embed one query (ms), when the model ran.
    pub embed_ms: Option<f64>,
}

/// Scores each mode on the split's queries. Modes that need embeddings are skipped without a
/// model.
pub fn evaluate(
    index: &BookIndex,
    model: Option<&SentenceModel>,
    queries: &[Query],
    split: Split,
) -> Result<Evaluation> {
    let queries: Vec<&Query> = queries.iter().filter(|q| split.holds(q)).collect();
    let started = Instant::now();
    let embeddings: Option<Vec<Vec<f32>>> = model.map(|m| queries.iter().map(|q| m.embed(&q.query)).collect());
    let embed_ms = model.map(|_| started.elapsed().as_secs_f64() * 1e3 / queries.len().max(1) as f64);
    let mut modes = Vec::new();
    for mode in Mode::ALL {
        if mode != Mode::Keyword && (embeddings.is_none() || !index.has_embeddings()) {
            continue;
        }
        let mut found1 = 0;
        let mut found5 = 0;
        let mut mrr = 0.0;
        let mut kinds: BTreeMap<String, (usize, usize)> = BTreeMap::new();
        let mut misses = Vec::new();
        let started = Instant::now();
        for (i, q) in queries.iter().enumerate() {
            let embedding = embeddings.as_ref().map(|e| e[i].as_slice());
            let hits = index.search(&q.query, embedding, mode, 20)?;
            let rank = hits.iter().position(|h| q.relevant.contains(&h.book.id)).map(|r| r + 1);
            let kind = kinds.entry(q.kind.clone()).or_default();
            kind.0 += 1;
            if rank == Some(1) {
                found1 += 1;
                kind.1 += 1;
            } else {
                misses.push(Miss {
                    id: q.id.clone(),
                    query: q.query.clone(),
                    relevant: q.relevant.clone(),
                    first: hits.first().map(|h| (h.book.id.clone(), h.book.title.clone())),
                    rank,
                });
            }
            if rank.is_some_and(|r| r <= 5) {
                found5 += 1;
            }
            mrr += rank.map_or(0.0, |r| 1.0 / r as f64);
        }
        let n = queries.len().max(1) as f64;
        modes.push(ModeScore {
            mode,
            queries: queries.len(),
            recall_at_1: found1 as f64 / n,
            recall_at_5: found5 as f64 / n,
            mrr: mrr / n,
            rank_ms: started.elapsed().as_secs_f64() * 1e3 / n,
            by_kind: kinds.into_iter().map(|(k, (n, f))| (k, (n, f as f64 / n as f64))).collect(),
            misses,
        });
    }
    Ok(Evaluation { split, modes, embed_ms })
}
