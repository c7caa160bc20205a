//! The ferrobot task server: type a command, watch the robot do it, keep every task.
//!
//! An `axum` HTTP API under `/api/v1` (OpenAPI document at `/api/v1/openapi.json`), a WebSocket
//! of live state, a durable queue in SQLite or PostgreSQL (`sqlx`, runtime queries, embedded
//! migrations), one worker thread that runs tasks through `ferrobot-task` on any robot behind ferrobot-core's
//! robot seam (the simulator by default),
//! Prometheus metrics at `/metrics` (with the robot-level signals and alerts of a production
//! monitor: `deploy/prometheus/alerts.yml`, also evaluated live), and the dashboard at `/`.
//!
//! ```
//! use std::sync::Arc;
//! use ferrobot_server::{Server, ServerConfig, SessionExecutor, SessionParser};
//!
//! # tokio::runtime::Builder::new_multi_thread().enable_all().build()?.block_on(async {
//! let config = ServerConfig { database_url: "sqlite::memory:".into(), token: Some("secret".into()), ..ServerConfig::default() };
//! // The robot (here the simulator's default world) is built on the worker thread, which owns
//! // it from then on. Any `ferrobot_core::robot::Robot` will do.
//! let executor = SessionExecutor::factory(Box::new(|| {
//!     let world = ferrobot_sim::home_world(0).map_err(|e| e.to_string())?;
//!     let robot = ferrobot_sim::SimulatedRobot::new(world, 0).map_err(|e| e.to_string())?;
//!     Ok(Box::new(robot) as Box<dyn ferrobot_core::robot::Robot>)
//! }));
//! let server = Server::start(config, executor, Arc::new(SessionParser::new())).await?;
//! assert_eq!(server.token(), "secret");
//! let app = server.router(); // serve it with `ferrobot_server::serve(listener, app, shutdown)`
//! # drop(app);
//! server.shutdown().await;
//! # Ok::<(), Box<dyn std::error::Error>>(()) })?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## The queue
//! `POST /api/v1/tasks` parses the command (a clarification is a 422 and nothing is stored),
//! INSERTs the task as `queued` and commits before the 201 is sent. One worker thread owns the
//! `Session` (and its robot): it claims the oldest queued task in one `UPDATE … RETURNING`
//! (`running`, `started_at`), runs it paced to `speed` simulated seconds per wall second,
//! streams state frames (≈10 Hz), task changes and task events to the WebSocket, and writes the
//! outcome (`succeeded` / `failed` / `cancelled`, reason, times, report). While the e-stop is
//! latched nothing new starts. Between tasks the robot is stepped idle at 10 Hz.
//!
//! ## A fleet
//! [`Server::start_fleet`] drives a [`Fleet`] instead of one robot (`ferrobot serve --fleet N`:
//! one process per robot over ROS 2 / Zenoh, `ferrobot-fleet`'s dispatcher). The fleet worker
//! claims as many of the oldest queued tasks as the fleet has room for (about one per robot),
//! so several run at once while the rest wait, cancellable, in the queue; the dispatcher picks
//! each task's robot. Each task's events show its attempts (which robot, robots lost, back in
//! the queue); its report is the robot's own run. The e-stop stops every robot and holds the
//! queue; `/api/v1/robots` and the WebSocket's frames carry every robot with its state, task and
//! path.
//!
//! ## Restarts
//! A graceful shutdown ([`Server::shutdown`]: Ctrl-C or SIGTERM for `ferrobot serve`) halts the
//! running task and marks it `interrupted` at once. A start marks every task a previous process
//! left `running` (a crash or SIGKILL) as `interrupted`, with `finished_at` and a reason. With
//! [`InterruptPolicy::Requeue`] (the default) either also queues a copy of each, `rerun_of`
//! naming the original, in the same transaction; with [`InterruptPolicy::Fail`] the row stays
//! `interrupted` and nothing is queued. Either way no task disappears.
//!
//! ## The database
//! `sqlite://FILE` creates FILE when it does not exist, unless the URL says `mode=ro` or
//! `mode=rw` (SQLite's "existing database only"); [`Server::database_created`] tells. A file
//! that is not an SQLite database is refused at once ("FILE is not a SQLite database"), and a
//! start that fails removes a database file it created.
//!
//! ## Security
//! POSTs need `Authorization: Bearer <token>` (the scheme word in any case, `bearer` too;
//! compared in constant time; 401 JSON otherwise). With [`ReadAccess::Token`] reads need it too
//! (every GET but the dashboard page, its assets, health, readiness and the OpenAPI document;
//! the WebSocket also takes `?token=`, as browsers cannot give it headers); `ferrobot serve`
//! picks that off loopback unless `--public-read` ([`ReadAccess::for_address`]). The token is
//! the configured one, or one generated on first start and stored in the database's `settings`
//! table. Bodies are JSON objects: a body declared as another `Content-Type` (`text/plain`, a
//! form) gets 415 JSON, one with no `Content-Type` is read as JSON; bodies over the limit
//! (64 KiB by default) get 413 JSON; malformed ones, arrays and other non-objects get 400 JSON
//! naming the problem in JSON terms; unknown fields are errors; commands are 1–1000
//! characters. CORS is off unless an origin is configured; a panicking handler answers 500 JSON.
//!
//! ## Modules, bottom up
//! Each module names only modules above it in this list, so each reads knowing only those
//! (`tests/tests/layers.rs` fails on an import circle): `clock`, `error`, `alerts` (the
//! production monitor's rules and thresholds), `metrics` (the exposition and the monitor's state),
//! `telemetry` (the world as JSON), `route` (what one route is), `runner` (the traits the
//! server runs tasks and parses commands through: [`Executor`], [`CommandParser`]); `db` (the
//! queue); `config`; `session_runner` (those traits on a `ferrobot_task::Session`:
//! [`SessionExecutor`], [`SessionParser`]); `state` (what handlers and the worker share); `body`
//! (the JSON body extractor); `openapi`; `task_worker` (the thread that owns the robot and runs
//! the queue); `fleet_worker` (the thread that owns a [`Fleet`] instead and hands it the queue);
//! `planner` (the AI System Planner's page, catalogue, exports and Run, on ferrobot-sysplan);
//! `api` (the route table and its handlers); `server` (start, router, shutdown);
//! `launch` (`ferrobot serve`); `client` (`ferrobot client`).
#![deny(missing_docs)]

mod alerts;
mod api;
mod body;
mod books_api;
mod client;
mod clock;
mod config;
mod db;
mod error;
mod fleet_worker;
mod gestures;
mod launch;
mod library;
mod metrics;
mod openapi;
mod planner;
mod recording;
mod route;
mod runner;
mod server;
mod session_runner;
mod speech;
mod state;
mod submit;
mod task_worker;
mod telemetry;

pub use alerts::{AlertThresholds, SUCCESS_WINDOW};
pub use client::{BenchConfig, BenchReport, SubmitRequest, bench, submit};
pub use config::{ReadAccess, ServerConfig};
pub use db::{Backend, Db, FinishedTask, InterruptPolicy, Outcome, Task, TaskStatus};
pub use error::ServerError;
pub use launch::{ServeOptions, serve_blocking, serve_blocking_fleet};
pub use recording::RecordingConfig;
pub use runner::{CommandParser, Executor, ExecutorFactory, Fleet, FleetFactory, FleetRobotView, FleetUpdate, Parsed};
pub use server::{Server, Stopped, serve};
pub use session_runner::{RobotFactory, SESSION_TTL, SessionExecutor, SessionParser};
