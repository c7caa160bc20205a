//! The language-model planner against a stub OpenAI-compatible server started in the test, and
//! the JSON Schema derived from the spec's types checked against what serde actually writes and
//! against the hand-written schema it replaced.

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
            title: None,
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
    assert_eq!(m.matches("127.0.0.1").count(), 1, "the URL is named once: {m}");
    assert!(m.contains("Connection refused") || m.contains("connection refused"), "the cause is named: {m}");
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

// ----- the derived schema means what the hand-written one did -----

/// The schema `spec_schema` returned before it was derived from the types, kept as the
/// reference for what the derived one must mean.
fn hand_written_schema() -> Value {
    const COLOURS: [&str; 13] = [
        "red", "green", "blue", "yellow", "orange", "purple", "cyan", "magenta", "black", "white", "grey", "brown",
        "pink",
    ];
    let selector = json!({"enum": ["the", "any", "nearest", "farthest", "left_most", "right_most", "all"],
        "description": "the = exactly one must match; any = the nearest of them; left_most = largest world y; all = every match", "default": "the"});
    let step = |action: &str, props: Value, required: &[&str], description: &str| {
        let mut properties = serde_json::Map::new();
        properties.insert("action".into(), json!({"const": action}));
        if let Value::Object(p) = props {
            properties.extend(p);
        }
        let mut req = vec![json!("action")];
        req.extend(required.iter().map(|r| json!(r)));
        json!({"type": "object", "description": description, "additionalProperties": false,
            "required": req, "properties": properties})
    };
    let location = |kind: &str, props: Value, required: &[&str], description: &str| {
        let mut properties = serde_json::Map::new();
        properties.insert("kind".into(), json!({"const": kind}));
        if let Value::Object(p) = props {
            properties.extend(p);
        }
        let mut req = vec![json!("kind")];
        req.extend(required.iter().map(|r| json!(r)));
        json!({"type": "object", "description": description, "additionalProperties": false,
            "required": req, "properties": properties})
    };
    let obj = json!({"$ref": "#/$defs/ObjectQuery"});
    let loc = json!({"$ref": "#/$defs/Location"});
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "TaskSpec",
        "description": "A robot command: steps run in order.",
        "type": "object",
        "additionalProperties": false,
        "required": ["steps"],
        "properties": {"steps": {"type": "array", "minItems": 1, "items": {"$ref": "#/$defs/Step"}}},
        "$defs": {
            "Step": {"oneOf": [
                step("pick", json!({"object": obj}), &["object"], "pick an object up and keep it"),
                step("place", json!({"object": {"oneOf": [obj, {"type": "null"}]}, "target": loc}), &["target"],
                    "put an object (null or absent: what the robot holds) at the target"),
                step("bring", json!({"object": obj, "target": loc}), &["object", "target"],
                    "fetch an object to the target (home = to the person)"),
                step("navigate", json!({"target": loc}), &["target"], "drive to the target"),
                step("find", json!({"object": obj}), &["object"], "look for an object"),
                step("sort", json!({"objects": obj}), &["objects"], "put every matching object into the bin of its colour"),
                step("follow_line", json!({"target": loc}), &["target"], "follow the floor line to a node"),
                step("stop", json!({}), &[], "stop all motion"),
                step("wait", json!({"seconds": {"type": "number", "minimum": 0}}), &["seconds"], "stay still"),
                step("return", json!({}), &[], "drive back to where the robot started"),
                step("charge", json!({}), &[], "drive to the dock and dock"),
            ]},
            "ObjectQuery": {
                "type": "object",
                "additionalProperties": false,
                "properties": {
                    "name": {"type": "string", "description": "exact object name from the world"},
                    "colour": {"type": "string", "enum": COLOURS},
                    "kind": {"type": "string", "description": "singular type word: ball, cube, book, …; absent = any type"},
                    "size": {"enum": ["small", "large"]},
                    "selector": selector,
                    "near": loc,
                    // Added with the exceptions of issue 18 ("everything except the red ones").
                    "except": {"type": "array", "items": obj},
                    // Added with the library of issue 23 ("the book about swarms").
                    "about": {"type": "string"},
                },
            },
            "Location": {"oneOf": [
                location("bin", json!({"name": {"type": "string"}, "colour": {"type": "string", "enum": COLOURS}}), &[],
                    "a bin by name or colour; neither = the bin matching the object's colour"),
                location("place", json!({"name": {"type": "string"}}), &["name"], "a named place or floor-line node"),
                location("point", json!({"x": {"type": "number"}, "y": {"type": "number"}}), &["x", "y"], "a point in metres"),
                location("next_to", json!({"object": obj}), &["object"], "beside an object"),
                location("home", json!({}), &[], "where the robot started; the person ('me', 'here')"),
                location("dock", json!({}), &[], "the charging dock"),
            ]},
        },
    })
}

/// What a schema says, without its wording: objects as (closed?, required, properties), tagged
/// alternatives by their tag, enumerations as value sets, numbers with their minimum, arrays
/// with their minimum length. Descriptions, titles, defaults, formats and `null` alternatives
/// (serde reads a missing optional field and `null` alike) are left out; `$ref`s to `Step`,
/// `ObjectQuery` and `Location` stay names (they are recursive), others are followed.
fn meaning(schema: &Value, root: &Value) -> Value {
    if let Some(r) = schema.get("$ref").and_then(Value::as_str) {
        let name = r.trim_start_matches("#/$defs/");
        if ["Step", "ObjectQuery", "Location"].contains(&name) {
            return json!({ "ref": name });
        }
        return meaning(root.pointer(r.trim_start_matches('#')).unwrap_or(&Value::Null), root);
    }
    if let Some(c) = schema.get("const") {
        return json!({ "const": c });
    }
    let alternatives = schema.get("oneOf").or_else(|| schema.get("anyOf")).and_then(Value::as_array);
    if let Some(options) = alternatives {
        let mut kept: Vec<Value> =
            options.iter().filter(|o| o.get("type") != Some(&json!("null"))).map(|o| meaning(o, root)).collect();
        if kept.iter().all(|k| k.get("const").is_some()) {
            let mut values: Vec<String> = kept.iter().map(|k| k["const"].to_string()).collect();
            values.sort();
            return json!({ "enum": values });
        }
        if kept.len() == 1 {
            return kept.remove(0);
        }
        kept.sort_by_key(|k| k.to_string());
        return json!({ "one_of": kept });
    }
    if let Some(e) = schema.get("enum").and_then(Value::as_array) {
        let mut values: Vec<String> = e.iter().filter(|v| !v.is_null()).map(Value::to_string).collect();
        values.sort();
        return json!({ "enum": values });
    }
    let types: Vec<&str> = match schema.get("type") {
        Some(Value::String(t)) => vec![t.as_str()],
        Some(Value::Array(ts)) => ts.iter().filter_map(Value::as_str).filter(|t| *t != "null").collect(),
        _ => Vec::new(),
    };
    match types.as_slice() {
        ["object"] => {
            let mut required: Vec<String> = schema["required"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|r| r.as_str().map(String::from))
                .collect();
            required.sort();
            let properties: serde_json::Map<String, Value> = schema["properties"]
                .as_object()
                .into_iter()
                .flatten()
                .map(|(k, v)| (k.clone(), meaning(v, root)))
                .collect();
            json!({
                "closed": schema.get("additionalProperties") == Some(&Value::Bool(false)),
                "required": required,
                "properties": properties,
            })
        }
        ["array"] => json!({
            "array_of": meaning(&schema["items"], root),
            "min_items": schema.get("minItems").and_then(Value::as_u64).unwrap_or(0),
        }),
        ["number"] => json!({ "number_min": schema.get("minimum").and_then(Value::as_f64) }),
        [t] => json!({ "type": t }),
        _ => json!("any"),
    }
}

#[test]
fn the_derived_schema_means_what_the_hand_written_one_did() {
    let (derived, hand) = (spec_schema(), hand_written_schema());
    assert_eq!(derived["$schema"], "https://json-schema.org/draft/2020-12/schema");
    assert_eq!(meaning(&derived, &derived), meaning(&hand, &hand), "TaskSpec");
    for name in ["Step", "ObjectQuery", "Location"] {
        let (d, h) = (&derived["$defs"][name], &hand["$defs"][name]);
        assert!(d.is_object(), "no $defs/{name}");
        assert_eq!(meaning(d, &derived), meaning(h, &hand), "{name}");
    }
    // The comparison sees what matters: a spot check of a few of the constraints it compared.
    let step = meaning(&hand["$defs"]["Step"], &hand);
    let text = step.to_string();
    for needle in [r#""number_min":0.0"#, r#""required":["action","object","target"]"#, r#""closed":true"#] {
        assert!(text.contains(needle), "{needle} not in {text}");
    }
    assert!(!derived.to_string().contains("\"there\""), "`there` is no finished step's location");
}
