//! Search by meaning: exact cosine over the sentence embeddings (320 books: a scan is
//! microseconds, so no approximate index), BM25 over the words, and the two fused by
//! reciprocal-rank fusion (Cormack, Clarke and Büttcher 2009; k = 60, the paper's value).

use std::str::FromStr;

use serde::Serialize;

use crate::catalogue::{Book, Catalogue};
use crate::error::{BooksError, Result};
use crate::keyword::Bm25;
use crate::minilm::{DIM, SentenceModel};

/// Reciprocal-rank fusion's constant.
const RRF_K: f64 = 60.0;

/// How to rank.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Cosine between the query's and the books' sentence embeddings.
    Embedding,
    /// BM25 over title, author, subject and description.
    Keyword,
    /// Both, fused by reciprocal rank.
    Hybrid,
}

impl Mode {
    /// Every mode, in the order reports list them.
    pub const ALL: [Mode; 3] = [Mode::Embedding, Mode::Keyword, Mode::Hybrid];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Embedding => "embedding",
            Mode::Keyword => "keyword",
            Mode::Hybrid => "hybrid",
        }
    }
}

impl FromStr for Mode {
    type Err = BooksError;
    fn from_str(s: &str) -> Result<Mode> {
        Mode::ALL.into_iter().find(|m| m.name() == s).ok_or_else(|| {
            BooksError::Invalid(format!("unknown search mode `{s}` (known: embedding, keyword, hybrid)"))
        })
    }
}

/// One book found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Hit {
    /// The book.
    pub book: Book,
    /// The ranking's score (cosine, BM25 or fused; higher is better).
    pub score: f64,
    /// Cosine with the query, when embeddings were used.
    pub cosine: Option<f64>,
    /// BM25 score (0 when no word matched).
    pub bm25: f64,
}

/// The catalogue with its keyword index and, when the model ran, the books' embeddings.
#[derive(Clone, Debug)]
pub struct BookIndex {
    catalogue: Catalogue,
    bm25: Bm25,
    embeddings: Option<Vec<Vec<f32>>>,
}

impl BookIndex {
    /// An index that can only search by keyword.
    pub fn keyword_only(catalogue: Catalogue) -> BookIndex {
        let bm25 = Bm25::new(catalogue.books());
        BookIndex { catalogue, bm25, embeddings: None }
    }

    /// Embeds every book with the model (on every core).
    pub fn build(catalogue: Catalogue, model: &SentenceModel) -> BookIndex {
        let texts: Vec<String> = catalogue.books().iter().map(Book::embedding_text).collect();
        let embeddings = model.embed_all(&texts);
        BookIndex { embeddings: Some(embeddings), ..BookIndex::keyword_only(catalogue) }
    }

    /// An index from embeddings computed before (one per book, in catalogue order).
    pub fn with_embeddings(catalogue: Catalogue, embeddings: Vec<Vec<f32>>) -> Result<BookIndex> {
        if embeddings.len() != catalogue.len() || embeddings.iter().any(|e| e.len() != DIM) {
            return Err(BooksError::Invalid(format!(
                "{} embeddings for {} books (each {DIM} long)",
                embeddings.len(),
                catalogue.len()
            )));
        }
        Ok(BookIndex { embeddings: Some(embeddings), ..BookIndex::keyword_only(catalogue) })
    }

    /// The catalogue.
    pub fn catalogue(&self) -> &Catalogue {
        &self.catalogue
    }

    /// Whether embedding search is possible.
    pub fn has_embeddings(&self) -> bool {
        self.embeddings.is_some()
    }

    /// The books' embeddings, in catalogue order.
    pub fn embeddings(&self) -> Option<&[Vec<f32>]> {
        self.embeddings.as_deref()
    }

    /// The `k` best books for `query`. Embedding and hybrid modes need the query's embedding
    /// (from the same model the books were embedded with).
    pub fn search(&self, query: &str, query_embedding: Option<&[f32]>, mode: Mode, k: usize) -> Result<Vec<Hit>> {
        let bm25 = self.bm25.scores(query);
        let cosine: Option<Vec<f64>> = match (mode, &self.embeddings, query_embedding) {
            (Mode::Keyword, _, _) => None,
            (_, Some(books), Some(q)) => {
                Some(books.iter().map(|b| b.iter().zip(q).map(|(x, y)| (x * y) as f64).sum()).collect())
            }
            (_, None, _) => {
                return Err(BooksError::Invalid(format!(
                    "{} search needs the books' embeddings (the sentence model has not run)",
                    mode.name()
                )));
            }
            (_, _, None) => {
                return Err(BooksError::Invalid(format!("{} search needs the query's embedding", mode.name())));
            }
        };
        let score: Vec<f64> = match (mode, &cosine) {
            (Mode::Embedding, Some(c)) => c.clone(),
            (Mode::Hybrid, Some(c)) => {
                let dense = ranks(c, |_| true);
                let sparse = ranks(&bm25, |s| s > 0.0);
                dense
                    .iter()
                    .zip(&sparse)
                    .map(|(d, s)| {
                        d.map_or(0.0, |r| 1.0 / (RRF_K + r as f64)) + s.map_or(0.0, |r| 1.0 / (RRF_K + r as f64))
                    })
                    .collect()
            }
            _ => bm25.clone(),
        };
        let mut order: Vec<usize> = (0..score.len()).filter(|&i| mode != Mode::Keyword || bm25[i] > 0.0).collect();
        // Ties keep catalogue order, so the same query always lists the same books.
        order.sort_by(|&a, &b| score[b].total_cmp(&score[a]).then(a.cmp(&b)));
        Ok(order
            .into_iter()
            .take(k)
            .map(|i| Hit {
                book: self.catalogue.books()[i].clone(),
                score: score[i],
                cosine: cosine.as_ref().map(|c| c[i]),
                bm25: bm25[i],
            })
            .collect())
    }
}

/// Each item's 1-based rank by score, best first (ties by position); `None` where `counts` says
/// the item is not in the ranking at all.
fn ranks(score: &[f64], counts: impl Fn(f64) -> bool) -> Vec<Option<usize>> {
    let mut order: Vec<usize> = (0..score.len()).filter(|&i| counts(score[i])).collect();
    order.sort_by(|&a, &b| score[b].total_cmp(&score[a]).then(a.cmp(&b)));
    let mut rank = vec![None; score.len()];
    for (r, i) in order.into_iter().enumerate() {
        rank[i] = Some(r + 1);
    }
    rank
}

/// The bundled catalogue's embeddings, computed by this encoder (`ferrobot books embed`) and
/// shipped so that a server, a test or a task does not spend the minute of CPU that embedding
/// 320 paragraphs takes on a small machine. Stamped with the SHA-256 of the catalogue they were
/// computed from: an edited catalogue makes them stale, and they are then not used.
pub const CATALOGUE_EMBEDDINGS: &[u8] = include_bytes!("../data/catalogue.embeddings");

const MAGIC: &[u8; 8] = b"FRBEMB01";

/// The embeddings file for `catalogue_csv`: magic, dimension and count (u32 LE), the
/// catalogue's SHA-256, then each book's values (f32 LE) in catalogue order.
pub fn embeddings_file(catalogue_csv: &str, embeddings: &[Vec<f32>]) -> Vec<u8> {
    use sha2::Digest;
    let mut out = MAGIC.to_vec();
    out.extend_from_slice(&(DIM as u32).to_le_bytes());
    out.extend_from_slice(&(embeddings.len() as u32).to_le_bytes());
    out.extend_from_slice(&sha2::Sha256::digest(catalogue_csv.as_bytes()));
    for e in embeddings {
        e.iter().for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
    }
    out
}

/// Reads an embeddings file written for `catalogue_csv`; `None` when it is missing, malformed
/// or for another catalogue.
pub fn read_embeddings_file(bytes: &[u8], catalogue_csv: &str) -> Option<Vec<Vec<f32>>> {
    use sha2::Digest;
    let header = 8 + 4 + 4 + 32;
    if bytes.len() < header || &bytes[..8] != MAGIC {
        return None;
    }
    let u32_at = |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]) as usize;
    let (dim, count) = (u32_at(8), u32_at(12));
    if dim != DIM || bytes[16..48] != sha2::Sha256::digest(catalogue_csv.as_bytes())[..] {
        return None;
    }
    let data = &bytes[header..];
    if data.len() != count * dim * 4 {
        return None;
    }
    let values: Vec<f32> = data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    Some(values.chunks_exact(dim).map(<[f32]>::to_vec).collect())
}

impl BookIndex {
    /// The bundled catalogue's index: with the shipped embeddings when they are this
    /// catalogue's, else embedded by `model`, else keyword only.
    pub fn bundled(model: Option<&SentenceModel>) -> Result<BookIndex> {
        let catalogue = Catalogue::bundled()?;
        match (read_embeddings_file(CATALOGUE_EMBEDDINGS, crate::catalogue::CATALOGUE_CSV), model) {
            (Some(embeddings), _) => BookIndex::with_embeddings(catalogue, embeddings),
            (None, Some(model)) => Ok(BookIndex::build(catalogue, model)),
            (None, None) => Ok(BookIndex::keyword_only(catalogue)),
        }
    }
}
