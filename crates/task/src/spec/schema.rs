//! A [`TaskSpec`] as JSON from outside: its JSON Schema (given to the language model and in the
//! server's OpenAPI document) and strict reading, which refuses unknown fields anywhere.

use serde_json::Value;

use super::TaskSpec;
use crate::lang::COLOURS;

/// The JSON Schema (draft 2020-12) of a finished [`TaskSpec`], as given to the language model and
/// embedded in the server's OpenAPI document. It is derived from the spec's types (schemars reads
/// the same serde attributes, so it cannot drift from what serde accepts): steps are tagged by
/// `action`, locations by `kind`, optional fields may be left out, and no other fields are
/// allowed; the descriptions are the types' doc comments. `there` is left out: a finished spec
/// never contains it. Colour fields list the colours the language knows, which are the
/// lexicon's, not the type's (a `String`).
pub fn spec_schema() -> Value {
    let mut schema = schemars::schema_for!(TaskSpec).to_value();
    let colours = Value::from(COLOURS.to_vec());
    add_colour_enums(&mut schema, &colours);
    schema
}

/// Sets `enum` on every `colour` property in `schema`.
fn add_colour_enums(schema: &mut Value, colours: &Value) {
    match schema {
        Value::Object(map) => {
            if let Some(Value::Object(colour)) = map.get_mut("properties").and_then(|p| p.get_mut("colour")) {
                colour.insert("enum".into(), colours.clone());
            }
            for v in map.values_mut() {
                add_colour_enums(v, colours);
            }
        }
        Value::Array(items) => items.iter_mut().for_each(|v| add_colour_enums(v, colours)),
        _ => {}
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
