//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong while calibrating or reading a calibration file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CalibError {
    /// A solver was given fewer views, stations or readings than it needs.
    #[error("{what}: needs at least {needed} {unit}, got {got}")]
    TooFewViews {
        /// The step that refused ("camera calibration", "hand-eye", …).
        what: &'static str,
        /// The minimum it needs.
        needed: usize,
        /// What it got.
        got: usize,
        /// What is counted ("views", "stations", "readings").
        unit: &'static str,
    },
    /// The input has enough items but they do not determine the answer.
    #[error("{what}: degenerate input: {reason}")]
    Degenerate {
        /// The step that refused.
        what: &'static str,
        /// Why, in a sentence.
        reason: String,
    },
    /// Two inputs that must pair up item by item have different lengths.
    #[error("{what}: {left_name} has {left} items but {right_name} has {right}")]
    LengthMismatch {
        /// The step that refused.
        what: &'static str,
        /// Name of the first input.
        left_name: &'static str,
        /// Its length.
        left: usize,
        /// Name of the second input.
        right_name: &'static str,
        /// Its length.
        right: usize,
    },
    /// The corner detector did not find the whole checkerboard in an image.
    #[error("view {view}: checkerboard not found: {reason}")]
    BoardNotFound {
        /// Index of the image.
        view: usize,
        /// What failed.
        reason: String,
    },
    /// A parameter is out of its valid range (a setting, or a value read from a file).
    #[error("{field}: {reason}")]
    InvalidParameter {
        /// The parameter's name (`noise_px`, `camera.fx`, …).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A calibration file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A calibration file is not valid JSON for [`CalibrationFile`](crate::CalibrationFile).
    #[error("{}: line {line}, column {column}: {message}", path.display())]
    Parse {
        /// The file (or the source name given to the parser).
        path: PathBuf,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// serde's sentence (it names the missing or unknown field).
        message: String,
    },
    /// A calibration file parses but one of its fields holds an impossible value.
    #[error("{}: field `{field}`: {reason}", path.display())]
    Field {
        /// The file.
        path: PathBuf,
        /// Dotted path of the field (`camera.fx`, `hand_eye.rotation_xyzw`).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// The crate's result type.
pub type Result<T, E = CalibError> = std::result::Result<T, E>;
