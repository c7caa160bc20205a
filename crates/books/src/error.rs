//! The crate's one error type.

use std::path::PathBuf;

/// Why a catalogue, a query set or the sentence model could not be loaded or used. Every
/// variant says where.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BooksError {
    /// A file could not be read.
    #[error("cannot read {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A catalogue or query file is malformed: the file, its 1-based line and the field.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file (`<input>` for text that came from no file).
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong, naming the field.
        message: String,
    },
    /// The sentence model is missing or its files are not all-MiniLM-L6-v2's.
    #[error("sentence model: {0}")]
    Model(String),
    /// Tesseract is missing or failed.
    #[error("ocr: {0}")]
    Ocr(String),
    /// A book or query does not fit (an unknown id, an empty catalogue).
    #[error("{0}")]
    Invalid(String),
}

/// The crate's result type.
pub type Result<T, E = BooksError> = std::result::Result<T, E>;
