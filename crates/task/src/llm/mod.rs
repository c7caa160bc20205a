//! An optional language-model planner behind the same [`TaskSpec`]: it asks an
//! OpenAI-compatible chat-completions endpoint to write the spec, then checks the answer
//! (deserialization with unknown fields refused, then [`TaskSpec::validate`]) before anything
//! moves. Off by default; nothing here runs unless [`LlmPlanner::plan`] is called.
//!
//! The request goes through [`http`]: `http://` for local model servers (llama.cpp, vLLM,
//! Ollama), `https://` for hosted APIs. The spec's schema and strict JSON reading live with the
//! spec ([`crate::spec`]).

mod http;

use serde_json::{Value, json};

use crate::error::TaskError;
use crate::spec::schema::{spec_from_json, spec_schema};
use crate::spec::{Location, ObjectQuery, Selector, Step, TaskSpec};
use crate::world_model::WorldModel;
use http::Endpoint;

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

/// Removes a Markdown code fence (```` ```json … ``` ````) around a reply, if there is one.
fn strip_fences(text: &str) -> &str {
    let t = text.trim();
    let Some(rest) = t.strip_prefix("```") else { return t };
    // Drop the info string ("json") on the fence line.
    let rest = rest.split_once('\n').map_or("", |(_, body)| body);
    rest.trim_end().strip_suffix("```").unwrap_or(rest).trim()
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
        let hosted = Endpoint::parse("https://api.example.com/v1").map(|e| e.describe()).ok();
        assert_eq!(hosted.as_deref(), Some("https://api.example.com:443/v1/chat/completions"));
        let v6 = Endpoint::parse("http://[::1]:8080").map(|e| e.describe()).ok();
        assert_eq!(v6.as_deref(), Some("http://[::1]:8080/v1/chat/completions"));
        assert!(matches!(Endpoint::parse("ftp://x"), Err(TaskError::Llm(m)) if m.contains("http://")));
        assert!(matches!(Endpoint::parse("http://h:99999"), Err(TaskError::Llm(m)) if m.contains("bad port")));
    }

    #[test]
    fn fences_are_stripped() {
        assert_eq!(strip_fences("```json\n{\"a\":1}\n```"), "{\"a\":1}");
        assert_eq!(strip_fences("```\n{}\n```\n"), "{}");
        assert_eq!(strip_fences("  {}  "), "{}");
    }
}
