//! The server on a fleet (`Server::start_fleet`): the queue is handed out only as fast as the
//! fleet has room, several tasks run at once, their events and reports come back, cancels and
//! the e-stop reach the fleet, and a shutdown marks every running task interrupted. The fleet
//! here is a scripted one (two robots, each task takes a set number of rounds), so the
//! worker's book-keeping is checked exactly; `ferrobot serve --fleet` on real robot processes
//! is tested through the binary (crates/cli/tests/serve_fleet.rs).

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use ferrobot_server::{Fleet, FleetRobotView, FleetUpdate, Server};
use ferrobot_task::{TaskEvent, TaskReport, TaskSpec, WorldModel};

use crate::common::*;

/// What the scripted fleet saw, for the assertions.
#[derive(Default, Debug)]
struct Seen {
    submitted: Vec<i64>,
    cancelled: Vec<i64>,
    estops: Vec<bool>,
    most_at_once: usize,
    /// Rounds in which a task was handed over while the e-stop was pressed (must stay 0).
    submitted_under_estop: usize,
}

/// Two robots; a task takes `rounds` steps on a free robot, then succeeds (or fails when its
/// command says "fail").
struct Scripted {
    world: ferrobot_sim::World,
    robots: [Option<(i64, u32, String)>; 2],
    queue: Vec<(i64, String)>,
    rounds: u32,
    estop: bool,
    seen: Arc<Mutex<Seen>>,
    t: f64,
    pending_cancel: Vec<i64>,
}

impl Scripted {
    fn new(rounds: u32, seen: Arc<Mutex<Seen>>) -> Scripted {
        Scripted {
            world: ferrobot_sim::home_world(0).unwrap(),
            robots: [None, None],
            queue: Vec::new(),
            rounds,
            estop: false,
            seen,
            t: 0.0,
            pending_cancel: Vec::new(),
        }
    }

    fn report(command: &str, success: bool, reason: Option<&str>) -> Box<TaskReport> {
        let mut report = TaskReport::not_run(command, &TaskSpec { steps: Vec::new() }, String::new());
        report.success = success;
        report.failure_reason = reason.map(str::to_owned);
        report.events.push(TaskEvent::Log { t_s: 0.0, message: "robot's own event".into() });
        Box::new(report)
    }
}

impl Fleet for Scripted {
    fn scene(&self) -> &dyn ferrobot_core::scene::Scene {
        &self.world
    }
    fn model(&self) -> WorldModel {
        ferrobot_task::Session::new(Box::new(ferrobot_sim::SimulatedRobot::new(self.world.clone(), 0).unwrap())).model()
    }
    fn room(&self) -> usize {
        let free = self.robots.iter().filter(|r| r.is_none()).count();
        free.saturating_sub(self.queue.len())
    }
    fn submit(&mut self, task: i64, command: &str, _spec: &TaskSpec) -> Result<(), String> {
        let mut seen = self.seen.lock().unwrap();
        seen.submitted.push(task);
        if self.estop {
            seen.submitted_under_estop += 1;
        }
        self.queue.push((task, command.to_owned()));
        Ok(())
    }
    fn cancel(&mut self, task: i64, _reason: &str) {
        self.seen.lock().unwrap().cancelled.push(task);
        for slot in &mut self.robots {
            if slot.as_ref().is_some_and(|(t, ..)| *t == task) {
                slot.take();
            }
        }
        self.queue.retain(|(t, _)| *t != task);
        self.pending_cancel.push(task);
    }
    fn set_estop(&mut self, pressed: bool) {
        self.estop = pressed;
        self.seen.lock().unwrap().estops.push(pressed);
    }
    fn step(&mut self) -> Result<Vec<FleetUpdate>, String> {
        self.t += 0.1;
        let mut out: Vec<FleetUpdate> = self
            .pending_cancel
            .drain(..)
            .map(|task| FleetUpdate::Finished {
                task,
                robot: None,
                cancelled: true,
                report: Scripted::report("", false, Some("cancelled: cancelled by a client")),
            })
            .collect();
        for (i, slot) in self.robots.iter_mut().enumerate() {
            if slot.is_none()
                && !self.estop
                && let Some((task, command)) = (!self.queue.is_empty()).then(|| self.queue.remove(0))
            {
                out.push(FleetUpdate::Assigned { task, robot: format!("robot_{i}") });
                out.push(FleetUpdate::Event {
                    task,
                    event: TaskEvent::Log { t_s: self.t, message: format!("fleet: task to robot_{i}") },
                });
                *slot = Some((task, 0, command));
            }
            if self.estop {
                continue;
            }
            if let Some((task, done, command)) = slot {
                *done += 1;
                if *done >= self.rounds {
                    let fail = command.contains("fail");
                    out.push(FleetUpdate::Finished {
                        task: *task,
                        robot: Some(format!("robot_{i}")),
                        cancelled: false,
                        report: Scripted::report(command, !fail, fail.then_some("blocked")),
                    });
                    *slot = None;
                }
            }
        }
        let busy = self.robots.iter().filter(|r| r.is_some()).count();
        let mut seen = self.seen.lock().unwrap();
        seen.most_at_once = seen.most_at_once.max(busy);
        Ok(out)
    }
    fn robots(&self) -> Vec<FleetRobotView> {
        self.robots
            .iter()
            .enumerate()
            .map(|(i, slot)| FleetRobotView {
                name: format!("robot_{i}"),
                pose: [1.0 + i as f64, 1.0, 0.0],
                speed_mps: 0.0,
                state: if slot.is_some() { "busy".into() } else { "idle".into() },
                task: slot.as_ref().map(|(t, ..)| *t),
                path: if slot.is_some() { vec![[1.0, 1.0], [2.0, 2.0]] } else { Vec::new() },
            })
            .collect()
    }
    fn time_s(&self) -> f64 {
        self.t
    }
}

async fn fleet_server(rounds: u32) -> (Server, Arc<Mutex<Seen>>) {
    let seen = Arc::new(Mutex::new(Seen::default()));
    let kept = seen.clone();
    let fleet: ferrobot_server::FleetFactory =
        Box::new(move || Ok(Box::new(Scripted::new(rounds, kept)) as Box<dyn Fleet>));
    let server =
        Server::start_fleet(config(&sqlite_url(), 1.0), fleet, Arc::new(ferrobot_server::SessionParser::new()))
            .await
            .expect("the server starts on a fleet");
    (server, seen)
}

async fn submit(app: &axum::Router, command: &str) -> i64 {
    let (status, task) = post(app, "/api/v1/tasks", &format!(r#"{{"command": "{command}"}}"#)).await;
    assert_eq!(status.as_u16(), 201, "{task}");
    task["id"].as_i64().unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_fleet_takes_the_queue_as_it_has_room_and_every_task_comes_back_with_its_events() {
    let (server, seen) = fleet_server(5).await;
    let app = server.router();
    let mut ids = Vec::new();
    for command in ["go to the kitchen", "go to the dock", "go to the kitchen", "go to the dock", "go to the kitchen"] {
        ids.push(submit(&app, command).await);
    }
    let mut outcomes = BTreeMap::new();
    for &id in &ids {
        let task = wait_for(&app, id, finished).await;
        outcomes.insert(id, task["status"].as_str().unwrap().to_owned());
        let (_, full) = get(&app, &format!("/api/v1/tasks/{id}")).await;
        let events = full["report"]["events"].as_array().cloned().unwrap_or_default();
        assert!(
            events.iter().any(|e| e["message"] == "robot's own event"),
            "task {id}'s report is the robot's own: {full}"
        );
    }
    assert!(outcomes.values().all(|s| s == "succeeded"), "{outcomes:?}");
    {
        let seen = seen.lock().unwrap();
        // Handed over in queue order, each once, and never more than the two robots at once.
        assert_eq!(seen.submitted, ids);
        assert_eq!(seen.most_at_once, 2, "both robots worked, never more");
    }
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_robots_view_shows_each_robot_with_its_task_and_path() {
    let (server, _) = fleet_server(1_000_000).await;
    let app = server.router();
    let id = submit(&app, "go to the kitchen").await;
    wait_for(&app, id, |t| t["status"] == "running").await;
    let start = std::time::Instant::now();
    let robots = loop {
        let (_, robots) = get(&app, "/api/v1/robots").await;
        if robots["robots"].as_array().is_some_and(|r| r.iter().any(|r| r["task"] == id)) {
            break robots;
        }
        assert!(start.elapsed().as_secs() < 30, "{robots}");
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    };
    let list = robots["robots"].as_array().unwrap();
    assert_eq!(list.len(), 2, "{robots}");
    let busy = list.iter().find(|r| r["task"] == id).unwrap();
    assert_eq!(busy["state"], "busy");
    assert_eq!(busy["path"].as_array().unwrap().len(), 2);
    let idle = list.iter().find(|r| r["task"] != id).unwrap();
    assert_eq!((idle["state"].as_str(), idle["task"].is_null()), (Some("idle"), true));
    // The world view is the fleet's floor.
    let (_, world) = get(&app, "/api/v1/world").await;
    assert_eq!(world["fleet"], true);
    assert!(world["places"].as_array().is_some_and(|p| !p.is_empty()), "{world}");
    let stopped = server.shutdown().await;
    assert_eq!(stopped.interrupted, vec![id], "the running task is marked interrupted");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cancel_reaches_the_fleet_and_the_task_ends_cancelled() {
    let (server, seen) = fleet_server(1_000_000).await;
    let app = server.router();
    let a = submit(&app, "go to the kitchen").await;
    let b = submit(&app, "go to the dock").await;
    wait_for(&app, a, |t| t["status"] == "running").await;
    wait_for(&app, b, |t| t["status"] == "running").await;
    let (status, body) = post(&app, &format!("/api/v1/tasks/{b}/cancel"), "{}").await;
    assert_eq!(status.as_u16(), 200, "{body}");
    let task = wait_for(&app, b, finished).await;
    assert_eq!(task["status"], "cancelled", "{task}");
    assert_eq!(seen.lock().unwrap().cancelled, vec![b]);
    let stopped = server.shutdown().await;
    assert_eq!(stopped.interrupted, vec![a], "only the task still running is interrupted");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_estop_stops_the_fleet_and_holds_the_queue_until_released() {
    let (server, seen) = fleet_server(5).await;
    let app = server.router();
    let (status, body) = post(&app, "/api/v1/estop", r#"{"engaged": true}"#).await;
    assert_eq!(status.as_u16(), 200, "{body}");
    let start = std::time::Instant::now();
    while seen.lock().unwrap().estops != vec![true] {
        assert!(start.elapsed().as_secs() < 30, "the fleet was told of the e-stop");
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    }
    let id = submit(&app, "go to the kitchen").await;
    // Several rounds pass; the task stays queued (the worker hands nothing out).
    tokio::time::sleep(std::time::Duration::from_millis(500)).await;
    let (_, task) = get(&app, &format!("/api/v1/tasks/{id}")).await;
    assert_eq!(task["status"], "queued", "{task}");
    let (status, body) = post(&app, "/api/v1/estop", r#"{"engaged": false}"#).await;
    assert_eq!(status.as_u16(), 200, "{body}");
    let task = wait_for(&app, id, finished).await;
    assert_eq!(task["status"], "succeeded", "{task}");
    {
        let seen = seen.lock().unwrap();
        assert_eq!(seen.estops, vec![true, false]);
        assert_eq!(seen.submitted_under_estop, 0);
    }
    server.shutdown().await;
}
