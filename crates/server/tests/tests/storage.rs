//! Storage behaviour, the same on SQLite and PostgreSQL: the queue, paging, re-runs, restart
//! recovery, the stored token and migrations.

use axum::http::StatusCode;
use ferrobot_server::{Db, InterruptPolicy, TaskStatus};
use serde_json::json;

use crate::api::assert_task_shape;
use crate::common::{backends, config, finished, get, post, session_server, wait_for};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn listing_pages_newest_first_with_status_filters_and_totals() {
    for url in backends().await {
        let server = session_server(config(&url, 1e6)).await;
        let app = server.router();
        // Latch the e-stop so the tasks stay queued and the counts are exact.
        crate::common::engage_estop(&app).await;
        let mut ids = Vec::new();
        for i in 0..7 {
            let (status, task) =
                post(&app, "/api/v1/tasks", &format!(r#"{{"command": "wait {} seconds"}}"#, i + 1)).await;
            assert_eq!(status, StatusCode::CREATED, "{url}: {task}");
            ids.push(task["id"].as_i64().unwrap());
        }
        assert!(ids.windows(2).all(|w| w[0] < w[1]), "{url}: ids increase");
        let (_, page) = get(&app, "/api/v1/tasks?limit=3&offset=0").await;
        assert_eq!(page["total"], 7, "{url}");
        let got: Vec<i64> = page["tasks"].as_array().unwrap().iter().map(|t| t["id"].as_i64().unwrap()).collect();
        assert_eq!(got, vec![ids[6], ids[5], ids[4]], "{url}: newest first");
        page["tasks"].as_array().unwrap().iter().for_each(assert_task_shape);
        assert!(page["tasks"][0].get("report").is_none(), "lists leave reports out");
        let (_, page) = get(&app, "/api/v1/tasks?limit=3&offset=6").await;
        assert_eq!(page["tasks"].as_array().unwrap().len(), 1, "{url}");
        assert_eq!(page["tasks"][0]["id"], ids[0]);
        post(&app, &format!("/api/v1/tasks/{}/cancel", ids[2]), "").await;
        let (_, cancelled) = get(&app, "/api/v1/tasks?status=cancelled").await;
        assert_eq!(cancelled["total"], 1, "{url}");
        assert_eq!(cancelled["tasks"][0]["id"], ids[2]);
        let (_, queued) = get(&app, "/api/v1/tasks?status=queued&limit=0").await;
        assert_eq!(queued["total"], 6, "{url}");
        assert_eq!(queued["tasks"], json!([]));
        // Rerun copies the command and spec, and the queue drains once released.
        let (status, copy) = post(&app, &format!("/api/v1/tasks/{}/rerun", ids[3]), "").await;
        assert_eq!(status, StatusCode::CREATED, "{url}: {copy}");
        assert_eq!(copy["command"], "wait 4 seconds");
        assert_eq!(copy["spec"], json!({"steps": [{"action": "wait", "seconds": 4.0}]}));
        assert_eq!(copy["rerun_of"], ids[3]);
        post(&app, "/api/v1/estop", r#"{"engaged": false}"#).await;
        let last = wait_for(&app, copy["id"].as_i64().unwrap(), finished).await;
        assert_eq!(last["status"], "succeeded", "{url}");
        // The worker takes the oldest first: every earlier queued task finished before the copy started.
        for &id in &ids {
            let (_, task) = get(&app, &format!("/api/v1/tasks/{id}")).await;
            if id != ids[2] {
                assert_eq!(task["status"], "succeeded", "{url}: {task}");
                assert!(task["finished_at"].as_str().unwrap() <= last["started_at"].as_str().unwrap(), "{url}");
            }
        }
        let (_, summary) = get(&app, "/api/v1/metrics/summary").await;
        assert_eq!(summary["tasks_by_status"]["succeeded"], 7, "{url}: {summary}");
        assert_eq!(summary["tasks_by_status"]["cancelled"], 1, "{url}");
        server.shutdown().await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_restart_marks_running_tasks_interrupted_and_requeues_or_fails_them_by_policy() {
    for url in backends().await {
        for policy in [InterruptPolicy::Requeue, InterruptPolicy::Fail] {
            let url = if policy == InterruptPolicy::Fail {
                if url.starts_with("sqlite") {
                    crate::common::sqlite_url()
                } else {
                    crate::common::postgres_url().await.unwrap()
                }
            } else {
                url.clone()
            };
            // A previous process claimed a task and died.
            let db = Db::connect(&url).await.unwrap();
            let spec = json!({"steps": [{"action": "wait", "seconds": 1.0}]});
            let task = db.insert_task("wait 1 seconds", Some(&spec), None).await.unwrap();
            let waiting = db.insert_task("wait 2 seconds", Some(&spec), None).await.unwrap();
            let claimed = db.claim_next().await.unwrap().unwrap();
            assert_eq!((claimed.id, claimed.status), (task.id, TaskStatus::Running), "{url}");
            assert!(claimed.started_at.is_some());
            drop(db);
            let mut cfg = config(&url, 1e6);
            cfg.on_interrupt = policy;
            let server = session_server(cfg).await;
            assert_eq!(server.interrupted(), &[task.id], "{url}");
            let app = server.router();
            let (_, old) = get(&app, &format!("/api/v1/tasks/{}", task.id)).await;
            assert_eq!(old["status"], "interrupted", "{url}: {old}");
            assert!(old["failure_reason"].as_str().unwrap().contains("interrupted"));
            assert!(old["finished_at"].is_string());
            match policy {
                InterruptPolicy::Requeue => {
                    assert_eq!(server.requeued().len(), 1, "{url}");
                    let copy = wait_for(&app, server.requeued()[0], finished).await;
                    assert_eq!(copy["rerun_of"], task.id);
                    assert_eq!(copy["command"], "wait 1 seconds");
                    assert_eq!(copy["status"], "succeeded", "{url}: {copy}");
                }
                InterruptPolicy::Fail => assert!(server.requeued().is_empty()),
            }
            // The task that was only queued runs normally.
            let done = wait_for(&app, waiting.id, finished).await;
            assert_eq!(done["status"], "succeeded", "{url}");
            server.shutdown().await;
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_generated_token_is_stored_and_reused_and_migrations_apply_once() {
    for url in backends().await {
        let mut cfg = config(&url, 1e6);
        cfg.token = None;
        let first = session_server(cfg.clone()).await;
        assert!(first.token_generated(), "{url}");
        let token = first.token().to_owned();
        assert_eq!(token.len(), 48, "24 random bytes in hex");
        first.shutdown().await;
        let second = session_server(cfg.clone()).await;
        assert!(!second.token_generated());
        assert_eq!(second.token(), token, "{url}: stable across restarts");
        let app = second.router();
        let (status, _) =
            crate::common::call(&app, "POST", "/api/v1/parse", Some(&token), Some(r#"{"command": "stop"}"#)).await;
        assert_eq!(status, StatusCode::OK);
        second.shutdown().await;
        let db = Db::connect(&url).await.unwrap();
        assert_eq!(db.schema_version().await.unwrap(), 2, "{url}");
        // An explicit token wins over the stored one.
        cfg.token = Some("explicit".to_owned());
        let third = session_server(cfg).await;
        assert_eq!(third.token(), "explicit");
        third.shutdown().await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn readiness_names_the_backend() {
    for url in backends().await {
        let server = session_server(config(&url, 1e6)).await;
        let (status, ready) = get(&server.router(), "/api/v1/ready").await;
        assert_eq!(status, StatusCode::OK);
        let expected = if url.starts_with("sqlite") { "sqlite" } else { "postgres" };
        assert_eq!(ready, json!({"ready": true, "database": expected}));
        server.shutdown().await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_graceful_shutdown_marks_the_running_task_interrupted_at_once() {
    for url in backends().await {
        for policy in [InterruptPolicy::Requeue, InterruptPolicy::Fail] {
            let url = if policy == InterruptPolicy::Fail {
                if url.starts_with("sqlite") {
                    crate::common::sqlite_url()
                } else {
                    crate::common::postgres_url().await.unwrap()
                }
            } else {
                url.clone()
            };
            // One simulated second per wall second: the 200 s wait is surely running at the stop.
            let mut cfg = config(&url, 1.0);
            cfg.on_interrupt = policy;
            let server = session_server(cfg.clone()).await;
            let app = server.router();
            let (status, long) = post(&app, "/api/v1/tasks", r#"{"command": "wait 200 seconds"}"#).await;
            assert_eq!(status, StatusCode::CREATED, "{url}: {long}");
            let (_, queued) = post(&app, "/api/v1/tasks", r#"{"command": "wait 1 seconds"}"#).await;
            let id = long["id"].as_i64().unwrap();
            wait_for(&app, id, |t| t["status"] == "running").await;
            // What `ferrobot serve` calls on Ctrl-C or SIGTERM, once the socket has closed.
            let stopped = server.shutdown().await;
            assert_eq!(stopped.interrupted, [id], "{url} {policy:?}");
            // Read the rows as the database holds them now, before any start could recover them.
            let db = Db::connect(&url).await.unwrap();
            let old = db.task(id, false).await.unwrap().unwrap();
            assert_eq!(old.status, TaskStatus::Interrupted, "{url}: {old:?}");
            assert_eq!(
                old.failure_reason.as_deref(),
                Some("interrupted: the server was shut down while the task was running")
            );
            assert!(old.finished_at.is_some() && old.started_at.is_some(), "{old:?}");
            let waiting = db.task(queued["id"].as_i64().unwrap(), false).await.unwrap().unwrap();
            assert_eq!(waiting.status, TaskStatus::Queued, "a task that never started stays queued");
            match policy {
                InterruptPolicy::Requeue => {
                    assert_eq!(stopped.requeued.len(), 1, "{url}");
                    let copy = db.task(stopped.requeued[0], false).await.unwrap().unwrap();
                    assert_eq!((copy.status, copy.rerun_of), (TaskStatus::Queued, Some(id)), "{copy:?}");
                    assert_eq!(copy.command, "wait 200 seconds");
                }
                InterruptPolicy::Fail => assert!(stopped.requeued.is_empty(), "{url}"),
            }
            drop(db);
            // The next start finds nothing left running: it was all settled at the shutdown.
            let next = session_server(cfg).await;
            assert!(next.interrupted().is_empty() && next.requeued().is_empty(), "{url}: {:?}", next.interrupted());
            next.shutdown().await;
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_graceful_shutdown_with_nothing_running_interrupts_nothing() {
    let server = session_server(config(&crate::common::sqlite_url(), 1e6)).await;
    let app = server.router();
    let (_, task) = post(&app, "/api/v1/tasks", r#"{"command": "wait 1 seconds"}"#).await;
    let done = wait_for(&app, task["id"].as_i64().unwrap(), finished).await;
    assert_eq!(done["status"], "succeeded");
    assert_eq!(server.shutdown().await, ferrobot_server::Stopped::default());
}
