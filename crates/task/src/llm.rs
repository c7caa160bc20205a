//! An optional language-model planner behind the same [`TaskSpec`]: it asks an
//! OpenAI-compatible chat-completions endpoint to write the spec, then checks the answer
//! (deserialization with unknown fields refused, then [`TaskSpec::validate`]) before anything
//! moves. Off by default; nothing here runs unless [`LlmPlanner::plan`] is called.
//!
//! The HTTP client is a small blocking HTTP/1.1 client on `std::net::TcpStream` (Content-Length
//! and chunked bodies, connect/read/write timeouts). It speaks plain `http://` only: local model
//! servers (llama.cpp, vLLM, Ollama) listen on plain HTTP, and a TLS stack would cost more compile
//! time than the whole crate; reach a hosted `https://` API through a local proxy.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

use serde_json::{Value, json};

use crate::error::TaskError;
use crate::lang::{COLOURS, same_kind};
use crate::spec::{Location, ObjectQuery, Selector, Step, TaskSpec};
use crate::world_model::WorldModel;

/// How long to wait for the TCP connection.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(10);
/// How long to wait for the model's answer (generation can be slow on a CPU).
const READ_TIMEOUT: Duration = Duration::from_secs(120);
/// Replies larger than this are refused rather than buffered (bytes).
const MAX_REPLY_BYTES: usize = 8 << 20;

/// Plans with a language model through an OpenAI-compatible `POST {url}/v1/chat/completions`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LlmPlanner {
    /// Base URL, `http://host:port` with or without a trailing `/v1`.
    pub url: String,
    /// Model name sent in the request.
    pub model: String,
    /// Sent as `Authorization: Bearer …` when set.
    pub api_key: Option<String>,
}

impl LlmPlanner {
    /// Asks the model to turn `text` into a [`TaskSpec`] for `model`'s world, and returns it only
    /// when it deserializes and validates. Every failure is [`TaskError::Llm`] saying what was
    /// wrong (HTTP status, JSON error with line and column, unknown field, unknown name).
    pub fn plan(&self, text: &str, model: &WorldModel) -> Result<TaskSpec, TaskError> {
        let body = json!({
            "model": self.model,
            "temperature": 0,
            "response_format": {"type": "json_object"},
            "messages": [
                {"role": "system", "content": system_prompt(model)},
                {"role": "user", "content": text},
            ],
        });
        let endpoint = Endpoint::parse(&self.url)?;
        let (status, reply) = endpoint.post_json(&body.to_string(), self.api_key.as_deref())?;
        if !(200..300).contains(&status) {
            let snippet: String = reply.chars().take(300).collect();
            return Err(TaskError::Llm(format!("{} answered HTTP {status}: {snippet}", endpoint.describe())));
        }
        let reply: Value = serde_json::from_str(&reply)
            .map_err(|e| TaskError::Llm(format!("the reply from {} is not JSON: {e}", endpoint.describe())))?;
        let content = reply
            .pointer("/choices/0/message/content")
            .and_then(Value::as_str)
            .ok_or_else(|| TaskError::Llm("the reply has no choices[0].message.content string".into()))?;
        let content = strip_fences(content);
        let value: Value = serde_json::from_str(content)
            .map_err(|e| TaskError::Llm(format!("the model's answer is not a valid TaskSpec: {e}")))?;
        let spec = spec_from_json(&value)
            .map_err(|e| TaskError::Llm(format!("the model's answer is not a valid TaskSpec: {e}")))?;
        spec.validate(model)
            .map_err(|e| TaskError::Llm(format!("the model's TaskSpec does not fit this world: {e}")))?;
        Ok(spec)
    }
}

/// Reads a [`TaskSpec`] from JSON strictly: an unknown field anywhere is an error naming its
/// path. (serde alone lets unit variants of internally tagged enums, `stop` or `home`, carry
/// extra fields; writing the spec back and comparing catches them.)
pub fn spec_from_json(value: &Value) -> Result<TaskSpec, String> {
    let spec: TaskSpec = serde_json::from_value(value.clone()).map_err(|e| e.to_string())?;
    let written = serde_json::to_value(&spec).map_err(|e| e.to_string())?;
    match extra_field(value, &written, "") {
        Some(path) => Err(format!("unknown field `{path}`")),
        None => Ok(spec),
    }
}

/// The first field of `original` (as a dotted path) that `written` lacks; `null` fields are
/// the same as absent ones.
fn extra_field(original: &Value, written: &Value, path: &str) -> Option<String> {
    match (original, written) {
        (Value::Object(o), Value::Object(w)) => o.iter().find_map(|(k, v)| {
            let here = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
            match w.get(k) {
                None if v.is_null() => None,
                None => Some(here),
                Some(wv) => extra_field(v, wv, &here),
            }
        }),
        (Value::Array(o), Value::Array(w)) => {
            o.iter().zip(w).enumerate().find_map(|(i, (a, b))| extra_field(a, b, &format!("{path}[{i}]")))
        }
        _ => None,
    }
}

/// Removes a Markdown code fence (```` ```json … ``` ````) around a reply, if there is one.
fn strip_fences(text: &str) -> &str {
    let t = text.trim();
    let Some(rest) = t.strip_prefix("```") else { return t };
    // Drop the info string ("json") on the fence line.
    let rest = rest.split_once('\n').map_or("", |(_, body)| body);
    rest.trim_end().strip_suffix("```").unwrap_or(rest).trim()
}

impl TaskSpec {
    /// Checks a spec from outside the parser (a language model, a JSON request) against `model`:
    /// at least one step, finite coordinates, non-negative finite waits, known colours and
    /// types, and object, bin and place names that exist in the world. "there" is refused: it
    /// needs a context a written spec does not have.
    pub fn validate(&self, model: &WorldModel) -> Result<(), TaskError> {
        if self.steps.is_empty() {
            return Err(TaskError::InvalidSpec { step: 0, message: "the spec has no steps".into() });
        }
        for (i, step) in self.steps.iter().enumerate() {
            let fail = |message: String| TaskError::InvalidSpec { step: i + 1, message };
            match step {
                Step::Pick { object } | Step::Find { object } => check_query(object, model).map_err(fail)?,
                Step::Sort { objects } => check_query(objects, model).map_err(fail)?,
                Step::Place { object, target } => {
                    if let Some(o) = object {
                        check_query(o, model).map_err(fail)?;
                    }
                    check_location(target, model).map_err(fail)?;
                }
                Step::Bring { object, target } => {
                    check_query(object, model).map_err(fail)?;
                    check_location(target, model).map_err(fail)?;
                }
                Step::Navigate { target } | Step::FollowLine { target } => {
                    check_location(target, model).map_err(fail)?
                }
                Step::Wait { seconds } => {
                    if !seconds.is_finite() || *seconds < 0.0 {
                        return Err(fail(format!("wait of {seconds} s: seconds must be finite and ≥ 0")));
                    }
                }
                Step::Stop | Step::Return | Step::Charge => {}
            }
        }
        Ok(())
    }
}

fn names_of(model: &WorldModel) -> String {
    model.objects.iter().map(|o| o.name.as_str()).collect::<Vec<_>>().join(", ")
}

fn check_query(q: &ObjectQuery, model: &WorldModel) -> Result<(), String> {
    if let Some(name) = &q.name
        && !model.objects.iter().any(|o| o.name.eq_ignore_ascii_case(name))
    {
        return Err(format!("unknown object '{name}' (objects: {})", names_of(model)));
    }
    if let Some(c) = &q.colour {
        let c = c.to_lowercase();
        if !COLOURS.contains(&c.as_str())
            && c != "gray"
            && !model.objects.iter().any(|o| o.colour.as_deref() == Some(c.as_str()))
        {
            return Err(format!("unknown colour '{c}' (colours: {})", COLOURS.join(", ")));
        }
    }
    if let Some(k) = &q.kind {
        let k = k.to_lowercase();
        let known = crate::lang::is_kind_word(&k)
            || model.objects.iter().any(|o| same_kind(&o.kind.to_lowercase(), &k))
            || (k == "bin" && !model.bins.is_empty());
        if !known {
            let mut kinds: Vec<&str> = model.objects.iter().map(|o| o.kind.as_str()).collect();
            kinds.sort_unstable();
            kinds.dedup();
            return Err(format!("unknown object type '{k}' (types here: {})", kinds.join(", ")));
        }
    }
    if let Some(near) = &q.near {
        check_location(near, model)?;
    }
    Ok(())
}

fn check_location(l: &Location, model: &WorldModel) -> Result<(), String> {
    match l {
        Location::Bin { name: Some(n), .. } => {
            if !model.bins.iter().any(|b| b.name.eq_ignore_ascii_case(n)) {
                let bins: Vec<&str> = model.bins.iter().map(|b| b.name.as_str()).collect();
                return Err(format!("unknown bin '{n}' (bins: {})", bins.join(", ")));
            }
        }
        Location::Bin { name: None, colour: Some(c) } => {
            if !model.bins.iter().any(|b| b.colour.as_deref().is_some_and(|bc| bc.eq_ignore_ascii_case(c))) {
                return Err(format!("there is no {c} bin"));
            }
        }
        Location::Bin { .. } | Location::Home | Location::Dock => {}
        Location::Place { name } => {
            let known = model.places.iter().any(|p| p.name.eq_ignore_ascii_case(name))
                || model.bins.iter().any(|b| b.name.eq_ignore_ascii_case(name))
                || model.objects.iter().any(|o| o.name.eq_ignore_ascii_case(name));
            if !known {
                let places: Vec<&str> = model.places.iter().map(|p| p.name.as_str()).collect();
                return Err(format!("unknown place '{name}' (places: {})", places.join(", ")));
            }
        }
        Location::Point { x, y } => {
            if !x.is_finite() || !y.is_finite() {
                return Err(format!("point ({x}, {y}) is not finite"));
            }
        }
        Location::NextTo { object } => check_query(object, model)?,
        Location::There => return Err("'there' needs a context; name the place".into()),
    }
    Ok(())
}

/// The JSON Schema (draft 2020-12) of a finished [`TaskSpec`], as given to the language model and
/// embedded in the server's OpenAPI document. It is written by hand to match the serde shape:
/// steps are tagged by `action`, locations by `kind`, optional fields may be left out, and no
/// other fields are allowed. `there` is left out: a finished spec never contains it.
pub fn spec_schema() -> Value {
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

/// The system prompt: what a TaskSpec is, its schema, examples, and the world's names.
fn system_prompt(model: &WorldModel) -> String {
    let ball = ObjectQuery { colour: Some("red".into()), kind: Some("ball".into()), ..ObjectQuery::default() };
    let examples = [
        (
            "put the red ball in the red bin",
            TaskSpec {
                steps: vec![Step::Place {
                    object: Some(ball.clone()),
                    target: Location::Bin { name: None, colour: Some("red".into()) },
                }],
            },
        ),
        (
            "pick up the nearest cube, then go to (3, 4) and put it down there",
            TaskSpec {
                steps: vec![
                    Step::Pick {
                        object: ObjectQuery {
                            kind: Some("cube".into()),
                            selector: Selector::Nearest,
                            ..ObjectQuery::default()
                        },
                    },
                    Step::Navigate { target: Location::Point { x: 3.0, y: 4.0 } },
                    Step::Place { object: None, target: Location::Point { x: 3.0, y: 4.0 } },
                ],
            },
        ),
        (
            "bring me the ball next to the blue box, wait 5 seconds and charge",
            TaskSpec {
                steps: vec![
                    Step::Bring {
                        object: ObjectQuery {
                            kind: Some("ball".into()),
                            near: Some(Box::new(Location::NextTo {
                                object: ObjectQuery {
                                    colour: Some("blue".into()),
                                    kind: Some("box".into()),
                                    ..ObjectQuery::default()
                                },
                            })),
                            ..ObjectQuery::default()
                        },
                        target: Location::Home,
                    },
                    Step::Wait { seconds: 5.0 },
                    Step::Charge,
                ],
            },
        ),
        (
            "tidy up all the red things",
            TaskSpec {
                steps: vec![Step::Sort {
                    objects: ObjectQuery {
                        colour: Some("red".into()),
                        selector: Selector::All,
                        ..ObjectQuery::default()
                    },
                }],
            },
        ),
        (
            "follow the line to n4",
            TaskSpec { steps: vec![Step::FollowLine { target: Location::Place { name: "n4".into() } }] },
        ),
    ];
    let mut out = String::from(
        "You turn a person's command to a mobile robot with a gripper into a TaskSpec: one JSON object, nothing else. \
         Use only the fields of this JSON Schema; leave optional fields out rather than inventing values. \
         Use only the object, bin and place names listed below; describe objects by colour and kind when the person does. \
         Replace 'it', 'them' and 'there' by what they refer to. 'me' and 'here' are {\"kind\":\"home\"}. \
         Left-most means the largest y in the world frame.\n\nSchema:\n",
    );
    out.push_str(&spec_schema().to_string());
    out.push_str("\n\nExamples:\n");
    for (text, spec) in &examples {
        out.push_str(&format!("{text}\n{}\n", serde_json::to_string(spec).unwrap_or_default()));
    }
    out.push_str("\nThis world:\nobjects:");
    for o in &model.objects {
        let colour = o.colour.as_deref().unwrap_or("no colour");
        let grip = if o.graspable { "" } else { ", not graspable" };
        out.push_str(&format!(
            "\n- {} ({colour} {}) at ({:.2}, {:.2}){grip}",
            o.name, o.kind, o.position[0], o.position[1]
        ));
    }
    out.push_str("\nbins:");
    for b in &model.bins {
        out.push_str(&format!("\n- {} ({})", b.name, b.colour.as_deref().unwrap_or("no colour")));
    }
    out.push_str("\nplaces:");
    for p in &model.places {
        out.push_str(&format!("\n- {} ({:?}) at ({:.2}, {:.2})", p.name, p.kind, p.position[0], p.position[1]));
    }
    out.push_str(&format!(
        "\nrobot: {} at ({:.2}, {:.2}), {}\n",
        model.robot.name,
        model.robot.pose[0],
        model.robot.pose[1],
        if model.robot.has_arm { "with an arm" } else { "without an arm" }
    ));
    out
}

/// Where to POST: host, port and path of `…/v1/chat/completions`.
struct Endpoint {
    host: String,
    port: u16,
    path: String,
}

impl Endpoint {
    fn parse(url: &str) -> Result<Endpoint, TaskError> {
        let url = url.trim();
        if url.starts_with("https://") {
            return Err(TaskError::Llm(format!(
                "{url}: https is not supported by the built-in HTTP client; run a local proxy or model server on http:// (e.g. http://127.0.0.1:8080) and pass that URL"
            )));
        }
        let rest = url
            .strip_prefix("http://")
            .ok_or_else(|| TaskError::Llm(format!("{url}: the planner URL must start with http://")))?;
        let (authority, path) = rest.split_once('/').map_or((rest, ""), |(a, p)| (a, p));
        let (host, port) = if let Some(v6) = authority.strip_prefix('[') {
            let (h, after) =
                v6.split_once(']').ok_or_else(|| TaskError::Llm(format!("{url}: unclosed '[' in the host")))?;
            (h.to_string(), after.strip_prefix(':').unwrap_or(""))
        } else {
            match authority.rsplit_once(':') {
                Some((h, p)) => (h.to_string(), p),
                None => (authority.to_string(), ""),
            }
        };
        if host.is_empty() {
            return Err(TaskError::Llm(format!("{url}: no host in the planner URL")));
        }
        let port = if port.is_empty() {
            80
        } else {
            port.parse::<u16>().map_err(|_| TaskError::Llm(format!("{url}: bad port '{port}'")))?
        };
        let mut path = path.trim_end_matches('/').to_string();
        if !path.ends_with("chat/completions") {
            if path.ends_with("v1") {
                path.truncate(path.len() - 2);
            }
            let base = path.trim_end_matches('/');
            path = if base.is_empty() { "v1/chat/completions".into() } else { format!("{base}/v1/chat/completions") };
        }
        Ok(Endpoint { host, port, path: format!("/{}", path.trim_start_matches('/')) })
    }

    fn describe(&self) -> String {
        format!("http://{}:{}{}", self.host, self.port, self.path)
    }

    fn post_json(&self, body: &str, api_key: Option<&str>) -> Result<(u16, String), TaskError> {
        let fail = |what: &str, e: std::io::Error| TaskError::Llm(format!("{}: {what}: {e}", self.describe()));
        let addrs: Vec<_> = (self.host.as_str(), self.port)
            .to_socket_addrs()
            .map_err(|e| fail("cannot resolve the host", e))?
            .collect();
        let mut last = None;
        let mut stream = None;
        for a in &addrs {
            match TcpStream::connect_timeout(a, CONNECT_TIMEOUT) {
                Ok(s) => {
                    stream = Some(s);
                    break;
                }
                Err(e) => last = Some(e),
            }
        }
        let stream = match (stream, last) {
            (Some(s), _) => s,
            (None, Some(e)) => return Err(fail("cannot connect", e)),
            (None, None) => return Err(TaskError::Llm(format!("{}: the host has no address", self.describe()))),
        };
        stream.set_read_timeout(Some(READ_TIMEOUT)).map_err(|e| fail("socket", e))?;
        stream.set_write_timeout(Some(READ_TIMEOUT)).map_err(|e| fail("socket", e))?;
        let host_header = if self.host.contains(':') {
            format!("[{}]:{}", self.host, self.port)
        } else {
            format!("{}:{}", self.host, self.port)
        };
        let mut request = format!(
            "POST {} HTTP/1.1\r\nHost: {host_header}\r\nContent-Type: application/json\r\nAccept: application/json\r\nContent-Length: {}\r\nConnection: close\r\n",
            self.path,
            body.len()
        );
        if let Some(key) = api_key {
            request.push_str(&format!("Authorization: Bearer {key}\r\n"));
        }
        request.push_str("\r\n");
        let mut writer = &stream;
        writer.write_all(request.as_bytes()).map_err(|e| fail("sending the request", e))?;
        writer.write_all(body.as_bytes()).map_err(|e| fail("sending the request", e))?;
        writer.flush().map_err(|e| fail("sending the request", e))?;
        let mut reader = BufReader::new(&stream);
        read_response(&mut reader).map_err(|e| match e {
            ResponseError::Io(e) => fail("reading the reply", e),
            ResponseError::Bad(m) => TaskError::Llm(format!("{}: {m}", self.describe())),
        })
    }
}

enum ResponseError {
    Io(std::io::Error),
    Bad(String),
}

impl From<std::io::Error> for ResponseError {
    fn from(e: std::io::Error) -> Self {
        ResponseError::Io(e)
    }
}

fn read_line_limited<R: BufRead>(r: &mut R) -> Result<String, ResponseError> {
    let mut line = Vec::new();
    r.by_ref().take(64 * 1024).read_until(b'\n', &mut line)?;
    Ok(String::from_utf8_lossy(&line).trim_end_matches(['\r', '\n']).to_string())
}

/// Reads an HTTP/1.1 response: status, headers, and a Content-Length, chunked or
/// read-to-close body.
fn read_response<R: BufRead>(r: &mut R) -> Result<(u16, String), ResponseError> {
    let status_line = read_line_limited(r)?;
    let mut parts = status_line.split_whitespace();
    let version = parts.next().unwrap_or_default();
    if !version.starts_with("HTTP/") {
        return Err(ResponseError::Bad(format!(
            "not an HTTP reply: '{}'",
            status_line.chars().take(80).collect::<String>()
        )));
    }
    let status: u16 = parts
        .next()
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| ResponseError::Bad(format!("bad status line '{status_line}'")))?;
    let mut length = None;
    let mut chunked = false;
    loop {
        let line = read_line_limited(r)?;
        if line.is_empty() {
            break;
        }
        if let Some((name, value)) = line.split_once(':') {
            let name = name.trim().to_ascii_lowercase();
            let value = value.trim();
            if name == "content-length" {
                length = Some(
                    value.parse::<usize>().map_err(|_| ResponseError::Bad(format!("bad Content-Length '{value}'")))?,
                );
            } else if name == "transfer-encoding" && value.to_ascii_lowercase().contains("chunked") {
                chunked = true;
            }
        }
    }
    let mut body = Vec::new();
    if chunked {
        loop {
            let size_line = read_line_limited(r)?;
            let size_hex = size_line.split(';').next().unwrap_or_default().trim();
            let size = usize::from_str_radix(size_hex, 16)
                .map_err(|_| ResponseError::Bad(format!("bad chunk size '{size_hex}'")))?;
            if size == 0 {
                break;
            }
            if body.len() + size > MAX_REPLY_BYTES {
                return Err(ResponseError::Bad(format!("reply larger than {MAX_REPLY_BYTES} bytes")));
            }
            let start = body.len();
            body.resize(start + size, 0);
            r.read_exact(&mut body[start..])?;
            let _ = read_line_limited(r)?; // the CRLF after each chunk
        }
    } else if let Some(n) = length {
        if n > MAX_REPLY_BYTES {
            return Err(ResponseError::Bad(format!("reply larger than {MAX_REPLY_BYTES} bytes")));
        }
        body.resize(n, 0);
        r.read_exact(&mut body)?;
    } else {
        r.take(MAX_REPLY_BYTES as u64 + 1).read_to_end(&mut body)?;
        if body.len() > MAX_REPLY_BYTES {
            return Err(ResponseError::Bad(format!("reply larger than {MAX_REPLY_BYTES} bytes")));
        }
    }
    let text = String::from_utf8(body).map_err(|_| ResponseError::Bad("the reply body is not UTF-8".into()))?;
    Ok((status, text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_accept_base_urls_with_or_without_v1() {
        for (url, path) in [
            ("http://127.0.0.1:8080", "/v1/chat/completions"),
            ("http://127.0.0.1:8080/", "/v1/chat/completions"),
            ("http://127.0.0.1:8080/v1", "/v1/chat/completions"),
            ("http://127.0.0.1:8080/v1/", "/v1/chat/completions"),
            ("http://localhost/api/v1", "/api/v1/chat/completions"),
            ("http://localhost:1/v1/chat/completions", "/v1/chat/completions"),
        ] {
            let e = Endpoint::parse(url).unwrap_or_else(|_| panic!("{url}"));
            assert_eq!(e.path, path, "{url}");
        }
        assert_eq!(Endpoint::parse("http://localhost").map(|e| e.port).ok(), Some(80));
        assert!(
            matches!(Endpoint::parse("https://api.example.com"), Err(TaskError::Llm(m)) if m.contains("local proxy"))
        );
        assert!(matches!(Endpoint::parse("ftp://x"), Err(TaskError::Llm(m)) if m.contains("http://")));
        assert!(matches!(Endpoint::parse("http://h:99999"), Err(TaskError::Llm(m)) if m.contains("bad port")));
    }

    #[test]
    fn fences_are_stripped() {
        assert_eq!(strip_fences("```json\n{\"a\":1}\n```"), "{\"a\":1}");
        assert_eq!(strip_fences("```\n{}\n```\n"), "{}");
        assert_eq!(strip_fences("  {}  "), "{}");
    }

    #[test]
    fn chunked_replies_are_joined() {
        let raw = b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n5\r\nhello\r\n6;x=1\r\n world\r\n0\r\n\r\n";
        let mut r = BufReader::new(&raw[..]);
        let (status, body) = read_response(&mut r).ok().unwrap_or_default();
        assert_eq!((status, body.as_str()), (200, "hello world"));
    }
}
