//! Per-task MCAP recordings: the task links its recording, the API serves it, the retention
//! limit removes the oldest, and the default folder follows the database.

use std::path::PathBuf;

use axum::body::Body;
use axum::http::{Request, StatusCode};
use ferrobot_server::RecordingConfig;
use tower::ServiceExt as _;

use crate::common::{TOKEN, config, finished, get, post, session_server, sqlite_url, wait_for};

fn recordings_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ferrobot-server-recordings-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

async fn submit(app: &axum::Router, command: &str) -> i64 {
    let (status, task) = post(app, "/api/v1/tasks", &serde_json::json!({ "command": command }).to_string()).await;
    assert_eq!(status, StatusCode::CREATED, "{task}");
    let id = task["id"].as_i64().expect("id");
    let done = wait_for(app, id, finished).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    id
}

/// GET with the token: status, Content-Type and body.
async fn download(app: &axum::Router, uri: &str) -> (StatusCode, String, Vec<u8>) {
    let request = Request::builder().uri(uri).header("authorization", format!("Bearer {TOKEN}")).body(Body::empty());
    let response = app.clone().oneshot(request.expect("request")).await.expect("response");
    let status = response.status();
    let media = response.headers().get("content-type").and_then(|v| v.to_str().ok()).unwrap_or("").to_owned();
    let bytes = axum::body::to_bytes(response.into_body(), usize::MAX).await.expect("body");
    (status, media, bytes.to_vec())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn each_task_is_recorded_linked_served_and_the_oldest_removed_past_the_limit() {
    let dir = recordings_dir("keep");
    let mut config = config(&sqlite_url(), 1e6);
    config.recordings =
        Some(RecordingConfig { dir: dir.clone(), keep: 2, world: String::new(), world_yaml: None, seed: 0 });
    let server = session_server(config).await;
    let app = server.router();
    let first = submit(&app, "go to the kitchen").await;
    let (_, task) = get(&app, &format!("/api/v1/tasks/{first}")).await;
    let url = format!("/api/v1/tasks/{first}/recording");
    assert_eq!(task["recording"], url.as_str(), "{task}");
    let (status, media, bytes) = download(&app, &url).await;
    assert_eq!((status, media.as_str()), (StatusCode::OK, "application/x-mcap"));
    let recording = ferrobot_record::read_recording(&bytes).expect("the download is a whole MCAP file");
    let meta = &recording.metadata["ferrobot"];
    assert_eq!((meta["source"].as_str(), meta["command"].as_str()), ("serve", "go to the kitchen"));
    assert_eq!(meta["task_id"], first.to_string());
    assert_eq!(recording.metadata["ferrobot.outcome"]["status"], "succeeded");
    assert!(recording.count("/odom") > 10 && recording.count("/plan") >= 1);
    // Two more tasks: with --record-keep 2 the first one's recording goes.
    let second = submit(&app, "wait 1 second").await;
    let third = submit(&app, "wait 1 second").await;
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().into_string().expect("utf-8"))
        .collect();
    files.sort();
    assert_eq!(files, [format!("task-{second}.mcap"), format!("task-{third}.mcap")]);
    let (_, task) = get(&app, &format!("/api/v1/tasks/{first}")).await;
    assert!(task.get("recording").is_none(), "{task}");
    let (status, body) = get(&app, &url).await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    assert_eq!(
        body["error"]["message"],
        format!(
            "task {first} has no recording: it ran before recording was on, or the retention limit (--record-keep 2) removed it"
        )
    );
    let (status, body) = get(&app, "/api/v1/tasks/999/recording").await;
    assert_eq!((status, body["error"]["message"].as_str()), (StatusCode::NOT_FOUND, Some("no task 999")));
    server.shutdown().await;
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_server_that_records_nothing_says_so() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let id = submit(&app, "wait 1 second").await;
    let (_, task) = get(&app, &format!("/api/v1/tasks/{id}")).await;
    assert!(task.get("recording").is_none(), "{task}");
    let (status, body) = get(&app, &format!("/api/v1/tasks/{id}/recording")).await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    assert_eq!(
        body["error"]["message"],
        format!(
            "task {id} has no recording: this server records nothing (started with --record off or an in-memory database)"
        )
    );
    server.shutdown().await;
}

#[test]
fn recordings_go_beside_the_sqlite_file_and_nowhere_for_memory() {
    assert_eq!(
        RecordingConfig::default_dir("sqlite://data/ferrobot.db?mode=rwc"),
        Some(PathBuf::from("data/recordings"))
    );
    assert_eq!(RecordingConfig::default_dir("sqlite://ferrobot.db"), Some(PathBuf::from("./recordings")));
    assert_eq!(RecordingConfig::default_dir("sqlite::memory:"), None);
    assert_eq!(RecordingConfig::default_dir("postgres://u:p@localhost/db"), Some(PathBuf::from("recordings")));
}

/// `--foxglove`: the server answers a Foxglove client's upgrade on its port while tasks run as
/// before, and a port already taken is a start error that names the flag.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_live_foxglove_port_answers_and_a_taken_one_is_a_start_error() {
    use std::io::{Read, Write};
    let mut cfg = config(&sqlite_url(), 50.0);
    cfg.foxglove = Some("127.0.0.1:0".parse().expect("address"));
    let server = session_server(cfg).await;
    let port = server.foxglove_port().expect("a Foxglove port");
    let handshake = tokio::task::spawn_blocking(move || {
        let mut stream = std::net::TcpStream::connect(("127.0.0.1", port)).expect("connects");
        stream.set_read_timeout(Some(std::time::Duration::from_secs(5))).expect("timeout");
        let request = format!(
            "GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
             Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\
             Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n"
        );
        stream.write_all(request.as_bytes()).expect("sent");
        let mut answer = [0u8; 512];
        let n = stream.read(&mut answer).expect("answer");
        String::from_utf8_lossy(&answer[..n]).into_owned()
    })
    .await
    .expect("joined");
    assert!(handshake.starts_with("HTTP/1.1 101"), "{handshake}");
    assert!(handshake.to_ascii_lowercase().contains("sec-websocket-protocol: foxglove.websocket.v1"), "{handshake}");
    submit(&server.router(), "go to the kitchen").await;
    let mut taken = config(&sqlite_url(), 50.0);
    taken.foxglove = Some(format!("127.0.0.1:{port}").parse().expect("address"));
    let factory = ferrobot_server::SessionExecutor::factory(crate::common::home_robot());
    let parser = std::sync::Arc::new(ferrobot_server::SessionParser::new());
    let error = ferrobot_server::Server::start(taken, factory, parser).await.err().expect("refused");
    let text = error.to_string();
    assert!(text.starts_with(&format!("--foxglove 127.0.0.1:{port}: ")) && text.contains("cannot serve on"), "{text}");
}
