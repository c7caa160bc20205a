//! A task's stream live over the Foxglove WebSocket protocol: the same channels, schemas and
//! messages a recording holds (one [`Feed`] builds both), sent as the robot steps, while the
//! robot idles between tasks too. Log times are the wall clock (what a live viewer plots
//! against); the messages' header stamps are simulated time, as in a recording.
//!
//! Foxglove has no latched topics, so the map and the objects are sent again every 2 s and at
//! once when a client connects; a channel nobody subscribes to costs no encoding.

use std::sync::Arc;
use std::time::{Duration, Instant};

use ferrobot_core::robot::Robot;
use ferrobot_ros::FoxgloveServer;
use ferrobot_ros::bridge::Frames;
use ferrobot_task::{Observer, TaskEvent};
use serde_json::Value;

use crate::error::{RecordError, Result};
use crate::write::{Feed, Sink, Topic};

/// How often the map and the objects are sent again for clients that joined since.
const REFRESH: Duration = Duration::from_secs(2);

/// The Foxglove side: each topic's name under the stream's namespace.
struct LiveSink {
    server: Arc<FoxgloveServer>,
    names: Vec<String>,
    /// The first error met (a live stream never fails a task; whoever owns it may report it).
    error: Option<RecordError>,
}

impl Sink for LiveSink {
    fn wants(&self, topic: Topic) -> bool {
        self.server.wanted(&self.names[topic as usize])
    }

    fn write(&mut self, topic: Topic, _t_s: f64, data: &[u8]) {
        let now = ferrobot_ros::wire::system_time_ns().max(0) as u64;
        if let Err(error) = self.server.log_raw(&self.names[topic as usize], data, now)
            && self.error.is_none()
        {
            self.error = Some(RecordError::Write { reason: error.to_string() });
        }
    }
}

/// One robot's live stream on a Foxglove server: `/tf`, `/odom`, `/scan`, `/map`, `/plan` (ROS 2
/// messages, CDR) and `/task/status`, `/bt/transitions`, `/safety/interventions`,
/// `/task/events`, `/objects` (JSON), under `namespace` (`/` for none, `/robot_1` in a fleet).
///
/// ```
/// use std::sync::Arc;
/// use ferrobot_record::LiveStream;
/// let server = Arc::new(ferrobot_ros::FoxgloveServer::start("127.0.0.1:0".parse()?, "doc")?);
/// let robot = ferrobot_core::robot::doc_robot();
/// let mut live = LiveStream::new(server.clone(), "/", &robot)?;
/// live.step(&robot); // nobody subscribes yet: nothing is encoded
/// assert!(live.error().is_none());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct LiveStream {
    sink: LiveSink,
    feed: Feed,
    last_refresh: Option<Instant>,
    clients: usize,
}

impl LiveStream {
    /// Advertises the stream's channels on `server` for `robot` (clients see them at once).
    pub fn new(server: Arc<FoxgloveServer>, namespace: &str, robot: &dyn Robot) -> Result<LiveStream> {
        let prefix = namespace.trim_matches('/');
        let names: Vec<String> = Topic::ALL
            .iter()
            .map(|t| if prefix.is_empty() { t.name().to_string() } else { format!("/{prefix}{}", t.name()) })
            .collect();
        for (topic, name) in Topic::ALL.iter().zip(&names) {
            if !topic.present(robot) {
                continue;
            }
            let (schema, encoding, data) = topic.schema();
            server
                .advertise_raw(name, topic.message_encoding(), Some((schema, encoding, &data)))
                .map_err(|e| RecordError::Write { reason: e.to_string() })?;
        }
        let mut feed = Feed::new(Frames::with_prefix(prefix), robot.time_s());
        // Foxglove has no tf_static: the LiDAR's mount rides along on every tf.
        feed.mount_laser = true;
        Ok(LiveStream { sink: LiveSink { server, names, error: None }, feed, last_refresh: None, clients: 0 })
    }

    /// The robot after a step (a task's or an idle one): tf and odometry, the scan at 10 Hz,
    /// the objects when they changed; the map and objects again every 2 s or for a new client.
    pub fn step(&mut self, robot: &dyn Robot) {
        let clients = self.sink.server.clients();
        let refresh = self.last_refresh.is_none_or(|t| t.elapsed() >= REFRESH) || clients > self.clients;
        self.clients = clients;
        if refresh {
            self.last_refresh = Some(Instant::now());
            self.feed.map(&mut self.sink, robot.scene(), robot.time_s());
            self.feed.all_objects(&mut self.sink, robot.scene(), robot.time_s());
        }
        self.feed.step(&mut self.sink, robot);
    }

    /// A task event on its channel.
    pub fn event(&mut self, event: &TaskEvent) {
        if let Err(error) = self.feed.event(&mut self.sink, event)
            && self.sink.error.is_none()
        {
            self.sink.error = Some(error);
        }
    }

    /// A planned path (world frame, m).
    pub fn path(&mut self, path: &[[f64; 2]]) {
        self.feed.path(&mut self.sink, path);
    }

    /// A task's status on `/task/status` (a JSON object: `status`, `command`, `task_id`, or a
    /// finished task's outcome), stamped with the last step's simulated time.
    pub fn status(&mut self, status: &Value) {
        if self.sink.wants(Topic::Status) {
            let mut status = status.clone();
            if let Value::Object(map) = &mut status {
                map.insert("t_s".into(), serde_json::json!(self.feed.last_time_s));
            }
            let t = self.feed.last_time_s;
            self.sink.write(Topic::Status, t, status.to_string().as_bytes());
        }
    }

    /// The first error met while streaming, if any.
    pub fn error(&self) -> Option<&RecordError> {
        self.sink.error.as_ref()
    }
}

impl Observer for LiveStream {
    fn on_step(&mut self, robot: &dyn Robot) {
        self.step(robot);
    }
    fn on_event(&mut self, event: &TaskEvent) {
        self.event(event);
    }
    fn on_path(&mut self, path: &[[f64; 2]]) {
        self.path(path);
    }
}
