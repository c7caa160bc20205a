//! JSON request bodies: the extractor every POST handler takes its body through (413, 415 and
//! 400 answered in JSON, in words a client knows), and the limits the OpenAPI document states.

use axum::body::Bytes;
use axum::extract::{FromRequest, Request};
use axum::http::{StatusCode, header};
use serde::de::DeserializeOwned;
use serde_json::Value;

use crate::error::ApiError;
use crate::state::AppState;

/// Longest accepted command (characters): a sentence or three, not a document.
pub(crate) const MAX_COMMAND_CHARS: usize = 1000;

/// A request body type, and the sentence that says what it must look like.
pub(crate) trait BodyShape: DeserializeOwned {
    /// "a JSON object with …", for the 400 a body of another shape gets.
    const SHAPE: &'static str;
}

/// A JSON body, with 413 for too large, 415 for a body declared as something other than JSON,
/// and 400 naming the problem (line, column, field) in words without the server's type names.
pub(crate) struct JsonBody<T>(pub(crate) T);

/// Whether a `Content-Type` names JSON: `application/json` or a `+json` type, parameters allowed.
fn is_json_media_type(content_type: &str) -> bool {
    let essence = content_type.split(';').next().unwrap_or("").trim().to_ascii_lowercase();
    essence == "application/json" || (essence.starts_with("application/") && essence.ends_with("+json"))
}

/// What a JSON value is, in words, for "got an array".
pub(crate) fn json_kind(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// serde's messages name the Rust types they expected ("expected struct SubmitBody", "internally
/// tagged enum Step") and its own data model ("sequence", "map"); a client knows only the JSON,
/// so those become JSON words.
pub(crate) fn plain_serde_message(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some((index, word)) = ["struct ", "internally tagged enum ", "adjacently tagged enum ", "enum "]
        .iter()
        .filter_map(|word| rest.find(word).map(|i| (i, *word)))
        .min_by_key(|(i, word)| (*i, std::cmp::Reverse(word.len())))
    {
        let after = &rest[index + word.len()..];
        let name_len = after.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(after.len());
        out.push_str(&rest[..index]);
        if name_len > 0 && after.starts_with(|c: char| c.is_ascii_uppercase()) {
            out.push_str(if word == "enum " { "one of the documented values" } else { "a JSON object" });
            rest = &after[name_len..];
            // "struct X with 2 elements": serde's count of a struct's fields read from an array.
            if let Some(tail) = rest.strip_prefix(" with ") {
                let digits = tail.find(|c: char| !c.is_ascii_digit()).unwrap_or(tail.len());
                let tail = &tail[digits..];
                if digits > 0 && (tail.starts_with(" elements") || tail.starts_with(" element")) {
                    rest = tail.strip_prefix(" elements").or_else(|| tail.strip_prefix(" element")).unwrap_or(tail);
                }
            }
        } else {
            out.push_str(word);
            rest = after;
        }
    }
    out.push_str(rest);
    out.replace("invalid type: sequence", "invalid type: an array")
        .replace("invalid type: map", "invalid type: an object")
        .replace("invalid type: unit value", "invalid type: null")
}

impl<T: BodyShape> FromRequest<AppState> for JsonBody<T> {
    type Rejection = ApiError;

    async fn from_request(request: Request, state: &AppState) -> Result<Self, ApiError> {
        let limit = state.body_limit;
        // No Content-Type is read as JSON (a bare `curl --data-binary`); a declared other type
        // (`text/plain`, a form) is refused rather than guessed at.
        if let Some(declared) = request.headers().get(header::CONTENT_TYPE) {
            let declared = String::from_utf8_lossy(declared.as_bytes()).into_owned();
            if !is_json_media_type(&declared) {
                return Err(ApiError::UnsupportedMediaType(declared));
            }
        }
        let bytes = match Bytes::from_request(request, state).await {
            Ok(bytes) => bytes,
            Err(rejection) if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE => {
                return Err(ApiError::PayloadTooLarge(limit));
            }
            Err(rejection) => {
                return Err(ApiError::BadRequest(format!("could not read the body: {}", rejection.body_text())));
            }
        };
        if bytes.iter().all(u8::is_ascii_whitespace) {
            return Err(ApiError::BadRequest(format!("the body is empty; it must be {}", T::SHAPE)));
        }
        // serde would read an array positionally into the fields (`["go"]` as a command), so
        // any top level other than an object is refused before the fields are looked at.
        if bytes.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'{') {
            return Err(match serde_json::from_slice::<Value>(&bytes) {
                Ok(value) => ApiError::BadRequest(format!("the body must be {}; got {}", T::SHAPE, json_kind(&value))),
                Err(e) => ApiError::BadRequest(format!("invalid JSON body: {}", plain_serde_message(&e.to_string()))),
            });
        }
        serde_json::from_slice(&bytes)
            .map(JsonBody)
            .map_err(|e| ApiError::BadRequest(format!("invalid JSON body: {}", plain_serde_message(&e.to_string()))))
    }
}

/// `value` as a JSON answer with `status`.
pub(crate) fn json_response(status: StatusCode, value: &impl serde::Serialize) -> axum::response::Response {
    use axum::response::IntoResponse as _;
    (status, axum::Json(value)).into_response()
}

#[cfg(test)]
mod tests {
    use super::plain_serde_message;

    #[test]
    fn serde_messages_lose_rust_type_names_and_keep_the_rest() {
        for (raw, plain) in [
            (
                "invalid type: string \"go\", expected struct SubmitBody",
                "invalid type: string \"go\", expected a JSON object",
            ),
            ("invalid length 0, expected struct TaskSpec with 1 element", "invalid length 0, expected a JSON object"),
            (
                "invalid length 1, expected struct Pair with 2 elements at line 1",
                "invalid length 1, expected a JSON object at line 1",
            ),
            (
                "invalid type: integer `5`, expected internally tagged enum Step",
                "invalid type: integer `5`, expected a JSON object",
            ),
            (
                "invalid type: map, expected enum Colour",
                "invalid type: an object, expected one of the documented values",
            ),
            (
                "invalid type: sequence, expected a string at line 1 column 12",
                "invalid type: an array, expected a string at line 1 column 12",
            ),
            (
                "unknown variant `fly`, expected one of `wait`, `stop`",
                "unknown variant `fly`, expected one of `wait`, `stop`",
            ),
            ("the struct keyword and an enum value stay", "the struct keyword and an enum value stay"),
        ] {
            assert_eq!(plain_serde_message(raw), plain, "{raw}");
        }
    }
}
