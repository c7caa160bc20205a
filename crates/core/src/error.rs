use std::path::PathBuf;

/// Everything that can go wrong in `ferrobot-core`. Every variant says where.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CoreError {
    /// A file could not be opened or read.
    // The reason is part of the message and deliberately not a `#[source]`: error chains
    // printed with `{:#}` would otherwise say it twice.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        reason: std::io::Error,
    },
    /// A line of a text format did not hold what the format requires.
    #[error("{path}:{line}: expected {expected}, found `{found}`")]
    Syntax {
        /// The file (or `<string>` for in-memory input).
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What the format requires at this place.
        expected: String,
        /// What was there instead (shortened).
        found: String,
    },
    /// A map cell holds a character the format does not define.
    #[error("{path}:{line}:{column}: unknown terrain `{ch}` ({allowed})")]
    Terrain {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The character found.
        ch: char,
        /// The characters this format allows.
        allowed: &'static str,
    },
    /// A value is out of its allowed range or inconsistent with the rest of the input.
    #[error("{path}:{line}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line number (0 when the problem is not tied to a line).
        line: usize,
        /// What is wrong, in a sentence.
        message: String,
    },
    /// An image could not be decoded or encoded.
    #[error("{path}: image: {message}")]
    Image {
        /// The file.
        path: PathBuf,
        /// The decoder's reason.
        message: String,
    },
    /// A query asked for a cell outside the map.
    #[error("cell ({x}, {y}) is outside the {width}×{height} map")]
    OutOfBounds {
        /// Column.
        x: i64,
        /// Row.
        y: i64,
        /// Map width in cells.
        width: usize,
        /// Map height in cells.
        height: usize,
    },
    /// A graph refers to a node it does not define.
    #[error("{path}:{line}: unknown node `{node}`")]
    UnknownNode {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The name used.
        node: String,
    },
    /// A hardware adapter refused or failed a request.
    #[error("{device}: {message}")]
    Hardware {
        /// Which device (e.g. `drive base`).
        device: &'static str,
        /// What happened.
        message: String,
    },
    /// A manipulator could not pick or place: the message is the robot's own reason.
    #[error("{message}")]
    Manipulation {
        /// How far the target was from the arm's base when it was out of reach (m); `None`
        /// for every other reason (not graspable, too heavy, occupied spot, …).
        out_of_reach_m: Option<f64>,
        /// The robot's reason, as it says it.
        message: String,
    },
    /// A picture could not be encoded: the message is the encoder's own reason.
    #[error("{message}")]
    Encode {
        /// `GIF`, `PNG`.
        format: &'static str,
        /// The encoder's reason.
        message: String,
    },
    /// A robot lacks what a request needs (a `Capability` of the robot seam).
    #[error("robot `{robot}` has no {capability}")]
    Unsupported {
        /// The robot's name.
        robot: String,
        /// What it lacks, in words (`arm`, `overhead camera`, …).
        capability: String,
    },
    /// A name that is none of the known object kinds (the scene module's `ObjectKind`).
    #[error("unknown object kind `{kind}` (expected ball, kettlebell, cube, box, block, book or dumbbell)")]
    UnknownObjectKind {
        /// The name as given (shortened).
        kind: String,
    },
}

/// Shorthand for results in this crate.
pub type Result<T, E = CoreError> = std::result::Result<T, E>;

/// Shortens user input quoted in an error so one bad line can't flood a terminal.
pub(crate) fn shorten(text: &str) -> String {
    const MAX: usize = 60;
    let mut out: String = text.chars().take(MAX).collect();
    if text.chars().count() > MAX {
        out.push('…');
    }
    out
}
