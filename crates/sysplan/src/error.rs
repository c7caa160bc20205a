//! The crate's one error type.

use crate::validate::Problem;

/// Why a spec could not be read, validated or exported. Every variant says where.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SysplanError {
    /// The text is not a spec: bad YAML/JSON, a wrong type, an unknown field.
    #[error("{origin}:{line}:{column}: {field}: {message}")]
    Parse {
        /// The file (or `request body`) the text came from.
        origin: String,
        /// 1-based line (0: unknown).
        line: usize,
        /// 1-based column (0: unknown).
        column: usize,
        /// The field's path, or `spec`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The spec parsed, but names things this build does not have or values out of range.
    #[error("{origin}: {}", problems.iter().map(|p| p.to_string()).collect::<Vec<_>>().join("; "))]
    Invalid {
        /// The file (or `request body`) the spec came from.
        origin: String,
        /// Every problem, in field order.
        problems: Vec<Problem>,
    },
    /// An export format this build does not write.
    #[error("unknown export format `{name}`; choose docx, xlsx, pdf, yaml or json")]
    UnknownFormat {
        /// What was asked for.
        name: String,
    },
    /// A writer failed (a bug or an exhausted resource, not bad input).
    #[error("writing the {format} export: {message}")]
    Export {
        /// `docx`, `xlsx`, `pdf`, `yaml` or `json`.
        format: &'static str,
        /// The writer's error.
        message: String,
    },
}
