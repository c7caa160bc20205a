//! Why a recording could not be written or read.

/// A recording that could not be written or read. Every variant says what and where.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[non_exhaustive]
pub enum RecordError {
    /// The MCAP writer failed (usually the file system underneath it: disk full, file removed).
    #[error("writing the recording: {reason}")]
    Write {
        /// What the writer said.
        reason: String,
    },
    /// The bytes are not a complete, valid MCAP file.
    #[error("{reason} (at record {record}; is the file truncated or not an MCAP recording?)")]
    Read {
        /// What is wrong.
        reason: String,
        /// How many records were read before it (0: the header itself).
        record: usize,
    },
    /// A message on a ferrobot channel does not decode as its schema says.
    #[error("message {sequence} on {topic} does not decode: {reason}")]
    Decode {
        /// The channel's topic.
        topic: String,
        /// The message's sequence number on its channel.
        sequence: u32,
        /// What the decoder said.
        reason: String,
    },
}

/// Results of this crate.
pub type Result<T> = std::result::Result<T, RecordError>;

impl RecordError {
    pub(crate) fn write(error: mcap::McapError) -> RecordError {
        RecordError::Write { reason: error.to_string() }
    }
}
