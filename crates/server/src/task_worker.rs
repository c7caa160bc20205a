//! The task worker: one OS thread that owns the [`Executor`] (and so the robot), takes
//! the oldest queued task, runs it paced to `--speed`, streams what happens to the WebSocket, and
//! writes the outcome back. Between tasks it steps the robot idle so the live view stays live.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use ferrobot_core::robot::Robot;
use ferrobot_core::view3d::MotionReply;
use ferrobot_task::{Observer, TaskEvent, TaskSpec};
use serde_json::json;

use crate::db::{Outcome, Task, TaskStatus};
use crate::recording::{self, TaskRecorder};
use crate::runner::{Executor, ExecutorFactory};
use crate::state::Shared;
use crate::telemetry;

/// Wall time between state frames (≈10 Hz).
const FRAME_INTERVAL: Duration = Duration::from_millis(100);
/// Wall time between camera images while a client asks for them (2 Hz).
const CAMERA_INTERVAL: Duration = Duration::from_millis(500);
/// Idle stepping and queue polling period.
const IDLE_INTERVAL: Duration = Duration::from_millis(100);

/// Publishes snapshots and step counts; shared by the idle loop and the running observer.
struct Publisher {
    shared: Arc<Shared>,
    last_frame: Option<Instant>,
    rate_window: (Instant, u64),
    static_world: serde_json::Map<String, serde_json::Value>,
    last_objects: Option<serde_json::Value>,
    /// The running skill's planned path (world frame, m), drawn by the dashboard.
    path: Vec<[f64; 2]>,
    /// The robot's name: the `robot` label of its metrics.
    robot_name: String,
    /// The live Foxglove stream, when the server serves one.
    live: Option<ferrobot_record::LiveStream>,
    /// When the cameras were last rendered for a client.
    last_views: Option<Instant>,
}

impl Publisher {
    /// Streams a step (a task's or an idle one) to Foxglove.
    fn stream_step(&mut self, robot: &dyn Robot) {
        if let Some(live) = self.live.as_mut() {
            live.step(robot);
        }
    }

    /// Puts a task's status on Foxglove's `/task/status`.
    fn stream_status(&mut self, status: serde_json::Value) {
        if let Some(live) = self.live.as_mut() {
            live.status(&status);
        }
    }

    fn count_step(&mut self, robot: &dyn Robot) {
        if let Some(scan) = robot.last_scan() {
            self.shared.metrics.sensor_frame(&self.robot_name, scan.stamp_s);
        }
        let total = self.shared.metrics.count_step();
        let elapsed = self.rate_window.0.elapsed();
        if elapsed >= Duration::from_secs(1) {
            let rate = (total - self.rate_window.1) as f64 / elapsed.as_secs_f64();
            self.shared.metrics.set_steps_per_second(rate);
            self.rate_window = (Instant::now(), total);
        }
    }

    /// Refreshes the snapshot and sends a state frame, at most every [`FRAME_INTERVAL`] unless forced.
    fn publish(&mut self, robot: &dyn Robot, force: bool) {
        if !force && self.last_frame.is_some_and(|t| t.elapsed() < FRAME_INTERVAL) {
            return;
        }
        self.last_frame = Some(Instant::now());
        let estop = self.shared.estop_pressed();
        let objects = telemetry::world_objects(robot.scene());
        let world_body = if self.last_objects.as_ref() != Some(&objects) {
            let mut body = self.static_world.clone();
            body.insert("objects".into(), objects.clone());
            self.last_objects = Some(objects);
            Some(Arc::<str>::from(serde_json::Value::Object(body).to_string()))
        } else {
            None
        };
        let frame: Arc<str> = telemetry::state_frame(robot, estop, &self.path).to_string().into();
        let robots: Arc<str> = telemetry::robots(robot.scene(), estop).to_string().into();
        {
            let mut snapshot = self.shared.snapshot.write().unwrap_or_else(|e| e.into_inner());
            if let Some(body) = world_body {
                snapshot.world = body;
            }
            snapshot.robots = robots;
            snapshot.state_frame = frame.clone();
        }
        if self.shared.frames.receiver_count() > 0 {
            let _ = self.shared.frames.send(frame);
        }
        if self.shared.cameras_wanted() && self.last_views.is_none_or(|t| t.elapsed() >= CAMERA_INTERVAL) {
            self.last_views = Some(Instant::now());
            self.shared.store_views(&robot.camera_views());
        }
    }
}

/// Paces, watches and cancels one run.
struct Watch<'a> {
    publisher: &'a mut Publisher,
    task_id: i64,
    speed: f64,
    start: Option<(Instant, f64)>,
    /// The task's MCAP recording, when the server records.
    recorder: Option<&'a mut TaskRecorder>,
}

impl Observer for Watch<'_> {
    fn on_step(&mut self, robot: &dyn Robot) {
        if let Some(recorder) = self.recorder.as_deref_mut() {
            recorder.step(robot);
        }
        self.publisher.stream_step(robot);
        self.publisher.count_step(robot);
        let start = *self.start.get_or_insert((Instant::now(), robot.time_s()));
        pace(start, robot.time_s(), self.speed);
        self.publisher.publish(robot, false);
    }

    fn on_motion(&mut self, frame: &ferrobot_core::view3d::MotionFrame) {
        // The recording shows the arm moving inside a pick; the dashboard saw it live already
        // (the robot's motion sink).
        if let Some(recorder) = self.recorder.as_deref_mut() {
            recorder.motion(frame);
        }
    }

    fn on_event(&mut self, event: &TaskEvent) {
        if let Some(recorder) = self.recorder.as_deref_mut() {
            recorder.event(event);
        }
        if let Some(live) = self.publisher.live.as_mut() {
            live.event(event);
        }
        let shared = &self.publisher.shared;
        if let TaskEvent::Intervention { action, .. } = event {
            shared.metrics.intervention(&self.publisher.robot_name, action);
        }
        if shared.frames.receiver_count() > 0 {
            let frame = json!({"type": "event", "task_id": self.task_id, "event": event}).to_string();
            let _ = shared.frames.send(frame.into());
        }
    }

    fn on_path(&mut self, path: &[[f64; 2]]) {
        if let Some(recorder) = self.recorder.as_deref_mut() {
            recorder.path(path);
        }
        if let Some(live) = self.publisher.live.as_mut() {
            live.path(path);
        }
        self.publisher.path = path.to_vec();
    }

    fn on_planned(&mut self, seconds: f64) {
        self.publisher.shared.metrics.planned(&self.publisher.robot_name, seconds);
    }

    fn cancelled(&mut self) -> bool {
        let shared = &self.publisher.shared;
        shared.shutdown.load(Ordering::SeqCst) || shared.cancel_requested.load(Ordering::SeqCst) == self.task_id
    }
}

/// Sleeps until wall time since `start` (wall, simulated) catches up with simulated time `t_s`
/// at `speed`; never sleeps off a debt larger than one frame (a slow step must not make the
/// next ones burst).
fn pace((wall_start, sim_start): (Instant, f64), t_s: f64, speed: f64) {
    let due = Duration::from_secs_f64(((t_s - sim_start) / speed).max(0.0));
    let elapsed = wall_start.elapsed();
    if due > elapsed {
        std::thread::sleep((due - elapsed).min(FRAME_INTERVAL));
    }
}

/// The sink of the robot's long motions (an arm's pick, inside one call): each frame goes to the
/// WebSocket as a `motion` frame, paced to `--speed` like the steps the observer sees, and a
/// pressed e-stop (or a cancel of the running task) stops the motion at that frame.
fn motion_sink(shared: Arc<Shared>) -> ferrobot_core::view3d::MotionSink {
    // (wall, simulated) time when this motion began; a motion begins after a pause in frames.
    let mut anchor: Option<(Instant, f64)> = None;
    let mut last = Instant::now();
    Box::new(move |frame| {
        let start = match anchor {
            Some((wall, sim)) if last.elapsed() < FRAME_INTERVAL * 5 && frame.t_s >= sim => (wall, sim),
            _ => *anchor.insert((Instant::now(), frame.t_s)),
        };
        pace(start, frame.t_s, shared.speed);
        last = Instant::now();
        if shared.frames.receiver_count() > 0 {
            let _ = shared.frames.send(telemetry::motion_frame(frame).to_string().into());
        }
        if !frame.views.is_empty() {
            shared.store_views(&frame.views);
        }
        let running = shared.running_task.load(Ordering::SeqCst);
        let cancelled = running != 0 && shared.cancel_requested.load(Ordering::SeqCst) == running;
        MotionReply {
            go_on: !shared.estop_pressed() && !cancelled && !shared.shutdown.load(Ordering::SeqCst),
            views: shared.cameras_wanted(),
        }
    })
}

/// Tells the server's start whether the worker came up (or why not).
pub(crate) type Ready = tokio::sync::oneshot::Sender<Result<(), String>>;

/// Starts a worker thread named `name` that builds what it drives with `factory` (so that need
/// not be `Send`), then hands it to `body` with `ready` (which `body` answers once set up); a
/// failed build is reported on `ready` and ends the thread.
pub(crate) fn spawn_thread<T: 'static>(
    name: &str,
    factory: Box<dyn FnOnce() -> Result<T, String> + Send>,
    ready: Ready,
    body: impl FnOnce(T, Ready) + Send + 'static,
) -> std::io::Result<std::thread::JoinHandle<()>> {
    std::thread::Builder::new().name(name.into()).spawn(move || match factory() {
        Ok(built) => body(built, ready),
        Err(message) => {
            let _ = ready.send(Err(message));
        }
    })
}

/// Starts the worker thread. The executor is built on it; `ready` reports success or why not.
pub(crate) fn spawn(
    shared: Arc<Shared>,
    factory: ExecutorFactory,
    wake: Receiver<()>,
    ready: Ready,
) -> std::io::Result<std::thread::JoinHandle<()>> {
    let runtime = tokio::runtime::Handle::current();
    spawn_thread("ferrobot-task-worker", factory, ready, move |mut executor, ready| {
        let estop = executor.estop();
        let model = executor.model();
        shared.parser.update_model(model.clone());
        let mut static_world = telemetry::world_static(executor.robot().scene(), &model);
        if let Some(scene3d) = telemetry::scene3d(executor.robot()) {
            static_world.insert("scene3d".into(), scene3d);
            executor.set_motion_sink(Some(motion_sink(shared.clone())));
        }
        let mut publisher = Publisher {
            static_world,
            shared: shared.clone(),
            last_frame: None,
            rate_window: (Instant::now(), 0),
            last_objects: None,
            path: Vec::new(),
            robot_name: executor.robot().name().to_owned(),
            last_views: None,
            live: shared.foxglove.as_ref().and_then(|server| {
                ferrobot_record::LiveStream::new(server.clone(), "/", executor.robot())
                    .map_err(|e| eprintln!("ferrobot-server: the Foxglove stream: {e}"))
                    .ok()
            }),
        };
        // The e-stop latch is the session's: the API presses it through this clone.
        let _ = shared.estop_slot.set(estop);
        // One image of each camera at start: `GET /api/v1/cameras` lists them from there on.
        shared.store_views(&executor.robot().camera_views());
        publisher.publish(executor.robot(), true);
        let _ = ready.send(Ok(()));
        run_loop(&shared, executor.as_mut(), &mut publisher, &wake, &runtime);
    })
}

fn run_loop(
    shared: &Arc<Shared>,
    executor: &mut dyn Executor,
    publisher: &mut Publisher,
    wake: &Receiver<()>,
    runtime: &tokio::runtime::Handle,
) {
    while !shared.shutdown.load(Ordering::SeqCst) {
        // While the e-stop is latched the queue waits: starting a task would only fail it.
        let next = if shared.estop_pressed() {
            Ok(None)
        } else {
            let _gate = shared.queue_gate.blocking_write();
            runtime.block_on(shared.db.claim_next())
        };
        match next {
            Ok(Some(task)) => run_task(shared, executor, publisher, task, runtime),
            Ok(None) => {
                if let Err(error) = executor.step_idle() {
                    eprintln!("ferrobot-server: worker: idle step: {error}");
                }
                publisher.stream_step(executor.robot());
                publisher.count_step(executor.robot());
                publisher.publish(executor.robot(), false);
                match wake.recv_timeout(IDLE_INTERVAL) {
                    Ok(()) | Err(RecvTimeoutError::Timeout) => {}
                    Err(RecvTimeoutError::Disconnected) => return,
                }
            }
            Err(error) => {
                eprintln!("ferrobot-server: worker: {error}");
                std::thread::sleep(Duration::from_secs(1));
            }
        }
    }
}

fn run_task(
    shared: &Arc<Shared>,
    executor: &mut dyn Executor,
    publisher: &mut Publisher,
    task: Task,
    runtime: &tokio::runtime::Handle,
) {
    shared.task_changed(&task);
    publisher.stream_status(json!({"status": "running", "command": task.command, "task_id": task.id}));
    let outcome = match stored_spec(&task) {
        Ok(spec) => {
            let config = shared.recordings.as_ref();
            let mut recorder =
                config.and_then(|c| recording::start(c, task.id, &task.command, &spec, executor.robot()));
            let mut watch = Watch {
                publisher: &mut *publisher,
                task_id: task.id,
                speed: shared.speed,
                start: None,
                recorder: recorder.as_mut(),
            };
            shared.running_task.store(task.id, Ordering::SeqCst);
            let report = executor.run(&task.command, &spec, &mut watch);
            shared.running_task.store(0, Ordering::SeqCst);
            // The path belonged to this task; the live view stops drawing it.
            publisher.path.clear();
            if shared.shutdown.load(Ordering::SeqCst) {
                if let (Some(config), Some(recorder)) = (config, recorder) {
                    recording::abandon(config, task.id, recorder);
                }
                // Leave the row `running`: the next start marks it interrupted (and re-queues it),
                // exactly as after a crash.
                return;
            }
            let cancelled = shared.cancel_requested.load(Ordering::SeqCst) == task.id;
            let status = if report.success {
                TaskStatus::Succeeded
            } else if cancelled {
                TaskStatus::Cancelled
            } else {
                TaskStatus::Failed
            };
            if let (Some(config), Some(recorder)) = (config, recorder) {
                let outcome = ferrobot_record::Outcome::of(&report, status.as_str());
                recording::finish(config, task.id, recorder, executor.robot(), &outcome);
            }
            let failure_reason = if report.success { None } else { report.failure_reason.clone() };
            Outcome {
                status,
                failure_reason: failure_reason.or_else(|| (!report.success).then(|| "failed".to_owned())),
                sim_time_s: report.sim_time_s,
                retries: i64::from(report.retries),
                report: serde_json::to_string(&report).unwrap_or_else(|_| "null".to_owned()),
            }
        }
        Err(reason) => Outcome {
            status: TaskStatus::Failed,
            failure_reason: Some(reason),
            sim_time_s: 0.0,
            retries: 0,
            report: "null".to_owned(),
        },
    };
    publisher.stream_status(json!({
        "status": outcome.status.as_str(),
        "command": task.command,
        "task_id": task.id,
        "failure_reason": outcome.failure_reason,
        "sim_time_s": outcome.sim_time_s,
    }));
    let _ = shared.cancel_requested.compare_exchange(task.id, 0, Ordering::SeqCst, Ordering::SeqCst);
    // The world view and the parser's model first: whoever sees the task finished must also see
    // the world it left behind.
    shared.parser.update_model(executor.model());
    publisher.publish(executor.robot(), true);
    store_outcome(shared, runtime, task.id, &outcome, &publisher.robot_name);
}

/// The spec a task was stored with.
pub(crate) fn stored_spec(task: &Task) -> Result<TaskSpec, String> {
    match &task.spec {
        Some(value) => {
            serde_json::from_value(value.clone()).map_err(|e| format!("the stored spec is not a TaskSpec: {e}"))
        }
        None => Err("the task has no spec".to_owned()),
    }
}

/// Writes task `id`'s outcome, then tells the metrics (robot `robot`), the WebSocket and the
/// alerts. The result must reach the database: it retries through transient errors (a locked
/// file, a restarting PostgreSQL) rather than lose it, until the server shuts down (the row
/// then stays `running`, and the next start marks it interrupted).
pub(crate) fn store_outcome(
    shared: &Shared,
    runtime: &tokio::runtime::Handle,
    id: i64,
    outcome: &Outcome,
    robot: &str,
) {
    for attempt in 0.. {
        match runtime.block_on(shared.db.finish(id, outcome)) {
            Ok(Some(done)) => {
                shared.metrics.task_finished(robot, done.status.as_str());
                shared.task_changed(&done);
                // The success rate just changed: its alert need not wait for the next tick.
                shared.evaluate_alerts();
                return;
            }
            Ok(None) => return,
            Err(error) => {
                eprintln!("ferrobot-server: worker: storing task {id}: {error} (attempt {attempt})");
                if shared.shutdown.load(Ordering::SeqCst) {
                    return;
                }
                std::thread::sleep(Duration::from_millis(200));
            }
        }
    }
}
