//! Gestures at the API: the same frames the page posts. An open palm engages the e-stop on the
//! server (the same latch as the button); other gestures are answered; bad frames are a 422
//! naming the frame and field, and change nothing.

use ferrobot_gesture::{Gesture, synth};
use serde_json::{Value, json};

use crate::common::{config, get, post, session_server, sqlite_url};

fn frames(g: Gesture, t0: f64, seconds: f64) -> Vec<Value> {
    (0..(seconds * 30.0) as usize)
        .map(|i| {
            let f = synth::pose_frame(g, [35.0, 0.0, 25.0], 0.12, i % 2 == 0, t0 + i as f64 / 30.0).expect("pose");
            serde_json::to_value(f).expect("json")
        })
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_open_palm_engages_the_estop_and_a_fist_is_answered() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let (_, robots) = get(&app, "/api/v1/robots").await;
    assert_eq!(robots["robots"][0]["estop"], false, "{robots}");
    let body = json!({"source": "test-cam", "aspect_ratio": 1.0, "frames": frames(Gesture::Fist, 0.0, 1.0)});
    let (status, answer) = post(&app, "/api/v1/gestures", &body.to_string()).await;
    assert_eq!(status, 200, "{answer}");
    let events = answer["events"].as_array().expect("events");
    assert_eq!(events.len(), 1, "one event per onset: {answer}");
    assert_eq!(events[0]["gesture"], "fist");
    assert_eq!(events[0]["estop"], false);
    // The same source goes on: no hand for a moment, then an open palm held still.
    let mut next: Vec<Value> = (0..10).map(|_| Value::Null).collect();
    next.extend(frames(Gesture::OpenPalm, 1.5, 1.2));
    let (status, answer) =
        post(&app, "/api/v1/gestures", &json!({"source": "test-cam", "aspect_ratio": 1.0, "frames": next}).to_string())
            .await;
    assert_eq!(status, 200, "{answer}");
    let names: Vec<&str> =
        answer["events"].as_array().expect("events").iter().filter_map(|e| e["gesture"].as_str()).collect();
    assert_eq!(names, ["open_palm"], "{answer}");
    assert_eq!(answer["events"][0]["estop"], true);
    let (_, estop) = post(&app, "/api/v1/estop", "{\"engaged\": true}").await;
    assert_eq!(estop["engaged"], true, "the palm latched the same e-stop");
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_frames_name_the_frame_and_change_nothing() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let mut palm = frames(Gesture::OpenPalm, 0.0, 1.2);
    palm[20]["landmarks"].as_array_mut().expect("points").truncate(5);
    let (status, answer) = post(&app, "/api/v1/gestures", &json!({"frames": palm}).to_string()).await;
    assert_eq!(status, 422, "{answer}");
    let message = answer["error"]["message"].as_str().expect("message");
    assert!(message.starts_with("frames[20]:") && message.contains("expected 21 points"), "{message}");
    let mut backwards = frames(Gesture::OpenPalm, 0.0, 1.2);
    backwards[7]["t"] = json!(0.01);
    let (status, answer) = post(&app, "/api/v1/gestures", &json!({"frames": backwards}).to_string()).await;
    assert_eq!(status, 422, "{answer}");
    assert_eq!(
        answer["error"]["message"],
        "frames[7].t: 0.01 s is before the previous frame's 0.2 s (frames must come in time order)"
    );
    let (status, answer) =
        post(&app, "/api/v1/gestures", &json!({"source": "no spaces", "frames": []}).to_string()).await;
    assert_eq!(status, 400, "{answer}");
    // None of it reached the latch.
    let (_, robots) = get(&app, "/api/v1/robots").await;
    assert_eq!(robots["robots"][0]["estop"], false, "{robots}");
    server.shutdown().await;
}

/// The browser test's frames (`browser/fixtures/open_palm.json`, posted by voice.mjs) are the
/// synthetic generator's, byte for byte: regenerate with FERROBOT_WRITE_FIXTURES=1.
#[test]
fn the_browser_fixture_is_the_generators_open_palm() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("browser/fixtures/open_palm.json");
    let text = serde_json::to_string(
        &json!({"source": "browser-test", "aspect_ratio": 1.0, "frames": frames(Gesture::OpenPalm, 0.0, 1.2)}),
    )
    .expect("json")
        + "\n";
    if std::env::var("FERROBOT_WRITE_FIXTURES").as_deref() == Ok("1") {
        std::fs::write(&path, &text).expect("write fixture");
    }
    assert_eq!(std::fs::read_to_string(&path).expect("fixture"), text, "regenerate with FERROBOT_WRITE_FIXTURES=1");
}
