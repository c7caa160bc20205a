//! `ferrobot serve --fleet 2`: the task server on two robot processes (and a world process)
//! over ROS 2 / Zenoh. Tasks posted to the API are dispatched to both robots, the robots'
//! view shows each with its task and path, a cancel stops the robot that runs the task, and
//! each task's report names its robot's attempts.

use std::io::{BufRead as _, BufReader};
use std::net::SocketAddr;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::Value;

use super::server::{TOKEN, http};

/// The server process and what it has written on stderr so far (printed when a test fails, so
/// a CI log shows what the fleet did).
pub(super) struct Server(pub(super) Child, Arc<Mutex<Vec<String>>>);

impl Drop for Server {
    fn drop(&mut self) {
        if std::thread::panicking() {
            let lines = self.1.lock().unwrap_or_else(|e| e.into_inner());
            eprintln!("--- the server's stderr ({} lines) ---", lines.len());
            for line in lines.iter() {
                eprintln!("{line}");
            }
        }
        // SIGTERM: the server stops its fleet (the children die with it).
        let _ = Command::new("kill").args(["-TERM", &self.0.id().to_string()]).status();
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            if let Ok(Some(_)) = self.0.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

pub(super) fn start(args: &[&str]) -> (Server, SocketAddr) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ferrobot"))
        .args(["serve", "--addr", "127.0.0.1:0", "--db", "sqlite::memory:", "--token", TOKEN])
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let log = Arc::new(Mutex::new(Vec::new()));
    let kept = log.clone();
    let started = Instant::now();
    std::thread::spawn(move || {
        let mut tx = Some(tx);
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(rest) = line.split("listening on http://").nth(1)
                && let Some(tx) = tx.take()
            {
                let _ = tx.send(rest.trim().to_owned());
            }
            let line = format!("{:7.2} s  {line}", started.elapsed().as_secs_f64());
            kept.lock().unwrap_or_else(|e| e.into_inner()).push(line);
        }
    });
    let addr = rx.recv_timeout(Duration::from_secs(120)).expect("the server prints its address");
    (Server(child, log), addr.parse().expect("a socket address"))
}

pub(super) fn get(addr: SocketAddr, path: &str) -> Value {
    let (status, body) = http(addr, "GET", path, None).unwrap();
    assert_eq!(status, 200, "{path}: {body}");
    body
}

/// Polls `probe` every 100 ms until it returns something; panics after `limit` (a hung fleet,
/// not a timing assertion).
pub(super) fn until<T>(limit: Duration, what: &str, mut probe: impl FnMut() -> Option<T>) -> T {
    let start = Instant::now();
    loop {
        if let Some(v) = probe() {
            return v;
        }
        assert!(start.elapsed() < limit, "gave up waiting: {what}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn serve_fleet_dispatches_api_tasks_to_both_robot_processes_and_cancels_one_on_its_robot() {
    let (_server, addr) = start(&["--fleet", "2"]);
    // Both agents joined (each publishes its status once connected).
    until(Duration::from_secs(90), "two robots in /api/v1/robots", || {
        (get(addr, "/api/v1/robots")["robots"].as_array()?.len() == 2).then_some(())
    });
    let mut ids = Vec::new();
    for command in ["go to the kitchen", "go to the dock", "go to the kitchen"] {
        let (status, task) =
            http(addr, "POST", "/api/v1/tasks", Some(&format!(r#"{{"command": "{command}"}}"#))).unwrap();
        assert_eq!(status, 201, "{task}");
        ids.push(task["id"].as_i64().unwrap());
    }
    // Two run at once (one per robot); the robots' view shows a robot on each with a path.
    let robots = until(Duration::from_secs(60), "both robots busy with a task and a path", || {
        let robots = get(addr, "/api/v1/robots");
        let list = robots["robots"].as_array()?;
        list.iter()
            .all(|r| {
                r["task"].as_i64().is_some_and(|t| ids.contains(&t))
                    && r["path"].as_array().is_some_and(|p| p.len() >= 2)
            })
            .then_some(robots)
    });
    let list = robots["robots"].as_array().unwrap();
    assert_ne!(list[0]["task"], list[1]["task"], "{robots}");
    assert_eq!(get(addr, &format!("/api/v1/tasks/{}", ids[2]))["status"], "queued", "the third waits for a robot");
    // The first two finish; the third then starts on whichever robot is free, and is cancelled.
    for &id in &ids[..2] {
        let task = until(Duration::from_secs(120), "a task to finish", || {
            let task = get(addr, &format!("/api/v1/tasks/{id}"));
            (!matches!(task["status"].as_str(), Some("queued" | "running"))).then_some(task)
        });
        assert_eq!(task["status"], "succeeded", "{task}");
        let events = task["report"]["events"].as_array().cloned().unwrap_or_default();
        let fleet: Vec<&str> =
            events.iter().filter_map(|e| e["message"].as_str()).filter(|m| m.starts_with("fleet: ")).collect();
        assert!(fleet.iter().any(|m| m.contains("(attempt 1) to robot_")), "{fleet:?}");
        assert!(fleet.iter().any(|m| m.contains("done by robot_")), "{fleet:?}");
        assert!(!task["report"]["tree_xml"].as_str().unwrap_or("").is_empty(), "the robot's own report: {task}");
    }
    let third = ids[2];
    until(Duration::from_secs(60), "the third task running on a robot", || {
        get(addr, "/api/v1/robots")["robots"].as_array()?.iter().any(|r| r["task"] == third).then_some(())
    });
    let (status, body) = http(addr, "POST", &format!("/api/v1/tasks/{third}/cancel"), Some("{}")).unwrap();
    assert_eq!(status, 200, "{body}");
    let task = until(Duration::from_secs(30), "the cancelled task to end", || {
        let task = get(addr, &format!("/api/v1/tasks/{third}"));
        (task["status"] != "running").then_some(task)
    });
    assert_eq!(task["status"], "cancelled", "{task}");
    assert!(task["failure_reason"].as_str().is_some_and(|r| r.starts_with("cancelled")), "{task}");
    // Its robot stops and goes idle.
    until(Duration::from_secs(30), "every robot idle", || {
        get(addr, "/api/v1/robots")["robots"].as_array()?.iter().all(|r| r["state"] == "idle").then_some(())
    });
}

#[test]
fn serve_fleet_refuses_a_robot_flag_and_logs_without_a_fleet() {
    for (args, line) in [
        (
            vec!["serve", "--fleet", "2", "--robot", "ros2:/"],
            "--fleet and --robot ros2:/: a fleet's robots are its own processes (leave --robot out)",
        ),
        (vec!["serve", "--logs", "/tmp/x"], "--logs goes with --fleet N"),
        (vec!["serve", "--fleet", "0"], "--fleet 0: a fleet needs at least one robot"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_ferrobot")).args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(line), "{args:?}: {stderr}");
    }
}

/// The processes `parent` started whose command line contains `needle`.
fn children_matching(parent: u32, needle: &str) -> Vec<u32> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Some(pid) = entry.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else { continue };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else { continue };
        // `pid (comm) state ppid …`: the command name may hold spaces, so split after the ')'.
        let ppid = stat.rsplit_once(')').and_then(|(_, rest)| rest.split_whitespace().nth(1)?.parse::<u32>().ok());
        let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
        let cmdline = String::from_utf8_lossy(&cmdline).replace('\0', " ");
        if ppid == Some(parent) && cmdline.contains(needle) {
            out.push(pid);
        }
    }
    out
}

#[test]
fn serve_fleet_restarts_a_killed_agent_and_stays_up_when_the_world_dies() {
    let (server, addr) = start(&["--fleet", "2"]);
    let robots_alive = || -> Option<usize> {
        let robots = get(addr, "/api/v1/robots");
        Some(robots["robots"].as_array()?.iter().filter(|r| r["state"] != "lost").count())
    };
    until(Duration::from_secs(90), "two robots", || (robots_alive()? == 2).then_some(()));
    // SIGKILL robot_1's agent: it is seen lost, then started again and back.
    let agent = children_matching(server.0.id(), "--robot robot_1");
    assert_eq!(agent.len(), 1, "one agent process for robot_1");
    assert!(Command::new("kill").args(["-KILL", &agent[0].to_string()]).status().unwrap().success());
    until(Duration::from_secs(30), "robot_1 lost", || {
        get(addr, "/api/v1/robots")["robots"]
            .as_array()?
            .iter()
            .any(|r| r["name"] == "robot_1" && r["state"] == "lost")
            .then_some(())
    });
    until(Duration::from_secs(90), "robot_1 back", || (robots_alive()? == 2).then_some(()));
    let restarted = children_matching(server.0.id(), "--robot robot_1");
    assert!(restarted.len() == 1 && restarted != agent, "a new agent process: {restarted:?}");
    // SIGKILL the world: a task posted now fails with the reason, and the server answers on.
    let world = children_matching(server.0.id(), "sim ros");
    assert_eq!(world.len(), 1, "one world process");
    assert!(Command::new("kill").args(["-KILL", &world[0].to_string()]).status().unwrap().success());
    let task = until(Duration::from_secs(60), "a task to fail for the world's loss", || {
        let (status, task) = http(addr, "POST", "/api/v1/tasks", Some(r#"{"command": "go to the kitchen"}"#)).ok()?;
        assert_eq!(status, 201, "{task}");
        let id = task["id"].as_i64()?;
        let task = until(Duration::from_secs(30), "the task to end", || {
            let task = get(addr, &format!("/api/v1/tasks/{id}"));
            (!matches!(task["status"].as_str(), Some("queued" | "running"))).then_some(task)
        });
        task["failure_reason"].as_str().is_some_and(|r| r.contains("the world process is gone")).then_some(task)
    });
    assert_eq!(task["status"], "failed", "{task}");
    assert_eq!(get(addr, "/api/v1/health")["status"], "ok");
}
