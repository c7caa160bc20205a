//! A [`TaskSpec`] as JSON from outside: its JSON Schema (given to the language model and in the
//! server's OpenAPI document) and strict reading, which refuses unknown fields anywhere.

use serde_json::{Value, json};

use super::TaskSpec;
use crate::lang::COLOURS;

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
