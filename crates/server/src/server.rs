//! The running server: start (database, token, recovery, the worker thread), the router, and
//! graceful shutdown.

use std::collections::BTreeSet;
use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU64, Ordering};
use std::sync::mpsc::channel;
use std::sync::{Arc, Mutex, OnceLock, RwLock};

use rand::RngCore as _;
use tokio::sync::broadcast;

use crate::config::{ReadAccess, ServerConfig};
use crate::db::{Backend, Db};
use crate::error::ServerError;
use crate::metrics::Metrics;
use crate::runner::{CommandParser, ExecutorFactory, FleetFactory};
use crate::state::{Shared, Snapshot};

/// What the worker thread drives: one robot, or a fleet.
enum Robots {
    One(ExecutorFactory),
    Fleet(FleetFactory),
}

/// What a graceful [`Server::shutdown`] did with the task that was running.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Stopped {
    /// The tasks that were running, now `interrupted` (empty when none ran).
    pub interrupted: Vec<i64>,
    /// Their queued copies (policy `requeue`), which the next start runs.
    pub requeued: Vec<i64>,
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
        Server::start_with(config, Robots::One(executor), parser).await
    }

    /// As [`Server::start`], with a fleet instead of one robot: the worker hands queued tasks
    /// to `fleet` as it has room for them, and several run at once, on robots of its choosing.
    /// `speed` does not apply (a fleet runs in real time).
    pub async fn start_fleet(
        config: ServerConfig,
        fleet: FleetFactory,
        parser: Arc<dyn CommandParser>,
    ) -> Result<Server, ServerError> {
        Server::start_with(config, Robots::Fleet(fleet), parser).await
    }

    async fn start_with(
        config: ServerConfig,
        robots: Robots,
        parser: Arc<dyn CommandParser>,
    ) -> Result<Server, ServerError> {
        if !(config.speed.is_finite() && config.speed > 0.0) {
            return Err(ServerError::Config {
                field: "--speed",
                message: format!("{} is not a positive number", config.speed),
            });
        }
        let db = Db::connect(&config.database_url).await?;
        match Server::start_on(db.clone(), config, robots, parser).await {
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
        robots: Robots,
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
        let foxglove = match config.foxglove {
            Some(address) => {
                Some(Arc::new(ferrobot_record::FoxgloveServer::start(address, "ferrobot serve").map_err(|e| {
                    ServerError::Io { address: format!("--foxglove {address}"), message: e.to_string() }
                })?))
            }
            None => None,
        };
        let (interrupted, requeued) = db.recover_interrupted(config.on_interrupt).await?;
        let library = Arc::new(crate::library::Library::open(&db).await?);
        let (wake_tx, wake_rx) = channel();
        let (frames, _) = broadcast::channel(256);
        let shared = Arc::new(Shared {
            db,
            library,
            token,
            speed: config.speed,
            body_limit: config.body_limit,
            cors_origin: config.cors_origin,
            read_access: config.read_access,
            on_interrupt: config.on_interrupt,
            recordings: config.recordings,
            foxglove,
            alert_thresholds: config.alerts,
            running_tasks: Mutex::new(BTreeSet::new()),
            parser,
            metrics: Metrics::default(),
            frames,
            snapshot: RwLock::new(Snapshot::empty()),
            estop_slot: OnceLock::new(),
            cancel_requested: AtomicI64::new(0),
            running_task: AtomicI64::new(0),
            camera_demand: Mutex::new(None),
            fleet_cancels: matches!(robots, Robots::Fleet(_)).then(|| Mutex::new(Vec::new())),
            shutdown: AtomicBool::new(false),
            wake: Mutex::new(wake_tx),
            queue_gate: tokio::sync::RwLock::new(()),
            generation: AtomicU64::new(0),
            summary_cache: Mutex::new(None),
        });
        let (ready_tx, ready_rx) = tokio::sync::oneshot::channel();
        let worker = match robots {
            Robots::One(executor) => crate::task_worker::spawn(shared.clone(), executor, wake_rx, ready_tx),
            Robots::Fleet(fleet) => crate::fleet_worker::spawn(shared.clone(), fleet, wake_rx, ready_tx),
        }
        .map_err(|e| ServerError::Worker(format!("the OS refused to start its thread: {e}")))?;
        match ready_rx.await {
            Ok(Ok(())) => {}
            Ok(Err(message)) => return Err(ServerError::World(message)),
            Err(_) => return Err(ServerError::Worker("it ended before the world was built".to_owned())),
        }
        spawn_monitor(Arc::downgrade(&shared));
        crate::library::Library::load_model_in_background(&shared.library, shared.db.clone());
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

    /// The port of the live Foxglove stream, when the server serves one.
    pub fn foxglove_port(&self) -> Option<u16> {
        self.shared.foxglove.as_ref().map(|f| f.port())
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
    pub fn backend(&self) -> Backend {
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

    /// Stops the worker and waits for it; then the tasks it was running (halted mid-way) are
    /// marked `interrupted` and, by the restart policy, re-queued for the next start, as a
    /// start after a crash would. Should that write fail, the row stays `running` and the next
    /// start recovers it (the failure is logged on stderr).
    pub async fn shutdown(mut self) -> Stopped {
        self.signal_stop();
        if let Some(worker) = self.worker.take() {
            let _ = tokio::task::spawn_blocking(move || worker.join()).await;
        }
        // The worker has returned, so no `running` frame can follow: these ids are final.
        let running = std::mem::take(&mut *self.shared.running_tasks.lock().unwrap_or_else(|e| e.into_inner()));
        let mut stopped = Stopped::default();
        for id in running {
            match self.shared.db.interrupt_on_shutdown(id, self.shared.on_interrupt).await {
                Ok((interrupted, copies)) => {
                    for copy in &copies {
                        self.shared.task_changed(copy);
                    }
                    stopped.interrupted.extend(interrupted);
                    stopped.requeued.extend(copies.iter().map(|t| t.id));
                }
                Err(error) => eprintln!("ferrobot-server: shutdown: marking task {id} interrupted: {error}"),
            }
        }
        stopped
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

/// Samples the process and evaluates the alerts once a second until shutdown, on the runtime
/// rather than the worker: a worker stuck in a long plan must not stop the monitor. It holds
/// the state weakly, so that it keeps no database open after the server is gone.
fn spawn_monitor(shared: std::sync::Weak<Shared>) {
    tokio::spawn(async move {
        let mut tick = tokio::time::interval(std::time::Duration::from_secs(1));
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            tick.tick().await;
            let Some(shared) = shared.upgrade() else { return };
            if shared.shutdown.load(Ordering::SeqCst) {
                return;
            }
            shared.metrics.sample_process();
            shared.evaluate_alerts();
        }
    });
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
