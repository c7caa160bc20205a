//! The AI System Planner: its page (`/planner`, the catalogue inlined so the page asks the server
//! nothing until the user exports or runs), the catalogue as JSON, the exports, and Run — which
//! queues the spec's plain-language tasks on this server's robot and says which parts need
//! `ferrobot spec run` (a fleet, a formation, a training run, a tree or a state machine).

use std::collections::HashMap;
use std::sync::OnceLock;

use axum::extract::{Query, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{self, MethodRouter};
use ferrobot_sysplan::{ExportFormat, Launch, Problem, SystemSpec, catalogue, launches, validate};
use serde_json::{Value, json};

use crate::body::{BodyShape, JsonBody};
use crate::error::{ApiError, error_body};
use crate::openapi::schema_ref;
use crate::route::{Access, Reply, Route, Verb};
use crate::state::AppState;

/// The page and its script, embedded at build time as the dashboard's are.
const PLANNER_HTML: &str = include_str!("../assets/planner.html");
const PLANNER_JS: &str = include_str!("../assets/planner.js");

/// Where the page's HTML takes the catalogue.
const CATALOGUE_MARK: &str = "<!--CATALOGUE-->";

/// The planner's routes, for the API's route table.
pub(crate) fn routes() -> Vec<Route<MethodRouter<AppState>>> {
    let spec_body = json!({"type": "object", "description": "a system spec (ferrobot-sysplan's SystemSpec, as `ferrobot spec` reads it)"});
    let invalid = Reply::Json(
        "the spec names something this build does not have: every problem with its field",
        json!({"type": "object", "properties": {"error": {"type": "object", "properties": {
            "code": {"const": "invalid_spec"}, "message": {"type": "string"},
            "problems": {"type": "array", "items": {"type": "object", "properties": {
                "field": {"type": "string"}, "line": {"type": "integer"}, "message": {"type": "string"}}}}}}}}),
    );
    vec![
        Route::new(Verb::Get, "/planner", Access::Open, "The AI System Planner (HTML)", routing::get(page))
            .reply(200, Reply::Media("HTML page", "text/html")),
        Route::new(Verb::Get, "/assets/planner.js", Access::Open, "The planner's script", routing::get(script))
            .reply(200, Reply::Media("JavaScript", "text/javascript")),
        Route::new(
            Verb::Get,
            "/api/v1/system/capabilities",
            Access::Read,
            "What this build can do, choice by choice: the module behind each and its measured figure",
            routing::get(capabilities),
        )
        .reply(200, Reply::Json("the catalogue", json!({"type": "object"}))),
        Route::new(
            Verb::Post,
            "/api/v1/system/export",
            Access::Write,
            "Validate a system spec and return it as a document (docx, xlsx, pdf) or as data (yaml, json)",
            routing::post(export),
        )
        .parameters(vec![json!({"name": "format", "in": "query", "required": true,
            "schema": {"enum": ["docx", "xlsx", "pdf", "yaml", "json"]}})])
        .body(spec_body.clone())
        .reply(200, Reply::Media("the file", "application/octet-stream"))
        .reply(400, Reply::BAD_REQUEST)
        .reply(422, invalid.clone()),
        Route::new(
            Verb::Post,
            "/api/v1/system/run",
            Access::Write,
            "Validate a system spec and queue its plain-language tasks on this server's robot; what the server cannot start is named with `ferrobot spec run`",
            routing::post(run),
        )
        .body(spec_body)
        .reply(
            201,
            Reply::Json(
                "queued",
                json!({"type": "object", "properties": {
                    "tasks": {"type": "array", "items": schema_ref("Task")},
                    "not_started": {"type": "array", "items": {"type": "object"}}}}),
            ),
        )
        .reply(400, Reply::BAD_REQUEST)
        .reply(409, Reply::Error("nothing in the spec runs on this server: use `ferrobot spec run FILE`"))
        .reply(422, invalid),
    ]
}

async fn page() -> Response {
    // Built once: the catalogue is this build's and does not change while it runs.
    static PAGE: OnceLock<String> = OnceLock::new();
    let page = PAGE.get_or_init(|| {
        // `</` inside a script element would end it early.
        let catalogue = serde_json::to_string(&catalogue()).unwrap_or_else(|_| "{}".into()).replace("</", "<\\/");
        PLANNER_HTML.replace(CATALOGUE_MARK, &catalogue)
    });
    ([(header::CONTENT_TYPE, "text/html; charset=utf-8"), (header::CACHE_CONTROL, "no-cache")], page.clone())
        .into_response()
}

async fn script() -> Response {
    ([(header::CONTENT_TYPE, "text/javascript; charset=utf-8"), (header::CACHE_CONTROL, "no-cache")], PLANNER_JS)
        .into_response()
}

async fn capabilities() -> Response {
    (StatusCode::OK, axum::Json(catalogue())).into_response()
}

/// A spec as the body: any JSON object, read as a [`SystemSpec`] after the body checks.
struct SpecBody(Value);

impl<'de> serde::Deserialize<'de> for SpecBody {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Value::deserialize(d).map(SpecBody)
    }
}

impl BodyShape for SpecBody {
    const SHAPE: &'static str = "a JSON object: a system spec (name, robot, decision, …)";
}

/// The spec, or the answer that says what is wrong with it.
fn checked(body: Value) -> Result<SystemSpec, Response> {
    let spec: SystemSpec = serde_json::from_value(body)
        .map_err(|e| ApiError::BadRequest(format!("the body is not a system spec: {e}")).into_response())?;
    let problems = validate(&spec);
    if problems.is_empty() { Ok(spec) } else { Err(invalid(&problems)) }
}

fn invalid(problems: &[Problem]) -> Response {
    let message = problems.iter().map(ToString::to_string).collect::<Vec<_>>().join("; ");
    let mut body = error_body("invalid_spec", &message);
    body["error"]["problems"] = json!(problems);
    (StatusCode::UNPROCESSABLE_ENTITY, axum::Json(body)).into_response()
}

/// A file name from the spec's name: letters, digits, `-` and `_`.
fn file_stem(name: &str) -> String {
    let stem: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' { c.to_ascii_lowercase() } else { '_' })
        .collect();
    let stem = stem.trim_matches('_').to_string();
    if stem.is_empty() { "system_spec".into() } else { stem }
}

async fn export(Query(query): Query<HashMap<String, String>>, JsonBody(body): JsonBody<SpecBody>) -> Response {
    let Some(name) = query.get("format") else {
        return ApiError::BadRequest("give `?format=docx|xlsx|pdf|yaml|json`".into()).into_response();
    };
    if let Some(key) = query.keys().find(|k| k.as_str() != "format") {
        return ApiError::BadRequest(format!("unknown query parameter `{key}` (known: format)")).into_response();
    }
    let format = match ExportFormat::parse(name) {
        Ok(f) => f,
        Err(e) => return ApiError::BadRequest(e.to_string()).into_response(),
    };
    let spec = match checked(body.0) {
        Ok(spec) => spec,
        Err(response) => return response,
    };
    // PDF layout and ZIP packing take milliseconds; keep them off the async workers anyway.
    let written = tokio::task::spawn_blocking(move || ferrobot_sysplan::export(&spec, format).map(|b| (b, spec.name)))
        .await
        .map_err(|e| e.to_string())
        .and_then(|r| r.map_err(|e| e.to_string()));
    match written {
        Ok((bytes, name)) => (
            [
                (header::CONTENT_TYPE, format.media_type().to_string()),
                (
                    header::CONTENT_DISPOSITION,
                    format!("attachment; filename=\"{}.{}\"", file_stem(&name), format.extension()),
                ),
            ],
            bytes,
        )
            .into_response(),
        Err(message) => ApiError::Internal(message).into_response(),
    }
}

async fn run(State(shared): State<AppState>, JsonBody(body): JsonBody<SpecBody>) -> Response {
    let spec = match checked(body.0) {
        Ok(spec) => spec,
        Err(response) => return response,
    };
    let mut commands = Vec::new();
    let mut not_started = Vec::new();
    for launch in launches(&spec) {
        match launch {
            // The server's own robot runs tasks; the world it runs them in is the server's.
            Launch::Tasks { tasks, .. } => commands.extend(tasks),
            other => not_started.push(json!({
                "launch": other.name(),
                "reason": format!("this server runs plain-language tasks on its own robot; a {} needs `ferrobot spec run FILE`", other.name().replace('_', " ")),
            })),
        }
    }
    if commands.is_empty() {
        let names: Vec<&str> = not_started.iter().filter_map(|n| n["launch"].as_str()).collect();
        return ApiError::Conflict(format!(
            "nothing in this spec runs on this server ({}): save it and use `ferrobot spec run FILE`",
            names.join(", ")
        ))
        .into_response();
    }
    // Every task is understood before any is queued, so a spec queues whole or not at all.
    let mut parsed = Vec::new();
    for (i, command) in commands.iter().enumerate() {
        match shared.parser.parse(None, command.trim()) {
            Ok(p) => parsed.push((command.trim().to_string(), p.spec)),
            Err(c) => {
                let problem = Problem {
                    field: format!("decision.tasks[{i}]"),
                    line: 0,
                    message: format!("\"{command}\": {}", c.error),
                };
                return invalid(&[problem]);
            }
        }
    }
    let gate = shared.queue_gate.read().await;
    let mut queued = Vec::new();
    for (command, spec) in parsed {
        let spec = match serde_json::to_value(&spec) {
            Ok(v) => v,
            Err(e) => return ApiError::Internal(e.to_string()).into_response(),
        };
        match shared.db.insert_task(&command, Some(&spec), None).await {
            Ok(task) => {
                shared.task_changed(&task);
                queued.push(task);
            }
            Err(e) => return ApiError::from(e).into_response(),
        }
    }
    drop(gate);
    shared.wake_worker();
    let safety = if spec.safety == ferrobot_sysplan::SafetySection::default() {
        None
    } else {
        Some("the server runs its tasks under its own safety limits; `ferrobot spec run` applies the spec's")
    };
    (StatusCode::CREATED, axum::Json(json!({"tasks": queued, "not_started": not_started, "note": safety})))
        .into_response()
}
