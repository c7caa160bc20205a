//! `ferrobot serve`: the production server (a `ferrobot_task::Session` on the robot the binary
//! hands it: the simulator's default world, a scenario file, a driver) on a socket until Ctrl-C.

use std::net::SocketAddr;
use std::sync::Arc;

use crate::config::{ReadAccess, ServerConfig};
use crate::error::ServerError;
use crate::runner::FleetFactory;
use crate::server::{Server, serve};
use crate::session_runner::{RobotFactory, SessionExecutor, SessionParser};

/// Everything `ferrobot serve` takes.
#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// Where to listen (`127.0.0.1:8080`; port 0 picks a free one).
    pub addr: SocketAddr,
    /// Database, token, speed, CORS, restart policy, read access (see [`ReadAccess::for_address`]).
    pub config: ServerConfig,
}

/// Starts the server on the robot `robot` builds (on the worker thread) and serves until Ctrl-C
/// (or SIGTERM). Prints the address and the dashboard URL (with the token) on stderr as soon as
/// the socket is bound.
pub fn serve_blocking(options: ServeOptions, robot: RobotFactory) -> Result<(), ServerError> {
    serve_robots(options, Robots::One(robot))
}

/// As [`serve_blocking`], with a fleet (built on the fleet worker thread by `fleet`) instead of
/// one robot: see [`Server::start_fleet`].
pub fn serve_blocking_fleet(options: ServeOptions, fleet: FleetFactory) -> Result<(), ServerError> {
    serve_robots(options, Robots::Fleet(fleet))
}

enum Robots {
    One(RobotFactory),
    Fleet(FleetFactory),
}

fn serve_robots(options: ServeOptions, robots: Robots) -> Result<(), ServerError> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .thread_name("ferrobot-server")
        .build()
        .map_err(|e| ServerError::Io { address: options.addr.to_string(), message: e.to_string() })?;
    runtime.block_on(async move {
        // Bind first: a taken port fails the start before the database is touched (and before
        // a new database file is created).
        let listener = tokio::net::TcpListener::bind(options.addr)
            .await
            .map_err(|e| ServerError::Io { address: options.addr.to_string(), message: e.to_string() })?;
        let bound = listener
            .local_addr()
            .map_err(|e| ServerError::Io { address: options.addr.to_string(), message: e.to_string() })?;
        let parser = Arc::new(SessionParser::new());
        let server = match robots {
            Robots::One(robot) => Server::start(options.config.clone(), SessionExecutor::factory(robot), parser).await?,
            Robots::Fleet(fleet) => Server::start_fleet(options.config.clone(), fleet, parser).await?,
        };
        if let Some(file) = server.database_created() {
            eprintln!("ferrobot serve: created the SQLite database {}", file.display());
        }
        if !server.interrupted().is_empty() {
            eprintln!(
                "ferrobot serve: {} task(s) were running when the server last stopped: marked interrupted {:?}, re-queued as {:?}",
                server.interrupted().len(),
                server.interrupted(),
                server.requeued()
            );
        }
        if server.token_generated() {
            eprintln!("ferrobot serve: generated an API token and stored it in the database (use --token or FERROBOT_TOKEN to choose one)");
        }
        eprintln!("ferrobot serve: {} database, listening on http://{bound}", server.backend().name());
        eprintln!("ferrobot serve: {}", read_access_line(server.read_access(), bound));
        eprintln!("ferrobot serve: dashboard http://{bound}/?token={}", server.token());
        let router = server.router();
        serve(listener, router, shutdown_signal()).await?;
        eprintln!("ferrobot serve: stopping");
        let stopped = server.shutdown().await;
        if !stopped.interrupted.is_empty() {
            eprintln!(
                "ferrobot serve: task(s) {:?} were running: marked interrupted, re-queued as {:?} for the next start",
                stopped.interrupted, stopped.requeued
            );
        }
        Ok(())
    })
}

/// The start-up line that says who may read.
fn read_access_line(access: ReadAccess, bound: SocketAddr) -> String {
    match access {
        ReadAccess::Public if bound.ip().is_loopback() => {
            "reads need no token (loopback address: only this machine can connect); POSTs need the token".to_owned()
        }
        ReadAccess::Public => format!(
            "reads need no token (--public-read): anyone who can reach {bound} sees the world and the task history; POSTs need the token"
        ),
        ReadAccess::Token => {
            "reads and POSTs need the token (not a loopback address; --public-read opens reads)".to_owned()
        }
    }
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut signal) => {
                signal.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => {}
        () = terminate => {}
    }
}
