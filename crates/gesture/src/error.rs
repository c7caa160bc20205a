//! The crate's one error type.

/// Why a hand frame, a sequence of frames or a configuration was refused. Every variant names
/// the field (and the landmark index) at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GestureError {
    /// `landmarks` (or `worldLandmarks`) does not hold MediaPipe Hands' 21 points.
    #[error(
        "{field}: expected 21 points (MediaPipe Hands' layout: wrist, thumb 1-4, index 5-8, middle 9-12, ring 13-16, pinky 17-20), found {found}"
    )]
    PointCount {
        /// `landmarks` or `worldLandmarks`.
        field: &'static str,
        /// How many points the frame had.
        found: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("{field}[{index}].{axis}: expected a finite number, found {value}")]
    NotFinite {
        /// `landmarks` or `worldLandmarks`.
        field: &'static str,
        /// The landmark's index (0 = wrist … 20 = pinky tip).
        index: usize,
        /// `x`, `y` or `z`.
        axis: &'static str,
        /// The value found.
        value: f64,
    },
    /// The timestamp is NaN or infinite.
    #[error("t: expected a finite time in seconds, found {value}")]
    TimeNotFinite {
        /// The value found.
        value: f64,
    },
    /// A frame is older than the one before it.
    #[error("t: {t_s} s is before the previous frame's {previous_s} s (frames must come in time order)")]
    TimeBackwards {
        /// This frame's time (s).
        t_s: f64,
        /// The previous frame's time (s).
        previous_s: f64,
    },
    /// `handedness` is neither `Left` nor `Right`.
    #[error("handedness: expected \"Left\" or \"Right\", found \"{found}\"")]
    Handedness {
        /// The label found.
        found: String,
    },
    /// A recogniser setting is out of its range.
    #[error("RecognizerConfig.{field}: {problem}, found {value}")]
    Config {
        /// The setting.
        field: &'static str,
        /// What it must be.
        problem: &'static str,
        /// The value found.
        value: f64,
    },
    /// A frame could not be read as JSON (MediaPipe's JS output shape).
    #[error("hand frame JSON: {message}")]
    Json {
        /// serde_json's sentence, with its line and column.
        message: String,
    },
}
