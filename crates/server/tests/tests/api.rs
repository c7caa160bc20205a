//! Every endpoint in-process, and every error the contract names.

use axum::http::StatusCode;
use axum::routing::get as get_route;
use serde_json::{Value, json};

use crate::common::{
    TOKEN, assert_error, call, call_raw, config, finished, get, post, session_server, sqlite_url, wait_for,
};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_ready_and_the_openapi_document_cover_every_route() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let (status, health) = get(&app, "/api/v1/health").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(health, json!({"status": "ok", "version": "0.1.0"}));
    let (status, ready) = get(&app, "/api/v1/ready").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(ready, json!({"ready": true, "database": "sqlite"}));
    let (status, doc) = get(&app, "/api/v1/openapi.json").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(doc["openapi"], "3.1.0");
    // The router and the document are built from one route table (whose unit test checks the
    // document against it); here every documented operation must be served: answered by its
    // handler, not by the router's 404 for an unknown path or its 405 for an unknown method.
    let mut operations = Vec::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for method in item.as_object().unwrap().keys() {
            operations.push((path.clone(), method.to_uppercase()));
        }
    }
    assert!(operations.contains(&("/api/v1/tasks".to_owned(), "POST".to_owned())), "{operations:?}");
    for (path, method) in &operations {
        // Task 999 does not exist and `{}` lacks every required field: nothing is changed.
        let uri = path.replace("{id}", "999");
        let body = (method == "POST").then_some("{}");
        let (status, answer) = call(&app, method, &uri, Some(TOKEN), body).await;
        assert_ne!(status, StatusCode::METHOD_NOT_ALLOWED, "{method} {path}: {answer}");
        let message = answer["error"]["message"].as_str().unwrap_or_default();
        assert!(!message.starts_with("no route for"), "{method} {path}: {answer}");
    }
    // What the loop would have seen for an operation nobody serves.
    let (status, answer) = call(&app, "GET", "/api/v1/nowhere", Some(TOKEN), None).await;
    assert_error(status, &answer, 404, "not_found");
    assert_eq!(answer["error"]["message"], "no route for GET /api/v1/nowhere");
    let (status, answer) = call(&app, "DELETE", "/api/v1/tasks", Some(TOKEN), None).await;
    assert_error(status, &answer, 405, "method_not_allowed");
    // Every $ref resolves.
    let text = doc.to_string();
    for reference in text.split("\"$ref\":\"#/components/schemas/").skip(1) {
        let name = reference.split('"').next().unwrap();
        assert!(doc["components"]["schemas"][name].is_object(), "dangling $ref {name}");
    }
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_dashboard_and_its_assets_are_served() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    for (path, needle) in [("/", "<"), ("/assets/app.js", ""), ("/assets/style.css", "")] {
        let (status, body) = call_raw(&app, "GET", path, None, None).await;
        assert_eq!(status, StatusCode::OK, "{path}");
        assert!(!body.is_empty() && String::from_utf8_lossy(&body).contains(needle), "{path}");
    }
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_submitted_command_is_queued_run_and_reported() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let (status, task) = post(&app, "/api/v1/tasks", r#"{"command": "wait 2 seconds"}"#).await;
    assert_eq!(status, StatusCode::CREATED, "{task}");
    assert_eq!(task["status"], "queued");
    assert_eq!(task["command"], "wait 2 seconds");
    assert_eq!(task["spec"], json!({"steps": [{"action": "wait", "seconds": 2.0}]}));
    for key in ["id", "failure_reason", "created_at", "started_at", "finished_at", "sim_time_s", "retries"] {
        assert!(task.get(key).is_some(), "Task has `{key}`: {task}");
    }
    let id = task["id"].as_i64().unwrap();
    let done = wait_for(&app, id, finished).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    assert!(done["failure_reason"].is_null());
    assert!(done["started_at"].as_str().unwrap() >= done["created_at"].as_str().unwrap());
    assert!(done["finished_at"].as_str().unwrap() >= done["started_at"].as_str().unwrap());
    // 2 s at the 20 Hz step: 40 steps, give or take the tree's own ticks.
    assert!((done["sim_time_s"].as_f64().unwrap() - 2.0).abs() <= 0.2, "{done}");
    assert_eq!(done["report"]["success"], true);
    assert!(done["report"]["events"].is_array());
    // A spec is accepted when it fits the world; its task reads as the command it means.
    let (status, task) = post(&app, "/api/v1/tasks", r#"{"spec": {"steps": [{"action": "stop"}]}}"#).await;
    assert_eq!(status, StatusCode::CREATED, "{task}");
    assert_eq!(task["command"], "stop");
    let done = wait_for(&app, task["id"].as_i64().unwrap(), finished).await;
    assert_eq!(done["status"], "succeeded");
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn parse_answers_a_spec_or_a_clarification_and_stores_nothing() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let (status, body) = post(&app, "/api/v1/parse", r#"{"command": "wait 3 seconds"}"#).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(body, json!({"spec": {"steps": [{"action": "wait", "seconds": 3.0}]}}));
    let (status, body) = post(&app, "/api/v1/parse", r#"{"command": "juggle the ball"}"#).await;
    assert_error(status, &body, 422, "clarification");
    assert_eq!(body["error"]["kind"], "unknown_word");
    assert!(body["error"]["suggestions"].as_array().is_some_and(|s| !s.is_empty()));
    let (status, body) = post(&app, "/api/v1/tasks", r#"{"command": "juggle the ball"}"#).await;
    assert_error(status, &body, 422, "clarification");
    let (_, list) = get(&app, "/api/v1/tasks").await;
    assert_eq!(list["total"], 0, "nothing stored: {list}");
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn posts_without_the_token_get_401_json_and_change_nothing() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let body = Some(r#"{"command": "wait 1 seconds"}"#);
    for token in [None, Some("wrong-token"), Some(""), Some(&TOKEN[..TOKEN.len() - 1])] {
        for uri in
            ["/api/v1/tasks", "/api/v1/parse", "/api/v1/tasks/1/cancel", "/api/v1/tasks/1/rerun", "/api/v1/estop"]
        {
            let (status, error) = call(&app, "POST", uri, token, body).await;
            assert_error(status, &error, 401, "unauthorized");
        }
    }
    // A scheme other than Bearer is refused too.
    let request = axum::http::Request::builder()
        .method("POST")
        .uri("/api/v1/tasks")
        .header("authorization", format!("Basic {TOKEN}"))
        .body(axum::body::Body::from("{}"))
        .unwrap();
    let response = tower::ServiceExt::oneshot(app.clone(), request).await.unwrap();
    assert_eq!(response.status(), StatusCode::UNAUTHORIZED);
    let (_, list) = get(&app, "/api/v1/tasks").await;
    assert_eq!(list["total"], 0);
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_requests_get_400_or_413_json_naming_the_problem() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let cases: &[(&str, &str, &str)] = &[
        (
            "/api/v1/tasks",
            r#"{"command": "wait 1 seconds""#,
            "invalid JSON body: EOF while parsing an object at line 1 column 28",
        ),
        ("/api/v1/tasks", "not json", "invalid JSON body: expected ident at line 1 column 2"),
        ("/api/v1/tasks", "", "the body is empty"),
        ("/api/v1/tasks", r#"{"command": "wait 1 seconds", "priority": 3}"#, "unknown field `priority`"),
        ("/api/v1/tasks", r#"{"command": 5}"#, "invalid type: integer `5`, expected a string"),
        ("/api/v1/tasks", r#"{"command": "   "}"#, "`command` is empty"),
        ("/api/v1/tasks", "{}", "the body needs `command` (text) or `spec` (a TaskSpec)"),
        ("/api/v1/tasks", r#"{"command": "stop", "spec": {"steps": [{"action": "stop"}]}}"#, "not both"),
        ("/api/v1/tasks", r#"{"spec": {"steps": []}}"#, "`spec.steps` is empty"),
        (
            "/api/v1/tasks",
            r#"{"spec": {"steps": [{"action": "fly"}]}}"#,
            "`spec` is not a TaskSpec: unknown variant `fly`",
        ),
        ("/api/v1/parse", r#"{"text": "wait 1 seconds"}"#, "unknown field `text`"),
        ("/api/v1/estop", r#"{"engaged": "yes"}"#, "invalid type: string \"yes\", expected a boolean"),
        ("/api/v1/tasks/abc/cancel", "", "task id `abc` is not a positive integer"),
    ];
    for (uri, body, expected) in cases {
        let (status, error) = post(&app, uri, body).await;
        assert_error(status, &error, 400, "bad_request");
        let message = error["error"]["message"].as_str().unwrap();
        assert!(message.contains(expected), "{uri} {body}: `{message}` should contain `{expected}`");
    }
    let long = format!(r#"{{"command": "{}"}}"#, "wait ".repeat(201));
    let (status, error) = post(&app, "/api/v1/tasks", &long).await;
    assert_error(status, &error, 400, "bad_request");
    assert!(error["error"]["message"].as_str().unwrap().contains("the limit is 1000"), "{error}");
    let huge = format!(r#"{{"command": "{}"}}"#, "x".repeat(100 * 1024));
    let (status, error) = post(&app, "/api/v1/tasks", &huge).await;
    assert_error(status, &error, 413, "payload_too_large");
    assert!(error["error"]["message"].as_str().unwrap().contains("65536 bytes"), "{error}");
    for (uri, expected) in [
        ("/api/v1/tasks?status=done", "unknown status `done`"),
        ("/api/v1/tasks?limit=-1", "limit `-1` must be an integer from 0 to 500"),
        ("/api/v1/tasks?limit=501", "limit `501`"),
        ("/api/v1/tasks?page=2", "unknown query parameter `page`"),
        ("/api/v1/tasks/0", "task id `0` is not a positive integer"),
    ] {
        let (status, error) = get(&app, uri).await;
        assert_error(status, &error, 400, "bad_request");
        assert!(error["error"]["message"].as_str().unwrap().contains(expected), "{uri}: {error}");
    }
    let (status, error) = get(&app, "/api/v1/tasks/999").await;
    assert_error(status, &error, 404, "not_found");
    let (status, error) = get(&app, "/api/v1/nothing-here").await;
    assert_error(status, &error, 404, "not_found");
    let (status, error) = call(&app, "GET", "/api/v1/estop", None, None).await;
    assert_eq!(status, StatusCode::METHOD_NOT_ALLOWED, "{error}");
    assert_eq!(error["error"]["code"], "method_not_allowed");
    let (_, list) = get(&app, "/api/v1/tasks").await;
    assert_eq!(list["total"], 0, "no malformed request stored anything");
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_panicking_handler_answers_500_json_and_the_server_keeps_serving() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router_with(axum::Router::new().route(
        "/boom",
        get_route(|| async {
            if std::hint::black_box(true) {
                panic!("kaboom");
            }
            "unreachable"
        }),
    ));
    let (status, error) = get(&app, "/boom").await;
    assert_error(status, &error, 500, "internal");
    assert!(error["error"]["message"].as_str().unwrap().contains("kaboom"));
    let (status, _) = get(&app, "/api/v1/health").await;
    assert_eq!(status, StatusCode::OK);
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn estop_latches_pauses_the_queue_and_cancel_takes_queued_tasks_at_once() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let (status, body) = post(&app, "/api/v1/estop", r#"{"engaged": true}"#).await;
    assert_eq!((status, body), (StatusCode::OK, json!({"engaged": true})));
    // The robots' view shows the latch once the worker publishes (≤ 100 ms).
    let start = std::time::Instant::now();
    loop {
        let (_, robots) = get(&app, "/api/v1/robots").await;
        if robots["robots"][0]["estop"] == true {
            break;
        }
        assert!(start.elapsed() < std::time::Duration::from_secs(30), "{robots}");
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    }
    let (_, task) = post(&app, "/api/v1/tasks", r#"{"command": "wait 1 seconds"}"#).await;
    let id = task["id"].as_i64().unwrap();
    tokio::time::sleep(std::time::Duration::from_millis(300)).await;
    let (_, still) = get(&app, &format!("/api/v1/tasks/{id}")).await;
    assert_eq!(still["status"], "queued", "nothing starts while the e-stop is latched");
    let (status, cancelled) = post(&app, &format!("/api/v1/tasks/{id}/cancel"), "").await;
    assert_eq!(status, StatusCode::OK, "{cancelled}");
    assert_eq!(cancelled["status"], "cancelled");
    assert!(cancelled["finished_at"].is_string());
    let (status, error) = post(&app, &format!("/api/v1/tasks/{id}/cancel"), "").await;
    assert_error(status, &error, 409, "conflict");
    let (status, error) = post(&app, "/api/v1/tasks/4242/cancel", "").await;
    assert_error(status, &error, 404, "not_found");
    // Released, the queue runs again.
    let (_, second) = post(&app, "/api/v1/tasks", r#"{"command": "wait 1 seconds"}"#).await;
    let (status, body) = post(&app, "/api/v1/estop", r#"{"engaged": false}"#).await;
    assert_eq!((status, body), (StatusCode::OK, json!({"engaged": false})));
    let done = wait_for(&app, second["id"].as_i64().unwrap(), finished).await;
    assert_eq!(done["status"], "succeeded");
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_running_task_is_cancelled_when_the_worker_halts_it() {
    // One simulated second per wall second: a 200 s wait is still running when cancelled.
    let server = session_server(config(&sqlite_url(), 1.0)).await;
    let app = server.router();
    let (_, task) = post(&app, "/api/v1/tasks", r#"{"command": "wait 200 seconds"}"#).await;
    let id = task["id"].as_i64().unwrap();
    wait_for(&app, id, |t| t["status"] == "running").await;
    let (status, answer) = post(&app, &format!("/api/v1/tasks/{id}/cancel"), "").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(answer["status"], "running", "cancel is asynchronous for a running task");
    let done = wait_for(&app, id, finished).await;
    assert_eq!(done["status"], "cancelled", "{done}");
    assert!(done["sim_time_s"].as_f64().unwrap() < 200.0);
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn robots_world_summary_and_prometheus_metrics_have_the_contract_shapes() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let (_, task) = post(&app, "/api/v1/tasks", r#"{"command": "wait 1 seconds"}"#).await;
    wait_for(&app, task["id"].as_i64().unwrap(), finished).await;
    let (status, robots) = get(&app, "/api/v1/robots").await;
    assert_eq!(status, StatusCode::OK);
    let robot = &robots["robots"][0];
    assert_eq!(robot["name"], "burger");
    assert_eq!(robot["pose"].as_array().unwrap().len(), 3);
    assert_eq!(robot["velocity"].as_array().unwrap().len(), 2);
    assert!(robot["holding"].is_null());
    assert_eq!(robot["estop"], false);
    let (status, world) = get(&app, "/api/v1/world").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(world["name"], "home");
    assert_eq!(world["bounds"], json!({"min": [0.0, 0.0], "max": [6.0, 4.5]}));
    assert_eq!(world["obstacles"][0], json!({"type": "box", "center": [3.0, 2.4], "size": [0.12, 2.0], "yaw": 0.0}));
    assert_eq!(world["obstacles"][2], json!({"type": "circle", "center": [4.6, 1.5], "radius": 0.15}));
    assert_eq!(world["bins"].as_array().unwrap().len(), 4);
    assert_eq!(world["bins"][0]["name"], "red_bin");
    let red_ball = world["objects"].as_array().unwrap().iter().find(|o| o["name"] == "red_ball").unwrap();
    assert_eq!(red_ball["kind"], "ball");
    assert_eq!(red_ball["shape"], json!({"type": "circle", "center": [1.8, 1.6], "radius": 0.03}));
    assert!(red_ball["held_by"].is_null());
    assert_eq!(world["line_graph"]["nodes"][0], json!({"name": "n0", "position": [0.9, 0.9]}));
    assert_eq!(world["line_graph"]["edges"][0], json!([0, 1]));
    let dock = world["places"].as_array().unwrap().iter().find(|p| p["name"] == "dock").expect("the dock is a place");
    assert_eq!(dock["kind"], "dock");
    for key in ["name", "obstacles", "bins", "objects", "line_graph", "places"] {
        assert!(world.get(key).is_some(), "world has `{key}`: {world}");
    }
    let (status, summary) = get(&app, "/api/v1/metrics/summary").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(summary["tasks_by_status"]["succeeded"], 1, "{summary}");
    assert_eq!(summary["tasks_by_status"]["queued"], 0);
    assert_eq!(summary["completion_rate"], 1.0);
    assert!((summary["mean_task_s"].as_f64().unwrap() - 1.0).abs() < 0.2, "{summary}");
    assert_eq!(summary["recent"][0]["id"], task["id"]);
    assert_eq!(summary["recent"][0]["success"], true);
    let (status, text) = call_raw(&app, "GET", "/metrics", None, None).await;
    assert_eq!(status, StatusCode::OK);
    let text = String::from_utf8(text).unwrap();
    assert!(text.contains("# TYPE ferrobot_http_request_duration_seconds histogram"));
    assert!(
        text.contains(
            r#"ferrobot_http_request_duration_seconds_count{method="GET",route="/api/v1/tasks/{id}",status="200"}"#
        ),
        "latency by route template: {text}"
    );
    assert!(text.contains(
        r#"ferrobot_http_request_duration_seconds_count{method="POST",route="/api/v1/tasks",status="201"} 1"#
    ));
    assert!(text.contains("ferrobot_tasks{status=\"succeeded\"} 1\n"));
    assert!(text.contains("# TYPE ferrobot_sim_steps_per_second gauge"));
    let steps: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("ferrobot_sim_steps_total "))
        .and_then(|v| v.parse().ok())
        .expect("a steps counter");
    assert!(steps >= 20.0, "the 1 s task stepped the world ≥ 20 times: {steps}");
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cors_is_off_by_default_and_allows_exactly_the_configured_origin() {
    let preflight = |origin: &str| {
        axum::http::Request::builder()
            .method("OPTIONS")
            .uri("/api/v1/tasks")
            .header("origin", origin)
            .header("access-control-request-method", "POST")
            .body(axum::body::Body::empty())
            .unwrap()
    };
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let response = tower::ServiceExt::oneshot(server.router(), preflight("http://evil.example")).await.unwrap();
    assert!(response.headers().get("access-control-allow-origin").is_none());
    server.shutdown().await;
    let mut with_cors = config(&sqlite_url(), 1e6);
    with_cors.cors_origin = Some("http://localhost:3000".to_owned());
    let server = session_server(with_cors).await;
    let allowed = tower::ServiceExt::oneshot(server.router(), preflight("http://localhost:3000")).await.unwrap();
    assert_eq!(allowed.headers().get("access-control-allow-origin").unwrap(), "http://localhost:3000");
    // Another origin is told only the allowed one, which its browser then refuses.
    let refused = tower::ServiceExt::oneshot(server.router(), preflight("http://evil.example")).await.unwrap();
    assert_ne!(refused.headers().get("access-control-allow-origin").unwrap(), "http://evil.example");
    server.shutdown().await;
}

/// Every field a Task has, for shape checks elsewhere.
pub fn assert_task_shape(task: &Value) {
    for key in [
        "id",
        "command",
        "spec",
        "status",
        "failure_reason",
        "created_at",
        "started_at",
        "finished_at",
        "sim_time_s",
        "retries",
    ] {
        assert!(task.get(key).is_some(), "Task has `{key}`: {task}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_real_pick_and_place_moves_the_ball_into_the_bin_and_reports_the_tree() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let (status, task) =
        post(&app, "/api/v1/tasks", r#"{"command": "put the red ball in the red bin", "session": "s1"}"#).await;
    assert_eq!(status, StatusCode::CREATED, "{task}");
    assert_eq!(task["spec"]["steps"][0]["action"], "place");
    let done = wait_for(&app, task["id"].as_i64().unwrap(), finished).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    assert!(done["sim_time_s"].as_f64().unwrap() > 1.0, "the robot drove: {done}");
    let report = &done["report"];
    assert!(report["tree_xml"].as_str().unwrap().contains("<root"), "BT.CPP XML: {report}");
    assert!(report["events"].as_array().unwrap().iter().any(|e| e["event"] == "transition"));
    assert_eq!(report["safety_violations"], 0);
    // The world view follows: the ball now lies in the red bin (0.45, 0.35) ± (0.25, 0.2).
    let (_, world) = get(&app, "/api/v1/world").await;
    let ball = world["objects"].as_array().unwrap().iter().find(|o| o["name"] == "red_ball").unwrap();
    let center = &ball["shape"]["center"];
    let (x, y) = (center[0].as_f64().unwrap(), center[1].as_f64().unwrap());
    assert!((x - 0.45).abs() <= 0.25 && (y - 0.35).abs() <= 0.2, "{ball}");
    // "it" refers to the session's last object…
    let (status, spec) =
        post(&app, "/api/v1/parse", r#"{"command": "bring it to the kitchen", "session": "s1"}"#).await;
    assert_eq!(status, StatusCode::OK, "{spec}");
    assert_eq!(spec["spec"]["steps"][0]["object"]["name"], "red_ball", "{spec}");
    // …and to nothing for another client, or for one that keeps no session.
    for body in
        [r#"{"command": "bring it to the kitchen", "session": "s2"}"#, r#"{"command": "bring it to the kitchen"}"#]
    {
        let (status, answer) = post(&app, "/api/v1/parse", body).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{answer}");
        assert_eq!(answer["error"]["kind"], "no_context", "{answer}");
    }
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_answered_question_is_stored_as_the_whole_command_and_questions_stay_in_their_session() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let (status, question) =
        post(&app, "/api/v1/tasks", r#"{"command": "put the cube in the red bin", "session": "alice"}"#).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{question}");
    assert_eq!(question["error"]["kind"], "ambiguous", "{question}");
    let answer = question["error"]["suggestions"][0].as_str().unwrap().to_owned();
    // Bob's bare answer is not an answer to Alice's question.
    let body = |session: &str| json!({"command": answer, "session": session}).to_string();
    let (status, _) = post(&app, "/api/v1/tasks", &body("bob")).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    let (status, task) = post(&app, "/api/v1/tasks", &body("alice")).await;
    assert_eq!(status, StatusCode::CREATED, "{task}");
    let command = task["command"].as_str().unwrap();
    assert!(
        command.starts_with("put ") && command.ends_with(" in the red bin") && command.contains("cube"),
        "{command}"
    );
    assert_ne!(command, answer, "the stored command is the whole request, not the bare answer");
    let (status, bad) = post(&app, "/api/v1/parse", r#"{"command": "wait 1 second", "session": "no spaces"}"#).await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{bad}");
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_spec_gets_the_checks_a_command_gets_at_submit_time() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let cases = [
        (
            r#"{"spec": {"steps": [{"action": "wait", "seconds": -5}]}}"#,
            "step 1: wait of -5 s: seconds must be finite and ≥ 0",
        ),
        (r#"{"spec": {"steps": [{"action": "navigate", "target": {"kind": "place", "name": "attic"}}]}}"#, ""),
        (r#"{"spec": {"steps": [{"action": "navigate", "target": {"kind": "point", "x": 1e308, "y": -1e308}}]}}"#, ""),
        (r#"{"command": "go to (100, 100)"}"#, "(100, 100) is outside the world, which spans (0, 0)–(6, 4.5)."),
        (r#"{"command": "go to (-3, 2)"}"#, "(-3, 2) is outside the world, which spans (0, 0)–(6, 4.5)."),
        (r#"{"command": "go to (1.3, 3.5)"}"#, "(1.3, 3.5) is inside the table; shall I go next to it, to (1.3, 3.1)?"),
    ];
    for (body, message) in cases {
        let (status, answer) = post(&app, "/api/v1/tasks", body).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{body}: {answer}");
        if !message.is_empty() {
            assert_eq!(answer["error"]["message"], message, "{body}");
        }
    }
    let (_, tasks) = get(&app, "/api/v1/tasks").await;
    assert_eq!(tasks["total"], 0, "nothing was stored: {tasks}");
    server.shutdown().await;
}

/// One POST with the given `Content-Type` (or none) and `Authorization` header value.
async fn post_as(
    app: &axum::Router,
    uri: &str,
    content_type: Option<&str>,
    authorization: &str,
    body: &str,
) -> (StatusCode, Value) {
    let mut request = axum::http::Request::builder().method("POST").uri(uri).header("authorization", authorization);
    if let Some(content_type) = content_type {
        request = request.header("content-type", content_type);
    }
    let request = request.body(axum::body::Body::from(body.to_owned())).unwrap();
    let response = tower::ServiceExt::oneshot(app.clone(), request).await.unwrap();
    let status = response.status();
    let bytes = axum::body::to_bytes(response.into_body(), usize::MAX).await.unwrap();
    (status, serde_json::from_slice(&bytes).unwrap_or(Value::Null))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bodies_that_are_not_json_objects_get_400_in_plain_words() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let shape = "a JSON object with a `command` field (text) or a `spec` field (a TaskSpec)";
    let submit = format!("the body must be {shape}");
    let cases: &[(&str, &str, String)] = &[
        // serde used to read this positionally as {"command": "go"}, and the parser answered 422.
        ("/api/v1/tasks", r#"["go"]"#, format!("{submit}; got an array")),
        ("/api/v1/tasks", r#"  ["wait 1 seconds", null]"#, format!("{submit}; got an array")),
        ("/api/v1/tasks", r#""wait 1 seconds""#, format!("{submit}; got a string")),
        ("/api/v1/tasks", "42", format!("{submit}; got a number")),
        ("/api/v1/tasks", "null", format!("{submit}; got null")),
        ("/api/v1/tasks", " \n", format!("the body is empty; it must be {shape}")),
        (
            "/api/v1/parse",
            r#"["stop"]"#,
            "the body must be a JSON object with a `command` field (text); got an array".to_owned(),
        ),
        (
            "/api/v1/estop",
            "[true]",
            "the body must be a JSON object with an `engaged` field (true or false); got an array".to_owned(),
        ),
        (
            "/api/v1/estop",
            "true",
            "the body must be a JSON object with an `engaged` field (true or false); got a boolean".to_owned(),
        ),
        ("/api/v1/tasks", "[1,", "invalid JSON body: EOF while parsing a value at line 1 column 3".to_owned()),
    ];
    for (uri, body, expected) in cases {
        let (status, error) = post(&app, uri, body).await;
        assert_error(status, &error, 400, "bad_request");
        assert_eq!(error["error"]["message"], expected.as_str(), "{uri} {body}");
    }
    // No message names a Rust type or serde's data model, whatever is wrong where.
    let spec = "`spec` is not a TaskSpec: ";
    for (body, expected) in [
        (r#"{"spec": {"steps": [5]}}"#, format!("{spec}invalid type: integer `5`, expected a JSON object")),
        (r#"{"spec": {"steps": [{"action": "wait"}]}}"#, format!("{spec}missing field `seconds`")),
        (
            r#"{"spec": {"steps": [{"action": "place", "object": 3}]}}"#,
            format!("{spec}invalid type: integer `3`, expected a JSON object"),
        ),
        (r#"{"spec": []}"#, "`spec` must be a JSON object (a TaskSpec with `steps`); got an array".to_owned()),
        (r#"{"spec": "stop"}"#, "`spec` must be a JSON object (a TaskSpec with `steps`); got a string".to_owned()),
        (
            r#"{"command": ["go"]}"#,
            "invalid JSON body: invalid type: an array, expected a string at line 1 column 12".to_owned(),
        ),
        (
            r#"{"command": {"text": "go"}}"#,
            "invalid JSON body: invalid type: an object, expected a string at line 1 column 12".to_owned(),
        ),
    ] {
        let (status, error) = post(&app, "/api/v1/tasks", body).await;
        assert_error(status, &error, 400, "bad_request");
        assert_eq!(error["error"]["message"], expected.as_str(), "{body}");
    }
    let (_, list) = get(&app, "/api/v1/tasks").await;
    assert_eq!(list["total"], 0, "nothing stored");
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_body_declared_as_another_type_is_415_and_the_bearer_scheme_is_case_insensitive() {
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    let app = server.router();
    let bearer = format!("Bearer {TOKEN}");
    let body = r#"{"command": "wait 1 seconds"}"#;
    for declared in ["text/plain", "text/plain; charset=utf-8", "application/x-www-form-urlencoded"] {
        let (status, error) = post_as(&app, "/api/v1/tasks", Some(declared), &bearer, body).await;
        assert_error(status, &error, 415, "unsupported_media_type");
        assert_eq!(
            error["error"]["message"],
            format!("the body must be JSON sent as `Content-Type: application/json`, not `{declared}`")
        );
    }
    // JSON in its spellings, and no Content-Type at all, are read.
    for declared in
        [Some("application/json"), Some("Application/JSON; charset=utf-8"), Some("application/merge-patch+json"), None]
    {
        let (status, task) = post_as(&app, "/api/v1/tasks", declared, &bearer, body).await;
        assert_eq!(status, StatusCode::CREATED, "{declared:?}: {task}");
    }
    // RFC 9110: the scheme word is case-insensitive.
    for scheme in ["bearer", "BEARER", "BeArEr"] {
        let (status, task) =
            post_as(&app, "/api/v1/tasks", Some("application/json"), &format!("{scheme} {TOKEN}"), body).await;
        assert_eq!(status, StatusCode::CREATED, "{scheme}: {task}");
    }
    let (status, error) =
        post_as(&app, "/api/v1/tasks", Some("application/json"), &format!("Token {TOKEN}"), body).await;
    assert_error(status, &error, 401, "unauthorized");
    let (_, list) = get(&app, "/api/v1/tasks").await;
    assert_eq!(list["total"], 7, "four typed JSON and three bearer spellings: {list}");
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reads_need_the_token_when_protected_and_not_when_public() {
    let reads = [
        "/api/v1/tasks",
        "/api/v1/tasks?status=queued&limit=5",
        "/api/v1/tasks/1",
        "/api/v1/robots",
        "/api/v1/world",
        "/api/v1/metrics/summary",
        "/api/v1/cameras",
        "/api/v1/ws",
        "/metrics",
    ];
    let open = [
        "/",
        "/assets/app.js",
        "/assets/style.css",
        "/assets/view3d.js",
        "/assets/vendor/three-0.170.0.module.min.js",
        "/api/v1/health",
        "/api/v1/ready",
        "/api/v1/openapi.json",
    ];
    let mut protected = config(&sqlite_url(), 1e6);
    protected.read_access = ferrobot_server::ReadAccess::Token;
    let server = session_server(protected).await;
    assert_eq!(server.read_access(), ferrobot_server::ReadAccess::Token);
    let app = server.router();
    let (status, task) = post(&app, "/api/v1/tasks", r#"{"command": "wait 1 seconds"}"#).await;
    assert_eq!((status, task["id"].as_i64()), (StatusCode::CREATED, Some(1)), "{task}");
    for uri in reads {
        for token in [None, Some("wrong-token")] {
            let (status, error) = call(&app, "GET", uri, token, None).await;
            assert_error(status, &error, 401, "unauthorized");
        }
        if uri != "/api/v1/ws" {
            let (status, _) = call_raw(&app, "GET", uri, Some(TOKEN), None).await;
            assert_eq!(status, StatusCode::OK, "{uri} with the token");
        }
    }
    for uri in open {
        let (status, _) = call_raw(&app, "GET", uri, None, None).await;
        assert_eq!(status, StatusCode::OK, "{uri} is open");
    }
    // The WebSocket takes the token as a query parameter too (a browser cannot set headers on
    // it); past authentication an in-process request, which cannot upgrade, is refused by the
    // upgrade itself, not with 401.
    let (status, _) = call_raw(&app, "GET", &format!("/api/v1/ws?token={TOKEN}"), None, None).await;
    assert_ne!(status, StatusCode::UNAUTHORIZED);
    let (status, _) = call_raw(&app, "GET", "/api/v1/ws?token=wrong", None, None).await;
    assert_eq!(status, StatusCode::UNAUTHORIZED);
    // Elsewhere a token in the URL is not accepted: it would end up in logs and histories.
    let (status, _) = call_raw(&app, "GET", &format!("/api/v1/tasks?token={TOKEN}"), None, None).await;
    assert_eq!(status, StatusCode::UNAUTHORIZED);
    server.shutdown().await;
    // Public (loopback, or --public-read): the same reads need no token.
    let server = session_server(config(&sqlite_url(), 1e6)).await;
    assert_eq!(server.read_access(), ferrobot_server::ReadAccess::Public);
    let app = server.router();
    for uri in reads.iter().filter(|u| **u != "/api/v1/ws" && **u != "/api/v1/tasks/1") {
        let (status, _) = call_raw(&app, "GET", uri, None, None).await;
        assert_eq!(status, StatusCode::OK, "{uri} is public");
    }
    let (status, _) = call_raw(&app, "GET", "/api/v1/ws", None, None).await;
    assert_ne!(status, StatusCode::UNAUTHORIZED);
    server.shutdown().await;
}

#[test]
fn serve_protects_reads_off_loopback_unless_public_read() {
    use ferrobot_server::ReadAccess;
    let at = |addr: &str, public_read| ReadAccess::for_address(addr.parse().unwrap(), public_read);
    assert_eq!(at("127.0.0.1:8080", false), ReadAccess::Public);
    assert_eq!(at("127.0.0.2:8080", false), ReadAccess::Public);
    assert_eq!(at("[::1]:8080", false), ReadAccess::Public);
    assert_eq!(at("0.0.0.0:8080", false), ReadAccess::Token);
    assert_eq!(at("[::]:8080", false), ReadAccess::Token);
    assert_eq!(at("192.168.1.20:8080", false), ReadAccess::Token);
    assert_eq!(at("0.0.0.0:8080", true), ReadAccess::Public);
}
