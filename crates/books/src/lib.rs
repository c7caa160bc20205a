//! ferrobot's library of books: a catalogue (title, author, year, subject, description) read
//! from CSV or JSON, sentence embeddings computed in Rust (all-MiniLM-L6-v2, checked against
//! sentence-transformers), BM25, and search by meaning that fuses the two; and reading a book's
//! spine from a wrist camera's picture ([`spine`], [`ocr`]: Tesseract 5 and the catalogue).
//!
//! ```
//! use ferrobot_books::{BookIndex, Catalogue, Mode};
//!
//! let catalogue = Catalogue::bundled()?;
//! assert!(catalogue.len() >= 300);
//! // Keyword search needs no model; `BookIndex::build` with a `SentenceModel` adds meaning.
//! let index = BookIndex::keyword_only(catalogue);
//! let hits = index.search("something by Asimov", None, Mode::Keyword, 5)?;
//! assert!(hits.iter().all(|h| h.book.author.contains("Asimov")));
//! # Ok::<(), ferrobot_books::BooksError>(())
//! ```

mod catalogue;
mod csv;
mod error;
pub mod eval;
mod keyword;
mod minilm;
pub mod ocr;
mod reading;
mod search;
pub mod spine;
mod wordpiece;

pub use catalogue::{Book, CATALOGUE_CSV, COLUMNS, Catalogue};
pub use error::{BooksError, Result};
pub use keyword::{Bm25, terms};
pub use minilm::{DIM, MAX_TOKENS, MODEL_DIR_VAR, SentenceModel, locate};
pub use reading::{ReaderScore, ReadingConfig, ReadingMiss, ReadingReport, run_reading_bench};
pub use search::{BookIndex, CATALOGUE_EMBEDDINGS, Hit, Mode, embeddings_file, read_embeddings_file};
pub use spine::WristCamera;
pub use wordpiece::WordPiece;

/// For tests and checks that may skip without the model: the model when it loads; `None`,
/// after saying why on stderr, when it is missing and `FERROBOT_REQUIRE_MINILM` is not `1`;
/// the error when it is (CI installs the model and sets it).
pub fn model_or_skip() -> Result<Option<std::sync::Arc<SentenceModel>>> {
    match SentenceModel::shared() {
        Ok(model) => Ok(Some(model)),
        Err(e) if std::env::var("FERROBOT_REQUIRE_MINILM").as_deref() != Ok("1") => {
            eprintln!("skipped: {e}");
            Ok(None)
        }
        Err(e) => Err(e),
    }
}
