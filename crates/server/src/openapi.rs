//! The OpenAPI 3.1 description of every route, written out by hand (a derive framework would
//! cost more compile time than this whole file).

use serde_json::{Value, json};

fn error_response(description: &str) -> Value {
    json!({"description": description, "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Error"}}}})
}

fn json_body(schema: Value) -> Value {
    json!({"required": true, "content": {"application/json": {"schema": schema}}})
}

fn ok(description: &str, schema: Value) -> Value {
    json!({"description": description, "content": {"application/json": {"schema": schema}}})
}

fn task_ref() -> Value {
    json!({"$ref": "#/components/schemas/Task"})
}

fn id_parameter() -> Value {
    json!({"name": "id", "in": "path", "required": true, "schema": {"type": "integer", "minimum": 1}})
}

fn secured() -> Value {
    json!([{"bearer": []}])
}

/// Reads: the token, or none where reads are public (loopback, `--public-read`).
fn read_secured() -> Value {
    json!([{"bearer": []}, {}])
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

/// The document served at `/api/v1/openapi.json`.
pub(crate) fn document() -> Value {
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
                "report": {"type": "object", "description": "TaskReport (events, tree_xml, metrics); GET one task only, once finished"}
            }
        },
        "Submit": {
            "type": "object",
            "additionalProperties": false,
            "description": "exactly one of command and spec; a spec gets the same checks as a command (422 when it does not fit the world) and its task's command is the spec in words",
            "properties": {
                "command": {"type": "string", "minLength": 1, "maxLength": crate::api::MAX_COMMAND_CHARS},
                "spec": {"$ref": "#/components/schemas/TaskSpec"},
                "session": {"$ref": "#/components/schemas/Session"}
            }
        },
        "Command": {
            "type": "object",
            "additionalProperties": false,
            "required": ["command"],
            "properties": {
                "command": {"type": "string", "minLength": 1, "maxLength": crate::api::MAX_COMMAND_CHARS},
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
    let unauthorized = error_response("missing or wrong bearer token");
    let bad_request = error_response("malformed body, unknown field, empty or too long command");
    let too_large = error_response("body over the limit");
    let not_json = error_response("the body was sent with a Content-Type other than application/json");
    let clarification = error_response("the command was not understood: a question back, with suggestions");
    let not_found = error_response("no such task");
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
        "paths": {
            "/": {"get": {"summary": "The dashboard (HTML)", "responses": {"200": {"description": "HTML page", "content": {"text/html": {}}}}}},
            "/assets/app.js": {"get": {"summary": "Dashboard script", "responses": {"200": {"description": "JavaScript", "content": {"text/javascript": {}}}}}},
            "/assets/style.css": {"get": {"summary": "Dashboard style sheet", "responses": {"200": {"description": "CSS", "content": {"text/css": {}}}}}},
            "/api/v1/health": {"get": {"summary": "Liveness", "responses": {"200": ok("alive", json!({"type": "object", "properties": {"status": {"const": "ok"}, "version": {"type": "string"}}}))}}},
            "/api/v1/ready": {"get": {"summary": "Readiness (database reachable)", "responses": {
                "200": ok("ready", json!({"type": "object", "properties": {"ready": {"type": "boolean"}, "database": {"enum": ["sqlite", "postgres"]}}})),
                "503": ok("database unreachable", json!({"type": "object"}))
            }}},
            "/api/v1/openapi.json": {"get": {"summary": "This document", "responses": {"200": ok("OpenAPI 3.1", json!({"type": "object"}))}}},
            "/api/v1/parse": {"post": {
                "summary": "Parse a command against the current world; nothing is stored",
                "security": secured(),
                "requestBody": json_body(json!({"$ref": "#/components/schemas/Command"})),
                "responses": {
                    "200": ok("what it means", json!({"type": "object", "properties": {"spec": {"$ref": "#/components/schemas/TaskSpec"}}})),
                    "400": bad_request.clone(), "401": unauthorized.clone(), "413": too_large.clone(), "415": not_json.clone(), "422": clarification.clone()
                }
            }},
            "/api/v1/tasks": {
                "get": {
                    "summary": "List tasks, newest first; page with limit and offset, filter by status",
                    "security": read_secured(),
                    "parameters": [
                        {"name": "status", "in": "query", "schema": {"$ref": "#/components/schemas/TaskStatus"}},
                        {"name": "limit", "in": "query", "schema": {"type": "integer", "minimum": 0, "maximum": 500, "default": 50}},
                        {"name": "offset", "in": "query", "schema": {"type": "integer", "minimum": 0, "default": 0}}
                    ],
                    "responses": {
                        "200": ok("a page", json!({"type": "object", "properties": {"tasks": {"type": "array", "items": task_ref()}, "total": {"type": "integer"}}})),
                        "400": bad_request.clone(), "401": unauthorized.clone()
                    }
                },
                "post": {
                    "summary": "Submit a task (stored before the answer: it survives a crash)",
                    "security": secured(),
                    "requestBody": json_body(json!({"$ref": "#/components/schemas/Submit"})),
                    "responses": {
                        "201": ok("queued", task_ref()),
                        "400": bad_request.clone(), "401": unauthorized.clone(), "413": too_large.clone(), "415": not_json.clone(), "422": clarification.clone()
                    }
                }
            },
            "/api/v1/tasks/{id}": {"get": {
                "summary": "One task, with its report once finished",
                "security": read_secured(),
                "parameters": [id_parameter()],
                "responses": {"200": ok("the task", task_ref()), "400": bad_request.clone(), "401": unauthorized.clone(), "404": not_found.clone()}
            }},
            "/api/v1/tasks/{id}/cancel": {"post": {
                "summary": "Cancel: queued at once, running when the worker halts it",
                "security": secured(),
                "parameters": [id_parameter()],
                "responses": {"200": ok("the task", task_ref()), "401": unauthorized.clone(), "404": not_found.clone(), "409": error_response("already finished")}
            }},
            "/api/v1/tasks/{id}/rerun": {"post": {
                "summary": "Queue a new task with the same command and spec",
                "security": secured(),
                "parameters": [id_parameter()],
                "responses": {"201": ok("the new task", task_ref()), "401": unauthorized.clone(), "404": not_found.clone()}
            }},
            "/api/v1/robots": {"get": {"summary": "Robots and their state", "security": read_secured(), "responses": {"401": unauthorized.clone(), "200": ok("robots", json!({"type": "object", "properties": {"robots": {"type": "array", "items": {"$ref": "#/components/schemas/Robot"}}}}))}}},
            "/api/v1/world": {"get": {"summary": "The world: bounds, obstacles, bins, objects, floor lines, places", "security": read_secured(), "responses": {"401": unauthorized.clone(), "200": ok("the world", json!({"$ref": "#/components/schemas/World"}))}}},
            "/api/v1/metrics/summary": {"get": {"summary": "Task counts, completion rate, task times", "security": read_secured(), "responses": {"401": unauthorized.clone(), "200": ok("summary", json!({"$ref": "#/components/schemas/Summary"}))}}},
            "/api/v1/estop": {"post": {
                "summary": "Latch (true) or reset (false) the emergency stop",
                "security": secured(),
                "requestBody": json_body(json!({"type": "object", "additionalProperties": false, "required": ["engaged"], "properties": {"engaged": {"type": "boolean"}}})),
                "responses": {"200": ok("the latch now", json!({"type": "object", "properties": {"engaged": {"type": "boolean"}}})), "400": bad_request.clone(), "401": unauthorized.clone(), "413": too_large, "415": not_json}
            }},
            "/api/v1/ws": {"get": {
                "summary": "WebSocket: text frames {type: state|task|event}; state ≈10 Hz with poses, LiDAR, paths, objects, estop",
                "security": read_secured(),
                "parameters": [{"name": "token", "in": "query", "schema": {"type": "string"}, "description": "the token, for browsers (which cannot set headers on a WebSocket)"}],
                "responses": {"101": {"description": "switching protocols"}, "401": unauthorized.clone()}
            }},
            "/metrics": {"get": {"summary": "Prometheus metrics (off loopback, scrape with `authorization: {credentials: TOKEN}`)", "security": read_secured(), "responses": {"200": {"description": "text exposition 0.0.4", "content": {"text/plain": {}}}, "401": unauthorized}}}
        }
    })
}
