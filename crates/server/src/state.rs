//! The state every request handler and the worker thread share, and the world views the worker
//! publishes for the handlers to serve as they are.

use std::collections::BTreeSet;
use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU64, Ordering};
use std::sync::mpsc::Sender;
use std::sync::{Arc, Mutex, OnceLock, RwLock};

use ferrobot_task::EStop;
use tokio::sync::broadcast;

use crate::config::ReadAccess;
use crate::db::{Db, InterruptPolicy, Task, TaskStatus};
use crate::metrics::Metrics;
use crate::runner::CommandParser;

/// The state axum hands every handler and middleware.
pub(crate) type AppState = Arc<Shared>;

/// The latest world views, serialized once by the worker and served as-is.
pub(crate) struct Snapshot {
    /// `/api/v1/world`.
    pub(crate) world: Arc<str>,
    /// `/api/v1/robots`.
    pub(crate) robots: Arc<str>,
    /// The newest WebSocket state frame (sent first to a new client).
    pub(crate) state_frame: Arc<str>,
    /// The robot's cameras' newest images, PNG, by camera name (refreshed while someone asks).
    pub(crate) cameras: std::collections::BTreeMap<String, Arc<[u8]>>,
}

impl Snapshot {
    /// Empty until the worker publishes.
    pub(crate) fn empty() -> Snapshot {
        Snapshot {
            world: "{}".into(),
            robots: "{\"robots\":[]}".into(),
            state_frame: "{}".into(),
            cameras: Default::default(),
        }
    }
}

/// What every handler and the worker share.
pub(crate) struct Shared {
    pub(crate) db: Db,
    /// The library's books, their index and the sentence model.
    pub(crate) library: Arc<crate::library::Library>,
    pub(crate) token: String,
    pub(crate) speed: f64,
    pub(crate) body_limit: usize,
    pub(crate) cors_origin: Option<String>,
    pub(crate) read_access: ReadAccess,
    pub(crate) on_interrupt: InterruptPolicy,
    /// The live Foxglove stream's server (`None`: off).
    pub(crate) foxglove: Option<Arc<ferrobot_record::FoxgloveServer>>,
    /// Where task recordings go (`None`: off).
    pub(crate) recordings: Option<crate::recording::RecordingConfig>,
    /// Where the server's own alerts fire.
    pub(crate) alert_thresholds: crate::alerts::AlertThresholds,
    /// The tasks running (one on a lone robot, several in a fleet), followed through
    /// [`Shared::task_changed`]: a graceful shutdown marks them interrupted.
    pub(crate) running_tasks: Mutex<BTreeSet<i64>>,
    pub(crate) parser: Arc<dyn CommandParser>,
    pub(crate) metrics: Metrics,
    /// Pre-serialized frames for WebSocket clients.
    pub(crate) frames: broadcast::Sender<Arc<str>>,
    pub(crate) snapshot: RwLock<Snapshot>,
    /// The session's e-stop latch, once the worker has built it.
    pub(crate) estop_slot: OnceLock<EStop>,
    /// Id of the running task a client asked to cancel (0 = none).
    pub(crate) cancel_requested: AtomicI64,
    /// Id of the task the worker runs now (0 = none): a long motion inside one robot call checks
    /// it against `cancel_requested`.
    pub(crate) running_task: AtomicI64,
    /// When a client last asked for a camera image: the worker renders them only for a while
    /// after (see [`Shared::cameras_wanted`]).
    pub(crate) camera_demand: Mutex<Option<std::time::Instant>>,
    /// Running tasks clients asked to cancel, for a fleet (several run at once); `None` when
    /// the server runs one robot.
    pub(crate) fleet_cancels: Option<Mutex<Vec<i64>>>,
    pub(crate) shutdown: AtomicBool,
    /// Nudges the worker when a task is queued.
    pub(crate) wake: Mutex<Sender<()>>,
    /// Held shared by a submission from its INSERT until its `queued` frame is sent, and
    /// exclusively by the worker while it claims: so clients always see `queued` before `running`.
    pub(crate) queue_gate: tokio::sync::RwLock<()>,
    /// Bumped on every task change; keys the summary cache.
    pub(crate) generation: AtomicU64,
    pub(crate) summary_cache: Mutex<Option<(u64, std::time::Instant, Arc<str>)>>,
}

impl Shared {
    pub(crate) fn estop_pressed(&self) -> bool {
        self.estop_slot.get().is_some_and(EStop::is_pressed)
    }

    /// Tells WebSocket clients (and caches) that a task changed.
    pub(crate) fn task_changed(&self, task: &Task) {
        self.generation.fetch_add(1, Ordering::SeqCst);
        {
            let mut running = self.running_tasks.lock().unwrap_or_else(|e| e.into_inner());
            if task.status == TaskStatus::Running {
                running.insert(task.id);
            } else if task.status.is_finished() {
                running.remove(&task.id);
            }
        }
        if self.frames.receiver_count() > 0 {
            let frame = serde_json::json!({"type": "task", "task": task}).to_string();
            let _ = self.frames.send(frame.into());
        }
    }

    /// Evaluates the monitor's alerts and, when the active set changed, tells WebSocket
    /// clients: `{"type": "alerts", "active": […], "raised": […], "cleared": […]}`.
    pub(crate) fn evaluate_alerts(&self) {
        let Some(change) = self.metrics.evaluate(&self.alert_thresholds) else { return };
        for alert in &change.raised {
            eprintln!("ferrobot-server: alert {}: {}", alert.name, alert.summary);
        }
        if self.frames.receiver_count() > 0 {
            let frame = serde_json::json!({
                "type": "alerts",
                "active": change.active,
                "raised": change.raised,
                "cleared": change.cleared,
            });
            let _ = self.frames.send(frame.to_string().into());
        }
    }

    /// The frame a new WebSocket client gets for the alerts active now (`None`: none are).
    pub(crate) fn alerts_frame(&self) -> Option<Arc<str>> {
        let active = self.metrics.active_alerts();
        (!active.is_empty()).then(|| {
            serde_json::json!({"type": "alerts", "active": active, "raised": [], "cleared": []}).to_string().into()
        })
    }

    /// Whether a client asked for a camera image in the last 5 s.
    pub(crate) fn cameras_wanted(&self) -> bool {
        self.camera_demand
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .is_some_and(|t| t.elapsed() < std::time::Duration::from_secs(5))
    }

    /// Notes that a client asked for a camera image now.
    pub(crate) fn want_cameras(&self) {
        *self.camera_demand.lock().unwrap_or_else(|e| e.into_inner()) = Some(std::time::Instant::now());
    }

    /// Keeps the newest images of the robot's cameras (PNG) for `GET /api/v1/cameras/{name}.png`.
    pub(crate) fn store_views(&self, views: &[ferrobot_core::view3d::CameraView]) {
        let encoded: Vec<(String, Arc<[u8]>)> = views
            .iter()
            .filter_map(|v| match v.image.to_png() {
                Ok(png) => Some((v.name.clone(), Arc::from(png))),
                Err(error) => {
                    eprintln!("ferrobot-server: camera {}: {error}", v.name);
                    None
                }
            })
            .collect();
        let mut snapshot = self.snapshot.write().unwrap_or_else(|e| e.into_inner());
        snapshot.cameras.extend(encoded);
    }

    /// Asks the worker to halt running task `id`.
    pub(crate) fn request_cancel(&self, id: i64) {
        self.cancel_requested.store(id, Ordering::SeqCst);
        if let Some(cancels) = &self.fleet_cancels {
            cancels.lock().unwrap_or_else(|e| e.into_inner()).push(id);
        }
        self.wake_worker();
    }

    pub(crate) fn wake_worker(&self) {
        let _ = self.wake.lock().unwrap_or_else(|e| e.into_inner()).send(());
    }
}
