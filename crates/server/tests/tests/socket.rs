//! Every endpoint over a real socket on 127.0.0.1:0, the WebSocket included.

use std::time::Duration;

use serde_json::{Value, json};
use tokio::io::{AsyncReadExt as _, AsyncWriteExt as _};

use crate::common::{TOKEN, config, session_server, sqlite_url};

pub(crate) struct Live {
    pub(crate) base: String,
    pub(crate) addr: std::net::SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    serving: tokio::task::JoinHandle<()>,
}

pub(crate) async fn listen(server: &ferrobot_server::Server) -> Live {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let router = server.router();
    let serving = tokio::spawn(async move {
        ferrobot_server::serve(listener, router, async move {
            let _ = stopped.await;
        })
        .await
        .unwrap();
    });
    Live { base: format!("http://{addr}"), addr, stop: Some(stop), serving }
}

impl Live {
    pub(crate) async fn close(mut self) {
        let _ = self.stop.take().unwrap().send(());
        let _ = tokio::time::timeout(Duration::from_secs(10), self.serving).await;
    }
}

async fn json_of(response: reqwest::Response) -> (u16, Value) {
    let status = response.status().as_u16();
    (status, response.json().await.unwrap_or(Value::Null))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_endpoint_answers_over_a_real_socket() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let live = listen(&server).await;
    let client = reqwest::Client::new();
    let base = &live.base;
    for path in ["/", "/assets/app.js", "/assets/style.css", "/metrics"] {
        let response = client.get(format!("{base}{path}")).send().await.unwrap();
        assert_eq!(response.status(), 200, "{path}");
    }
    let html = client.get(format!("{base}/")).send().await.unwrap();
    assert!(html.headers()["content-type"].to_str().unwrap().starts_with("text/html"));
    for (path, key) in [
        ("/api/v1/health", "status"),
        ("/api/v1/ready", "ready"),
        ("/api/v1/openapi.json", "openapi"),
        ("/api/v1/tasks", "tasks"),
        ("/api/v1/robots", "robots"),
        ("/api/v1/world", "bounds"),
        ("/api/v1/metrics/summary", "tasks_by_status"),
    ] {
        let (status, body) = json_of(client.get(format!("{base}{path}")).send().await.unwrap()).await;
        assert_eq!(status, 200, "{path}: {body}");
        assert!(body.get(key).is_some(), "{path}: {body}");
    }
    let post = |path: &str, body: Value| client.post(format!("{base}{path}")).bearer_auth(TOKEN).json(&body).send();
    let (status, parsed) = json_of(post("/api/v1/parse", json!({"command": "wait 1 seconds"})).await.unwrap()).await;
    assert_eq!((status, &parsed["spec"]["steps"][0]["action"]), (200, &json!("wait")));
    let (status, task) = json_of(post("/api/v1/tasks", json!({"command": "wait 1 seconds"})).await.unwrap()).await;
    assert_eq!(status, 201, "{task}");
    let id = task["id"].as_i64().unwrap();
    let (status, _) = json_of(client.get(format!("{base}/api/v1/tasks/{id}")).send().await.unwrap()).await;
    assert_eq!(status, 200);
    let (status, copy) = json_of(post(&format!("/api/v1/tasks/{id}/rerun"), json!(null)).await.unwrap()).await;
    assert_eq!(status, 201);
    let (status, _) = json_of(post(&format!("/api/v1/tasks/{}/cancel", copy["id"]), json!(null)).await.unwrap()).await;
    assert!(status == 200 || status == 409, "cancelled, or already finished: {status}");
    let (status, body) = json_of(post("/api/v1/estop", json!({"engaged": false})).await.unwrap()).await;
    assert_eq!((status, body), (200, json!({"engaged": false})));
    // Unauthenticated over the wire too.
    let (status, body) = json_of(
        client.post(format!("{base}/api/v1/tasks")).json(&json!({"command": "wait 1 seconds"})).send().await.unwrap(),
    )
    .await;
    assert_eq!((status, &body["error"]["code"]), (401, &json!("unauthorized")));
    // An oversized body: the server answers 413 from the Content-Length without reading it all
    // (a client still writing may then see the connection closed instead of the answer).
    let huge = "x".repeat(80 * 1024);
    let sent = client
        .post(format!("{base}/api/v1/tasks"))
        .bearer_auth(TOKEN)
        .header("content-type", "application/json")
        .body(huge)
        .send()
        .await;
    match sent {
        Ok(response) => {
            let (status, body) = json_of(response).await;
            assert_eq!((status, &body["error"]["code"]), (413, &json!("payload_too_large")));
        }
        Err(error) => assert!(format!("{error:?}").contains("BodyWrite"), "refused mid-body, nothing else: {error:?}"),
    }
    let (status, _) = json_of(client.get(format!("{base}/api/v1/health")).send().await.unwrap()).await;
    assert_eq!(status, 200, "still serving");
    live.close().await;
    server.shutdown().await;
}

/// A minimal WebSocket client: the RFC 6455 handshake, then unmasked server text frames.
pub(crate) struct WsClient {
    stream: tokio::net::TcpStream,
    buffer: Vec<u8>,
}

impl WsClient {
    pub(crate) async fn connect(addr: std::net::SocketAddr, path: &str) -> WsClient {
        let mut stream = tokio::net::TcpStream::connect(addr).await.unwrap();
        let request = format!(
            "GET {path} HTTP/1.1\r\nHost: {addr}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
             Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
        );
        stream.write_all(request.as_bytes()).await.unwrap();
        let mut buffer = Vec::new();
        let mut chunk = [0u8; 4096];
        let header_end = loop {
            let n = stream.read(&mut chunk).await.unwrap();
            assert!(n > 0, "connection closed during the handshake");
            buffer.extend_from_slice(&chunk[..n]);
            if let Some(i) = buffer.windows(4).position(|w| w == b"\r\n\r\n") {
                break i + 4;
            }
        };
        let head = String::from_utf8_lossy(&buffer[..header_end]).to_string();
        assert!(head.starts_with("HTTP/1.1 101"), "{head}");
        // The RFC's sample key has this accept value.
        assert!(head.contains("s3pPLMBiTxaQ9kYGzzhZRbK+xOo="), "{head}");
        buffer.drain(..header_end);
        WsClient { stream, buffer }
    }

    async fn fill(&mut self, n: usize) {
        let mut chunk = [0u8; 65536];
        while self.buffer.len() < n {
            let read = self.stream.read(&mut chunk).await.unwrap();
            assert!(read > 0, "the server closed the WebSocket");
            self.buffer.extend_from_slice(&chunk[..read]);
        }
    }

    /// The next text frame as JSON.
    pub(crate) async fn next_json(&mut self) -> Value {
        loop {
            self.fill(2).await;
            let opcode = self.buffer[0] & 0x0f;
            let (len, header) = match self.buffer[1] & 0x7f {
                126 => {
                    self.fill(4).await;
                    (u16::from_be_bytes([self.buffer[2], self.buffer[3]]) as usize, 4)
                }
                127 => {
                    self.fill(10).await;
                    (u64::from_be_bytes(self.buffer[2..10].try_into().unwrap()) as usize, 10)
                }
                n => (n as usize, 2),
            };
            self.fill(header + len).await;
            let payload: Vec<u8> = self.buffer[header..header + len].to_vec();
            self.buffer.drain(..header + len);
            if opcode == 1 {
                return serde_json::from_slice(&payload).unwrap();
            }
            assert_ne!(opcode, 8, "close frame");
        }
    }

    /// Frames until one satisfies `wanted` (at most `limit` frames).
    pub(crate) async fn until(&mut self, limit: usize, wanted: impl Fn(&Value) -> bool) -> Value {
        for _ in 0..limit {
            let frame = tokio::time::timeout(Duration::from_secs(30), self.next_json()).await.expect("a frame");
            if wanted(&frame) {
                return frame;
            }
        }
        panic!("no wanted frame among {limit}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_websocket_streams_state_task_and_event_frames() {
    let server = session_server(config(&sqlite_url(), 20.0)).await;
    let live = listen(&server).await;
    let mut ws = WsClient::connect(live.addr, "/api/v1/ws").await;
    let state = ws.next_json().await;
    assert_eq!(state["type"], "state", "the first frame is the current state: {state}");
    let robot = &state["robots"][0];
    assert_eq!(robot["name"], "burger");
    assert_eq!(robot["pose"].as_array().unwrap().len(), 3);
    let scan = &robot["scan"];
    let ranges = scan["ranges"].as_array().unwrap();
    assert_eq!(ranges.len(), 360, "LDS-01: 360 beams");
    assert!(scan["angle_increment"].as_f64().unwrap() > 0.0);
    // Returns are in range; beyond 3.5 m there is none (null).
    assert!(ranges.iter().all(|r| r.is_null() || r.as_f64().is_some_and(|d| d > 0.0 && d < 3.5)), "{scan}");
    assert!(ranges.iter().any(|r| r.is_number()), "{scan}");
    assert!(robot["path"].is_array());
    assert_eq!(state["estop"], false);
    assert!(state["objects"].is_array());
    let client = reqwest::Client::new();
    let task: Value = client
        .post(format!("{}/api/v1/tasks", live.base))
        .bearer_auth(TOKEN)
        .json(&json!({"command": "wait 2 seconds"}))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let id = task["id"].clone();
    let queued = ws.until(200, |f| f["type"] == "task" && f["task"]["id"] == id).await;
    assert_eq!(queued["task"]["status"], "queued");
    let event = ws.until(500, |f| f["type"] == "event" && f["task_id"] == id).await;
    assert!(event["event"]["event"].is_string(), "a TaskEvent: {event}");
    let done =
        ws.until(500, |f| f["type"] == "task" && f["task"]["id"] == id && f["task"]["status"] == "succeeded").await;
    assert!(done["task"]["finished_at"].is_string());
    // State frames keep coming between tasks (≈10 Hz).
    ws.until(100, |f| f["type"] == "state").await;
    live.close().await;
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_client_submits_and_waits_and_the_load_generator_counts_without_errors() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let live = listen(&server).await;
    let base = live.base.clone();
    let (task, report, refused) = tokio::task::spawn_blocking(move || {
        let request = ferrobot_server::SubmitRequest {
            url: base.clone(),
            token: TOKEN.to_owned(),
            command: "wait 1 second".to_owned(),
            session: None,
            wait: true,
            timeout: Duration::from_secs(60),
        };
        let task = ferrobot_server::submit(&request).unwrap();
        let refused = ferrobot_server::submit(&ferrobot_server::SubmitRequest { token: "nope".to_owned(), ..request })
            .unwrap_err()
            .to_string();
        let report = ferrobot_server::bench(&ferrobot_server::BenchConfig {
            url: base,
            token: TOKEN.to_owned(),
            duration: Duration::from_millis(500),
            concurrency: 4,
            write_fraction: 0.1,
            command: None,
        })
        .unwrap();
        (task, report, refused)
    })
    .await
    .unwrap();
    assert_eq!(task["status"], "succeeded", "{task}");
    assert!(task["finished_at"].is_string());
    assert!(refused.contains("HTTP 401 unauthorized"), "{refused}");
    assert_eq!(report.errors, 0, "{report:?}");
    assert!(report.requests > 0 && report.submissions > 0, "{report:?}");
    assert!(report.p50_ms <= report.p95_ms && report.p95_ms <= report.p99_ms && report.p99_ms <= report.max_ms);
    live.close().await;
    server.shutdown().await;
}
