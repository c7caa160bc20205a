//! The crate's one error type.

/// Why a kinematics request could not be served. Every variant says which input and where.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum KinError {
    /// A file could not be read at all.
    #[error("{path}: cannot read file: {message}")]
    Io {
        /// The file that was asked for.
        path: String,
        /// What the operating system said.
        message: String,
    },
    /// The URDF text is not valid URDF (XML syntax, a missing attribute, a malformed vector);
    /// XML syntax errors carry their `line:column` in the message.
    #[error("{source_name}: URDF does not parse: {message}")]
    UrdfParse {
        /// The file (or `<string>`) the URDF came from.
        source_name: String,
        /// What `urdf-rs` reported.
        message: String,
    },
    /// A link named by the caller or by a joint is not in the URDF.
    #[error("{source_name}: no link named `{link}` (links: {available})")]
    UnknownLink {
        /// The file the URDF came from.
        source_name: String,
        /// The link that was asked for.
        link: String,
        /// The links the URDF does have, comma separated.
        available: String,
    },
    /// The URDF's joints do not form a tree with one root link.
    #[error("{source_name}: {message}")]
    BadTree {
        /// The file the URDF came from.
        source_name: String,
        /// What is wrong with the tree (no root, several roots, a link with two parents).
        message: String,
    },
    /// No tip link was named and the tree has several leaves, so the chain is ambiguous.
    #[error("{source_name}: the tree has several end links ({leaves}); name the tip link")]
    AmbiguousTip {
        /// The file the URDF came from.
        source_name: String,
        /// The leaf links, comma separated.
        leaves: String,
    },
    /// A joint on the chain has a type this crate does not model.
    #[error(
        "{source_name}: joint `{joint}` has type `{kind}`; only fixed, revolute, continuous and prismatic joints are supported"
    )]
    UnsupportedJoint {
        /// The file the URDF came from.
        source_name: String,
        /// The joint's name.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A movable joint has a zero or non-finite axis.
    #[error("{source_name}: joint `{joint}` has axis {axis:?}, which has no direction")]
    BadAxis {
        /// The file the URDF came from.
        source_name: String,
        /// The joint's name.
        joint: String,
        /// The axis as written.
        axis: [f64; 3],
    },
    /// A joint's lower limit is above its upper limit, or a limit is NaN.
    #[error("{source_name}: joint `{joint}` has limits lower={lower} > upper={upper}")]
    BadLimits {
        /// The file the URDF came from.
        source_name: String,
        /// The joint's name.
        joint: String,
        /// The lower limit (rad or m).
        lower: f64,
        /// The upper limit (rad or m).
        upper: f64,
    },
    /// A revolute or prismatic joint has no `<limit>` element, which URDF requires for them.
    #[error(
        "{source_name}: joint `{joint}` is {kind} but has no <limit lower upper effort velocity>; use type=\"continuous\" for an unlimited revolute joint"
    )]
    MissingLimit {
        /// The file the URDF came from.
        source_name: String,
        /// The joint's name.
        joint: String,
        /// Its URDF type.
        kind: &'static str,
    },
    /// A joint vector has the wrong number of entries for the chain.
    #[error("joint vector has {found} values but the chain {base} -> {tip} has {expected} movable joints ({names})")]
    JointCount {
        /// How many the chain needs.
        expected: usize,
        /// How many were given.
        found: usize,
        /// The chain's base link.
        base: String,
        /// The chain's tip link.
        tip: String,
        /// The movable joints' names in order, comma separated.
        names: String,
    },
    /// A joint value is NaN or infinite.
    #[error("joint {index} (`{joint}`) is {value}, not a finite number")]
    NonFiniteJoint {
        /// Position in the joint vector (0-based).
        index: usize,
        /// The joint's name.
        joint: String,
        /// The value given.
        value: f64,
    },
    /// A numeric parameter is out of its domain (a negative link length, zero cells, ...).
    #[error("{name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: String,
        /// The value given.
        value: f64,
        /// What the value must be.
        reason: &'static str,
    },
    /// The chain does not have the geometry of a UR-style arm, so the closed form does not apply.
    #[error("chain {base} -> {tip} is not a UR-style 6-DOF arm: {reason}")]
    NotUrStyle {
        /// The chain's base link.
        base: String,
        /// The chain's tip link.
        tip: String,
        /// Which geometric condition failed.
        reason: String,
    },
    /// An obstacle file is not valid JSON of the expected shape.
    #[error("{path}:{line}:{column}: {message}")]
    ObstacleFile {
        /// The obstacle file.
        path: String,
        /// 1-based line of the problem.
        line: usize,
        /// 1-based column of the problem.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// An obstacle rectangle is empty, inverted or not finite.
    #[error("{path}: obstacle {index}: {reason}")]
    InvalidObstacle {
        /// The obstacle file (or `<input>`).
        path: String,
        /// 0-based index of the rectangle.
        index: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// An image could not be written.
    #[error("{path}: cannot write PNG: {message}")]
    Image {
        /// The output file.
        path: String,
        /// What the encoder said.
        message: String,
    },
    /// Planning a motion failed at some stage (inverse kinematics, search, timing).
    #[error("{stage}: {message}")]
    PlanFailed {
        /// Which stage: `ik`, `planning` or `trajectory`.
        stage: &'static str,
        /// What went wrong.
        message: String,
    },
}
