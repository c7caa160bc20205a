//! The HTTP API: the route table and its handlers, authentication, latency metrics and panic
//! guards. JSON bodies come through [`JsonBody`]; the OpenAPI document is built from the table.

use std::borrow::Cow;
use std::collections::HashMap;
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use axum::Router;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{DefaultBodyLimit, MatchedPath, Path, Query, Request, State};
use axum::handler::Handler;
use axum::http::{HeaderValue, Method, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{self, MethodRouter};
use ferrobot_task::TaskSpec;
use serde::Deserialize;
use serde_json::{Value, json};
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::cors::{AllowOrigin, CorsLayer};

use crate::body::{BodyShape, JsonBody, json_kind, json_response, plain_serde_message};
use crate::config::ReadAccess;
use crate::db::{Task, TaskStatus};
use crate::error::{ApiError, error_body};
use crate::openapi::{id_parameter, schema_ref};
use crate::route::{Access, Reply, Route, Verb};
use crate::state::{AppState, Shared};
use crate::submit::{Submitted, check_command, parse_command, queue, submit_command};

type ApiResult = Result<Response, ApiError>;

/// The dashboard's files, embedded at build time (no build step, no files to ship).
mod assets {
    pub(super) const INDEX_HTML: &str = include_str!("../assets/index.html");
    pub(super) const APP_JS: &str = include_str!("../assets/app.js");
    pub(super) const STYLE_CSS: &str = include_str!("../assets/style.css");
    pub(super) const VIEW3D_JS: &str = include_str!("../assets/view3d.js");
    /// three.js r170 (npm `three` 0.170.0, MIT; see assets/vendor/SOURCE), for the 3-D view.
    pub(super) const THREE_JS: &str = include_str!("../assets/vendor/three-0.170.0.module.min.js");
}

/// The API's route, its handler an axum `MethodRouter`.
type ApiRoute = Route<MethodRouter<AppState>>;

/// A read: [`Access::Open`] or [`Access::Read`].
fn get<H: Handler<T, AppState>, T: 'static>(
    path: &'static str,
    access: Access,
    summary: &'static str,
    handler: H,
) -> ApiRoute {
    Route::new(Verb::Get, path, access, summary, routing::get(handler))
}

/// A change: every POST needs the token ([`Access::Write`]), as [`authenticate`] enforces.
fn post<H: Handler<T, AppState>, T: 'static>(path: &'static str, summary: &'static str, handler: H) -> ApiRoute {
    Route::new(Verb::Post, path, Access::Write, summary, routing::post(handler))
}

/// Every route the server answers, each written once: [`router`] serves them, the
/// authentication middleware reads their [`Access`], and the OpenAPI document describes them.
pub(crate) fn routes() -> Vec<ApiRoute> {
    let task_ref = || schema_ref("Task");
    vec![
        get("/", Access::Open, "The dashboard (HTML)", index).reply(200, Reply::Media("HTML page", "text/html")),
        get("/assets/app.js", Access::Open, "Dashboard script", app_js)
            .reply(200, Reply::Media("JavaScript", "text/javascript")),
        get("/assets/style.css", Access::Open, "Dashboard style sheet", style_css)
            .reply(200, Reply::Media("CSS", "text/css")),
        get("/assets/view3d.js", Access::Open, "The dashboard's 3-D view (an ES module)", view3d_js)
            .reply(200, Reply::Media("JavaScript", "text/javascript")),
        get("/assets/vendor/three-0.170.0.module.min.js", Access::Open, "three.js r170 (MIT), for the 3-D view", three_js)
            .reply(200, Reply::Media("JavaScript", "text/javascript")),
        get("/api/v1/health", Access::Open, "Liveness", health).reply(
            200,
            Reply::Json(
                "alive",
                json!({"type": "object", "properties": {"status": {"const": "ok"}, "version": {"type": "string"}}}),
            ),
        ),
        get("/api/v1/ready", Access::Open, "Readiness (database reachable)", ready)
            .reply(
                200,
                Reply::Json(
                    "ready",
                    json!({"type": "object", "properties": {"ready": {"type": "boolean"}, "database": {"enum": ["sqlite", "postgres"]}}}),
                ),
            )
            .reply(503, Reply::Json("database unreachable", json!({"type": "object"}))),
        get("/api/v1/openapi.json", Access::Open, "This document", openapi)
            .reply(200, Reply::Json("OpenAPI 3.1", json!({"type": "object"}))),
        post("/api/v1/parse", "Parse a command against the current world; nothing is stored", parse)
            .body(schema_ref("Command"))
            .reply(200, Reply::Json("what it means", json!({"type": "object", "properties": {"spec": schema_ref("TaskSpec")}})))
            .reply(422, Reply::CLARIFICATION),
        get(
            "/api/v1/tasks",
            Access::Read,
            "List tasks, newest first; page with limit and offset, filter by status",
            list_tasks,
        )
        .parameters(vec![
            json!({"name": "status", "in": "query", "schema": schema_ref("TaskStatus")}),
            json!({"name": "limit", "in": "query", "schema": {"type": "integer", "minimum": 0, "maximum": 500, "default": 50}}),
            json!({"name": "offset", "in": "query", "schema": {"type": "integer", "minimum": 0, "default": 0}}),
        ])
        .reply(
            200,
            Reply::Json(
                "a page",
                json!({"type": "object", "properties": {"tasks": {"type": "array", "items": task_ref()}, "total": {"type": "integer"}}}),
            ),
        )
        .reply(400, Reply::BAD_REQUEST),
        post("/api/v1/tasks", "Submit a task (stored before the answer: it survives a crash)", submit)
            .body(schema_ref("Submit"))
            .reply(201, Reply::Json("queued", task_ref()))
            .reply(422, Reply::CLARIFICATION),
        get("/api/v1/tasks/{id}", Access::Read, "One task, with its report once finished", get_task)
            .parameters(vec![id_parameter()])
            .reply(200, Reply::Json("the task", task_ref()))
            .reply(400, Reply::BAD_REQUEST)
            .reply(404, Reply::NO_SUCH_TASK),
        get(
            "/api/v1/tasks/{id}/recording",
            Access::Read,
            "The task's MCAP recording: ROS 2 channels (tf, odom, scan, map, plan) and its events as JSON; opens in Foxglove, Lichtblick, ros2 bag",
            get_recording,
        )
        .parameters(vec![id_parameter()])
        .reply(200, Reply::Media("MCAP file", RECORDING_MEDIA_TYPE))
        .reply(400, Reply::BAD_REQUEST)
        .reply(404, Reply::Error("no such task, or it has no recording (recording off, still running, or removed by the retention limit)")),
        get("/api/v1/cameras", Access::Read, "The robot's cameras (name and image URL); empty for a robot without any", cameras)
            .reply(
                200,
                Reply::Json(
                    "the cameras",
                    json!({"type": "object", "properties": {"cameras": {"type": "array", "items": {"type": "object", "properties": {"name": {"type": "string"}, "url": {"type": "string"}}}}}}),
                ),
            ),
        get(
            "/api/v1/cameras/{file}",
            Access::Read,
            "A camera's newest image as PNG (`overhead.png`, `wrist.png`); refreshed twice a second while clients ask",
            camera_image,
        )
        .parameters(vec![json!({"name": "file", "in": "path", "required": true, "schema": {"type": "string"}, "description": "the camera's name and `.png`"})])
        .reply(200, Reply::Media("PNG image", "image/png"))
        .reply(404, Reply::Error("no such camera")),
        post("/api/v1/tasks/{id}/cancel", "Cancel: queued at once, running when the worker halts it", cancel)
            .parameters(vec![id_parameter()])
            .reply(200, Reply::Json("the task", task_ref()))
            .reply(404, Reply::NO_SUCH_TASK)
            .reply(409, Reply::Error("already finished")),
        post("/api/v1/tasks/{id}/rerun", "Queue a new task with the same command and spec", rerun)
            .parameters(vec![id_parameter()])
            .reply(201, Reply::Json("the new task", task_ref()))
            .reply(404, Reply::NO_SUCH_TASK),
        get("/api/v1/robots", Access::Read, "Robots and their state", robots).reply(
            200,
            Reply::Json(
                "robots",
                json!({"type": "object", "properties": {"robots": {"type": "array", "items": schema_ref("Robot")}}}),
            ),
        ),
        get("/api/v1/world", Access::Read, "The world: bounds, obstacles, bins, objects, floor lines, places", world)
            .reply(200, Reply::Json("the world", schema_ref("World"))),
        get("/api/v1/metrics/summary", Access::Read, "Task counts, completion rate, task times", summary)
            .reply(200, Reply::Json("summary", schema_ref("Summary"))),
        get("/api/v1/alerts", Access::Read, "The monitor's alerts firing now, and their thresholds", alerts).reply(
            200,
            Reply::Json(
                "alerts",
                json!({"type": "object", "properties": {
                    "alerts": {"type": "array", "items": {"type": "object", "properties": {
                        "name": {"type": "string"}, "robot": {"type": ["string", "null"]},
                        "value": {"type": "number"}, "threshold": {"type": "number"}, "summary": {"type": "string"}}}},
                    "thresholds": {"type": "object"}}}),
            ),
        ),
        post("/api/v1/estop", "Latch (true) or reset (false) the emergency stop", estop)
            .body(json!({"type": "object", "additionalProperties": false, "required": ["engaged"], "properties": {"engaged": {"type": "boolean"}}}))
            .reply(
                200,
                Reply::Json("the latch now", json!({"type": "object", "properties": {"engaged": {"type": "boolean"}}})),
            ),
        get(
            WEBSOCKET_PATH,
            Access::Read,
            "WebSocket: text frames {type: state|task|event|alerts|gesture|motion}; state ≈10 Hz with poses, LiDAR, paths, objects, estop (and, for a robot with a 3-D world, poses3d, joints, wrench); motion: 30 per simulated second of a motion that runs inside one robot call (an arm's pick); alerts when the firing set changes (and first, when any fire)",
            websocket,
        )
        .parameters(vec![
            json!({"name": "token", "in": "query", "schema": {"type": "string"}, "description": "the token, for browsers (which cannot set headers on a WebSocket)"}),
        ])
        .reply(101, Reply::Empty("switching protocols")),
        get(
            "/metrics",
            Access::Read,
            "Prometheus metrics (off loopback, scrape with `authorization: {credentials: TOKEN}`)",
            prometheus,
        )
        .reply(200, Reply::Media("text exposition 0.0.4", "text/plain")),
    ]
    .into_iter()
    .chain(crate::planner::routes())
    .chain(crate::speech::routes())
    .chain(crate::gestures::routes())
    .chain(crate::books_api::routes())
    .collect()
}

/// The paths anyone may read, whatever [`ReadAccess`] says (the [`Access::Open`] routes).
type OpenPaths = Arc<[&'static str]>;

/// Every route of [`routes`], behind the middleware. `extra` routes (tests, extensions) get the
/// same middleware, and are never open.
pub(crate) fn router(shared: AppState, extra: Router<AppState>) -> Router {
    let body_limit = shared.body_limit;
    let cors = shared.cors_origin.clone();
    let routes = routes();
    let open: OpenPaths = routes.iter().filter(|r| r.access == Access::Open).map(|r| r.path).collect();
    let mut app = Router::new();
    for route in routes {
        // Two methods on one path merge into one method router (axum panics on a repeated one).
        app = app.route(route.path, route.handler);
    }
    let mut app = app
        .merge(extra)
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(middleware::from_fn_with_state((shared.clone(), open), authenticate))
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

/// The token check, by method (so it answers before routing: an unknown path or method is a 401
/// to a caller without the token): reads need it when [`ReadAccess::Token`] unless the path is
/// an [`Access::Open`] route's; every other method needs it.
async fn authenticate(State((shared, open)): State<(AppState, OpenPaths)>, request: Request, next: Next) -> Response {
    let needs_token = match *request.method() {
        // A CORS preflight carries no credentials by design.
        Method::OPTIONS => false,
        Method::GET | Method::HEAD => shared.read_access == ReadAccess::Token && !open.contains(&request.uri().path()),
        _ => true,
    };
    if needs_token
        && !presented_token(&request).is_some_and(|t| constant_time_eq(t.as_bytes(), shared.token.as_bytes()))
    {
        return ApiError::Unauthorized.into_response();
    }
    next.run(request).await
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

async fn view3d_js() -> Response {
    ([(header::CONTENT_TYPE, "text/javascript; charset=utf-8"), (header::CACHE_CONTROL, "no-cache")], assets::VIEW3D_JS)
        .into_response()
}

async fn three_js() -> Response {
    // The file's name carries its version: it never changes under that name.
    (
        [
            (header::CONTENT_TYPE, "text/javascript; charset=utf-8"),
            (header::CACHE_CONTROL, "public, max-age=31536000, immutable"),
        ],
        assets::THREE_JS,
    )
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
    // Built once: it depends on nothing but the route table and the crate's version.
    static DOCUMENT: OnceLock<Value> = OnceLock::new();
    json_response(StatusCode::OK, DOCUMENT.get_or_init(|| crate::openapi::document(&routes())))
}

/// `{"command": "…"}`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CommandBody {
    command: String,
    /// The conversation this command belongs to (see [`crate::submit::check_session`]).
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
    /// The conversation a command belongs to (see [`crate::submit::check_session`]).
    #[serde(default)]
    session: Option<String>,
}

impl BodyShape for SubmitBody {
    const SHAPE: &'static str = "a JSON object with a `command` field (text) or a `spec` field (a TaskSpec)";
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
    // A question about the world is answered, never queued ("what is in the red bin?").
    if let Some(answer) = shared.parser.answer(check_command(&body.command)?) {
        return Ok(json_response(StatusCode::OK, &json!({ "answer": answer })));
    }
    let parsed = parse_command(&shared, body.session.as_deref(), &body.command)?;
    Ok(json_response(StatusCode::OK, &json!({ "spec": parsed.spec })))
}

async fn submit(State(shared): State<AppState>, JsonBody(body): JsonBody<SubmitBody>) -> ApiResult {
    let task = match (body.command, body.spec) {
        (Some(_), Some(_)) => return Err(ApiError::BadRequest("give `command` or `spec`, not both".to_owned())),
        (None, None) => {
            return Err(ApiError::BadRequest("the body needs `command` (text) or `spec` (a TaskSpec)".to_owned()));
        }
        (Some(command), None) => match submit_command(&shared, body.session.as_deref(), &command).await? {
            Submitted::Answer(answer) => return Ok(json_response(StatusCode::OK, &json!({ "answer": answer }))),
            Submitted::Task(task) => *task,
        },
        (None, Some(spec)) => {
            let spec = check_spec(spec)?;
            shared.parser.check(&spec).map_err(ApiError::Clarification)?;
            // The task list shows what the spec says, as a command a person could have typed.
            queue(&shared, &spec.to_string(), &spec).await?
        }
    };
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

async fn find_task(shared: &Shared, id: i64, with_report: bool) -> Result<Task, ApiError> {
    shared.db.task(id, with_report).await?.ok_or_else(|| ApiError::NotFound(format!("no task {id}")))
}

async fn get_task(State(shared): State<AppState>, Path(raw): Path<String>) -> ApiResult {
    let task = find_task(&shared, task_id(&raw)?, true).await?;
    let mut value = serde_json::to_value(&task).map_err(|e| ApiError::Internal(e.to_string()))?;
    let recorded = shared.recordings.as_ref().is_some_and(|r| r.file(task.id).is_file());
    if let (true, Value::Object(map)) = (recorded, &mut value) {
        map.insert("recording".into(), json!(format!("/api/v1/tasks/{}/recording", task.id)));
    }
    Ok(json_response(StatusCode::OK, &value))
}

/// The media type of MCAP files (as Foxglove's docs register it).
const RECORDING_MEDIA_TYPE: &str = "application/x-mcap";

async fn cameras(State(shared): State<AppState>) -> ApiResult {
    shared.want_cameras();
    let names: Vec<String> =
        shared.snapshot.read().unwrap_or_else(|e| e.into_inner()).cameras.keys().cloned().collect();
    let list: Vec<Value> =
        names.iter().map(|n| json!({"name": n, "url": format!("/api/v1/cameras/{n}.png")})).collect();
    Ok(json_response(StatusCode::OK, &json!({"cameras": list})))
}

async fn camera_image(State(shared): State<AppState>, Path(file): Path<String>) -> ApiResult {
    shared.want_cameras();
    let (image, names) = {
        let snapshot = shared.snapshot.read().unwrap_or_else(|e| e.into_inner());
        let name = file.strip_suffix(".png").unwrap_or("");
        (snapshot.cameras.get(name).cloned(), snapshot.cameras.keys().cloned().collect::<Vec<_>>())
    };
    match image {
        Some(png) => Ok((
            [(header::CONTENT_TYPE, "image/png".to_owned()), (header::CACHE_CONTROL, "no-store".to_owned())],
            png.to_vec(),
        )
            .into_response()),
        None if names.is_empty() => Err(ApiError::NotFound("this robot has no cameras to show".to_owned())),
        None => Err(ApiError::NotFound(format!(
            "no camera image `{file}` (this robot's: {})",
            names.iter().map(|n| format!("{n}.png")).collect::<Vec<_>>().join(", ")
        ))),
    }
}

async fn get_recording(State(shared): State<AppState>, Path(raw): Path<String>) -> ApiResult {
    let id = task_id(&raw)?;
    let task = find_task(&shared, id, false).await?;
    let Some(config) = shared.recordings.as_ref() else {
        return Err(ApiError::NotFound(format!(
            "task {id} has no recording: this server records nothing (started with --record off or an in-memory database)"
        )));
    };
    let file = config.file(id);
    let read = tokio::task::spawn_blocking(move || std::fs::read(file))
        .await
        .map_err(|e| ApiError::Internal(format!("reading the recording: {e}")))?;
    match read {
        Ok(bytes) => Ok((
            [
                (header::CONTENT_TYPE, RECORDING_MEDIA_TYPE.to_owned()),
                (header::CONTENT_DISPOSITION, format!("attachment; filename=\"task-{id}.mcap\"")),
            ],
            bytes,
        )
            .into_response()),
        Err(error) if error.kind() == std::io::ErrorKind::NotFound => Err(ApiError::NotFound(match task.status {
            TaskStatus::Queued | TaskStatus::Running => {
                format!(
                    "task {id} has no recording yet: it is {} (the recording appears when it finishes)",
                    task.status.as_str()
                )
            }
            _ => format!(
                "task {id} has no recording: it ran before recording was on, or the retention limit (--record-keep {}) removed it",
                config.keep
            ),
        })),
        Err(error) => Err(ApiError::Internal(format!("reading task {id}'s recording: {error}"))),
    }
}

async fn cancel(State(shared): State<AppState>, Path(raw): Path<String>) -> ApiResult {
    let id = task_id(&raw)?;
    let task = find_task(&shared, id, false).await?;
    if task.status == TaskStatus::Queued {
        if let Some(cancelled) = shared.db.cancel_queued(id).await? {
            // A fleet may already be looking at it (queued tasks are shown to its dispatcher).
            if let Some(cancels) = &shared.fleet_cancels {
                cancels.lock().unwrap_or_else(|e| e.into_inner()).push(id);
            }
            shared.task_changed(&cancelled);
            return Ok(json_response(StatusCode::OK, &cancelled));
        }
    }
    // Queued a moment ago but claimed since, or running: ask the worker to halt it.
    let task = find_task(&shared, id, false).await?;
    match task.status {
        TaskStatus::Running => {
            shared.request_cancel(id);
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

async fn alerts(State(shared): State<AppState>) -> ApiResult {
    // Evaluated now, so that the answer reflects what was just measured (a change is also sent
    // to the WebSocket, as the once-a-second evaluation would).
    shared.evaluate_alerts();
    let body = json!({"alerts": shared.metrics.active_alerts(), "thresholds": shared.alert_thresholds});
    Ok(json_response(StatusCode::OK, &body))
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
    if let Some(alerts) = shared.alerts_frame()
        && socket.send(Message::Text(alerts.as_ref().into())).await.is_err()
    {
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
    use std::collections::BTreeSet;

    use super::routes;
    use crate::route::{Access, Verb};

    #[test]
    fn the_openapi_paths_are_the_route_table() {
        let routes = routes();
        let document = crate::openapi::document(&routes);
        let table: BTreeSet<(&str, &str)> = routes.iter().map(|r| (r.path, r.verb.key())).collect();
        assert_eq!(table.len(), routes.len(), "a method and path is listed twice in the table");
        let paths = document["paths"].as_object().expect("paths is an object");
        let documented: BTreeSet<(&str, &str)> = paths
            .iter()
            .flat_map(|(path, methods)| {
                methods.as_object().expect("a path item is an object").keys().map(move |m| (path.as_str(), m.as_str()))
            })
            .collect();
        assert_eq!(documented, table);
        for route in &routes {
            let operation = &paths[route.path][route.verb.key()];
            assert_eq!(operation["summary"], route.summary, "{} {}", route.verb.key(), route.path);
            // What the document says of who may call a route is the rule the middleware applies.
            let (security, unauthorized) = (operation.get("security"), operation["responses"].get("401"));
            match route.access {
                Access::Open => assert!(security.is_none() && unauthorized.is_none(), "{}", route.path),
                Access::Read => {
                    assert_eq!(security, Some(&serde_json::json!([{"bearer": []}, {}])), "{}", route.path);
                    assert!(unauthorized.is_some(), "{}", route.path);
                }
                Access::Write => {
                    assert_eq!(security, Some(&serde_json::json!([{"bearer": []}])), "{}", route.path);
                    assert!(unauthorized.is_some(), "{}", route.path);
                }
            }
            // The middleware asks for the token on every method but GET/HEAD, so a POST is never
            // documented as a read, nor a GET as a change.
            assert_eq!(route.access == Access::Write, route.verb != Verb::Get, "{}", route.path);
            assert_eq!(route.body.is_some(), operation.get("requestBody").is_some(), "{}", route.path);
            for (status, _) in &route.replies {
                assert!(operation["responses"].get(status.to_string()).is_some(), "{} {status}", route.path);
            }
        }
    }
}
