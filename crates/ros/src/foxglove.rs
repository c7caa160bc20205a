//! A live Foxglove WebSocket stream (the `foxglove.sdk.v1` protocol, first named
//! `foxglove.websocket.v1`: both names are accepted; served by the `foxglove` crate) of ROS 2
//! messages with their `ros2msg` schemas and CDR payloads — what Foxglove, Lichtblick and
//! `@foxglove/ws-protocol` clients open directly — and of JSON channels for what has no ROS
//! message (task status, behavior-tree transitions, safety interventions).
//!
//! Each server has its own `foxglove::Context`, so several can run in one process (tests, a
//! fleet). A channel is created on first use; a message is encoded only while someone
//! subscribes to its channel.

use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};

use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};

use crate::error::{Result, RosError};
use crate::message::Message;

/// A Foxglove WebSocket server and its channels.
pub struct FoxgloveServer {
    context: Arc<Context>,
    handle: Option<WebSocketServerHandle>,
    /// The public port's front door, which also speaks the protocol's first name.
    shim: Option<crate::foxglove_shim::Shim>,
    channels: Mutex<HashMap<String, Arc<RawChannel>>>,
}

impl std::fmt::Debug for FoxgloveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FoxgloveServer").field("port", &self.port()).finish()
    }
}

fn foxglove_error(e: impl std::fmt::Display) -> RosError {
    RosError::Foxglove { message: e.to_string() }
}

impl FoxgloveServer {
    /// Starts a server on `addr` (port 0 picks a free one), named `name` in clients. Clients
    /// may name the protocol `foxglove.sdk.v1` (v1.1), as the Foxglove app does, or
    /// `foxglove.websocket.v1`, as Lichtblick and `@foxglove/ws-protocol` do.
    pub fn start(addr: SocketAddr, name: &str) -> Result<FoxgloveServer> {
        let context = Context::new();
        // The crate's server on a loopback port of its own, behind the front door on `addr`.
        let server = WebSocketServer::new().name(name).bind("127.0.0.1", 0).context(&context);
        // `start_blocking` runs a runtime of its own, which tokio forbids on a thread that is
        // already driving one (the task server's): start it from a thread of its own.
        let handle = std::thread::scope(|s| s.spawn(|| server.start_blocking()).join())
            .map_err(|_| RosError::Foxglove { message: format!("cannot serve on {addr}: the start panicked") })?
            .map_err(|e| RosError::Foxglove { message: format!("cannot serve on {addr}: {e}") })?;
        let inner = SocketAddr::from(([127, 0, 0, 1], handle.port()));
        let shim = crate::foxglove_shim::Shim::start(addr, inner)
            .map_err(|e| RosError::Foxglove { message: format!("cannot serve on {addr}: {e}") })?;
        Ok(FoxgloveServer { context, handle: Some(handle), shim: Some(shim), channels: Mutex::new(HashMap::new()) })
    }

    /// The port it listens on.
    pub fn port(&self) -> u16 {
        self.shim.as_ref().map_or(0, crate::foxglove_shim::Shim::port)
    }

    fn channel(&self, topic: &str, build: impl FnOnce() -> ChannelBuilder) -> Result<Arc<RawChannel>> {
        let mut channels = self.channels.lock().map_err(|_| foxglove_error("a channel table lock was poisoned"))?;
        if let Some(channel) = channels.get(topic) {
            return Ok(channel.clone());
        }
        let channel = build().context(&self.context).build_raw().map_err(foxglove_error)?;
        channels.insert(topic.to_string(), channel.clone());
        Ok(channel)
    }

    /// Whether anyone subscribes to `topic` now (skip the encoding when not).
    pub fn wanted(&self, topic: &str) -> bool {
        self.channels.lock().ok().and_then(|c| c.get(topic).map(|ch| ch.has_sinks())).unwrap_or(false)
    }

    /// Logs a ROS 2 message on `topic` at `log_time_ns` (ns since the Unix epoch, or simulated).
    pub fn log<M: Message>(&self, topic: &str, message: &M, log_time_ns: u64) -> Result<()> {
        let channel = self.channel(topic, || {
            ChannelBuilder::new(topic).message_encoding("cdr").schema(Schema::new(
                M::TYPE_NAME,
                "ros2msg",
                M::definition().into_bytes(),
            ))
        })?;
        if channel.has_sinks() {
            channel.log_with_meta(&message.to_cdr(), PartialMetadata { log_time: Some(log_time_ns) });
        }
        Ok(())
    }

    /// Logs a JSON value on `topic` (schemaless JSON channel).
    pub fn log_json(&self, topic: &str, value: &serde_json::Value, log_time_ns: u64) -> Result<()> {
        let channel = self.channel(topic, || ChannelBuilder::new(topic).message_encoding("json"))?;
        if channel.has_sinks() {
            let bytes = serde_json::to_vec(value).map_err(foxglove_error)?;
            channel.log_with_meta(&bytes, PartialMetadata { log_time: Some(log_time_ns) });
        }
        Ok(())
    }

    /// Declares `topic` now (clients see it advertised before its first message).
    pub fn advertise<M: Message>(&self, topic: &str) -> Result<()> {
        self.channel(topic, || {
            ChannelBuilder::new(topic).message_encoding("cdr").schema(Schema::new(
                M::TYPE_NAME,
                "ros2msg",
                M::definition().into_bytes(),
            ))
        })
        .map(|_| ())
    }

    /// Declares `topic` with a schema of any encoding (`ros2msg`, `jsonschema`, or none) for
    /// messages of `message_encoding` (`cdr`, `json`): what a recording's channel holds, so a
    /// recording or a live task stream is served as it was written.
    pub fn advertise_raw(
        &self,
        topic: &str,
        message_encoding: &str,
        schema: Option<(&str, &str, &[u8])>,
    ) -> Result<()> {
        self.channel(topic, || {
            let builder = ChannelBuilder::new(topic).message_encoding(message_encoding);
            match schema {
                Some((name, encoding, data)) => builder.schema(Schema::new(name, encoding, data.to_vec())),
                None => builder,
            }
        })
        .map(|_| ())
    }

    /// Logs an encoded message on a topic declared with [`FoxgloveServer::advertise_raw`] (an
    /// undeclared topic is an error: its encoding is not known).
    pub fn log_raw(&self, topic: &str, data: &[u8], log_time_ns: u64) -> Result<()> {
        let channel = {
            let channels = self.channels.lock().map_err(|_| foxglove_error("a channel table lock was poisoned"))?;
            channels.get(topic).cloned()
        };
        let channel = channel.ok_or_else(|| foxglove_error(format!("`{topic}` was not advertised")))?;
        if channel.has_sinks() {
            channel.log_with_meta(data, PartialMetadata { log_time: Some(log_time_ns) });
        }
        Ok(())
    }

    /// How many clients are connected.
    pub fn clients(&self) -> usize {
        self.handle.as_ref().map_or(0, |h| h.client_count())
    }
}

impl Drop for FoxgloveServer {
    fn drop(&mut self) {
        self.shim.take();
        if let Some(handle) = self.handle.take() {
            let _ = handle.stop();
        }
    }
}
