//! The one error type of ferrobot-voice.

use std::path::PathBuf;

/// What went wrong in speech: bad audio (with where in the file), a missing library or model
/// (with what to install), or an engine that refused.
#[derive(Debug, thiserror::Error)]
pub enum VoiceError {
    /// The bytes are not audio this crate reads; `at` is the byte offset of the problem.
    #[error("audio: {message} (at byte {at})")]
    BadAudio {
        /// What is wrong.
        message: String,
        /// Byte offset in the upload.
        at: usize,
    },
    /// The audio reads, but it is not something to recognize (silent, too long, clipped, …).
    #[error("audio: {0}")]
    Unusable(String),
    /// A shared library could not be opened or lacks a symbol.
    #[error("{library} could not be loaded ({reason}); install it with `apt-get install {package}`")]
    Library {
        /// The library's file name.
        library: &'static str,
        /// The Debian package that ships it.
        package: &'static str,
        /// What the loader said.
        reason: String,
    },
    /// A model file or folder is missing.
    #[error("speech model {path}: {reason}")]
    Model {
        /// Where it was looked for.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The engine refused a call (espeak-ng or PocketSphinx returned an error).
    #[error("{engine}: {message}")]
    Engine {
        /// `espeak-ng` or `PocketSphinx`.
        engine: &'static str,
        /// What failed.
        message: String,
    },
    /// A voice, rate or other setting out of range.
    #[error("{0}")]
    Setting(String),
    /// Reading or writing a file.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        reason: String,
    },
}

/// Results of this crate.
pub type Result<T> = std::result::Result<T, VoiceError>;
