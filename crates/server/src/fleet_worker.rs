//! The fleet worker: the thread that owns a [`Fleet`] when the server drives several robots.
//! Ten times a second it shows the fleet as many of the oldest queued tasks as it has room for
//! (its dispatcher matches robots against the head of the queue), claims a task (`running`)
//! when the fleet gives it to a robot — until then it stays `queued`, visible and cancellable —
//! passes on cancels and the e-stop, steps the fleet, writes what ended, and publishes every
//! robot with its task and its path for the live view.

use std::collections::BTreeSet;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use ferrobot_task::{EStop, TaskReport};
use serde_json::{Value, json};

use crate::db::{Outcome, TaskStatus};
use crate::runner::{Fleet, FleetFactory, FleetRobotView, FleetUpdate};
use crate::state::Shared;
use crate::task_worker::{Ready, spawn_thread, store_outcome, stored_spec};
use crate::telemetry;

/// The fleet's round, and the live view's frame period.
const ROUND: Duration = Duration::from_millis(100);

/// Starts the fleet worker thread. The fleet is built on it; `ready` reports success or why not.
pub(crate) fn spawn(
    shared: Arc<Shared>,
    factory: FleetFactory,
    wake: Receiver<()>,
    ready: Ready,
) -> std::io::Result<std::thread::JoinHandle<()>> {
    let runtime = tokio::runtime::Handle::current();
    spawn_thread("ferrobot-fleet-worker", factory, ready, move |mut fleet, ready| {
        let model = fleet.model();
        shared.parser.update_model(model.clone());
        let mut world = telemetry::world_static(fleet.scene(), &model);
        world.insert("objects".into(), telemetry::world_objects(fleet.scene()));
        world.insert("fleet".into(), Value::Bool(true));
        shared.snapshot.write().unwrap_or_else(|e| e.into_inner()).world = Value::Object(world).to_string().into();
        let estop = EStop::new();
        let _ = shared.estop_slot.set(estop.clone());
        let mut worker = FleetWorker {
            shared: shared.clone(),
            runtime,
            estop,
            estop_sent: false,
            ours: BTreeSet::new(),
            claimed: BTreeSet::new(),
            last_shown: 0,
            to_cancel: Vec::new(),
        };
        worker.publish(fleet.as_ref());
        let _ = ready.send(Ok(()));
        worker.run(fleet.as_mut(), &wake);
    })
}

struct FleetWorker {
    shared: Arc<Shared>,
    runtime: tokio::runtime::Handle,
    estop: EStop,
    /// The e-stop state the fleet was last told.
    estop_sent: bool,
    /// The tasks shown to the fleet and not yet ended.
    ours: BTreeSet<i64>,
    /// Those of them a robot was given (`running` in the database).
    claimed: BTreeSet<i64>,
    /// The newest task id shown to the fleet (tasks only ever get newer ids).
    last_shown: i64,
    /// Tasks to call off in the fleet (cancelled in the database before they were claimed).
    to_cancel: Vec<i64>,
}

impl FleetWorker {
    fn run(&mut self, fleet: &mut dyn Fleet, wake: &Receiver<()>) {
        while !self.shared.shutdown.load(Ordering::SeqCst) {
            let round = Instant::now();
            let pressed = self.estop.is_pressed();
            if pressed != self.estop_sent {
                fleet.set_estop(pressed);
                self.estop_sent = pressed;
            }
            self.pass_cancels(fleet);
            // While the e-stop is latched the queue waits: a task handed out would only fail.
            if !pressed {
                self.hand_out(fleet);
            }
            match fleet.step() {
                Ok(updates) => {
                    for update in updates {
                        self.apply(update);
                    }
                }
                Err(error) => eprintln!("ferrobot-server: fleet: {error}"),
            }
            for task in std::mem::take(&mut self.to_cancel) {
                fleet.cancel(task, "cancelled by a client");
            }
            self.publish(fleet);
            match wake.recv_timeout(ROUND.saturating_sub(round.elapsed())) {
                Ok(()) | Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return,
            }
        }
    }

    fn pass_cancels(&mut self, fleet: &mut dyn Fleet) {
        let Some(cancels) = &self.shared.fleet_cancels else { return };
        let asked = std::mem::take(&mut *cancels.lock().unwrap_or_else(|e| e.into_inner()));
        for id in asked {
            if self.ours.contains(&id) {
                fleet.cancel(id, "cancelled by a client");
            }
        }
    }

    /// Shows the fleet the oldest queued tasks it has not seen, as many as it has room for.
    fn hand_out(&mut self, fleet: &mut dyn Fleet) {
        let room = fleet.room();
        if room == 0 {
            return;
        }
        let tasks = match self.runtime.block_on(self.shared.db.queued_after(self.last_shown, room as i64)) {
            Ok(tasks) => tasks,
            Err(error) => {
                eprintln!("ferrobot-server: fleet worker: {error}");
                return;
            }
        };
        for task in tasks {
            self.last_shown = self.last_shown.max(task.id);
            match stored_spec(&task).and_then(|spec| fleet.submit(task.id, &task.command, &spec)) {
                Ok(()) => {
                    self.ours.insert(task.id);
                }
                Err(reason) => {
                    if self.claim(task.id) {
                        let outcome = Outcome {
                            status: TaskStatus::Failed,
                            failure_reason: Some(reason),
                            sim_time_s: 0.0,
                            retries: 0,
                            report: "null".to_owned(),
                        };
                        store_outcome(&self.shared, &self.runtime, task.id, &outcome, "fleet");
                    }
                }
            }
        }
    }

    /// Marks queued task `id` running; `false` when it was not queued any more (cancelled).
    fn claim(&mut self, id: i64) -> bool {
        if self.claimed.contains(&id) {
            return true;
        }
        let claimed = {
            let _gate = self.shared.queue_gate.blocking_write();
            self.runtime.block_on(self.shared.db.claim(id))
        };
        match claimed {
            Ok(Some(task)) => {
                self.claimed.insert(id);
                self.shared.task_changed(&task);
                true
            }
            Ok(None) => false,
            Err(error) => {
                eprintln!("ferrobot-server: fleet worker: claiming task {id}: {error}");
                false
            }
        }
    }

    fn apply(&mut self, update: FleetUpdate) {
        match update {
            FleetUpdate::Assigned { task, robot } => {
                if !self.claim(task) {
                    eprintln!(
                        "ferrobot-server: fleet: task {task} was cancelled as it went to {robot}; calling it off"
                    );
                    self.to_cancel.push(task);
                }
            }
            FleetUpdate::Event { task, event } => {
                if self.shared.frames.receiver_count() > 0 {
                    let frame = json!({"type": "event", "task_id": task, "event": event}).to_string();
                    let _ = self.shared.frames.send(frame.into());
                }
            }
            FleetUpdate::Finished { task, robot, cancelled, report } => {
                self.ours.remove(&task);
                // A task cancelled while it waited is cancelled in the database already; one that
                // ended without reaching a robot (the world is gone) is claimed to be finished.
                if !self.claimed.contains(&task) && (cancelled || !self.claim(task)) {
                    return;
                }
                self.claimed.remove(&task);
                let outcome = outcome_of(&report, cancelled);
                store_outcome(&self.shared, &self.runtime, task, &outcome, robot.as_deref().unwrap_or("fleet"));
            }
        }
    }

    /// The live view: `/api/v1/robots` and a WebSocket state frame.
    fn publish(&self, fleet: &dyn Fleet) {
        let estop = self.estop.is_pressed();
        let robots = fleet.robots();
        let frame: Arc<str> = state_frame(&robots, fleet.time_s(), estop).to_string().into();
        let list: Arc<str> = robots_json(&robots, estop).to_string().into();
        {
            let mut snapshot = self.shared.snapshot.write().unwrap_or_else(|e| e.into_inner());
            snapshot.robots = list;
            snapshot.state_frame = frame.clone();
        }
        if self.shared.frames.receiver_count() > 0 {
            let _ = self.shared.frames.send(frame);
        }
    }
}

/// The row a finished fleet task gets.
fn outcome_of(report: &TaskReport, cancelled: bool) -> Outcome {
    let status = if report.success {
        TaskStatus::Succeeded
    } else if cancelled {
        TaskStatus::Cancelled
    } else {
        TaskStatus::Failed
    };
    Outcome {
        status,
        failure_reason: if report.success {
            None
        } else {
            Some(report.failure_reason.clone().unwrap_or_else(|| "failed".to_owned()))
        },
        sim_time_s: report.sim_time_s,
        retries: i64::from(report.retries),
        report: serde_json::to_string(report).unwrap_or_else(|_| "null".to_owned()),
    }
}

fn robot_json(r: &FleetRobotView) -> Value {
    json!({
        "name": r.name,
        "pose": r.pose,
        "speed_mps": r.speed_mps,
        "state": r.state,
        "task": r.task,
        "path": r.path,
        "holding": Value::Null,
    })
}

/// `/api/v1/robots` for a fleet: each robot with its state, task and path.
fn robots_json(robots: &[FleetRobotView], estop: bool) -> Value {
    let list: Vec<Value> = robots
        .iter()
        .map(|r| {
            let mut v = robot_json(r);
            v["estop"] = Value::Bool(estop);
            v
        })
        .collect();
    json!({ "robots": list, "fleet": true })
}

/// A WebSocket state frame for a fleet (the shape the dashboard draws; `t_s` is seconds since
/// the fleet started, which runs in real time).
fn state_frame(robots: &[FleetRobotView], t_s: f64, estop: bool) -> Value {
    let list: Vec<Value> = robots.iter().map(robot_json).collect();
    json!({"type": "state", "t_s": t_s, "robots": list, "objects": [], "estop": estop, "fleet": true})
}
