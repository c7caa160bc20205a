//! Hand gestures at the API: `POST /api/v1/gestures` takes hand-landmark frames (what
//! `@mediapipe/hands` gives a page, one per camera frame, or `null` for a frame with no hand)
//! and runs them through a recogniser kept per source. An open palm engages the e-stop here, on
//! the server, through the same latch as the dashboard's button (a client that crashed after
//! seeing the palm must not be what stops the robot); the other gestures are answered and
//! broadcast for the page to act on (fist and point open a voice command, thumbs-up confirms
//! "Did you say …?", wave cancels it). Every gesture is logged and sent to WebSocket clients.

use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::{self, MethodRouter};
use ferrobot_gesture::{Gesture, GestureEvent, HandFrame, Recognizer, RecognizerConfig};
use serde::Deserialize;
use serde_json::{Value, json};

use crate::body::{BodyShape, JsonBody};
use crate::error::{ApiError, error_body};
use crate::route::{Access, Reply, Route, Verb};
use crate::state::AppState;

/// Frames one request may carry (a second of 30 fps video is 30).
const MAX_FRAMES: usize = 300;

/// Sources (cameras, pages) the server keeps a recogniser for; the oldest is dropped beyond.
const MAX_SOURCES: usize = 32;

/// The routes of this module, for the API's table.
pub(crate) fn routes() -> Vec<Route<MethodRouter<AppState>>> {
    let frame = json!({"oneOf": [{"type": "null"}, {"type": "object", "required": ["t", "landmarks"], "properties": {
        "t": {"type": "number", "description": "s, the camera's clock"},
        "landmarks": {"type": "array", "minItems": 21, "maxItems": 21, "items": {"type": "object", "properties": {
            "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}}},
        "worldLandmarks": {"type": "array", "minItems": 21, "maxItems": 21},
        "handedness": {"enum": ["Left", "Right"]}}}]});
    vec![
        Route::new(
            Verb::Post,
            "/api/v1/gestures",
            Access::Write,
            "Hand landmarks (MediaPipe Hands' 21 points per frame) → gestures: open palm engages the e-stop; fist, point, thumbs-up and wave are answered and broadcast",
            routing::post(gestures),
        )
        .body(json!({"type": "object", "additionalProperties": false, "required": ["frames"], "properties": {
            "source": {"type": "string", "description": "the camera or page (1–64 of A-Z a-z 0-9 - _ .); each has its own recogniser", "default": "dashboard"},
            "aspect_ratio": {"type": "number", "description": "image width / height (4/3 for 640×480)", "default": 1.3333},
            "frames": {"type": "array", "maxItems": MAX_FRAMES, "items": frame,
                "description": "in time order; null for a frame where no hand was seen"},
            "reset": {"type": "boolean", "description": "forget this source's history first"}}}))
        .reply(
            200,
            Reply::Json(
                "the gestures that began in these frames, with what each did",
                json!({"type": "object", "properties": {"events": {"type": "array", "items": {"type": "object", "properties": {
                    "gesture": {"enum": ["open_palm", "fist", "point", "thumbs_up", "wave"]},
                    "onset_s": {"type": "number"}, "t_s": {"type": "number"}, "confidence": {"type": "number"},
                    "meaning": {"type": "string"}, "estop": {"type": "boolean"}}}},
                    "active": {"type": ["string", "null"]}}}),
            ),
        )
        .reply(422, Reply::Error("a frame is not 21 finite points, or goes back in time (the error names the frame and field)")),
    ]
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GesturesBody {
    #[serde(default)]
    source: Option<String>,
    #[serde(default)]
    aspect_ratio: Option<f64>,
    frames: Vec<Value>,
    #[serde(default)]
    reset: bool,
}

impl BodyShape for GesturesBody {
    const SHAPE: &'static str = "a JSON object with `frames` (MediaPipe hand landmarks per frame, or null)";
}

type Recognizers = Mutex<(HashMap<String, (u64, Recognizer)>, u64)>;

fn recognizers() -> &'static Recognizers {
    static R: OnceLock<Recognizers> = OnceLock::new();
    R.get_or_init(|| Mutex::new((HashMap::new(), 0)))
}

/// What a gesture means to the robot.
fn meaning(g: Gesture) -> &'static str {
    match g {
        Gesture::OpenPalm => "stop everything: the e-stop is engaged",
        Gesture::Fist => "ready for a command: speak now",
        Gesture::Point => "what should I do? speak a command",
        Gesture::ThumbsUp => "yes: confirms the question asked",
        Gesture::Wave => "cancel: the question asked is dropped",
        Gesture::None => "no gesture",
    }
}

async fn gestures(State(shared): State<AppState>, JsonBody(body): JsonBody<GesturesBody>) -> Response {
    let source = body.source.unwrap_or_else(|| "dashboard".to_owned());
    if !(1..=64).contains(&source.len())
        || !source.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
    {
        return ApiError::BadRequest("`source` must be 1–64 of A-Z a-z 0-9 - _ .".into()).into_response();
    }
    if body.frames.len() > MAX_FRAMES {
        return ApiError::BadRequest(format!("{} frames in one request; at most {MAX_FRAMES}", body.frames.len()))
            .into_response();
    }
    let aspect = body.aspect_ratio.unwrap_or(4.0 / 3.0);
    if !(aspect.is_finite() && (0.2..=5.0).contains(&aspect)) {
        return ApiError::BadRequest(format!("`aspect_ratio` {aspect} is outside 0.2 to 5")).into_response();
    }
    // Every frame is read before any is pushed, so a bad frame changes nothing.
    let mut frames: Vec<Option<HandFrame>> = Vec::with_capacity(body.frames.len());
    let mut last_t = f64::NEG_INFINITY;
    for (k, raw) in body.frames.into_iter().enumerate() {
        let frame = if raw.is_null() {
            None
        } else {
            match serde_json::from_value::<HandFrame>(raw) {
                Ok(f) => Some(f),
                Err(e) => return unprocessable(&format!("frames[{k}]: {e}")),
            }
        };
        if let Some(f) = &frame {
            if f.t() < last_t {
                return unprocessable(&format!(
                    "frames[{k}].t: {} s is before the previous frame's {last_t} s (frames must come in time order)",
                    f.t()
                ));
            }
            last_t = f.t();
        }
        frames.push(frame);
    }
    let mut events: Vec<GestureEvent> = Vec::new();
    let active;
    {
        let mut guard = recognizers().lock().unwrap_or_else(|e| e.into_inner());
        let (map, clock) = &mut *guard;
        *clock += 1;
        let now = *clock;
        if !map.contains_key(&source) && map.len() >= MAX_SOURCES {
            if let Some(oldest) = map.iter().min_by_key(|(_, (used, _))| *used).map(|(k, _)| k.clone()) {
                map.remove(&oldest);
            }
        }
        let config = RecognizerConfig { aspect_ratio: aspect, ..RecognizerConfig::default() };
        let entry = match map.entry(source.clone()) {
            std::collections::hash_map::Entry::Occupied(o) => o.into_mut(),
            std::collections::hash_map::Entry::Vacant(v) => match Recognizer::new(config) {
                Ok(r) => v.insert((now, r)),
                Err(e) => return ApiError::Internal(e.to_string()).into_response(),
            },
        };
        entry.0 = now;
        if body.reset {
            entry.1.reset();
        }
        // A frame without a hand is stamped with the time of the last frame that had one (the
        // page sends `null`, which carries no time).
        let mut last_t = None;
        for (k, frame) in frames.iter().enumerate() {
            let pushed = match frame {
                Some(f) => {
                    last_t = Some(f.t());
                    entry.1.push(f)
                }
                None => match last_t {
                    Some(t) => entry.1.push_none(t),
                    None => Ok(None),
                },
            };
            match pushed {
                Ok(Some(e)) => events.push(e),
                Ok(None) => {}
                Err(e) => return unprocessable(&format!("frames[{k}]: {e}")),
            }
        }
        active = entry.1.active();
    }
    let mut out = Vec::new();
    for e in &events {
        let estop = e.gesture == Gesture::OpenPalm;
        if estop {
            match shared.estop_slot.get() {
                Some(latch) => latch.press(),
                None => return ApiError::Internal("the worker has not started".to_owned()).into_response(),
            }
            eprintln!("ferrobot-server: e-stop engaged by an open palm (gesture source `{source}`)");
        } else {
            eprintln!("ferrobot-server: gesture {} from `{source}`", e.gesture.name());
        }
        let item = json!({
            "gesture": e.gesture, "onset_s": e.onset_s, "t_s": e.t_s, "confidence": e.confidence,
            "meaning": meaning(e.gesture), "estop": estop,
        });
        if shared.frames.receiver_count() > 0 {
            let frame = json!({"type": "gesture", "source": source, "event": item}).to_string();
            let _ = shared.frames.send(frame.into());
        }
        out.push(item);
    }
    (StatusCode::OK, axum::Json(json!({"events": out, "active": active}))).into_response()
}

fn unprocessable(message: &str) -> Response {
    (StatusCode::UNPROCESSABLE_ENTITY, axum::Json(error_body("bad_frame", message))).into_response()
}
