//! The OpenAPI 3.1 document: the schemas written out by hand (a derive framework would cost more
//! compile time than this whole file), the `paths` built from the API's route table.

use serde_json::{Map, Value, json};

use crate::body::MAX_COMMAND_CHARS;
use crate::route::{Access, Reply, Route};

/// A reference to one of the document's schemas.
pub(crate) fn schema_ref(name: &str) -> Value {
    json!({"$ref": format!("#/components/schemas/{name}")})
}

/// The `{id}` path parameter of the routes that name a task.
pub(crate) fn id_parameter() -> Value {
    json!({"name": "id", "in": "path", "required": true, "schema": {"type": "integer", "minimum": 1}})
}

/// The task crate's TaskSpec schema (a JSON Schema 2020-12 document), re-rooted under
/// `components/schemas`: its `$defs` become sibling schemas and its references follow them.
fn task_spec_schemas() -> serde_json::Map<String, Value> {
    let text = ferrobot_task::spec_schema().to_string().replace("#/$defs/", "#/components/schemas/");
    let mut schemas = serde_json::Map::new();
    if let Ok(Value::Object(mut spec)) = serde_json::from_str::<Value>(&text) {
        spec.remove("$schema");
        if let Some(Value::Object(defs)) = spec.remove("$defs") {
            schemas.extend(defs);
        }
        schemas.insert("TaskSpec".to_owned(), Value::Object(spec));
    }
    schemas
}

/// The document served at `/api/v1/openapi.json`, describing `routes`.
pub(crate) fn document<H>(routes: &[Route<H>]) -> Value {
    let nullable_string = json!({"type": ["string", "null"]});
    let mut schemas = json!({
        "Error": {
            "type": "object",
            "required": ["error"],
            "properties": {"error": {
                "type": "object",
                "required": ["code", "message"],
                "properties": {
                    "code": {"enum": ["unauthorized", "bad_request", "payload_too_large", "not_found", "clarification", "conflict", "internal", "method_not_allowed", "unsupported_media_type"]},
                    "message": {"type": "string"},
                    "kind": {"type": "string", "description": "clarification only: empty, unknown_word, unparsed, ambiguous, not_found, impossible, no_context"},
                    "suggestions": {"type": "array", "items": {"type": "string"}}
                }
            }}
        },
        "TaskStatus": {"enum": ["queued", "running", "succeeded", "failed", "cancelled", "interrupted"]},
        "Task": {
            "type": "object",
            "required": ["id", "command", "spec", "status", "failure_reason", "created_at", "started_at", "finished_at", "sim_time_s", "retries"],
            "properties": {
                "id": {"type": "integer"},
                "command": {"type": "string"},
                "spec": {"oneOf": [{"$ref": "#/components/schemas/TaskSpec"}, {"type": "null"}]},
                "status": {"$ref": "#/components/schemas/TaskStatus"},
                "failure_reason": nullable_string,
                "created_at": {"type": "string", "format": "date-time"},
                "started_at": {"type": ["string", "null"], "format": "date-time"},
                "finished_at": {"type": ["string", "null"], "format": "date-time"},
                "sim_time_s": {"type": ["number", "null"]},
                "retries": {"type": ["integer", "null"]},
                "rerun_of": {"type": ["integer", "null"], "description": "the task this one re-runs (rerun, or a restart's re-queue of an interrupted task)"},
                "report": {"type": "object", "description": "TaskReport (events, tree_xml, metrics); GET one task only, once finished"},
                "recording": {"type": "string", "description": "URL of the task's MCAP recording; GET one task only, once finished and when the server records"}
            }
        },
        "Submit": {
            "type": "object",
            "additionalProperties": false,
            "description": "exactly one of command and spec; a spec gets the same checks as a command (422 when it does not fit the world) and its task's command is the spec in words",
            "properties": {
                "command": {"type": "string", "minLength": 1, "maxLength": MAX_COMMAND_CHARS},
                "spec": {"$ref": "#/components/schemas/TaskSpec"},
                "session": {"$ref": "#/components/schemas/Session"}
            }
        },
        "Command": {
            "type": "object",
            "additionalProperties": false,
            "required": ["command"],
            "properties": {
                "command": {"type": "string", "minLength": 1, "maxLength": MAX_COMMAND_CHARS},
                "session": {"$ref": "#/components/schemas/Session"}
            }
        },
        "Session": {
            "type": "string", "pattern": "^[A-Za-z0-9._-]{1,64}$",
            "description": "the client's conversation id: \"it\", \"there\" and an open \"which one?\" belong to it (kept 30 min after its last command); without one a command has no context"
        },
        "Point": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2, "description": "[x, y] (m), world frame"},
        "Pose": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3, "description": "[x (m), y (m), yaw (rad)]"},
        "Shape": {
            "type": "object",
            "required": ["type"],
            "properties": {
                "type": {"enum": ["circle", "box", "polygon"]},
                "center": {"$ref": "#/components/schemas/Point"},
                "radius": {"type": "number"},
                "size": {"$ref": "#/components/schemas/Point"},
                "yaw": {"type": "number"},
                "points": {"type": "array", "items": {"$ref": "#/components/schemas/Point"}}
            }
        },
        "Robot": {
            "type": "object",
            "properties": {
                "name": {"type": "string"},
                "pose": {"$ref": "#/components/schemas/Pose"},
                "velocity": {"type": "array", "items": {"type": "number"}, "description": "[v (m/s), omega (rad/s)]"},
                "holding": nullable_string,
                "estop": {"type": "boolean"}
            }
        },
        "World": {
            "type": "object",
            "properties": {
                "name": {"type": "string"},
                "bounds": {"type": "object", "properties": {"min": {"$ref": "#/components/schemas/Point"}, "max": {"$ref": "#/components/schemas/Point"}}},
                "obstacles": {"type": "array", "items": {"$ref": "#/components/schemas/Shape"}},
                "bins": {"type": "array", "items": {"type": "object", "properties": {"name": {"type": "string"}, "colour": {"type": "array", "items": {"type": "integer"}}, "shape": {"$ref": "#/components/schemas/Shape"}}}},
                "objects": {"type": "array", "items": {"type": "object", "properties": {"name": {"type": "string"}, "kind": {"type": "string"}, "colour": {"type": "array", "items": {"type": "integer"}}, "shape": {"$ref": "#/components/schemas/Shape"}, "held_by": nullable_string}}},
                "line_graph": {"type": "object", "properties": {"nodes": {"type": "array", "items": {"type": "object", "properties": {"name": {"type": "string"}, "position": {"$ref": "#/components/schemas/Point"}}}}, "edges": {"type": "array", "items": {"type": "array", "items": {"type": "integer"}}}}},
                "places": {"type": "array", "items": {"type": "object", "properties": {"name": {"type": "string"}, "position": {"$ref": "#/components/schemas/Point"}, "kind": {"type": "string"}}}}
            }
        },
        "Summary": {
            "type": "object",
            "properties": {
                "tasks_by_status": {"type": "object", "additionalProperties": {"type": "integer"}},
                "completion_rate": {"type": "number"},
                "mean_task_s": {"type": "number"},
                "p95_task_s": {"type": "number"},
                "recent": {"type": "array", "items": {"type": "object", "properties": {"id": {"type": "integer"}, "sim_time_s": {"type": ["number", "null"]}, "success": {"type": "boolean"}, "finished_at": nullable_string}}}
            }
        }
    });
    if let Some(map) = schemas.as_object_mut() {
        map.extend(task_spec_schemas());
    }
    json!({
        "openapi": "3.1.0",
        "info": {
            "title": "ferrobot task server",
            "version": env!("CARGO_PKG_VERSION"),
            "description": "Submit plain-language robot tasks, watch them run in the simulator, keep their history. POSTs need `Authorization: Bearer <token>` (the scheme in any case: `bearer` works). Reads (every GET but the dashboard page, its assets, health, ready and this document) need it too when the server listens off loopback without `--public-read`; the WebSocket also takes it as `?token=`. Bodies are JSON objects: a body sent with another Content-Type (text/plain, a form) is a 415; one without a Content-Type is read as JSON."
        },
        "components": {
            "securitySchemes": {"bearer": {"type": "http", "scheme": "bearer", "description": "the server's token (`--token`, FERROBOT_TOKEN, or generated on first start and printed); the scheme word is case-insensitive"}},
            "schemas": schemas
        },
        "paths": paths(routes)
    })
}

/// The `paths` object: every route of the table, under its path and method.
fn paths<H>(routes: &[Route<H>]) -> Value {
    let mut paths = Map::new();
    for route in routes {
        if let Value::Object(methods) = paths.entry(route.path).or_insert_with(|| Value::Object(Map::new())) {
            methods.insert(route.verb.key().to_owned(), operation(route));
        }
    }
    Value::Object(paths)
}

/// One operation object. Its security and the answers it shares with its kind follow from the
/// route's access rule (401 on every guarded route) and body (400, 413 and 415 on every route
/// that takes one); its own answers come after and may override them.
fn operation<H>(route: &Route<H>) -> Value {
    let mut operation = Map::new();
    operation.insert("summary".to_owned(), json!(route.summary));
    match route.access {
        Access::Open => {}
        // Reads: the token, or none where reads are public (loopback, `--public-read`).
        Access::Read => {
            operation.insert("security".to_owned(), json!([{"bearer": []}, {}]));
        }
        Access::Write => {
            operation.insert("security".to_owned(), json!([{"bearer": []}]));
        }
    }
    if !route.parameters.is_empty() {
        operation.insert("parameters".to_owned(), Value::Array(route.parameters.clone()));
    }
    let mut responses = Map::new();
    if route.access != Access::Open {
        responses.insert("401".to_owned(), reply(&Reply::UNAUTHORIZED));
    }
    if let Some(schema) = &route.body {
        operation.insert(
            "requestBody".to_owned(),
            json!({"required": true, "content": {"application/json": {"schema": schema}}}),
        );
        for (status, shared) in [(400, Reply::BAD_REQUEST), (413, Reply::TOO_LARGE), (415, Reply::NOT_JSON)] {
            responses.insert(status.to_string(), reply(&shared));
        }
    }
    for (status, own) in &route.replies {
        responses.insert(status.to_string(), reply(own));
    }
    operation.insert("responses".to_owned(), Value::Object(responses));
    Value::Object(operation)
}

/// A response object.
fn reply(reply: &Reply) -> Value {
    match reply {
        Reply::Json(description, schema) => {
            json!({"description": description, "content": {"application/json": {"schema": schema}}})
        }
        Reply::Media(description, media_type) => json!({"description": description, "content": {(*media_type): {}}}),
        Reply::Error(description) => {
            json!({"description": description, "content": {"application/json": {"schema": schema_ref("Error")}}})
        }
        Reply::Empty(description) => json!({"description": description}),
    }
}
