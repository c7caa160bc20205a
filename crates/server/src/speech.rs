//! Speech at the API: `POST /api/v1/speech` takes an utterance (WAV, any rate and width) and
//! answers with what was heard, word by word with confidences, and the task it started or the
//! question it asks; `GET /api/v1/tasks/{id}/speech` is the robot's reply about a task, spoken;
//! `POST /api/v1/speech/say` speaks any sentence (the dashboard's questions and safety
//! announcements). Recognition and synthesis run on the blocking pool: a decoder is a second of
//! CPU at most, never on the async workers.

use std::sync::{Mutex, OnceLock};

use axum::body::Body;
use axum::extract::{Path, Query, Request, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{self, MethodRouter};
use ferrobot_task::{Location, Step, TaskSpec};
use ferrobot_voice::{ASK_BACK_BELOW, Audio, Recognizer, Transcript, Voice, VoiceError};
use serde::Deserialize;
use serde_json::{Value, json};

use crate::body::{BodyShape, JsonBody, json_response};
use crate::db::{Task, TaskStatus};
use crate::error::ApiError;
use crate::openapi::id_parameter;
use crate::route::{Access, Reply, Route, Verb};
use crate::state::AppState;
use crate::submit::{Submitted, submit_command};

/// The largest upload: 30 s of 48 kHz stereo 32-bit float is 11.5 MB.
pub(crate) const SPEECH_BODY_LIMIT: usize = 12 * 1024 * 1024;

/// The longest sentence `POST /api/v1/speech/say` speaks.
const MAX_SAY_CHARS: usize = 500;

/// The routes of this module, for the API's table.
pub(crate) fn routes() -> Vec<Route<MethodRouter<AppState>>> {
    let heard = json!({"type": "object", "properties": {
        "transcript": {"type": "string", "description": "what the recognizer heard, spoken forms"},
        "command": {"type": "string", "description": "the reading acted on or asked about, written form"},
        "confidence": {"type": "number"},
        "words": {"type": "array", "items": {"type": "object", "properties": {
            "word": {"type": "string"}, "confidence": {"type": "number"}, "start_s": {"type": "number"}, "end_s": {"type": "number"}}}},
        "duration_s": {"type": "number"},
        "action": {"enum": ["task", "confirm", "question", "answer"]},
        "task": {"type": "object"},
        "question": {"type": "string"},
        "answer": {"type": "string"}}});
    vec![
        Route::new(
            Verb::Post,
            "/api/v1/speech",
            Access::Write,
            "Recognize a spoken command (body: a WAV file, any rate, PCM or float): the transcript with per-word confidences, and the task it started, or \"Did you say …?\" when unsure",
            routing::post(hear),
        )
        .parameters(vec![json!({"name": "session", "in": "query", "schema": {"type": "string"},
            "description": "the conversation the command belongs to, as for POST /api/v1/tasks"})])
        .reply(200, Reply::Json("heard: a task started, a confirmation or clarifying question, or an answer", heard))
        .reply(400, Reply::Error("not a WAV file, or one whose header lies (the error names the byte)"))
        .reply(413, Reply::Error("over 12 MiB"))
        .reply(415, Reply::Error("a Content-Type other than audio/wav, audio/x-wav, audio/wave or application/octet-stream"))
        .reply(422, Reply::Error("audio that cannot be a command: empty, silent, clipped, shorter than 0.1 s or longer than 30 s"))
        .reply(503, Reply::Error("speech is not installed on this server (the error says which Debian packages)")),
        Route::new(
            Verb::Post,
            "/api/v1/speech/say",
            Access::Write,
            "Speak a sentence with espeak-ng: a WAV file",
            routing::post(say),
        )
        .body(json!({"type": "object", "additionalProperties": false, "required": ["text"], "properties": {
            "text": {"type": "string", "maxLength": MAX_SAY_CHARS}, "voice": {"type": "string"},
            "rate": {"type": "integer", "minimum": 80, "maximum": 450}}}))
        .reply(200, Reply::Media("the sentence spoken, 16-bit mono WAV", "audio/wav"))
        .reply(503, Reply::Error("espeak-ng is not installed on this server")),
        Route::new(
            Verb::Get,
            "/api/v1/tasks/{id}/speech",
            Access::Read,
            "The robot's reply about a task, spoken (\"Done. The red cube is in the blue bin.\"); `?as=text` gives the sentence as JSON",
            routing::get(task_speech),
        )
        .parameters(vec![
            id_parameter(),
            json!({"name": "as", "in": "query", "schema": {"enum": ["wav", "text"], "default": "wav"}}),
        ])
        .reply(200, Reply::Media("the reply, 16-bit mono WAV (or {text} with ?as=text)", "audio/wav"))
        .reply(400, Reply::BAD_REQUEST)
        .reply(404, Reply::NO_SUCH_TASK)
        .reply(503, Reply::Error("espeak-ng is not installed on this server")),
    ]
}

/// A speech error as an API answer: bad bytes 400, unusable audio 422, a missing engine 503.
fn speech_error(e: VoiceError) -> Response {
    let (status, code) = match &e {
        VoiceError::BadAudio { .. } => (StatusCode::BAD_REQUEST, "bad_audio"),
        VoiceError::Unusable(_) => (StatusCode::UNPROCESSABLE_ENTITY, "unusable_audio"),
        VoiceError::Setting(_) => (StatusCode::BAD_REQUEST, "bad_request"),
        VoiceError::Library { .. } | VoiceError::Model { .. } => {
            (StatusCode::SERVICE_UNAVAILABLE, "speech_unavailable")
        }
        VoiceError::Engine { .. } | VoiceError::Io { .. } => (StatusCode::INTERNAL_SERVER_ERROR, "internal"),
    };
    json_response(status, &crate::error::error_body(code, &e.to_string()))
}

/// The server's decoder, built on first use (the domain model is written under the temp dir).
fn ears() -> &'static Mutex<Option<Result<Recognizer, String>>> {
    static EARS: OnceLock<Mutex<Option<Result<Recognizer, String>>>> = OnceLock::new();
    EARS.get_or_init(|| Mutex::new(None))
}

fn recognize(audio: &Audio) -> Result<Transcript, VoiceError> {
    let mut slot = ears().lock().unwrap_or_else(|e| e.into_inner());
    if slot.is_none() {
        let dir = std::env::temp_dir().join(format!("ferrobot-voice-server-{}", std::process::id()));
        *slot = Some(
            ferrobot_voice::available()
                .and_then(|()| ferrobot_voice::domain_spec(&dir))
                .and_then(|(spec, _)| Recognizer::new(&spec))
                .map_err(|e| e.to_string()),
        );
    }
    match slot.as_mut() {
        Some(Ok(r)) => r.recognize(audio),
        Some(Err(message)) => Err(VoiceError::Library {
            library: "speech",
            package: "libespeak-ng1 libpocketsphinx3 pocketsphinx-en-us",
            reason: message.clone(),
        }),
        None => Err(VoiceError::Engine { engine: "PocketSphinx", message: "no decoder".into() }),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HearQuery {
    session: Option<String>,
}

async fn hear(State(shared): State<AppState>, Query(query): Query<HearQuery>, request: Request) -> Response {
    let declared = request
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .map(|v| v.split(';').next().unwrap_or("").trim().to_ascii_lowercase());
    if let Some(media) = &declared {
        if !matches!(
            media.as_str(),
            "audio/wav" | "audio/x-wav" | "audio/wave" | "audio/vnd.wave" | "application/octet-stream"
        ) {
            return json_response(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                &crate::error::error_body(
                    "unsupported_media_type",
                    &format!("the body must be a WAV file (`Content-Type: audio/wav`), not `{media}`"),
                ),
            );
        }
    }
    let bytes = match axum::body::to_bytes(request.into_body(), SPEECH_BODY_LIMIT).await {
        Ok(b) => b,
        Err(_) => return ApiError::PayloadTooLarge(SPEECH_BODY_LIMIT).into_response(),
    };
    let heard = tokio::task::spawn_blocking(move || -> Result<(Transcript, f64), VoiceError> {
        let audio = Audio::from_wav(&bytes)?;
        audio.check_utterance()?;
        let duration = audio.duration_s();
        Ok((recognize(&audio)?, duration))
    })
    .await;
    let (transcript, duration_s) = match heard {
        Ok(Ok(t)) => t,
        Ok(Err(e)) => return speech_error(e),
        Err(e) => return ApiError::Internal(format!("recognizing: {e}")).into_response(),
    };
    let context = ferrobot_task::Context::default();
    let (command, _) = transcript.reading(|t| ferrobot_task::parse_command(t, &context).is_ok());
    let mut body = json!({
        "transcript": transcript.text,
        "command": command,
        "confidence": transcript.confidence,
        "words": transcript.words,
        "duration_s": duration_s,
    });
    if command.trim().is_empty() {
        body["action"] = json!("question");
        body["question"] = json!("I heard nothing I know. Could you say it again?");
        return json_response(StatusCode::OK, &body);
    }
    if transcript.confidence < ASK_BACK_BELOW {
        // Unsure: nothing moves until the person confirms (the dashboard's "yes" submits it).
        body["action"] = json!("confirm");
        body["question"] = json!(format!("Did you say \u{201c}{command}\u{201d}?"));
        return json_response(StatusCode::OK, &body);
    }
    match submit_command(&shared, query.session.as_deref(), &command).await {
        Ok(Submitted::Answer(answer)) => {
            body["action"] = json!("answer");
            body["answer"] = json!(answer);
            json_response(StatusCode::OK, &body)
        }
        Ok(Submitted::Task(task)) => {
            body["action"] = json!("task");
            body["task"] = serde_json::to_value(&task).unwrap_or(Value::Null);
            json_response(StatusCode::CREATED, &body)
        }
        Err(ApiError::Clarification(c)) => {
            body["action"] = json!("question");
            body["question"] = json!(c.error);
            body["suggestions"] = json!(c.suggestions);
            json_response(StatusCode::OK, &body)
        }
        Err(e) => e.into_response(),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SayBody {
    text: String,
    #[serde(default)]
    voice: Option<String>,
    #[serde(default)]
    rate: Option<u32>,
}

impl BodyShape for SayBody {
    const SHAPE: &'static str = "a JSON object with a `text` field (and optionally `voice`, `rate`)";
}

async fn say(JsonBody(body): JsonBody<SayBody>) -> Response {
    let text = body.text.trim().to_owned();
    if text.is_empty() {
        return ApiError::BadRequest("`text` is empty".into()).into_response();
    }
    if text.chars().count() > MAX_SAY_CHARS {
        return ApiError::BadRequest(format!("`text` is over {MAX_SAY_CHARS} characters")).into_response();
    }
    let voice = Voice {
        name: body.voice.unwrap_or_else(|| Voice::default().name),
        rate_wpm: body.rate.unwrap_or(Voice::default().rate_wpm),
        ..Voice::default()
    };
    spoken_wav(text, voice).await
}

async fn spoken_wav(text: String, voice: Voice) -> Response {
    match tokio::task::spawn_blocking(move || ferrobot_voice::speak(&text, &voice)).await {
        Ok(Ok(audio)) => {
            ([(header::CONTENT_TYPE, "audio/wav"), (header::CACHE_CONTROL, "no-store")], Body::from(audio.to_wav()))
                .into_response()
        }
        Ok(Err(e)) => speech_error(e),
        Err(e) => ApiError::Internal(format!("speaking: {e}")).into_response(),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpeechQuery {
    #[serde(rename = "as")]
    form: Option<String>,
}

async fn task_speech(
    State(shared): State<AppState>,
    Path(raw): Path<String>,
    Query(query): Query<SpeechQuery>,
) -> Response {
    let Some(id) = raw.parse::<i64>().ok().filter(|id| *id > 0) else {
        return ApiError::BadRequest(format!("task id `{raw}` is not a positive integer")).into_response();
    };
    let task = match shared.db.task(id, false).await {
        Ok(Some(t)) => t,
        Ok(None) => return ApiError::NotFound(format!("no task {id}")).into_response(),
        Err(e) => return ApiError::from(e).into_response(),
    };
    let text = reply_sentence(&task);
    match query.form.as_deref() {
        None | Some("wav") => spoken_wav(text, Voice::default()).await,
        Some("text") => json_response(StatusCode::OK, &json!({"id": task.id, "text": text})),
        Some(other) => ApiError::BadRequest(format!("`as` is `wav` or `text`, not `{other}`")).into_response(),
    }
}

/// "The red cube" from "the red cube".
fn capitalized(s: &str) -> String {
    let mut c = s.chars();
    c.next().map(|f| f.to_uppercase().collect::<String>() + c.as_str()).unwrap_or_default()
}

/// Where something ended up, as the end of a sentence: "in the blue bin", "at the kitchen".
fn resting_place(target: &Location) -> String {
    let phrase = target.to_string();
    match phrase.strip_prefix("to ") {
        // A named place takes "the" ("at the kitchen"); a node ("n5"), a point or a phrase
        // that has its own article does not.
        Some(rest) if rest.chars().all(|c| c.is_ascii_lowercase()) && !matches!(rest, "home" | "me" | "here") => {
            format!("at the {rest}")
        }
        Some("home") => "home".to_owned(),
        Some("me" | "here") => "here".to_owned(),
        Some(rest) => format!("at {rest}"),
        None => phrase,
    }
}

/// What the robot says about a task: what it achieved, why it could not, or that it is on it.
pub(crate) fn reply_sentence(task: &Task) -> String {
    let spec: Option<TaskSpec> = task.spec.as_ref().and_then(|v| ferrobot_task::spec_from_json(v).ok());
    let what = if task.command.trim().is_empty() {
        spec.as_ref().map(ToString::to_string).unwrap_or_else(|| "that".into())
    } else {
        task.command.trim().to_owned()
    };
    match task.status {
        TaskStatus::Queued => format!("I will {what}."),
        TaskStatus::Running => format!("Working on it: {what}."),
        TaskStatus::Succeeded => {
            let outcome = spec.as_ref().and_then(|s| s.steps.last()).and_then(|step| match step {
                Step::Place { object: Some(o), target } | Step::Bring { object: o, target } => {
                    Some(format!("{} is {}.", capitalized(&o.to_string()), resting_place(target)))
                }
                Step::Place { object: None, target } => Some(format!("It is {}.", resting_place(target))),
                Step::Navigate { target } | Step::FollowLine { target } => {
                    Some(format!("I am {}.", resting_place(target)))
                }
                Step::Pick { object } => Some(format!("I have {}.", object)),
                Step::Find { object } => Some(format!("I found {}.", object)),
                Step::Sort { objects } => Some(format!("{} are sorted.", capitalized(&objects.to_string()))),
                _ => None,
            });
            match outcome {
                Some(o) => format!("Done. {o}"),
                None => "Done.".to_owned(),
            }
        }
        TaskStatus::Failed | TaskStatus::Cancelled | TaskStatus::Interrupted => {
            let why = task.failure_reason.as_deref().unwrap_or("it did not finish");
            format!("Sorry, I could not {what}: {why}.")
        }
    }
}
