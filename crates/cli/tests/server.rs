//! `ferrobot serve` durability: SIGKILL in the middle of a burst of submissions; after a restart
//! on the same database every acknowledged (201) task is there with a consistent status, and the
//! task that was running is marked interrupted and re-queued. SIGTERM marks it interrupted (and
//! re-queues it) before the server exits.

use std::io::{BufRead as _, BufReader, Read as _, Write as _};
use std::net::{SocketAddr, TcpStream};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::Value;

pub(super) const TOKEN: &str = "durability-test-token";

/// Starts `ferrobot serve` on a free port; returns the child and the address it printed.
fn start_server(db: &str, speed: &str) -> (Child, SocketAddr) {
    let (child, addr, _) = start_server_logged(db, speed);
    (child, addr)
}

/// [`start_server`], and every line the server writes on stderr (now and until it exits).
fn start_server_logged(db: &str, speed: &str) -> (Child, SocketAddr, Arc<Mutex<Vec<String>>>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ferrobot"))
        .args(["serve", "--addr", "127.0.0.1:0", "--db", db, "--token", TOKEN, "--speed", speed])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let log = Arc::new(Mutex::new(Vec::new()));
    let kept = log.clone();
    std::thread::spawn(move || {
        let mut lines = BufReader::new(stderr).lines();
        let mut tx = Some(tx);
        // Keep draining after the address so the pipe never fills.
        for line in lines.by_ref().map_while(Result::ok) {
            if let Some(rest) = line.split("listening on http://").nth(1) {
                if let Some(tx) = tx.take() {
                    let _ = tx.send(rest.trim().to_owned());
                }
            }
            kept.lock().unwrap().push(line);
        }
    });
    let addr = rx.recv_timeout(Duration::from_secs(120)).expect("the server prints its address");
    (child, addr.parse().expect("a socket address"), log)
}

/// One HTTP/1.1 request on a fresh connection (with [`TOKEN`]).
pub(super) fn http(addr: SocketAddr, method: &str, path: &str, body: Option<&str>) -> std::io::Result<(u16, Value)> {
    let mut stream = TcpStream::connect(addr)?;
    stream.set_read_timeout(Some(Duration::from_secs(30)))?;
    let body = body.unwrap_or("");
    write!(
        stream,
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nAuthorization: Bearer {TOKEN}\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )?;
    let mut response = String::new();
    stream.read_to_string(&mut response)?;
    let (head, payload) = response
        .split_once("\r\n\r\n")
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::UnexpectedEof, "no complete response"))?;
    let status = head
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidData, "no status"))?;
    Ok((status, serde_json::from_str(payload).unwrap_or(Value::Null)))
}

fn task(addr: SocketAddr, id: i64) -> Value {
    let (status, task) = http(addr, "GET", &format!("/api/v1/tasks/{id}"), None).unwrap();
    assert_eq!(status, 200, "acknowledged task {id} is present: {task}");
    task
}

#[test]
fn sigkill_mid_burst_loses_no_acknowledged_task() {
    let dir = std::env::temp_dir().join(format!("ferrobot-durability-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let db_path = dir.join("tasks.db");
    let _ = std::fs::remove_file(&db_path);
    let db = format!("sqlite://{}?mode=rwc", db_path.display());
    // One simulated second per wall second: the first task is surely running when the kill comes.
    let (mut child, addr) = start_server(&db, "1");
    let (status, long) = http(addr, "POST", "/api/v1/tasks", Some(r#"{"command": "wait 200 seconds"}"#)).unwrap();
    assert_eq!(status, 201, "{long}");
    let long_id = long["id"].as_i64().unwrap();
    let start = Instant::now();
    while task(addr, long_id)["status"] != "running" {
        assert!(start.elapsed() < Duration::from_secs(60), "the worker never took the first task");
        std::thread::sleep(Duration::from_millis(20));
    }
    // The burst: four clients submitting as fast as they can; every 201's id is recorded.
    let acknowledged = Arc::new(Mutex::new(vec![long_id]));
    let stop = Arc::new(AtomicBool::new(false));
    let clients: Vec<_> = (0..4)
        .map(|client| {
            let (acknowledged, stop) = (acknowledged.clone(), stop.clone());
            std::thread::spawn(move || {
                let mut n = 0;
                while !stop.load(Ordering::SeqCst) {
                    n += 1;
                    let body = format!(r#"{{"command": "wait {} seconds"}}"#, 1 + (client * 100 + n) % 5);
                    match http(addr, "POST", "/api/v1/tasks", Some(&body)) {
                        Ok((201, task)) if task["id"].is_i64() => {
                            acknowledged.lock().unwrap().push(task["id"].as_i64().unwrap())
                        }
                        // A 201 cut off by the kill: the client cannot know, so it is not counted.
                        Ok((201, _)) => return,
                        Ok((status, body)) => panic!("a submission failed before the kill: {status} {body}"),
                        // The server is gone: what was acknowledged is all that counts.
                        Err(_) => return,
                    }
                }
            })
        })
        .collect();
    while acknowledged.lock().unwrap().len() < 40 {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().expect("SIGKILL"); // `Child::kill` is SIGKILL on unix
    child.wait().unwrap();
    stop.store(true, Ordering::SeqCst);
    for client in clients {
        client.join().expect("no client saw an error answer");
    }
    let acknowledged = acknowledged.lock().unwrap().clone();
    let (mut child, addr) = start_server(&db, "1000000");
    let (status, list) = http(addr, "GET", "/api/v1/tasks?limit=500", None).unwrap();
    assert_eq!(status, 200);
    let all = list["tasks"].as_array().unwrap().clone();
    for &id in &acknowledged {
        let task = task(addr, id);
        let status = task["status"].as_str().unwrap();
        match status {
            "queued" => assert!(task["started_at"].is_null() && task["finished_at"].is_null(), "{task}"),
            "running" => assert!(task["started_at"].is_string() && task["finished_at"].is_null(), "{task}"),
            "succeeded" | "failed" | "cancelled" => {
                assert!(task["started_at"].is_string() && task["finished_at"].is_string(), "{task}")
            }
            "interrupted" => {
                assert!(task["finished_at"].is_string(), "{task}");
                assert!(
                    all.iter().any(|t| t["rerun_of"] == id && t["command"] == task["command"]),
                    "interrupted task {id} was re-queued"
                );
            }
            other => panic!("task {id} has status `{other}`"),
        }
    }
    assert_eq!(task(addr, long_id)["status"], "interrupted", "the task running at the kill");
    eprintln!(
        "durability: {} acknowledged before SIGKILL, {} rows after restart, all present",
        acknowledged.len(),
        all.len()
    );
    let _ = child.kill();
    let _ = child.wait();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn client_submit_prints_the_stored_task_and_bad_tokens_exit_2() {
    let dir = std::env::temp_dir().join(format!("ferrobot-client-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let db = format!("sqlite://{}?mode=rwc", dir.join("tasks.db").display());
    let (mut child, addr) = start_server(&db, "1000000");
    let url = format!("http://{addr}");
    let run = |token: &str| {
        Command::new(env!("CARGO_BIN_EXE_ferrobot"))
            .args(["client", "submit", "wait 1 second", "--url", &url, "--token", token, "--wait", "--json"])
            .output()
            .unwrap()
    };
    let out = run(TOKEN);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert_eq!(stdout.lines().count(), 1, "{stdout}");
    let task: Value = serde_json::from_str(&stdout).unwrap();
    let mut keys: Vec<&str> = task.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(keys, ["command", "created_at", "failure_reason", "finished_at", "id", "started_at", "status"]);
    assert_eq!(task["status"], "succeeded");
    assert_eq!(task["command"], "wait 1 second");
    // A task that runs and fails prints the stored task, then exits 2 with one line (as `task run`).
    let failed = Command::new(env!("CARGO_BIN_EXE_ferrobot"))
        .args(["client", "submit", "go to (2, 0.45)", "--url", &url, "--token", TOKEN, "--wait", "--json"])
        .output()
        .unwrap();
    assert_eq!(failed.status.code(), Some(2), "{}", String::from_utf8_lossy(&failed.stderr));
    let task: Value = serde_json::from_slice(&failed.stdout).unwrap();
    assert_eq!(task["status"], "failed", "{task}");
    let stderr = String::from_utf8_lossy(&failed.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("failed: (2, 0.45) is not reachable"), "{stderr}");
    let refused = run("wrong");
    assert_eq!(refused.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("HTTP 401 unauthorized"), "{stderr}");
    let _ = child.kill();
    let _ = child.wait();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigterm_marks_the_running_task_interrupted_before_the_server_exits() {
    let dir = std::env::temp_dir().join(format!("ferrobot-sigterm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let db_path = dir.join("tasks.db");
    // As the README writes it: no `?mode=rwc`, and the file does not exist yet.
    let db = format!("sqlite://{}", db_path.display());
    let (mut child, addr, log) = start_server_logged(&db, "1");
    // The start-up lines after the address arrive on the reader thread a moment later.
    let start = Instant::now();
    let started = loop {
        let lines = log.lock().unwrap().clone();
        if lines.iter().any(|l| l.starts_with("ferrobot serve: dashboard")) || start.elapsed() > Duration::from_secs(30)
        {
            break lines;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(
        started.contains(&format!("ferrobot serve: created the SQLite database {}", db_path.display())),
        "{started:?}"
    );
    assert!(
        started.iter().any(|l| l.starts_with("ferrobot serve: reads need no token (loopback address")),
        "the start says who may read: {started:?}"
    );
    let (status, long) = http(addr, "POST", "/api/v1/tasks", Some(r#"{"command": "wait 200 seconds"}"#)).unwrap();
    assert_eq!(status, 201, "{long}");
    let id = long["id"].as_i64().unwrap();
    let start = Instant::now();
    while task(addr, id)["status"] != "running" {
        assert!(start.elapsed() < Duration::from_secs(60), "the worker never took the task");
        std::thread::sleep(Duration::from_millis(20));
    }
    let killed = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().expect("kill runs");
    assert!(killed.success());
    let start = Instant::now();
    let exit = loop {
        if let Some(exit) = child.try_wait().unwrap() {
            break exit;
        }
        assert!(start.elapsed() < Duration::from_secs(60), "the server did not stop on SIGTERM");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(exit.success(), "a graceful stop exits 0: {exit:?}");
    let stopped = log.lock().unwrap().clone();
    assert!(
        stopped
            .iter()
            .any(|l| l.starts_with(&format!("ferrobot serve: task(s) [{id}] were running: marked interrupted"))),
        "{stopped:?}"
    );
    // The next start finds nothing left running: the shutdown settled it (the reason says so;
    // a start's own recovery would say "the server stopped while the task was running").
    let (mut child, addr, log) = start_server_logged(&db, "1000000");
    let old = task(addr, id);
    assert_eq!(old["status"], "interrupted", "{old}");
    assert_eq!(old["failure_reason"], "interrupted: the server was shut down while the task was running");
    let restarted = log.lock().unwrap().clone();
    assert!(!restarted.iter().any(|l| l.contains("were running when the server last stopped")), "{restarted:?}");
    assert!(!restarted.iter().any(|l| l.contains("created the SQLite database")), "{restarted:?}");
    let (_, list) = http(addr, "GET", "/api/v1/tasks?limit=10", None).unwrap();
    let copy = list["tasks"].as_array().unwrap().iter().find(|t| t["rerun_of"] == id).cloned();
    assert_eq!(copy.map(|c| c["command"].clone()), Some("wait 200 seconds".into()), "re-queued by the default policy");
    let _ = child.kill();
    let _ = child.wait();
    let _ = std::fs::remove_dir_all(&dir);
}
