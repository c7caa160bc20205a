//! Shared test helpers: servers on throw-away databases, in-process requests.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use axum::Router;
use axum::body::Body;
use axum::http::{Request, StatusCode};
use ferrobot_server::{InterruptPolicy, ReadAccess, Server, ServerConfig};
use serde_json::Value;
use tower::ServiceExt as _;

pub const TOKEN: &str = "test-token-0123456789";

static COUNTER: AtomicUsize = AtomicUsize::new(0);
static CLEANED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// A fresh SQLite file in the temp directory.
pub fn sqlite_url() -> String {
    let n = COUNTER.fetch_add(1, Ordering::SeqCst);
    let dir = std::env::temp_dir().join(format!("ferrobot-server-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("db{n}.sqlite"));
    let _ = std::fs::remove_file(&path);
    format!("sqlite://{}?mode=rwc", path.display())
}

/// A fresh PostgreSQL database on the server `FERROBOT_TEST_POSTGRES_URL` names, or `None` (with
/// a note on stderr) when the variable is not set.
pub async fn postgres_url() -> Option<String> {
    let Ok(base) = std::env::var("FERROBOT_TEST_POSTGRES_URL") else {
        eprintln!("note: FERROBOT_TEST_POSTGRES_URL is not set; skipping the PostgreSQL half of this test");
        return None;
    };
    use sqlx::Connection as _;
    let n = COUNTER.fetch_add(1, Ordering::SeqCst);
    let name = format!("ferrobot_t{}_{n}", std::process::id());
    let mut conn = sqlx::PgConnection::connect(&base).await.expect("FERROBOT_TEST_POSTGRES_URL connects");
    if !CLEANED.swap(true, Ordering::SeqCst) {
        // Databases earlier runs of this binary left behind (their pools closed only at exit).
        // A drop costs a checkpoint (about a second), so sweep only once 30 have piled up.
        let mine = format!("ferrobot_t{}_%", std::process::id());
        let stale: Vec<(String,)> = sqlx::query_as(
            "SELECT datname FROM pg_database WHERE datname ~ '^ferrobot_t[0-9]+_[0-9]+$' AND datname NOT LIKE $1",
        )
        .bind(&mine)
        .fetch_all(&mut conn)
        .await
        .unwrap_or_default();
        let sweep = stale.len() >= 30;
        for (old,) in stale.into_iter().filter(|_| sweep) {
            let _ = sqlx::query(&format!("DROP DATABASE IF EXISTS {old} WITH (FORCE)")).execute(&mut conn).await;
        }
    }
    sqlx::query(&format!("DROP DATABASE IF EXISTS {name}")).execute(&mut conn).await.unwrap();
    sqlx::query(&format!("CREATE DATABASE {name}")).execute(&mut conn).await.expect("may create databases");
    let (prefix, _) = base.rsplit_once('/').expect("the URL names a database");
    Some(format!("{prefix}/{name}"))
}

/// Every backend to run a storage test on: SQLite always, PostgreSQL when configured.
pub async fn backends() -> Vec<String> {
    let mut urls = vec![sqlite_url()];
    urls.extend(postgres_url().await);
    urls
}

pub fn config(url: &str, speed: f64) -> ServerConfig {
    ServerConfig {
        database_url: url.to_owned(),
        token: Some(TOKEN.to_owned()),
        speed,
        cors_origin: None,
        on_interrupt: InterruptPolicy::Requeue,
        body_limit: 64 * 1024,
        // As on loopback; the read-protection tests switch it.
        read_access: ReadAccess::Public,
        recordings: None,
        foxglove: None,
        alerts: ferrobot_server::AlertThresholds::default(),
    }
}

/// The production server: a `ferrobot_task::Session` over the default world (seed 0), the real
/// parser. At a large `speed` tasks run far faster than real time.
pub async fn session_server(config: ServerConfig) -> Server {
    let factory = ferrobot_server::SessionExecutor::factory(home_robot());
    Server::start(config, factory, Arc::new(ferrobot_server::SessionParser::new())).await.expect("server starts")
}

/// Sends one request in-process; returns status and JSON body (`Value::Null` when not JSON).
pub async fn call(
    app: &Router,
    method: &str,
    uri: &str,
    token: Option<&str>,
    body: Option<&str>,
) -> (StatusCode, Value) {
    let (status, bytes) = call_raw(app, method, uri, token, body).await;
    (status, serde_json::from_slice(&bytes).unwrap_or(Value::Null))
}

pub async fn call_raw(
    app: &Router,
    method: &str,
    uri: &str,
    token: Option<&str>,
    body: Option<&str>,
) -> (StatusCode, Vec<u8>) {
    let mut request = Request::builder().method(method).uri(uri);
    if let Some(token) = token {
        request = request.header("authorization", format!("Bearer {token}"));
    }
    if body.is_some() {
        request = request.header("content-type", "application/json");
    }
    let request = request.body(body.map_or_else(Body::empty, |b| Body::from(b.to_owned()))).unwrap();
    let response = app.clone().oneshot(request).await.unwrap();
    let status = response.status();
    let bytes = axum::body::to_bytes(response.into_body(), usize::MAX).await.unwrap();
    (status, bytes.to_vec())
}

pub async fn post(app: &Router, uri: &str, body: &str) -> (StatusCode, Value) {
    call(app, "POST", uri, Some(TOKEN), Some(body)).await
}

pub async fn get(app: &Router, uri: &str) -> (StatusCode, Value) {
    call(app, "GET", uri, None, None).await
}

/// Polls a task until `done(task)`; panics after 60 s (a hung worker, not a timing assertion).
pub async fn wait_for(app: &Router, id: i64, done: impl Fn(&Value) -> bool) -> Value {
    let start = Instant::now();
    loop {
        let (status, task) = get(app, &format!("/api/v1/tasks/{id}")).await;
        assert_eq!(status, StatusCode::OK, "{task}");
        if done(&task) {
            return task;
        }
        assert!(start.elapsed() < Duration::from_secs(60), "task {id} stuck: {task}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

pub fn finished(task: &Value) -> bool {
    !matches!(task["status"].as_str(), Some("queued" | "running"))
}

/// Asserts the contract's error shape and code.
pub fn assert_error(status: StatusCode, body: &Value, expected_status: u16, code: &str) {
    assert_eq!(status.as_u16(), expected_status, "{body}");
    assert_eq!(body["error"]["code"], code, "{body}");
    assert!(body["error"]["message"].as_str().is_some_and(|m| !m.is_empty()), "{body}");
}

/// Latches the e-stop and waits until the worker has seen it (its next snapshot shows it), so
/// no task can start after this returns.
pub async fn engage_estop(app: &Router) {
    let (status, body) = post(app, "/api/v1/estop", r#"{"engaged": true}"#).await;
    assert_eq!(status, StatusCode::OK, "{body}");
    let start = Instant::now();
    loop {
        let (_, robots) = get(app, "/api/v1/robots").await;
        if robots["robots"][0]["estop"] == true {
            return;
        }
        assert!(start.elapsed() < Duration::from_secs(30), "{robots}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Robot 0 of the simulator's default world (seed 0), built on the worker thread.
pub fn home_robot() -> ferrobot_server::RobotFactory {
    Box::new(|| {
        let world = ferrobot_sim::home_world(0).map_err(|e| e.to_string())?;
        let robot = ferrobot_sim::SimulatedRobot::new(world, 0).map_err(|e| e.to_string())?;
        Ok(Box::new(robot) as Box<dyn ferrobot_core::robot::Robot>)
    })
}
