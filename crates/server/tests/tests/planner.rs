//! The AI System Planner's endpoints: the page carries the catalogue (so it asks nothing on
//! load), exports are validated and come back as files, Run queues the spec's tasks on this
//! server's robot and names what it cannot start.

use axum::http::StatusCode;
use serde_json::{Value, json};

use crate::common::{TOKEN, call, call_raw, config, finished, get, post, session_server, sqlite_url, wait_for};

fn delivery() -> Value {
    json!({
        "name": "Delivery robot",
        "robot": {"kind": "mobile", "sensors": [{"kind": "lidar", "rate_hz": 20.0}]},
        "perception": {"detectors": ["ground-truth"]},
        "decision": {"framework": "tasks", "tasks": ["wait 1 second", "stop"]},
        "planning": {"grid": "astar"},
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_carries_the_catalogue_and_the_api_serves_it() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let (status, page) = call_raw(&app, "GET", "/planner", None, None).await;
    assert_eq!(status, StatusCode::OK);
    let page = String::from_utf8(page).expect("HTML");
    assert!(!page.contains("<!--CATALOGUE-->"), "the catalogue was not inlined");
    assert!(page.contains("\"implemented_by\":\"ferrobot-plan grid::AStar"), "the A* row is in the page");
    let (status, script) = call_raw(&app, "GET", "/assets/planner.js", None, None).await;
    assert_eq!(status, StatusCode::OK);
    assert!(String::from_utf8_lossy(&script).contains("localStorage"));
    let (status, cat) = get(&app, "/api/v1/system/capabilities").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(cat, serde_json::to_value(ferrobot_sysplan::catalogue()).expect("serializes"));
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn export_validates_and_returns_the_file() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let body = delivery().to_string();
    for (format, magic) in
        [("pdf", &b"%PDF-"[..]), ("docx", b"PK\x03\x04"), ("xlsx", b"PK\x03\x04"), ("yaml", b"name: Delivery robot")]
    {
        let (status, bytes) =
            call_raw(&app, "POST", &format!("/api/v1/system/export?format={format}"), Some(TOKEN), Some(&body)).await;
        assert_eq!(status, StatusCode::OK, "{format}: {}", String::from_utf8_lossy(&bytes));
        assert!(bytes.starts_with(magic), "{format}");
    }
    // A choice this build does not have: 422 with every problem and its field.
    let mut bad = delivery();
    bad["perception"]["detectors"] = json!(["yolo"]);
    bad["planning"]["grid"] = json!("jps");
    let (status, answer) = post(&app, "/api/v1/system/export?format=pdf", &bad.to_string()).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{answer}");
    assert_eq!(answer["error"]["code"], "invalid_spec");
    let fields: Vec<&str> =
        answer["error"]["problems"].as_array().expect("problems").iter().filter_map(|p| p["field"].as_str()).collect();
    assert_eq!(fields, ["perception.detectors[0]", "planning.grid"]);
    let (status, answer) = post(&app, "/api/v1/system/export?format=odt", &delivery().to_string()).await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{answer}");
    // Without the token nothing is exported.
    let (status, _) = call(&app, "POST", "/api/v1/system/export?format=pdf", None, Some(&body)).await;
    assert_eq!(status, StatusCode::UNAUTHORIZED);
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn run_queues_the_tasks_and_names_what_needs_the_cli() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let mut spec = delivery();
    spec["learning"] = json!({"algorithm": "dqn", "env": "CartPole-v1", "steps": 1000});
    let (status, answer) = post(&app, "/api/v1/system/run", &spec.to_string()).await;
    assert_eq!(status, StatusCode::CREATED, "{answer}");
    let commands: Vec<&str> =
        answer["tasks"].as_array().expect("tasks").iter().filter_map(|t| t["command"].as_str()).collect();
    assert_eq!(commands, ["wait 1 second", "stop"]);
    assert_eq!(answer["not_started"][0]["launch"], "training");
    assert!(answer["not_started"][0]["reason"].as_str().is_some_and(|r| r.contains("ferrobot spec run")));
    for task in answer["tasks"].as_array().expect("tasks") {
        let done = wait_for(&app, task["id"].as_i64().expect("an id"), finished).await;
        assert_eq!(done["status"], "succeeded", "{done}");
    }
    // A task the parser cannot read: nothing is queued, the field is named.
    let mut bad = delivery();
    bad["decision"]["tasks"] = json!(["stop", "frobnicate the moon"]);
    let (status, answer) = post(&app, "/api/v1/system/run", &bad.to_string()).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{answer}");
    assert_eq!(answer["error"]["problems"][0]["field"], "decision.tasks[1]");
    let (_, list) = get(&app, "/api/v1/tasks").await;
    assert_eq!(list["total"], 2, "nothing more was queued: {list}");
    // A swarm runs nowhere on this server.
    let swarm = json!({"name": "s", "robot": {"kind": "swarm", "count": 4}, "decision": {"framework": "leader-follower"}, "swarm": {"shape": "line"}});
    let (status, answer) = post(&app, "/api/v1/system/run", &swarm.to_string()).await;
    assert_eq!(status, StatusCode::CONFLICT, "{answer}");
    assert!(answer["error"]["message"].as_str().is_some_and(|m| m.contains("ferrobot spec run FILE")), "{answer}");
    server.shutdown().await;
}
