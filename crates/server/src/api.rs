//! The HTTP API: routes, the JSON body extractor, authentication, metrics and panic guards.

use std::borrow::Cow;
use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::Router;
use axum::body::Bytes;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{DefaultBodyLimit, FromRequest, MatchedPath, Path, Query, Request, State};
use axum::http::{HeaderValue, Method, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use ferrobot_task::TaskSpec;
use serde::Deserialize;
use serde::de::DeserializeOwned;
use serde_json::{Value, json};
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::cors::{AllowOrigin, CorsLayer};

use crate::db::TaskStatus;
use crate::error::{ApiError, error_body};
use crate::executor::Parsed;
use crate::state::{ReadAccess, Shared};

/// Longest accepted command (characters): a sentence or three, not a document.
pub(crate) const MAX_COMMAND_CHARS: usize = 1000;

type AppState = Arc<Shared>;
type ApiResult = Result<Response, ApiError>;

/// The dashboard's files, embedded at build time (no build step, no files to ship).
mod assets {
    pub(super) const INDEX_HTML: &str = include_str!("../assets/index.html");
    pub(super) const APP_JS: &str = include_str!("../assets/app.js");
    pub(super) const STYLE_CSS: &str = include_str!("../assets/style.css");
}

/// Every route, behind the middleware. `extra` routes (tests, extensions) get the same middleware.
pub(crate) fn router(shared: AppState, extra: Router<AppState>) -> Router {
    let body_limit = shared.body_limit;
    let cors = shared.cors_origin.clone();
    let mut app = Router::new()
        .route("/", get(index))
        .route("/assets/app.js", get(app_js))
        .route("/assets/style.css", get(style_css))
        .route("/api/v1/health", get(health))
        .route("/api/v1/ready", get(ready))
        .route("/api/v1/openapi.json", get(openapi))
        .route("/api/v1/parse", post(parse))
        .route("/api/v1/tasks", get(list_tasks).post(submit))
        .route("/api/v1/tasks/{id}", get(get_task))
        .route("/api/v1/tasks/{id}/cancel", post(cancel))
        .route("/api/v1/tasks/{id}/rerun", post(rerun))
        .route("/api/v1/robots", get(robots))
        .route("/api/v1/world", get(world))
        .route("/api/v1/metrics/summary", get(summary))
        .route("/api/v1/estop", post(estop))
        .route("/api/v1/ws", get(websocket))
        .route("/metrics", get(prometheus))
        .merge(extra)
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(middleware::from_fn_with_state(shared.clone(), authenticate))
        .layer(DefaultBodyLimit::max(body_limit))
        .layer(CatchPanicLayer::custom(panic_response))
        .layer(middleware::from_fn_with_state(shared.clone(), track_latency));
    if let Some(origin) = cors.and_then(|o| HeaderValue::from_str(&o).ok()) {
        app = app.layer(
            CorsLayer::new()
                .allow_origin(AllowOrigin::exact(origin))
                .allow_methods([Method::GET, Method::POST])
                .allow_headers([header::AUTHORIZATION, header::CONTENT_TYPE]),
        );
    }
    app.with_state(shared)
}

fn panic_response(panic: Box<dyn std::any::Any + Send + 'static>) -> Response {
    let message = panic
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| panic.downcast_ref::<&str>().copied())
        .unwrap_or("a handler panicked");
    ApiError::Internal(format!("a handler panicked: {message}")).into_response()
}

async fn track_latency(State(shared): State<AppState>, request: Request, next: Next) -> Response {
    let method = request.method().clone();
    // The route template (`/api/v1/tasks/{id}`), not the path, so the label set stays small.
    let route = request.extensions().get::<MatchedPath>().map_or("unmatched", |m| m.as_str()).to_owned();
    let start = Instant::now();
    let response = next.run(request).await;
    shared.metrics.observe(method.as_str(), &route, response.status().as_u16(), start.elapsed().as_secs_f64());
    response
}

/// Compares in time that depends only on the lengths, so the token cannot be guessed byte by
/// byte from response times.
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// The token a request presents: `Authorization: Bearer <token>` (the scheme in any case, as
/// RFC 9110 §11.1 has it), or `?token=` on the WebSocket, whose browser API cannot set headers.
fn presented_token(request: &Request) -> Option<Cow<'_, str>> {
    let header = request.headers().get(header::AUTHORIZATION).and_then(|v| v.to_str().ok()).and_then(|value| {
        let (scheme, token) = value.trim().split_once(' ')?;
        scheme.eq_ignore_ascii_case("bearer").then(|| Cow::Borrowed(token.trim()))
    });
    header.or_else(|| {
        (request.uri().path() == WEBSOCKET_PATH)
            .then(|| request.uri().query())
            .flatten()
            .and_then(|query| query.split('&').find_map(|pair| pair.strip_prefix("token=")))
            .and_then(percent_decoded)
    })
}

/// `%XX` escapes decoded (what `encodeURIComponent` writes); `None` when they do not make UTF-8.
fn percent_decoded(raw: &str) -> Option<Cow<'_, str>> {
    if !raw.contains('%') {
        return Some(Cow::Borrowed(raw));
    }
    let bytes = raw.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = raw.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok().map(Cow::Owned)
}

/// The WebSocket's route (it alone also takes the token as `?token=`).
const WEBSOCKET_PATH: &str = "/api/v1/ws";

/// Reads that show nothing of the robot or its history, open even when reads need the token:
/// the dashboard page itself (it asks for the token), probes and the API description.
fn always_open(path: &str) -> bool {
    matches!(
        path,
        "/" | "/assets/app.js" | "/assets/style.css" | "/api/v1/health" | "/api/v1/ready" | "/api/v1/openapi.json"
    )
}

async fn authenticate(State(shared): State<AppState>, request: Request, next: Next) -> Response {
    let needs_token = match *request.method() {
        // A CORS preflight carries no credentials by design.
        Method::OPTIONS => false,
        Method::GET | Method::HEAD => shared.read_access == ReadAccess::Token && !always_open(request.uri().path()),
        _ => true,
    };
    if needs_token
        && !presented_token(&request).is_some_and(|t| constant_time_eq(t.as_bytes(), shared.token.as_bytes()))
    {
        return ApiError::Unauthorized.into_response();
    }
    next.run(request).await
}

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
fn json_kind(value: &Value) -> &'static str {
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

fn json_response(status: StatusCode, value: &impl serde::Serialize) -> Response {
    (status, axum::Json(value)).into_response()
}

fn raw_json(body: Arc<str>) -> Response {
    ([(header::CONTENT_TYPE, "application/json")], body.to_string()).into_response()
}

async fn not_found(request: Request) -> Response {
    ApiError::NotFound(format!("no route for {} {}", request.method(), request.uri().path())).into_response()
}

async fn method_not_allowed(request: Request) -> Response {
    let body =
        error_body("method_not_allowed", &format!("{} is not allowed on {}", request.method(), request.uri().path()));
    (StatusCode::METHOD_NOT_ALLOWED, axum::Json(body)).into_response()
}

async fn index() -> Response {
    ([(header::CONTENT_TYPE, "text/html; charset=utf-8"), (header::CACHE_CONTROL, "no-cache")], assets::INDEX_HTML)
        .into_response()
}

async fn app_js() -> Response {
    ([(header::CONTENT_TYPE, "text/javascript; charset=utf-8"), (header::CACHE_CONTROL, "no-cache")], assets::APP_JS)
        .into_response()
}

async fn style_css() -> Response {
    ([(header::CONTENT_TYPE, "text/css; charset=utf-8"), (header::CACHE_CONTROL, "no-cache")], assets::STYLE_CSS)
        .into_response()
}

async fn health() -> Response {
    json_response(StatusCode::OK, &json!({"status": "ok", "version": env!("CARGO_PKG_VERSION")}))
}

async fn ready(State(shared): State<AppState>) -> Response {
    let database = shared.db.backend().name();
    match shared.db.ping().await {
        Ok(()) => json_response(StatusCode::OK, &json!({"ready": true, "database": database})),
        Err(error) => json_response(
            StatusCode::SERVICE_UNAVAILABLE,
            &json!({"ready": false, "database": database, "error": error.to_string()}),
        ),
    }
}

async fn openapi() -> Response {
    json_response(StatusCode::OK, &crate::openapi::document())
}

/// `{"command": "…"}`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CommandBody {
    command: String,
    /// The conversation this command belongs to (see [`check_session`]).
    #[serde(default)]
    session: Option<String>,
}

impl BodyShape for CommandBody {
    const SHAPE: &'static str = "a JSON object with a `command` field (text)";
}

/// `{"command": "…"}` or `{"spec": {…}}`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SubmitBody {
    #[serde(default)]
    command: Option<String>,
    #[serde(default)]
    spec: Option<Value>,
    /// The conversation a command belongs to (see [`check_session`]).
    #[serde(default)]
    session: Option<String>,
}

impl BodyShape for SubmitBody {
    const SHAPE: &'static str = "a JSON object with a `command` field (text) or a `spec` field (a TaskSpec)";
}

fn check_command(command: &str) -> Result<&str, ApiError> {
    let trimmed = command.trim();
    if trimmed.is_empty() {
        return Err(ApiError::BadRequest("`command` is empty; say what the robot should do".to_owned()));
    }
    let chars = trimmed.chars().count();
    if chars > MAX_COMMAND_CHARS {
        return Err(ApiError::BadRequest(format!(
            "`command` is {chars} characters long; the limit is {MAX_COMMAND_CHARS}"
        )));
    }
    if trimmed.chars().any(|c| c.is_control() && c != '\n' && c != '\t') {
        return Err(ApiError::BadRequest("`command` contains control characters".to_owned()));
    }
    Ok(trimmed)
}

/// A session id is what a client picks to keep its own conversation ("it", "there", an open
/// "which one?"): 1–64 letters, digits, `-`, `_` or `.`. Without one a command has no context.
fn check_session(session: Option<&str>) -> Result<Option<&str>, ApiError> {
    match session {
        None => Ok(None),
        Some(id)
            if (1..=64).contains(&id.len())
                && id.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.')) =>
        {
            Ok(Some(id))
        }
        Some(_) => Err(ApiError::BadRequest(
            "`session` must be 1–64 letters, digits, `-`, `_` or `.` (any id your client keeps)".to_owned(),
        )),
    }
}

fn parse_command(shared: &Shared, session: Option<&str>, command: &str) -> Result<Parsed, ApiError> {
    let command = check_command(command)?;
    let session = check_session(session)?;
    shared.parser.parse(session, command).map_err(ApiError::Clarification)
}

fn check_spec(spec: Value) -> Result<TaskSpec, ApiError> {
    // As for the body: serde would read an array positionally into the spec's fields.
    if !spec.is_object() {
        return Err(ApiError::BadRequest(format!(
            "`spec` must be a JSON object (a TaskSpec with `steps`); got {}",
            json_kind(&spec)
        )));
    }
    let spec: TaskSpec = ferrobot_task::spec_from_json(&spec).map_err(|e| {
        ApiError::BadRequest(format!("`spec` is not a TaskSpec: {}", plain_serde_message(&e.to_string())))
    })?;
    if spec.steps.is_empty() {
        return Err(ApiError::BadRequest("`spec.steps` is empty".to_owned()));
    }
    Ok(spec)
}

async fn parse(State(shared): State<AppState>, JsonBody(body): JsonBody<CommandBody>) -> ApiResult {
    let parsed = parse_command(&shared, body.session.as_deref(), &body.command)?;
    Ok(json_response(StatusCode::OK, &json!({ "spec": parsed.spec })))
}

async fn submit(State(shared): State<AppState>, JsonBody(body): JsonBody<SubmitBody>) -> ApiResult {
    let (command, spec) = match (body.command, body.spec) {
        (Some(_), Some(_)) => return Err(ApiError::BadRequest("give `command` or `spec`, not both".to_owned())),
        (None, None) => {
            return Err(ApiError::BadRequest("the body needs `command` (text) or `spec` (a TaskSpec)".to_owned()));
        }
        (Some(command), None) => {
            let parsed = parse_command(&shared, body.session.as_deref(), &command)?;
            // An answer to "which one?" ("the cube near n5") is stored as the whole command it
            // completes ("put the cube near n5 in the red bin"), so the task list reads true.
            let text = if parsed.answered_question { parsed.spec.to_string() } else { command.trim().to_owned() };
            (text, parsed.spec)
        }
        (None, Some(spec)) => {
            let spec = check_spec(spec)?;
            shared.parser.check(&spec).map_err(ApiError::Clarification)?;
            // The task list shows what the spec says, as a command a person could have typed.
            (spec.to_string(), spec)
        }
    };
    let spec = serde_json::to_value(&spec).map_err(|e| ApiError::Internal(e.to_string()))?;
    // Committed before the 201 is sent: an acknowledged task survives a crash.
    let gate = shared.queue_gate.read().await;
    let task = shared.db.insert_task(&command, Some(&spec), None).await?;
    shared.task_changed(&task);
    drop(gate);
    shared.wake_worker();
    Ok(json_response(StatusCode::CREATED, &task))
}

fn task_id(raw: &str) -> Result<i64, ApiError> {
    raw.parse::<i64>()
        .ok()
        .filter(|id| *id > 0)
        .ok_or_else(|| ApiError::BadRequest(format!("task id `{raw}` is not a positive integer")))
}

async fn list_tasks(State(shared): State<AppState>, Query(query): Query<Vec<(String, String)>>) -> ApiResult {
    let mut params: HashMap<&str, &str> = HashMap::new();
    for (key, value) in &query {
        if !matches!(key.as_str(), "status" | "limit" | "offset") {
            return Err(ApiError::BadRequest(format!(
                "unknown query parameter `{key}` (known: status, limit, offset)"
            )));
        }
        params.insert(key, value);
    }
    let status = params
        .get("status")
        .map(|s| s.parse::<TaskStatus>())
        .transpose()
        .map_err(|e| ApiError::BadRequest(format!("status: {e}")))?;
    let number = |name: &str, default: i64, max: i64| -> Result<i64, ApiError> {
        match params.get(name) {
            None => Ok(default),
            Some(raw) => raw
                .parse::<i64>()
                .ok()
                .filter(|n| (0..=max).contains(n))
                .ok_or_else(|| ApiError::BadRequest(format!("{name} `{raw}` must be an integer from 0 to {max}"))),
        }
    };
    let limit = number("limit", 50, 500)?;
    let offset = number("offset", 0, i64::MAX / 2)?;
    let (tasks, total) = shared.db.list_tasks(status, limit, offset).await?;
    Ok(json_response(StatusCode::OK, &json!({"tasks": tasks, "total": total})))
}

async fn find_task(shared: &Shared, id: i64, with_report: bool) -> Result<crate::db::Task, ApiError> {
    shared.db.task(id, with_report).await?.ok_or_else(|| ApiError::NotFound(format!("no task {id}")))
}

async fn get_task(State(shared): State<AppState>, Path(raw): Path<String>) -> ApiResult {
    let task = find_task(&shared, task_id(&raw)?, true).await?;
    Ok(json_response(StatusCode::OK, &task))
}

async fn cancel(State(shared): State<AppState>, Path(raw): Path<String>) -> ApiResult {
    let id = task_id(&raw)?;
    let task = find_task(&shared, id, false).await?;
    if task.status == TaskStatus::Queued {
        if let Some(cancelled) = shared.db.cancel_queued(id).await? {
            shared.task_changed(&cancelled);
            return Ok(json_response(StatusCode::OK, &cancelled));
        }
    }
    // Queued a moment ago but claimed since, or running: ask the worker to halt it.
    let task = find_task(&shared, id, false).await?;
    match task.status {
        TaskStatus::Running => {
            shared.cancel_requested.store(id, std::sync::atomic::Ordering::SeqCst);
            Ok(json_response(StatusCode::OK, &task))
        }
        status => Err(ApiError::Conflict(format!("task {id} is already {}", status.as_str()))),
    }
}

async fn rerun(State(shared): State<AppState>, Path(raw): Path<String>) -> ApiResult {
    let id = task_id(&raw)?;
    let old = find_task(&shared, id, false).await?;
    let gate = shared.queue_gate.read().await;
    let task = shared.db.insert_task(&old.command, old.spec.as_ref(), Some(id)).await?;
    shared.task_changed(&task);
    drop(gate);
    shared.wake_worker();
    Ok(json_response(StatusCode::CREATED, &task))
}

async fn robots(State(shared): State<AppState>) -> Response {
    let body = shared.snapshot.read().unwrap_or_else(|e| e.into_inner()).robots.clone();
    raw_json(body)
}

async fn world(State(shared): State<AppState>) -> Response {
    let body = shared.snapshot.read().unwrap_or_else(|e| e.into_inner()).world.clone();
    raw_json(body)
}

/// How long a summary may be reused while tasks keep changing (the dashboard polls it).
const SUMMARY_MAX_AGE: Duration = Duration::from_millis(200);

async fn summary(State(shared): State<AppState>) -> ApiResult {
    let generation = shared.generation.load(std::sync::atomic::Ordering::SeqCst);
    if let Some((cached_generation, at, body)) = shared.summary_cache.lock().unwrap_or_else(|e| e.into_inner()).as_ref()
    {
        if *cached_generation == generation || at.elapsed() < SUMMARY_MAX_AGE {
            return Ok(raw_json(body.clone()));
        }
    }
    let counts = shared.db.counts_by_status().await?;
    let finished = shared.db.recent_finished(1000).await?;
    let succeeded = finished.iter().filter(|t| t.success).count();
    let mut times: Vec<f64> = finished.iter().filter_map(|t| t.sim_time_s).collect();
    times.sort_by(f64::total_cmp);
    let mean = if times.is_empty() { 0.0 } else { times.iter().sum::<f64>() / times.len() as f64 };
    // Nearest-rank percentile.
    let p95 = if times.is_empty() {
        0.0
    } else {
        times[((0.95 * times.len() as f64).ceil() as usize).clamp(1, times.len()) - 1]
    };
    let by_status: serde_json::Map<String, Value> =
        counts.iter().map(|(s, n)| (s.as_str().to_owned(), json!(n))).collect();
    let body = json!({
        "tasks_by_status": by_status,
        "completion_rate": if finished.is_empty() { 0.0 } else { succeeded as f64 / finished.len() as f64 },
        "mean_task_s": mean,
        "p95_task_s": p95,
        "recent": finished.iter().take(20).collect::<Vec<_>>(),
    });
    let body: Arc<str> = body.to_string().into();
    *shared.summary_cache.lock().unwrap_or_else(|e| e.into_inner()) = Some((generation, Instant::now(), body.clone()));
    Ok(raw_json(body))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EStopBody {
    engaged: bool,
}

impl BodyShape for EStopBody {
    const SHAPE: &'static str = "a JSON object with an `engaged` field (true or false)";
}

async fn estop(State(shared): State<AppState>, JsonBody(body): JsonBody<EStopBody>) -> ApiResult {
    let Some(latch) = shared.estop_slot.get() else {
        return Err(ApiError::Internal("the worker has not started".to_owned()));
    };
    if body.engaged {
        latch.press();
    } else {
        latch.reset();
        shared.wake_worker();
    }
    Ok(json_response(StatusCode::OK, &json!({"engaged": latch.is_pressed()})))
}

async fn websocket(State(shared): State<AppState>, upgrade: WebSocketUpgrade) -> Response {
    upgrade.on_upgrade(move |socket| stream_frames(shared, socket))
}

async fn stream_frames(shared: AppState, mut socket: WebSocket) {
    let mut frames = shared.frames.subscribe();
    let first = shared.snapshot.read().unwrap_or_else(|e| e.into_inner()).state_frame.clone();
    if socket.send(Message::Text(first.as_ref().into())).await.is_err() {
        return;
    }
    loop {
        tokio::select! {
            frame = frames.recv() => match frame {
                Ok(frame) => {
                    if socket.send(Message::Text(frame.as_ref().into())).await.is_err() {
                        return;
                    }
                }
                // A slow client skips frames rather than slowing the worker.
                Err(tokio::sync::broadcast::error::RecvError::Lagged(_)) => {}
                Err(tokio::sync::broadcast::error::RecvError::Closed) => return,
            },
            incoming = socket.recv() => match incoming {
                Some(Ok(Message::Close(_))) | Some(Err(_)) | None => return,
                Some(Ok(_)) => {}
            },
        }
        if shared.shutdown.load(std::sync::atomic::Ordering::SeqCst) {
            let _ = socket.send(Message::Close(None)).await;
            return;
        }
    }
}

async fn prometheus(State(shared): State<AppState>) -> ApiResult {
    let counts = shared.db.counts_by_status().await?;
    let tasks: Vec<(&str, i64)> = counts.iter().map(|(s, n)| (s.as_str(), *n)).collect();
    Ok(([(header::CONTENT_TYPE, "text/plain; version=0.0.4; charset=utf-8")], shared.metrics.render(&tasks))
        .into_response())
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
