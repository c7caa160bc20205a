//! The production monitor: robot-level signals in `/metrics`, the alerting-rules file (checked
//! by `promtool`, and its thresholds the server's own), the alerts the server raises itself on
//! the API and the WebSocket, and a real Prometheus scraping the server and firing a rule.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use axum::Router;
use axum::http::StatusCode;
use ferrobot_server::AlertThresholds;
use serde_json::Value;

use crate::common::{TOKEN, call_raw, config, engage_estop, finished, get, post, session_server, sqlite_url, wait_for};
use crate::socket::{WsClient, listen};

fn rules_file() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../deploy/prometheus/alerts.yml")
}

/// Whether CI asked for the Prometheus tools (`.ci/services` installs Debian's `prometheus`).
fn prometheus_required() -> bool {
    std::env::var("FERROBOT_REQUIRE_PROMETHEUS").is_ok_and(|v| v == "1")
}

/// Whether `tool` runs; when not, says so, or fails where CI requires it.
fn have(tool: &str) -> bool {
    let found = Command::new(tool).arg("--version").stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok();
    if !found {
        assert!(!prometheus_required(), "FERROBOT_REQUIRE_PROMETHEUS=1 but `{tool}` is not on PATH");
        eprintln!("skipped: `{tool}` is not on PATH (Debian: apt-get install prometheus)");
    }
    found
}

async fn metrics_text(app: &Router) -> String {
    let (status, body) = call_raw(app, "GET", "/metrics", None, None).await;
    assert_eq!(status, StatusCode::OK);
    String::from_utf8(body).unwrap()
}

/// The value of the one sample `series` (name and labels, as exposed).
fn sample(text: &str, series: &str) -> Option<f64> {
    text.lines().find_map(|l| l.strip_prefix(series)?.strip_prefix(' ')?.parse().ok())
}

/// Polls `/metrics` until the robot's perception rate is measured (a second of its clock has
/// passed); panics after 60 s (a stuck worker, not a timing assertion).
async fn perception_measured(app: &Router) {
    let start = Instant::now();
    while sample(&metrics_text(app).await, r#"ferrobot_perception_rate_hz{robot="burger"}"#).is_none() {
        assert!(start.elapsed() < Duration::from_secs(60), "no perception rate");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// Starts a long task, latches the e-stop under it and waits until it has failed; returns it.
async fn fail_a_task(app: &Router) -> Value {
    let (status, task) = post(app, "/api/v1/tasks", r#"{"command": "wait 60 seconds"}"#).await;
    assert_eq!(status, StatusCode::CREATED, "{task}");
    let id = task["id"].as_i64().unwrap();
    wait_for(app, id, |t| t["status"] == "running").await;
    engage_estop(app).await;
    let task = wait_for(app, id, finished).await;
    assert_eq!(task["status"], "failed", "{task}");
    task
}

#[test]
fn the_rules_file_holds_the_servers_own_thresholds() {
    let text = std::fs::read_to_string(rules_file()).unwrap();
    let rules: Value = serde_norway::from_str(&text).unwrap();
    let rules = rules["groups"][0]["rules"].as_array().unwrap();
    let found: Vec<(String, String)> = rules
        .iter()
        .map(|r| (r["alert"].as_str().unwrap().to_owned(), r["expr"].as_str().unwrap().to_owned()))
        .collect();
    let t = AlertThresholds::default();
    let expected = [
        ("PerceptionRateLow", "ferrobot_perception_rate_hz", "<", t.perception_min_hz),
        ("PlanningSlow", "ferrobot_planning_last_seconds", ">", t.planning_max_s),
        ("TaskSuccessRateLow", "ferrobot_task_success_ratio", "<", t.success_min_ratio),
        ("ProcessCpuHigh", "ferrobot_process_cpu_ratio", ">", t.cpu_max_ratio),
        ("ProcessMemoryHigh", "ferrobot_process_memory_ratio", ">", t.memory_max_ratio),
    ];
    assert_eq!(found.len(), expected.len(), "{found:?}");
    for ((name, expr), (want_name, metric, op, threshold)) in found.iter().zip(expected) {
        assert_eq!(name, want_name);
        let parts: Vec<&str> = expr.split_whitespace().collect();
        assert_eq!(parts[..2], [metric, op], "{name}: {expr}");
        assert_eq!(parts[2].parse::<f64>().unwrap(), threshold, "{name}: {expr}");
    }
    assert_eq!((t.perception_min_hz, t.planning_max_s, t.success_min_ratio), (25.0, 1.0, 0.8), "the seed's");
    assert_eq!((t.cpu_max_ratio, t.memory_max_ratio), (0.9, 0.85), "the seed's");
}

#[test]
fn promtool_accepts_the_rules_file() {
    if !have("promtool") {
        return;
    }
    let out = Command::new("promtool").arg("check").arg("rules").arg(rules_file()).output().unwrap();
    let said = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{said}");
    assert!(said.contains("SUCCESS: 5 rules found"), "{said}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failed_task_raises_the_success_alert_on_the_api_the_websocket_and_in_metrics() {
    let server = session_server(config(&sqlite_url(), 1.0)).await;
    let app = server.router();
    let live = listen(&server).await;
    let mut ws = WsClient::connect(live.addr, "/api/v1/ws").await;
    assert_eq!(ws.next_json().await["type"], "state");
    perception_measured(&app).await;
    fail_a_task(&app).await;
    let frame = ws
        .until(2000, |f| {
            f["type"] == "alerts"
                && f["raised"].as_array().is_some_and(|a| a.iter().any(|x| x["name"] == "TaskSuccessRateLow"))
        })
        .await;
    let raised = frame["raised"].as_array().unwrap().iter().find(|a| a["name"] == "TaskSuccessRateLow").unwrap();
    assert_eq!(raised["robot"], "burger");
    assert_eq!((raised["value"].as_f64(), raised["threshold"].as_f64()), (Some(0.0), Some(0.8)));
    assert_eq!(raised["summary"], "burger: 0 % of the last tasks succeeded, below 80 %");
    let (status, alerts) = get(&app, "/api/v1/alerts").await;
    assert_eq!(status, StatusCode::OK);
    let names: Vec<&str> = alerts["alerts"].as_array().unwrap().iter().map(|a| a["name"].as_str().unwrap()).collect();
    // The simulator's LiDAR scans at its 20 Hz step, below the monitor's 25 Hz.
    assert!(names.starts_with(&["PerceptionRateLow", "TaskSuccessRateLow"]), "{alerts}");
    assert_eq!(alerts["thresholds"]["perception_min_hz"], 25.0);
    // A client that connects now hears of them at once, after the state.
    let mut late = WsClient::connect(live.addr, "/api/v1/ws").await;
    assert_eq!(late.next_json().await["type"], "state");
    let first = late.next_json().await;
    assert_eq!(first["type"], "alerts", "{first}");
    assert!(first["active"].as_array().unwrap().iter().any(|a| a["name"] == "TaskSuccessRateLow"), "{first}");
    let text = metrics_text(&app).await;
    let robot = r#"robot="burger""#;
    assert_eq!(sample(&text, &format!("ferrobot_task_success_ratio{{{robot}}}")), Some(0.0), "{text}");
    assert_eq!(sample(&text, &format!("ferrobot_tasks_finished_total{{{robot},status=\"failed\"}}")), Some(1.0));
    assert_eq!(sample(&text, &format!("ferrobot_perception_rate_hz{{{robot}}}")), Some(20.0), "{text}");
    assert_eq!(sample(&text, &format!("ferrobot_alert_active{{alert=\"TaskSuccessRateLow\",{robot}}}")), Some(1.0));
    assert!(sample(&text, "process_resident_memory_bytes").is_some_and(|b| b > 0.0), "{text}");
    assert!(sample(&text, "process_cpu_seconds_total").is_some_and(|s| s > 0.0), "{text}");
    live.close().await;
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_planned_drive_is_timed_and_a_zero_planning_budget_raises_planning_slow() {
    let mut settings = config(&sqlite_url(), 1e6);
    settings.alerts.planning_max_s = 0.0;
    let server = session_server(settings).await;
    let app = server.router();
    let (status, task) = post(&app, "/api/v1/tasks", r#"{"command": "go to the dock"}"#).await;
    assert_eq!(status, StatusCode::CREATED, "{task}");
    let task = wait_for(&app, task["id"].as_i64().unwrap(), finished).await;
    assert_eq!(task["status"], "succeeded", "{task}");
    let text = metrics_text(&app).await;
    let robot = r#"robot="burger""#;
    let plans = sample(&text, &format!("ferrobot_planning_duration_seconds_count{{{robot}}}")).unwrap_or(0.0);
    assert!(plans >= 1.0, "the drive was planned: {text}");
    let last = sample(&text, &format!("ferrobot_planning_last_seconds{{{robot}}}")).expect("a last plan");
    assert_eq!(sample(&text, &format!("ferrobot_task_success_ratio{{{robot}}}")), Some(1.0));
    let (_, alerts) = get(&app, "/api/v1/alerts").await;
    let slow = alerts["alerts"].as_array().unwrap().iter().find(|a| a["name"] == "PlanningSlow").expect("raised");
    assert_eq!((slow["value"].as_f64(), slow["threshold"].as_f64()), (Some(last), Some(0.0)), "{alerts}");
    assert!(!alerts["alerts"].as_array().unwrap().iter().any(|a| a["name"] == "TaskSuccessRateLow"), "{alerts}");
    server.shutdown().await;
}

/// A Prometheus server, killed when dropped.
struct Prometheus(Child, PathBuf);

impl Drop for Prometheus {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
        let _ = std::fs::remove_dir_all(&self.1);
    }
}

/// One instant query against Prometheus's HTTP API: its result vector.
async fn query(client: &reqwest::Client, base: &str, promql: &str) -> Vec<Value> {
    let Ok(response) = client.get(format!("{base}/api/v1/query")).query(&[("query", promql)]).send().await else {
        return Vec::new();
    };
    let body: Value = response.json().await.unwrap_or(Value::Null);
    body["data"]["result"].as_array().cloned().unwrap_or_default()
}

/// Polls `promql` until `ok` holds for its result; panics after 90 s (Prometheus never got
/// there, not a timing assertion).
async fn until(client: &reqwest::Client, base: &str, promql: &str, ok: impl Fn(&[Value]) -> bool) -> Vec<Value> {
    let start = Instant::now();
    loop {
        let result = query(client, base, promql).await;
        if ok(&result) {
            return result;
        }
        assert!(start.elapsed() < Duration::from_secs(90), "{promql}: {result:?}");
        tokio::time::sleep(Duration::from_millis(250)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_real_prometheus_scrapes_the_server_and_fires_the_success_rule() {
    if !have("prometheus") {
        return;
    }
    let server = session_server(config(&sqlite_url(), 1.0)).await;
    let app = server.router();
    let live = listen(&server).await;
    fail_a_task(&app).await;
    let dir = std::env::temp_dir().join(format!("ferrobot-prometheus-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    // The token as a server off loopback would need it (this one reads it and lets it be).
    let config_text = format!(
        "global: {{scrape_interval: 1s, evaluation_interval: 1s}}\n\
         rule_files: [{rules:?}]\n\
         scrape_configs:\n  - job_name: ferrobot\n    authorization: {{credentials: {TOKEN}}}\n    \
         static_configs: [{{targets: ['{addr}']}}]\n",
        rules = rules_file().display().to_string(),
        addr = live.addr,
    );
    std::fs::write(dir.join("prometheus.yml"), config_text).unwrap();
    let child = Command::new("prometheus")
        .arg(format!("--config.file={}", dir.join("prometheus.yml").display()))
        .arg(format!("--storage.tsdb.path={}", dir.join("data").display()))
        .arg(format!("--web.listen-address=127.0.0.1:{port}"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let _prometheus = Prometheus(child, dir);
    let base = format!("http://127.0.0.1:{port}");
    let client = reqwest::Client::new();
    let up = until(&client, &base, r#"up{job="ferrobot"}"#, |r| r.first().is_some_and(|s| s["value"][1] == "1")).await;
    assert_eq!(up.len(), 1, "{up:?}");
    let failed = until(&client, &base, r#"ferrobot_tasks{status="failed"}"#, |r| !r.is_empty()).await;
    assert_eq!(failed[0]["value"][1], "1", "{failed:?}");
    let hz = until(&client, &base, "ferrobot_perception_rate_hz", |r| !r.is_empty()).await;
    assert_eq!((hz[0]["metric"]["robot"].as_str(), hz[0]["value"][1].as_str()), (Some("burger"), Some("20")));
    let firing =
        until(&client, &base, r#"ALERTS{alertname="TaskSuccessRateLow",alertstate="firing"}"#, |r| !r.is_empty()).await;
    assert_eq!(firing[0]["metric"]["robot"], "burger", "{firing:?}");
    assert_eq!(firing[0]["metric"]["severity"], "critical", "{firing:?}");
    live.close().await;
    server.shutdown().await;
}
