//! What a tree knows about one node instance: its identity for loggers, errors and exports.

use crate::NodeKind;
use std::path::PathBuf;
use std::sync::Arc;

/// What a tree knows about one node instance, for loggers and exports.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeMeta {
    /// Pre-order index in the tree, unique, 0 for the root.
    pub uid: u32,
    /// Registration ID (`"Sequence"`, `"ComputePathToPose"`).
    pub id: String,
    /// The `name` attribute, or the ID when there is none.
    pub name: String,
    /// Names from the root down to this node, joined by `/`.
    pub path: String,
    /// Kind.
    pub kind: NodeKind,
    /// The XML attributes as written (ports and `_` attributes, not `ID`/`name`).
    pub attributes: Vec<(String, String)>,
    /// Source file (empty for trees built in code).
    pub file: Arc<PathBuf>,
    /// 1-based line in the source file (0 when built in code).
    pub line: usize,
    /// Depth from the root (root = 0).
    pub depth: usize,
}
