//! The crate's one error type.

use std::path::PathBuf;

/// Why a tree could not be loaded or ticked. Load errors name the file and line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BtError {
    /// The XML is not well formed (after the bare-`&` repair BT.CPP's parser also does).
    #[error("{file}:{line}: XML error: {message}")]
    Xml {
        /// File (or pseudo file name for text input).
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// What the parser said.
        message: String,
    },
    /// The tree structure breaks a rule of the format.
    #[error("{file}:{line}: {message}")]
    Format {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A node ID that nobody registered or declared.
    #[error("{file}:{line}: node not recognized: `{id}`{}", suggestion.as_ref().map(|s| format!(" (did you mean {s}?)")).unwrap_or_default())]
    UnknownNode {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// The unknown ID.
        id: String,
        /// A registered ID that differs only in case or by a small typo.
        suggestion: Option<String>,
    },
    /// A node has the wrong number of children for its kind.
    #[error("{file}:{line}: `{id}` must have {expected} but has {found}")]
    ChildCount {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// Node ID.
        id: String,
        /// What the kind requires ("exactly 1 child").
        expected: String,
        /// Children found.
        found: usize,
    },
    /// An XML attribute that is not a port of the node (BT.CPP rejects these too).
    #[error("{file}:{line}: `{id}` has no port named `{port}` (ports: {known})")]
    UnknownPort {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// Node ID.
        id: String,
        /// The attribute.
        port: String,
        /// The ports the model declares, comma separated.
        known: String,
    },
    /// A literal port value that cannot be converted to the port's type.
    #[error("{file}:{line}: port `{port}` of `{id}` expects {expected}, got `{value}`")]
    PortValue {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// Node ID.
        id: String,
        /// Port name.
        port: String,
        /// The literal text.
        value: String,
        /// The expected type.
        expected: &'static str,
    },
    /// A script (in `Script`, `ScriptCondition`, `Precondition` or a `_pre`/`_post` attribute)
    /// that does not parse.
    #[error("{file}:{line}: script in `{attribute}`: {message}")]
    ScriptSyntax {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// The attribute holding the script.
        attribute: String,
        /// Parser message with the column inside the script.
        message: String,
    },
    /// A file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The OS message.
        message: String,
    },
    /// A tree ID that is not registered.
    #[error("no BehaviorTree with ID `{id}` (registered: {available})")]
    UnknownTree {
        /// The ID asked for.
        id: String,
        /// Registered IDs, comma separated.
        available: String,
    },
    /// A script failed while running (unknown variable, type mismatch, `=` on a new entry).
    #[error("node `{node}`: script error: {message}")]
    Script {
        /// Path of the node running the script (empty outside a tree).
        node: String,
        /// What went wrong.
        message: String,
    },
    /// A port could not be read or written while ticking.
    #[error("node `{node}`: port `{port}`: {message}")]
    Port {
        /// Path of the node.
        node: String,
        /// Port name.
        port: String,
        /// What went wrong.
        message: String,
    },
    /// A blackboard entry was written with a value its type does not accept.
    #[error("blackboard entry `{key}`: {message}")]
    Blackboard {
        /// The key.
        key: String,
        /// What went wrong.
        message: String,
    },
    /// A node broke the tick protocol (returned IDLE, bad threshold, …).
    #[error("node `{node}`: {message}")]
    Logic {
        /// Path of the node.
        node: String,
        /// What went wrong.
        message: String,
    },
    /// A mock specification that cannot be used.
    #[error("mock spec: {message}")]
    Mock {
        /// What is wrong, with the node ID.
        message: String,
    },
}
