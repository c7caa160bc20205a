//! The crate's error type, and its HTTP form: `{"error":{"code","message"}}` with a stable code.

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use ferrobot_task::Clarification;

/// Everything that can go wrong in `ferrobot-server`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ServerError {
    /// A configuration value is wrong.
    #[error("{field}: {message}")]
    Config {
        /// The flag or setting (`--db`, `--addr`, `--world`).
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The database refused or failed.
    #[error("database ({context}): {message}")]
    Database {
        /// What the server was doing.
        context: &'static str,
        /// The driver's message.
        message: String,
    },
    /// The world or the task session could not be built.
    #[error("world: {0}")]
    World(String),
    /// The socket could not be bound or served.
    #[error("{address}: {message}")]
    Io {
        /// The address.
        address: String,
        /// The operating system's reason.
        message: String,
    },
    /// The worker thread is gone.
    #[error("the task worker stopped: {0}")]
    Worker(String),
    /// A write would overwrite what is stored (a book id already taken).
    #[error("{0}")]
    Conflict(String),
}

/// An error as the API returns it.
#[derive(Debug)]
pub(crate) enum ApiError {
    /// 400.
    BadRequest(String),
    /// 401.
    Unauthorized,
    /// 404.
    NotFound(String),
    /// 409.
    Conflict(String),
    /// 413.
    PayloadTooLarge(usize),
    /// 415: the body was declared as this `Content-Type`, not JSON.
    UnsupportedMediaType(String),
    /// 422, the parser's answer.
    Clarification(Clarification),
    /// 500; the message is for the log, the client sees a generic sentence plus it.
    Internal(String),
}

impl From<ServerError> for ApiError {
    fn from(error: ServerError) -> Self {
        match error {
            ServerError::Conflict(message) => ApiError::Conflict(message),
            other => ApiError::Internal(other.to_string()),
        }
    }
}

pub(crate) fn error_body(code: &str, message: &str) -> serde_json::Value {
    serde_json::json!({ "error": { "code": code, "message": message } })
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let (status, body) = match self {
            ApiError::BadRequest(message) => (StatusCode::BAD_REQUEST, error_body("bad_request", &message)),
            ApiError::Unauthorized => (
                StatusCode::UNAUTHORIZED,
                error_body(
                    "unauthorized",
                    "this endpoint needs `Authorization: Bearer <token>` with the server's token",
                ),
            ),
            ApiError::NotFound(message) => (StatusCode::NOT_FOUND, error_body("not_found", &message)),
            ApiError::Conflict(message) => (StatusCode::CONFLICT, error_body("conflict", &message)),
            ApiError::PayloadTooLarge(limit) => (
                StatusCode::PAYLOAD_TOO_LARGE,
                error_body("payload_too_large", &format!("the request body is larger than {limit} bytes")),
            ),
            ApiError::UnsupportedMediaType(declared) => (
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                error_body(
                    "unsupported_media_type",
                    &format!("the body must be JSON sent as `Content-Type: application/json`, not `{declared}`"),
                ),
            ),
            ApiError::Clarification(c) => (
                StatusCode::UNPROCESSABLE_ENTITY,
                serde_json::json!({ "error": {
                    "code": "clarification", "message": c.error, "kind": c.kind, "suggestions": c.suggestions,
                }}),
            ),
            ApiError::Internal(message) => {
                eprintln!("ferrobot-server: internal error: {message}");
                (StatusCode::INTERNAL_SERVER_ERROR, error_body("internal", &format!("internal error: {message}")))
            }
        };
        let mut response = axum::Json(body).into_response();
        *response.status_mut() = status;
        if status == StatusCode::UNAUTHORIZED {
            response.headers_mut().insert("www-authenticate", axum::http::HeaderValue::from_static("Bearer"));
        }
        response
    }
}
