//! The running server: configuration, the state every handler shares, start and shutdown.

use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU64, Ordering};
use std::sync::mpsc::{Sender, channel};
use std::sync::{Arc, Mutex, OnceLock, RwLock};

use ferrobot_task::EStop;
use rand::RngCore as _;
use tokio::sync::broadcast;

use crate::db::{Db, InterruptPolicy, Task, TaskStatus};
use crate::error::ServerError;
use crate::executor::{CommandParser, ExecutorFactory};
use crate::metrics::Metrics;

/// How to run a server.
#[derive(Clone, Debug)]
pub struct ServerConfig {
    /// Database URL: `sqlite://ferrobot.db?mode=rwc`, `sqlite::memory:`, `postgres://…`.
    pub database_url: String,
    /// The bearer token for POSTs; `None` = the one stored in the database, generated on first start.
    pub token: Option<String>,
    /// Simulated seconds per wall-clock second while a task runs (the live view's pace).
    pub speed: f64,
    /// An origin allowed to call the API from a browser (CORS); `None` = same origin only.
    pub cors_origin: Option<String>,
    /// What a start does with tasks a previous process left running.
    pub on_interrupt: InterruptPolicy,
    /// Largest accepted request body (bytes).
    pub body_limit: usize,
    /// Whether reads (tasks, world, robots, summary, metrics, the WebSocket) need the token.
    pub read_access: ReadAccess,
}

/// Who may read the server's state: its world, its robots and its task history.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ReadAccess {
    /// Every read needs the token as POSTs do (`Authorization: Bearer`, or `?token=` on the
    /// WebSocket, which browsers cannot give headers). The dashboard page, its assets, health,
    /// readiness and the OpenAPI document stay open: they show nothing of the robot.
    #[default]
    Token,
    /// Reads need no token: for a server only this machine can reach, or one meant to be watched.
    Public,
}

impl ReadAccess {
    /// What `ferrobot serve` picks: public on a loopback address (only this machine can
    /// connect) or when `public_read` is asked for, else the token.
    pub fn for_address(address: std::net::SocketAddr, public_read: bool) -> ReadAccess {
        if public_read || address.ip().is_loopback() { ReadAccess::Public } else { ReadAccess::Token }
    }
}

/// What a graceful [`Server::shutdown`] did with the task that was running.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Stopped {
    /// The task that was running, now `interrupted` (empty when none ran).
    pub interrupted: Vec<i64>,
    /// Its queued copy (policy `requeue`), which the next start runs.
    pub requeued: Vec<i64>,
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            database_url: "sqlite://ferrobot.db?mode=rwc".to_owned(),
            token: None,
            speed: 4.0,
            cors_origin: None,
            on_interrupt: InterruptPolicy::Requeue,
            body_limit: 64 * 1024,
            read_access: ReadAccess::Token,
        }
    }
}

/// The latest world views, serialized once by the worker and served as-is.
pub(crate) struct Snapshot {
    /// `/api/v1/world`.
    pub(crate) world: Arc<str>,
    /// `/api/v1/robots`.
    pub(crate) robots: Arc<str>,
    /// The newest WebSocket state frame (sent first to a new client).
    pub(crate) state_frame: Arc<str>,
}

/// What every handler and the worker share.
pub(crate) struct Shared {
    pub(crate) db: Db,
    pub(crate) token: String,
    pub(crate) speed: f64,
    pub(crate) body_limit: usize,
    pub(crate) cors_origin: Option<String>,
    pub(crate) read_access: ReadAccess,
    pub(crate) on_interrupt: InterruptPolicy,
    /// The task the worker is running (0 = none), followed through [`Shared::task_changed`]: a
    /// graceful shutdown marks it interrupted.
    pub(crate) running_task: AtomicI64,
    pub(crate) parser: Arc<dyn CommandParser>,
    pub(crate) metrics: Metrics,
    /// Pre-serialized frames for WebSocket clients.
    pub(crate) frames: broadcast::Sender<Arc<str>>,
    pub(crate) snapshot: RwLock<Snapshot>,
    /// The session's e-stop latch, once the worker has built it.
    pub(crate) estop_slot: OnceLock<EStop>,
    /// Id of the running task a client asked to cancel (0 = none).
    pub(crate) cancel_requested: AtomicI64,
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
        if task.status == TaskStatus::Running {
            self.running_task.store(task.id, Ordering::SeqCst);
        } else if task.status.is_finished() {
            let _ = self.running_task.compare_exchange(task.id, 0, Ordering::SeqCst, Ordering::SeqCst);
        }
        if self.frames.receiver_count() > 0 {
            let frame = serde_json::json!({"type": "task", "task": task}).to_string();
            let _ = self.frames.send(frame.into());
        }
    }

    pub(crate) fn wake_worker(&self) {
        let _ = self.wake.lock().unwrap_or_else(|e| e.into_inner()).send(());
    }
}

/// A started server: the database is migrated, the worker runs, [`Server::router`] serves.
pub struct Server {
    shared: Arc<Shared>,
    worker: Option<std::thread::JoinHandle<()>>,
    token_generated: bool,
    interrupted: Vec<i64>,
    requeued: Vec<i64>,
}

const TOKEN_KEY: &str = "api_token";

impl Server {
    /// Connects to the database, applies migrations, recovers interrupted tasks, settles the
    /// token and starts the worker (which builds its executor with `executor`).
    pub async fn start(
        config: ServerConfig,
        executor: ExecutorFactory,
        parser: Arc<dyn CommandParser>,
    ) -> Result<Server, ServerError> {
        if !(config.speed.is_finite() && config.speed > 0.0) {
            return Err(ServerError::Config {
                field: "--speed",
                message: format!("{} is not a positive number", config.speed),
            });
        }
        let db = Db::connect(&config.database_url).await?;
        match Server::start_on(db.clone(), config, executor, parser).await {
            Ok(server) => Ok(server),
            Err(error) => {
                // A failed start leaves no database file behind that it created.
                db.close_and_remove_created().await;
                Err(error)
            }
        }
    }

    async fn start_on(
        db: Db,
        config: ServerConfig,
        executor: ExecutorFactory,
        parser: Arc<dyn CommandParser>,
    ) -> Result<Server, ServerError> {
        let (token, token_generated) = match config.token {
            Some(token) if token.trim().is_empty() => {
                return Err(ServerError::Config { field: "--token", message: "the token is empty".to_owned() });
            }
            Some(token) => (token, false),
            None => match db.setting(TOKEN_KEY).await? {
                Some(token) => (token, false),
                None => {
                    let mut bytes = [0u8; 24];
                    rand::rng().fill_bytes(&mut bytes);
                    let fresh: String = bytes.iter().map(|b| format!("{b:02x}")).collect();
                    let stored = db.setting_or_insert(TOKEN_KEY, &fresh).await?;
                    let generated = stored == fresh;
                    (stored, generated)
                }
            },
        };
        let (interrupted, requeued) = db.recover_interrupted(config.on_interrupt).await?;
        let (wake_tx, wake_rx) = channel();
        let (frames, _) = broadcast::channel(256);
        let shared = Arc::new(Shared {
            db,
            token,
            speed: config.speed,
            body_limit: config.body_limit,
            cors_origin: config.cors_origin,
            read_access: config.read_access,
            on_interrupt: config.on_interrupt,
            running_task: AtomicI64::new(0),
            parser,
            metrics: Metrics::default(),
            frames,
            snapshot: RwLock::new(Snapshot::empty()),
            estop_slot: OnceLock::new(),
            cancel_requested: AtomicI64::new(0),
            shutdown: AtomicBool::new(false),
            wake: Mutex::new(wake_tx),
            queue_gate: tokio::sync::RwLock::new(()),
            generation: AtomicU64::new(0),
            summary_cache: Mutex::new(None),
        });
        let (ready_tx, ready_rx) = tokio::sync::oneshot::channel();
        let worker = crate::worker::spawn(shared.clone(), executor, wake_rx, ready_tx)
            .map_err(|e| ServerError::Worker(format!("the OS refused to start its thread: {e}")))?;
        match ready_rx.await {
            Ok(Ok(())) => {}
            Ok(Err(message)) => return Err(ServerError::World(message)),
            Err(_) => return Err(ServerError::Worker("it ended before the world was built".to_owned())),
        }
        Ok(Server {
            shared,
            worker: Some(worker),
            token_generated,
            interrupted,
            requeued: requeued.iter().map(|t| t.id).collect(),
        })
    }

    /// The HTTP application (every route, middleware included).
    pub fn router(&self) -> axum::Router {
        crate::api::router(self.shared.clone(), axum::Router::new())
    }

    /// The application with `extra` routes mounted under the same middleware (authentication,
    /// latency metrics, panic guard): for extensions, and tests of the middleware itself.
    pub fn router_with(&self, extra: axum::Router<()>) -> axum::Router {
        crate::api::router(self.shared.clone(), extra.with_state(()))
    }

    /// The bearer token POSTs need.
    pub fn token(&self) -> &str {
        &self.shared.token
    }

    /// Whether this start generated (and stored) the token.
    pub fn token_generated(&self) -> bool {
        self.token_generated
    }

    /// Tasks this start found left `running` and marked `interrupted`.
    pub fn interrupted(&self) -> &[i64] {
        &self.interrupted
    }

    /// The queued copies made of them (policy `requeue`).
    pub fn requeued(&self) -> &[i64] {
        &self.requeued
    }

    /// `sqlite` or `postgres`.
    pub fn backend(&self) -> crate::db::Backend {
        self.shared.db.backend()
    }

    /// The SQLite file this start created (it did not exist before).
    pub fn database_created(&self) -> Option<&std::path::Path> {
        self.shared.db.created_file()
    }

    /// Who may read without the token.
    pub fn read_access(&self) -> ReadAccess {
        self.shared.read_access
    }

    /// Stops the worker and waits for it; then the task it was running (halted mid-way) is
    /// marked `interrupted` and, by the restart policy, re-queued for the next start, as a
    /// start after a crash would. Should that write fail, the row stays `running` and the next
    /// start recovers it (the failure is logged on stderr).
    pub async fn shutdown(mut self) -> Stopped {
        self.signal_stop();
        if let Some(worker) = self.worker.take() {
            let _ = tokio::task::spawn_blocking(move || worker.join()).await;
        }
        // The worker has returned, so no `running` frame can follow: this id is final.
        let running = self.shared.running_task.swap(0, Ordering::SeqCst);
        if running == 0 {
            return Stopped::default();
        }
        match self.shared.db.interrupt_on_shutdown(running, self.shared.on_interrupt).await {
            Ok((interrupted, copies)) => {
                for copy in &copies {
                    self.shared.task_changed(copy);
                }
                Stopped { interrupted, requeued: copies.iter().map(|t| t.id).collect() }
            }
            Err(error) => {
                eprintln!("ferrobot-server: shutdown: marking task {running} interrupted: {error}");
                Stopped::default()
            }
        }
    }

    fn signal_stop(&self) {
        self.shared.shutdown.store(true, Ordering::SeqCst);
        self.shared.wake_worker();
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        // Signal only: joining here could block the runtime the worker needs to finish.
        self.signal_stop();
    }
}

/// Serves `router` on `listener` until `shutdown` resolves.
pub async fn serve(
    listener: tokio::net::TcpListener,
    router: axum::Router,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> Result<(), ServerError> {
    let address = listener.local_addr().map(|a| a.to_string()).unwrap_or_default();
    axum::serve(listener, router)
        .with_graceful_shutdown(shutdown)
        .await
        .map_err(|e| ServerError::Io { address, message: e.to_string() })
}
