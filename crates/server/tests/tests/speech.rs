//! Speech at the API: a spoken command becomes the same task a typed one does, an unsure one is
//! asked back, the reply is spoken, and every bad upload is a clear 4xx that moves nothing.
//! espeak-ng and PocketSphinx are Debian libraries: without them the engine tests say so and
//! pass, unless FERROBOT_REQUIRE_VOICE=1 (CI installs them and sets it).

use axum::Router;
use axum::body::Body;
use axum::http::{Request, StatusCode};
use ferrobot_voice::{Audio, Voice, speak};
use serde_json::Value;
use tower::ServiceExt;

use crate::common::{TOKEN, call, config, finished, get, post, session_server, sqlite_url, wait_for};

fn engines() -> bool {
    ferrobot_voice::available_or_skip().unwrap_or_else(|e| panic!("FERROBOT_REQUIRE_VOICE=1 but {e}"))
}

async fn upload(app: &Router, content_type: Option<&str>, bytes: Vec<u8>) -> (StatusCode, Value) {
    let mut request =
        Request::builder().method("POST").uri("/api/v1/speech").header("authorization", format!("Bearer {TOKEN}"));
    if let Some(t) = content_type {
        request = request.header("content-type", t);
    }
    let response = app.clone().oneshot(request.body(Body::from(bytes)).unwrap()).await.unwrap();
    let status = response.status();
    let body = axum::body::to_bytes(response.into_body(), usize::MAX).await.unwrap();
    (status, serde_json::from_slice(&body).unwrap_or(Value::Null))
}

fn tone(rate: u32, seconds: f64, amplitude: f32) -> Audio {
    let n = (f64::from(rate) * seconds) as usize;
    Audio { rate, samples: (0..n).map(|k| amplitude * ((k as f32) * 0.07).sin()).collect() }
}

/// A WAV file of 8-bit samples (the smallest a 10-minute upload can be).
fn wav8(rate: u32, samples: usize) -> Vec<u8> {
    let mut out = b"RIFF".to_vec();
    out.extend_from_slice(&(36 + samples as u32).to_le_bytes());
    out.extend_from_slice(b"WAVEfmt ");
    out.extend_from_slice(&16u32.to_le_bytes());
    out.extend_from_slice(&1u16.to_le_bytes());
    out.extend_from_slice(&1u16.to_le_bytes());
    out.extend_from_slice(&rate.to_le_bytes());
    out.extend_from_slice(&rate.to_le_bytes());
    out.extend_from_slice(&1u16.to_le_bytes());
    out.extend_from_slice(&8u16.to_le_bytes());
    out.extend_from_slice(b"data");
    out.extend_from_slice(&(samples as u32).to_le_bytes());
    out.extend((0..samples).map(|k| (128.0 + 60.0 * ((k as f32) * 0.05).sin()) as u8));
    out
}

/// An upload: what it is, its Content-Type, its bytes, the status and a part of the message.
type Case = (&'static str, Option<&'static str>, Vec<u8>, u16, &'static str);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_uploads_are_clear_4xx_and_move_nothing() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let cases: Vec<Case> = vec![
        (
            "empty",
            Some("audio/wav"),
            vec![],
            400,
            "audio: 0 bytes is too short for a WAV header (12 at least) (at byte 0)",
        ),
        (
            "silent",
            Some("audio/wav"),
            Audio { rate: 16_000, samples: vec![0.0; 16_000] }.to_wav(),
            422,
            "audio: nothing was heard: the level is -180.0 dBFS (silence)",
        ),
        (
            "clipped",
            Some("audio/wav"),
            tone(16_000, 1.0, 1.0).to_wav(),
            422,
            "% of the samples are at full scale (clipped); lower the input gain",
        ),
        (
            "ten minutes",
            Some("audio/wav"),
            wav8(8_000, 8_000 * 600),
            422,
            "audio: 600.0 s is longer than a command may be (30 s at most)",
        ),
        (
            "too large",
            Some("audio/wav"),
            tone(16_000, 600.0, 0.3).to_wav(),
            413,
            "the request body is larger than 12582912 bytes",
        ),
        (
            "not audio",
            Some("audio/wav"),
            b"{\"command\": \"go to the kitchen\"}".to_vec(),
            400,
            "audio: not a WAV file (no RIFF/WAVE header) (at byte 0)",
        ),
        (
            "webm",
            Some("audio/wav"),
            vec![0x1a, 0x45, 0xdf, 0xa3, 1, 2, 3, 4, 5, 6, 7, 8],
            400,
            "it is WebM/Matroska: send WAV",
        ),
        (
            "wrong media type",
            Some("text/plain"),
            tone(16_000, 1.0, 0.3).to_wav(),
            415,
            "the body must be a WAV file (`Content-Type: audio/wav`), not `text/plain`",
        ),
        (
            "wrong sample rate",
            Some("audio/wav"),
            Audio { rate: 4_000, samples: vec![0.1; 4_000] }.to_wav(),
            400,
            "a sample rate of 4000 Hz (8000 to 192000 are read)",
        ),
        (
            "header lies",
            Some("audio/wav"),
            {
                let mut b = tone(16_000, 0.5, 0.3).to_wav();
                b[40..44].copy_from_slice(&1_000_000u32.to_le_bytes());
                b
            },
            400,
            "chunk 'data' says 1000000 bytes but only 16000 follow (a header that lies about its length)",
        ),
    ];
    for (what, media, bytes, status, message) in cases {
        let (got, body) = upload(&app, media, bytes).await;
        assert_eq!(got.as_u16(), status, "{what}: {body}");
        let text = body["error"]["message"].as_str().unwrap_or_default();
        assert!(text.contains(message), "{what}: {text:?} should contain {message:?}");
    }
    let (status, tasks) = get(&app, "/api/v1/tasks").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(tasks["total"], 0, "a bad upload queued a task: {tasks}");
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_spoken_command_runs_and_the_reply_is_spoken() {
    if !engines() {
        return;
    }
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let audio = speak("go to the kitchen", &Voice::default()).expect("speaks");
    let (status, heard) = upload(&app, Some("audio/wav"), audio.to_wav()).await;
    assert!(status == StatusCode::CREATED || status == StatusCode::OK, "{status}: {heard}");
    assert_eq!(heard["transcript"], "go to the kitchen", "{heard}");
    let words: Vec<&str> =
        heard["words"].as_array().expect("words").iter().filter_map(|w| w["word"].as_str()).collect();
    assert_eq!(words, ["go", "to", "the", "kitchen"]);
    let id = match heard["action"].as_str() {
        Some("task") => heard["task"]["id"].as_i64().expect("id"),
        // Unsure: asked back, nothing queued; the person's "yes" submits the command.
        Some("confirm") => {
            assert_eq!(heard["question"], "Did you say \u{201c}go to the kitchen\u{201d}?");
            let (s, t) = post(&app, "/api/v1/tasks", &format!("{{\"command\": {}}}", heard["command"])).await;
            assert_eq!(s, StatusCode::CREATED, "{t}");
            t["id"].as_i64().expect("id")
        }
        other => panic!("unexpected action {other:?}: {heard}"),
    };
    let task = wait_for(&app, id, finished).await;
    assert_eq!(task["status"], "succeeded", "{task}");
    let (status, reply) = get(&app, &format!("/api/v1/tasks/{id}/speech?as=text")).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(reply["text"], "Done. I am at the kitchen.");
    let (status, wav) = crate::common::call_raw(&app, "GET", &format!("/api/v1/tasks/{id}/speech"), None, None).await;
    assert_eq!(status, StatusCode::OK);
    let spoken = Audio::from_wav(&wav).expect("a WAV");
    assert!(spoken.duration_s() > 0.8, "{} s", spoken.duration_s());
    let (status, body) = call(&app, "POST", "/api/v1/speech/say", Some(TOKEN), Some("{\"text\": \"\"}")).await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");
    server.shutdown().await;
}
