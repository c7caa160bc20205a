//! The crate's one error type.

/// What can go wrong in perception; every variant names the offending input.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum PerceptionError {
    /// A numeric parameter is out of its valid range (e.g. RDP epsilon ≤ 0, DBSCAN eps ≤ 0).
    #[error("invalid parameter `{field}` = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        field: &'static str,
        /// The value given.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// A colour name that the palette does not know.
    #[error("unknown colour `{name}` (known: {known})")]
    UnknownColor {
        /// The name given.
        name: String,
        /// The names that are known, comma-separated.
        known: String,
    },
    /// An image buffer whose length does not match its width and height.
    #[error("image buffer of {len} bytes does not match {width} × {height} × 3")]
    ImageSize {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Length of the buffer given.
        len: usize,
    },
    /// Not enough points for a fit.
    #[error("{what} needs at least {needed} points, got {got}")]
    TooFewPoints {
        /// The fit.
        what: &'static str,
        /// Minimum number of points.
        needed: usize,
        /// Number given.
        got: usize,
    },
    /// The points are degenerate for the fit (collinear for a circle, coincident for a line).
    #[error("{what}: degenerate input ({reason})")]
    Degenerate {
        /// The fit.
        what: &'static str,
        /// What is degenerate.
        reason: &'static str,
    },
    /// A benchmark scene could not be built (the `bench` feature's simulator scenes).
    #[error("{reason}")]
    BenchScene {
        /// What failed, and the simulator's answer.
        reason: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, PerceptionError>;

pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(PerceptionError::InvalidParameter { field, value, reason: "must be finite and > 0" })
    }
}
