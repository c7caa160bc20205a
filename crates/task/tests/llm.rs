//! The language-model planner against a stub OpenAI-compatible server started in the test, and
//! the hand-written JSON Schema checked against what serde actually writes.

// Without the `llm-http` feature only the schema tests and the no-client answer run.
#![cfg_attr(not(feature = "llm-http"), allow(dead_code, unused_imports))]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpListener;
use std::sync::mpsc;

use ferrobot_task::{
    BinInfo, Context, LlmPlanner, Location, ModelSource, ObjectInfo, ObjectQuery, PlaceInfo, PlaceKind, RobotInfo,
    Step, TaskError, TaskSpec, WorldModel, parse_command, spec_schema,
};
use serde_json::{Value, json};

fn world() -> WorldModel {
    WorldModel {
        source: ModelSource::GroundTruth,
        robot: RobotInfo {
            name: "burger".into(),
            pose: [0.6, 0.6, 0.0],
            home: [0.6, 0.6, 0.0],
            holding: None,
            has_arm: true,
            radius_m: 0.105,
        },
        objects: vec![ObjectInfo {
            name: "red_ball".into(),
            kind: "ball".into(),
            colour: Some("red".into()),
            position: [3.85, 0.6],
            size_m: 0.06,
            mass_kg: 0.1,
            graspable: true,
            in_bin: None,
            held: false,
        }],
        bins: vec![BinInfo { name: "red_bin".into(), colour: Some("red".into()), position: [1.35, 0.2] }],
        places: vec![PlaceInfo { name: "n4".into(), position: [2.1, 1.6], kind: PlaceKind::LineNode }],
        fixtures: vec!["wall".into()],
        bounds: None,
        solids: Vec::new(),
    }
}

/// One request as the stub saw it.
struct Seen {
    request_line: String,
    headers: Vec<String>,
    body: Value,
}

/// Serves exactly one request with `reply` (a whole HTTP response) and reports what it got.
fn stub(reply: String) -> (String, mpsc::Receiver<Seen>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap_or_else(|e| panic!("bind: {e}"));
    let url = format!("http://{}", listener.local_addr().unwrap_or_else(|e| panic!("{e}")));
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let Ok((stream, _)) = listener.accept() else { return };
        let mut reader = BufReader::new(&stream);
        let mut request_line = String::new();
        let _ = reader.read_line(&mut request_line);
        let mut headers = Vec::new();
        let mut length = 0;
        loop {
            let mut line = String::new();
            if reader.read_line(&mut line).unwrap_or(0) == 0 {
                break;
            }
            let line = line.trim_end().to_string();
            if line.is_empty() {
                break;
            }
            if let Some(v) = line.to_ascii_lowercase().strip_prefix("content-length:") {
                length = v.trim().parse().unwrap_or(0);
            }
            headers.push(line);
        }
        let mut body = vec![0; length];
        let _ = reader.read_exact(&mut body);
        let mut writer = &stream;
        let _ = writer.write_all(reply.as_bytes());
        let _ = writer.flush();
        let body = serde_json::from_slice(&body).unwrap_or(Value::Null);
        let _ = tx.send(Seen { request_line: request_line.trim_end().to_string(), headers, body });
    });
    (url, rx)
}

fn completion(content: &str) -> String {
    let body = json!({"id": "x", "object": "chat.completion", "choices": [{"index": 0, "message": {"role": "assistant", "content": content}, "finish_reason": "stop"}]})
        .to_string();
    format!("HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}", body.len())
}

fn planner(url: &str) -> LlmPlanner {
    LlmPlanner { url: url.into(), model: "stub-model".into(), api_key: None }
}

const VALID: &str = r#"{"steps":[{"action":"place","object":{"colour":"red","kind":"ball"},"target":{"kind":"bin","name":"red_bin"}}]}"#;

fn expected() -> TaskSpec {
    TaskSpec {
        steps: vec![Step::Place {
            object: Some(ObjectQuery {
                colour: Some("red".into()),
                kind: Some("ball".into()),
                ..ObjectQuery::default()
            }),
            target: Location::Bin { name: Some("red_bin".into()), colour: None },
        }],
    }
}

fn llm_error(r: Result<TaskSpec, TaskError>) -> String {
    match r {
        Err(TaskError::Llm(m)) => m,
        other => panic!("expected TaskError::Llm, got {other:?}"),
    }
}

#[cfg(feature = "llm-http")]
#[test]
fn a_valid_completion_becomes_the_spec_and_the_request_is_openai_shaped() {
    let (url, seen) = stub(completion(VALID));
    let p = LlmPlanner { url: format!("{url}/v1"), model: "stub-model".into(), api_key: Some("sk-test".into()) };
    let spec = p.plan("put the red ball in the red bin", &world()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(spec, expected());
    let seen = seen.recv().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(seen.request_line, "POST /v1/chat/completions HTTP/1.1");
    assert!(seen.headers.iter().any(|h| h == "Authorization: Bearer sk-test"), "{:?}", seen.headers);
    assert_eq!(seen.body["model"], "stub-model");
    assert_eq!(seen.body["temperature"], 0);
    assert_eq!(seen.body["response_format"], json!({"type": "json_object"}));
    assert_eq!(seen.body["messages"][1], json!({"role": "user", "content": "put the red ball in the red bin"}));
    let system = seen.body["messages"][0]["content"].as_str().unwrap_or_default();
    assert_eq!(seen.body["messages"][0]["role"], "system");
    for needle in ["red_ball", "red_bin", "n4", "\"$defs\"", "follow_line", "left_most"] {
        assert!(system.contains(needle), "system prompt lacks {needle}");
    }
}

#[cfg(feature = "llm-http")]
#[test]
fn fenced_and_chunked_completions_are_accepted() {
    let (url, _seen) = stub(completion(&format!("```json\n{VALID}\n```")));
    assert_eq!(planner(&url).plan("x", &world()).ok(), Some(expected()));

    let body = json!({"choices": [{"message": {"content": VALID}}]}).to_string();
    let (a, b) = body.split_at(body.len() / 2);
    let chunked = format!(
        "HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n{:x}\r\n{a}\r\n{:x}\r\n{b}\r\n0\r\n\r\n",
        a.len(),
        b.len()
    );
    let (url, _seen) = stub(chunked);
    assert_eq!(planner(&format!("{url}/")).plan("x", &world()).ok(), Some(expected()));
}

#[cfg(feature = "llm-http")]
#[test]
fn bad_answers_are_refused_with_the_reason() {
    let cases = [
        (completion("{\"steps\": [{\"action\": \"pick\",}]}"), "line 1 column"),
        (completion(r#"{"steps":[{"action":"stop","speed":3}]}"#), "unknown field `steps[0].speed`"),
        (completion(r#"{"steps":[{"action":"pick","object":{"kind":"ball","weight":3}}]}"#), "unknown field `weight`"),
        (
            completion(r#"{"steps":[{"action":"navigate","target":{"kind":"home","x":1}}]}"#),
            "unknown field `steps[0].target.x`",
        ),
        (
            completion(r#"{"steps":[{"action":"pick","object":{"name":"green_ball"}}]}"#),
            "step 1: unknown object 'green_ball'",
        ),
        (
            completion(r#"{"steps":[{"action":"navigate","target":{"kind":"place","name":"kitchen"}}]}"#),
            "unknown place 'kitchen'",
        ),
        (completion(r#"{"steps":[{"action":"wait","seconds":-1}]}"#), "seconds must be finite and ≥ 0"),
        (completion(r#"{"steps":[]}"#), "no steps"),
        (completion(r#"{"steps":[{"action":"navigate","target":{"kind":"there"}}]}"#), "'there' needs a context"),
        (completion(r#"{"steps":[{"action":"teleport"}]}"#), "unknown variant `teleport`"),
        ("HTTP/1.1 500 Internal Server Error\r\nContent-Length: 4\r\n\r\nboom".to_string(), "HTTP 500: boom"),
        ("HTTP/1.1 200 OK\r\nContent-Length: 2\r\n\r\n{}".to_string(), "no choices[0].message.content"),
        ("HTTP/1.1 200 OK\r\nContent-Length: 5\r\n\r\nhello".to_string(), "is not JSON"),
    ];
    for (reply, needle) in cases {
        let (url, _seen) = stub(reply);
        let m = llm_error(planner(&url).plan("x", &world()));
        assert!(m.contains(needle), "{m:?} does not contain {needle:?}");
    }
}

#[cfg(feature = "llm-http")]
#[test]
fn unreachable_http_and_https_urls_are_clear_errors() {
    // A port nobody listens on: bind, read the port, close.
    let port = TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).unwrap_or(9);
    let m = llm_error(planner(&format!("http://127.0.0.1:{port}")).plan("x", &world()));
    assert!(m.contains("cannot connect"), "{m}");
    assert!(m.starts_with(&format!("http://127.0.0.1:{port}/v1/chat/completions: cannot connect")), "{m}");
    // https is spoken too: the same closed port over https fails to connect, not as unsupported.
    let m = llm_error(planner(&format!("https://127.0.0.1:{port}/v1")).plan("x", &world()));
    assert!(m.starts_with(&format!("https://127.0.0.1:{port}/v1/chat/completions: cannot connect")), "{m}");
}

/// Without the HTTP client the planner answers so, naming the feature, and sends nothing.
#[cfg(not(feature = "llm-http"))]
#[test]
fn without_the_http_feature_the_planner_says_it_has_no_client() {
    let m = llm_error(planner("http://127.0.0.1:9").plan("x", &world()));
    assert_eq!(
        m,
        "http://127.0.0.1:9/v1/chat/completions: this build of ferrobot-task has no HTTP client (built without its `llm-http` feature)"
    );
}

// ----- the schema matches serde -----

/// A JSON Schema checker for the keywords `spec_schema` uses.
fn valid(schema: &Value, root: &Value, v: &Value) -> bool {
    if let Some(r) = schema.get("$ref").and_then(Value::as_str) {
        let target = root.pointer(r.trim_start_matches('#')).unwrap_or(&Value::Null);
        return valid(target, root, v);
    }
    if let Some(options) = schema.get("oneOf").and_then(Value::as_array) {
        return options.iter().filter(|s| valid(s, root, v)).count() == 1;
    }
    if let Some(c) = schema.get("const")
        && c != v
    {
        return false;
    }
    if let Some(e) = schema.get("enum").and_then(Value::as_array)
        && !e.contains(v)
    {
        return false;
    }
    if let Some(min) = schema.get("minimum").and_then(Value::as_f64)
        && v.as_f64().is_some_and(|x| x < min)
    {
        return false;
    }
    match schema.get("type").and_then(Value::as_str) {
        Some("object") => {
            let Some(obj) = v.as_object() else { return false };
            let props = schema.get("properties").and_then(Value::as_object);
            for r in schema.get("required").and_then(Value::as_array).into_iter().flatten() {
                if !obj.contains_key(r.as_str().unwrap_or_default()) {
                    return false;
                }
            }
            for (k, val) in obj {
                match props.and_then(|p| p.get(k)) {
                    Some(s) if !valid(s, root, val) => return false,
                    Some(_) => {}
                    None if schema.get("additionalProperties") == Some(&Value::Bool(false)) => return false,
                    None => {}
                }
            }
            true
        }
        Some("array") => {
            let Some(items) = v.as_array() else { return false };
            let min = schema.get("minItems").and_then(Value::as_u64).unwrap_or(0) as usize;
            items.len() >= min && items.iter().all(|i| schema.get("items").is_none_or(|s| valid(s, root, i)))
        }
        Some("string") => v.is_string(),
        Some("number") => v.is_number(),
        Some("null") => v.is_null(),
        _ => true,
    }
}

#[test]
fn every_parsed_spec_fits_the_schema_and_foreign_shapes_do_not() {
    let schema = spec_schema();
    for text in [
        "put the small red ball near n2 in the blue bin",
        "pick up the nearest cube, go to (3, 4), put it down there",
        "bring me the ball next to the blue box, wait 5 seconds and charge",
        "sort everything",
        "put it in the bin",
        "follow the line to n4, stop, come back",
        "find the left-most book",
        "put all red objects in red_bin",
        "bring the cup to the dock",
    ] {
        let spec = parse_command(text, &Context::default()).unwrap_or_else(|c| panic!("{text}: {c}"));
        let v = serde_json::to_value(&spec).unwrap_or(Value::Null);
        assert!(valid(&schema, &schema, &v), "{text}: {v} does not fit the schema");
    }
    for bad in [
        json!({"steps": []}),
        json!({"steps": [{"action": "stop", "speed": 1}]}),
        json!({"steps": [{"action": "wait", "seconds": -1}]}),
        json!({"steps": [{"action": "navigate", "target": {"kind": "there"}}]}),
        json!({"steps": [{"action": "pick", "object": {"selector": "some"}}]}),
        json!({"step": []}),
    ] {
        assert!(!valid(&schema, &schema, &bad), "{bad} should not fit");
    }
}
