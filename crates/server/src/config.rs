//! How to run a server: the settings [`crate::Server::start`] takes, and who may read.

use crate::db::InterruptPolicy;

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
    /// Where each task's MCAP recording goes; `None` records nothing.
    pub recordings: Option<crate::recording::RecordingConfig>,
    /// Where to serve a live Foxglove WebSocket stream of the robot (tf, odometry, scans, the
    /// map, planned paths and the task layer's events; port 0 picks a free one); `None`: off.
    pub foxglove: Option<std::net::SocketAddr>,
    /// Where the server's own alerts fire (the dashboard's and the WebSocket's `alerts` frames).
    pub alerts: crate::alerts::AlertThresholds,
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
            recordings: None,
            foxglove: None,
            alerts: crate::alerts::AlertThresholds::default(),
        }
    }
}
