//! The recorder: a task's steps and events as MCAP messages.

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use ferrobot_core::robot::Robot;
use ferrobot_core::scene::Scene;
use ferrobot_core::{Command, Pose2};
use ferrobot_ros::Message;
use ferrobot_ros::bridge::{
    Frames, RobotState, odometry_message, scan_message, scene_occupancy, tf_message, transform_stamped,
};
use ferrobot_ros::msgs::geometry_msgs::PoseStamped;
use ferrobot_ros::msgs::nav_msgs::{OccupancyGrid, Odometry, Path};
use ferrobot_ros::msgs::std_msgs::Header;
use ferrobot_ros::msgs::tf2_msgs::TfMessage;
use ferrobot_task::{Observer, TaskEvent, TaskReport};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::{RecordError, Result};

/// The topics a recording has, in channel order.
pub mod topics {
    /// `tf2_msgs/msg/TFMessage`: `map → odom → base_link` every step.
    pub const TF: &str = "/tf";
    /// `nav_msgs/msg/Odometry` every step.
    pub const ODOM: &str = "/odom";
    /// `sensor_msgs/msg/LaserScan` at 10 Hz.
    pub const SCAN: &str = "/scan";
    /// `nav_msgs/msg/OccupancyGrid` of the scene's static geometry, once at the start.
    pub const MAP: &str = "/map";
    /// `nav_msgs/msg/Path`, each path a skill plans.
    pub const PLAN: &str = "/plan";
    /// JSON: the task's status (`running` at the start, the outcome at the end).
    pub const STATUS: &str = "/task/status";
    /// JSON: behavior-tree node transitions.
    pub const TRANSITIONS: &str = "/bt/transitions";
    /// JSON: the safety monitor's interventions.
    pub const INTERVENTIONS: &str = "/safety/interventions";
    /// JSON: recoveries and progress lines.
    pub const EVENTS: &str = "/task/events";
    /// JSON: the scene's movable objects when one moves or is picked up (at most 10 Hz).
    pub const OBJECTS: &str = "/objects";
    /// `sensor_msgs/msg/JointState` at each observed step, at most 50 Hz, for a robot with joints
    /// (the arm world's UR5).
    pub const JOINT_STATES: &str = "/joint_states";
    /// `geometry_msgs/msg/WrenchStamped` with the joint states: the wrist force/torque reading.
    pub const WRENCH: &str = "/wrench";
}

/// Map resolution of the `/map` channel (m per cell), as `sim ros` publishes it.
const MAP_RESOLUTION_M: f64 = 0.05;
/// Scans are recorded at 10 Hz, as `sim ros` publishes them (TurtleBot3's LDS-01 rate), though
/// the simulator scans every step: they are most of a recording's bytes.
const SCAN_PERIOD_S: f64 = 0.1;
/// `/objects` at most at 10 Hz too: while the robot carries something every step moves it.
const OBJECTS_PERIOD_S: f64 = 0.1;
/// Joint states and wrenches at 50 Hz: the arm world steps at 500 Hz.
const JOINTS_PERIOD_S: f64 = 0.02;

/// The `/objects` message: every movable object's pose, holder and bin.
/// One object as the `/objects` channel has it (keys sorted, as `serde_json` writes a map).
fn object_json(scene: &dyn Scene, robots: &[ferrobot_core::scene::RobotView], i: usize) -> String {
    let o = &scene.objects()[i];
    json!({
        "name": o.name,
        "kind": o.kind,
        "colour": o.colour_name,
        "x": o.pose.x,
        "y": o.pose.y,
        "theta": o.pose.theta,
        "held_by": o.held_by.map(|r| robots.get(r).map_or_else(|| r.to_string(), |v| v.name.clone())),
        "bin": scene.bin_of(i).map(|b| scene.bins()[b].name.clone()),
    })
    .to_string()
}

/// Each object's JSON as last written, with what it was written from (its name, pose and
/// holder; kind, colour and the bins do not change during a run).
type ObjectCache = Vec<(String, Pose2, Option<usize>, String)>;

/// The `/objects` message: `{"objects":[…],"t_s":…}`, byte for byte what `serde_json` writes
/// for that object, with each object's part written again only when it moved or changed
/// hands (JSON for every object at 10 Hz, and each one's bin looked up, was most of what a
/// recording cost per step while the robot carried something).
fn objects_json(scene: &dyn Scene, t: f64, cache: &mut ObjectCache) -> String {
    let objects = scene.objects();
    cache.truncate(objects.len());
    let mut robots = None;
    let mut out = String::from("{\"objects\":[");
    for (i, o) in objects.iter().enumerate() {
        let fresh =
            cache.get(i).is_some_and(|(name, pose, held, _)| *name == o.name && *pose == o.pose && *held == o.held_by);
        if !fresh {
            let robots = robots.get_or_insert_with(|| scene.robots());
            let entry = (o.name.clone(), o.pose, o.held_by, object_json(scene, robots, i));
            if i < cache.len() {
                cache[i] = entry;
            } else {
                cache.push(entry);
            }
        }
        if i > 0 {
            out.push(',');
        }
        out.push_str(&cache[i].3);
    }
    out.push_str("],\"t_s\":");
    out.push_str(&json!(t).to_string());
    out.push('}');
    out
}

/// What the `/map` rasterization reads of a scene: the statics the [`Scene`] shows.
#[derive(Clone, PartialEq)]
struct MapKey {
    name: String,
    bounds: ferrobot_core::shape::Aabb,
    obstacles: Vec<ferrobot_core::scene::Obstacle>,
    static_map: Option<ferrobot_core::GridMap>,
}

/// The last `/map` drawn and what it was drawn from: a bench or a server records task after
/// task in one world, and drawing the map (a clearance query per 5 cm cell) cost more than
/// everything else a recording does per task.
static LAST_MAP: std::sync::Mutex<Option<(MapKey, OccupancyGrid)>> = std::sync::Mutex::new(None);

/// The occupancy grid of `scene`'s statics (as [`scene_occupancy`] draws it), drawn once per
/// world. Walls along the bounds are the one static the scene does not list; they can only
/// touch the outermost ring of cells, so that ring is drawn afresh and must agree before the
/// rest is reused. Only the stamps differ from a drawing of the cached world.
fn occupancy(scene: &dyn Scene, stamp_s: f64) -> OccupancyGrid {
    let key = MapKey {
        name: scene.name().to_owned(),
        bounds: scene.bounds(),
        obstacles: scene.obstacles().to_vec(),
        static_map: scene.static_map().cloned(),
    };
    let mut last = LAST_MAP.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((cached_key, cached)) = last.as_ref()
        && *cached_key == key
        && ring_agrees(scene, &cached.info, &cached.data)
    {
        let mut grid = cached.clone();
        grid.header = Header::at(stamp_s, "map");
        grid.info.map_load_time = ferrobot_ros::msgs::builtin_interfaces::Time::from_secs_f64(stamp_s);
        return grid;
    }
    let grid = scene_occupancy(scene, MAP_RESOLUTION_M, stamp_s);
    *last = Some((key, grid.clone()));
    grid
}

/// Whether the outermost ring of cells in `data` is what `scene` shows now.
fn ring_agrees(scene: &dyn Scene, info: &ferrobot_ros::msgs::nav_msgs::MapMetaData, data: &[i8]) -> bool {
    let (w, h) = (info.width as usize, info.height as usize);
    if w == 0 || h == 0 || data.len() != w * h {
        return false;
    }
    let bounds = scene.bounds();
    let cell = |col: usize, row: usize| {
        let centre = ferrobot_core::Vec2::new(
            bounds.min.x + (col as f64 + 0.5) * MAP_RESOLUTION_M,
            bounds.min.y + (row as f64 + 0.5) * MAP_RESOLUTION_M,
        );
        let drawn = if scene.is_free_of_statics(centre, 0.5 * MAP_RESOLUTION_M) { 0 } else { 100 };
        data[row * w + col] == drawn
    };
    (0..w).all(|c| cell(c, 0) && cell(c, h - 1)) && (0..h).all(|r| cell(0, r) && cell(w - 1, r))
}

/// What a recording was made from: the `ferrobot` metadata record, all a re-run needs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// Who recorded: `task run` (a fresh world, re-runnable) or `serve` (a task of a server's
    /// session, on the world earlier tasks left).
    pub source: String,
    /// The scenario file as given, or empty for the built-in world.
    pub world: String,
    /// The scenario file's text, so a re-run does not depend on the file still being there.
    pub world_yaml: Option<String>,
    /// Seed of the world's noise.
    pub seed: u64,
    /// The command as typed.
    pub command: String,
    /// The task spec it was understood as (JSON), when known.
    pub spec: Option<Value>,
    /// Simulated time limit (s).
    pub time_limit_s: f64,
    /// How Detect saw (`ground_truth`, `camera`, `perception`).
    pub detector: String,
    /// Injected faults, as `--fault` spells them.
    pub faults: Vec<String>,
    /// The server's task id, for `serve` recordings.
    pub task_id: Option<i64>,
}

impl RunInfo {
    /// The metadata record's map (MCAP metadata values are strings; lists and the spec as JSON).
    fn metadata(&self, start_time_s: f64) -> BTreeMap<String, String> {
        let mut map = BTreeMap::new();
        map.insert("ferrobot_version".into(), env!("CARGO_PKG_VERSION").into());
        map.insert("source".into(), self.source.clone());
        map.insert("world".into(), self.world.clone());
        if let Some(yaml) = &self.world_yaml {
            map.insert("world_yaml".into(), yaml.clone());
        }
        map.insert("seed".into(), self.seed.to_string());
        map.insert("command".into(), self.command.clone());
        if let Some(spec) = &self.spec {
            map.insert("spec".into(), spec.to_string());
        }
        map.insert("time_limit_s".into(), json!(self.time_limit_s).to_string());
        map.insert("detector".into(), self.detector.clone());
        map.insert("faults".into(), json!(self.faults).to_string());
        if let Some(id) = self.task_id {
            map.insert("task_id".into(), id.to_string());
        }
        // Log times count from here: simulated time when the task started (s).
        map.insert("start_time_s".into(), json!(start_time_s).to_string());
        map
    }

    /// The run info back from a recording's `ferrobot` metadata record.
    pub fn from_metadata(map: &BTreeMap<String, String>) -> Result<RunInfo> {
        let field = |name: &str| {
            map.get(name).cloned().ok_or_else(|| RecordError::Read {
                reason: format!("the `ferrobot` metadata record has no `{name}`"),
                record: 0,
            })
        };
        let parse = |name: &str, text: String| -> Result<Value> {
            serde_json::from_str(&text).map_err(|e| RecordError::Read {
                reason: format!("the `ferrobot` metadata's `{name}` is not JSON ({e}): {text}"),
                record: 0,
            })
        };
        let seed = field("seed")?;
        Ok(RunInfo {
            source: field("source")?,
            world: field("world")?,
            world_yaml: map.get("world_yaml").cloned(),
            seed: seed.parse().map_err(|_| RecordError::Read {
                reason: format!("the `ferrobot` metadata's seed is not a number: {seed}"),
                record: 0,
            })?,
            command: field("command")?,
            spec: map.get("spec").map(|s| parse("spec", s.clone())).transpose()?,
            time_limit_s: parse("time_limit_s", field("time_limit_s")?)?.as_f64().unwrap_or(300.0),
            detector: field("detector")?,
            faults: serde_json::from_value(parse("faults", field("faults")?)?).unwrap_or_default(),
            task_id: map.get("task_id").and_then(|s| s.parse().ok()),
        })
    }
}

/// How a recorded task ended: the last `/task/status` message and the `ferrobot.outcome`
/// metadata. Simulated quantities only (a report's wall-clock planning time would break
/// byte-identity).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// `succeeded`, `failed` or `cancelled`.
    pub status: String,
    /// Whether every step succeeded.
    pub success: bool,
    /// Why not.
    pub failure_reason: Option<String>,
    /// Simulated time the task took (s).
    pub sim_time_s: f64,
    /// Recoveries and retries that ran.
    pub retries: u32,
    /// Times the safety monitor clamped or vetoed.
    pub safety_interventions: u32,
    /// Commands over a limit that reached the robot (must be 0).
    pub safety_violations: u32,
    /// Distance driven (m).
    pub distance_m: f64,
}

impl Outcome {
    /// A report's outcome; `status` as the server words it.
    pub fn of(report: &TaskReport, status: &str) -> Outcome {
        Outcome {
            status: status.to_string(),
            success: report.success,
            failure_reason: report.failure_reason.clone(),
            sim_time_s: report.sim_time_s,
            retries: report.retries,
            safety_interventions: report.safety_interventions,
            safety_violations: report.safety_violations,
            distance_m: report.distance_m,
        }
    }
}

/// A channel of a task's stream, recorded or live, in [`topics`] order (the order the
/// recording declares their schemas and channels in).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Topic {
    Tf,
    Odom,
    Scan,
    Map,
    Plan,
    Status,
    Transitions,
    Interventions,
    Events,
    Objects,
    JointStates,
    Wrench,
}

impl Topic {
    /// Every topic, in declaration order.
    pub(crate) const ALL: [Topic; TOPICS] = [
        Topic::Tf,
        Topic::Odom,
        Topic::Scan,
        Topic::Map,
        Topic::Plan,
        Topic::Status,
        Topic::Transitions,
        Topic::Interventions,
        Topic::Events,
        Topic::Objects,
        Topic::JointStates,
        Topic::Wrench,
    ];

    /// Whether a stream for `robot` has this topic: every robot has the first ten; joint states
    /// and the wrench only a robot that reports them.
    pub(crate) fn present(self, robot: &dyn Robot) -> bool {
        match self {
            Topic::JointStates => robot.joint_states().is_some(),
            Topic::Wrench => robot.wrench_reading().is_some(),
            _ => true,
        }
    }

    /// The topic's name (see [`topics`]).
    pub(crate) fn name(self) -> &'static str {
        match self {
            Topic::Tf => topics::TF,
            Topic::Odom => topics::ODOM,
            Topic::Scan => topics::SCAN,
            Topic::Map => topics::MAP,
            Topic::Plan => topics::PLAN,
            Topic::Status => topics::STATUS,
            Topic::Transitions => topics::TRANSITIONS,
            Topic::Interventions => topics::INTERVENTIONS,
            Topic::Events => topics::EVENTS,
            Topic::Objects => topics::OBJECTS,
            Topic::JointStates => topics::JOINT_STATES,
            Topic::Wrench => topics::WRENCH,
        }
    }

    /// Its messages' encoding: `cdr` for the ROS 2 messages, `json` for the task layer's.
    pub(crate) fn message_encoding(self) -> &'static str {
        if self < Topic::Status || self >= Topic::JointStates { "cdr" } else { "json" }
    }

    /// Its schema: name, encoding (`ros2msg` or `jsonschema`) and text.
    pub(crate) fn schema(self) -> (&'static str, &'static str, Vec<u8>) {
        use ferrobot_ros::msgs::{geometry_msgs, nav_msgs, sensor_msgs, tf2_msgs};
        fn ros<M: Message>() -> (&'static str, &'static str, Vec<u8>) {
            (M::TYPE_NAME, "ros2msg", M::definition().into_bytes())
        }
        let t = json!({"type": "number", "description": "simulated time (s)"});
        let text = json!({"type": "string"});
        let json = |name, schema: Value| (name, "jsonschema", schema.to_string().into_bytes());
        match self {
            Topic::Tf => ros::<tf2_msgs::TfMessage>(),
            Topic::Odom => ros::<nav_msgs::Odometry>(),
            Topic::Scan => ros::<sensor_msgs::LaserScan>(),
            Topic::Map => ros::<nav_msgs::OccupancyGrid>(),
            Topic::Plan => ros::<nav_msgs::Path>(),
            Topic::JointStates => ros::<sensor_msgs::JointState>(),
            Topic::Wrench => ros::<geometry_msgs::WrenchStamped>(),
            Topic::Status => json(
                "ferrobot.TaskStatus",
                event_schema(&["t_s", "status"], json!({"t_s": t, "status": text, "command": text})),
            ),
            Topic::Transitions => json(
                "ferrobot.Transition",
                event_schema(&["t_s", "node", "from", "to"], json!({"t_s": t, "node": text, "from": text, "to": text})),
            ),
            Topic::Interventions => json(
                "ferrobot.Intervention",
                event_schema(&["t_s", "action", "reason"], json!({"t_s": t, "action": text, "reason": text})),
            ),
            Topic::Events => json(
                "ferrobot.TaskEvent",
                event_schema(
                    &["t_s", "event"],
                    json!({"t_s": t, "event": text, "kind": text, "cause": text, "message": text}),
                ),
            ),
            Topic::Objects => json(
                "ferrobot.Objects",
                event_schema(
                    &["t_s", "objects"],
                    json!({"t_s": t, "objects": {"type": "array", "items": {"type": "object"}}}),
                ),
            ),
        }
    }
}

/// How many topics a stream can have.
pub(crate) const TOPICS: usize = 12;

fn event_schema(required: &[&str], properties: Value) -> Value {
    json!({"type": "object", "required": required, "properties": properties})
}

/// Where a task's messages go: an MCAP file ([`Recorder`]) or a live Foxglove server.
pub(crate) trait Sink {
    /// Whether a message on `topic` would be kept now (a live channel nobody subscribes to
    /// is not: its message need not be built).
    fn wants(&self, topic: Topic) -> bool;
    /// Writes one message stamped with simulated time `t_s`.
    fn write(&mut self, topic: Topic, t_s: f64, data: &[u8]);
}

/// What a task's stream is made of, whoever keeps it: tf and odometry every step, scans at
/// 10 Hz, the objects when they change (at most 10 Hz), events and planned paths as they
/// come. One copy of that logic for the recording and the live stream, so what Foxglove shows
/// live is what the recording holds.
pub(crate) struct Feed {
    frames: Frames,
    /// Whether every tf also carries the LiDAR's mount (`base → laser`, fixed): a live viewer
    /// has no `tf_static` to learn it from.
    pub(crate) mount_laser: bool,
    /// Simulated time of the last step (s).
    pub(crate) last_time_s: f64,
    /// Nothing is stamped before this (the recording's log time 0).
    start_time_s: f64,
    last_scan_stamp_s: Option<f64>,
    /// The objects' poses and holders as last seen (what `/objects` changes on).
    object_state: Vec<(Pose2, Option<usize>)>,
    /// Whether that state changed since `/objects` last was written, and when that was.
    objects_changed: bool,
    last_objects_s: Option<f64>,
    /// Each object's JSON as last written.
    object_json: ObjectCache,
    /// When joint states and the wrench were last written.
    last_joints_s: Option<f64>,
}

impl Feed {
    /// A feed for a task starting at simulated time `start_time_s`.
    pub(crate) fn new(frames: Frames, start_time_s: f64) -> Feed {
        Feed {
            frames,
            mount_laser: false,
            last_time_s: start_time_s,
            start_time_s,
            last_scan_stamp_s: None,
            object_state: Vec::new(),
            objects_changed: false,
            last_objects_s: None,
            object_json: Vec::new(),
            last_joints_s: None,
        }
    }

    /// The robot after a step: tf and odometry always, the scan when there is a new one, the
    /// objects when they changed.
    pub(crate) fn step(&mut self, sink: &mut impl Sink, robot: &dyn Robot) {
        let t = robot.time_s();
        self.last_time_s = t;
        if sink.wants(Topic::Tf) || sink.wants(Topic::Odom) {
            let pose = robot.pose();
            let (odom, mut tf) = self.state_messages(t, pose, robot.velocity());
            if self.mount_laser {
                tf.transforms.push(transform_stamped(t, &self.frames.base, &self.frames.laser, Pose2::default()));
            }
            if sink.wants(Topic::Tf) {
                sink.write(Topic::Tf, t, &tf.to_cdr());
            }
            if sink.wants(Topic::Odom) {
                sink.write(Topic::Odom, t, &odom.to_cdr());
            }
        }
        // Half a step of slack: stamps are sums of steps, not exact multiples of the period.
        let due = |last: f64, stamp: f64| stamp - last >= SCAN_PERIOD_S - 0.5 * robot.step_s();
        // A scan is never stamped after the robot's clock: when the clock is not due, no scan
        // is, and the scan (a copy of every range) need not be asked for.
        if sink.wants(Topic::Scan)
            && self.last_scan_stamp_s.is_none_or(|last| due(last, t))
            && let Some(scan) = robot.last_scan()
            && self.last_scan_stamp_s.is_none_or(|last| due(last, scan.stamp_s))
        {
            self.last_scan_stamp_s = Some(scan.stamp_s);
            let message = scan_message(&scan, &self.frames.laser, SCAN_PERIOD_S.max(robot.step_s()));
            sink.write(Topic::Scan, scan.stamp_s.max(self.start_time_s), &message.to_cdr());
        }
        self.objects(sink, robot.scene(), t);
        self.joints(sink, robot, t);
    }

    /// Joint states and the wrist wrench at 50 Hz, for a robot that reports them.
    fn joints(&mut self, sink: &mut impl Sink, robot: &dyn Robot, t: f64) {
        if self.last_joints_s.is_some_and(|last| t - last < JOINTS_PERIOD_S - 0.5 * robot.step_s()) {
            return;
        }
        let wrench = robot.wrench_reading().map(|(w, frame)| (w, frame.to_owned()));
        self.write_joints(sink, t, robot.joint_states(), wrench);
    }

    /// A frame of a motion the robot ran inside one call (an arm's pick, 30 per simulated
    /// second): its joint states and wrench, so a recording shows the arm moving, not only the
    /// ends of the call.
    pub(crate) fn motion(&mut self, sink: &mut impl Sink, frame: &ferrobot_core::view3d::MotionFrame) {
        if frame.t_s < self.start_time_s {
            return;
        }
        self.write_joints(sink, frame.t_s, frame.joints.clone(), frame.wrench.clone());
    }

    fn write_joints(
        &mut self,
        sink: &mut impl Sink,
        t: f64,
        joints: Option<ferrobot_core::robot::JointStates>,
        wrench: Option<(ferrobot_core::hardware::Wrench, String)>,
    ) {
        let mut wrote = false;
        if sink.wants(Topic::JointStates)
            && let Some(joints) = joints
        {
            let message = ferrobot_ros::msgs::sensor_msgs::JointState {
                header: Header::at(t, ""),
                name: joints.names,
                position: joints.positions,
                velocity: joints.velocities,
                effort: joints.efforts,
            };
            sink.write(Topic::JointStates, t, &message.to_cdr());
            wrote = true;
        }
        if sink.wants(Topic::Wrench)
            && let Some((wrench, frame)) = wrench
        {
            use ferrobot_ros::msgs::geometry_msgs::{Vector3, Wrench, WrenchStamped};
            let v = |a: [f64; 3]| Vector3 { x: a[0], y: a[1], z: a[2] };
            let message = WrenchStamped {
                header: Header::at(t, &frame),
                wrench: Wrench { force: v(wrench.force_n), torque: v(wrench.torque_nm) },
            };
            sink.write(Topic::Wrench, t, &message.to_cdr());
            wrote = true;
        }
        if wrote {
            self.last_joints_s = Some(t);
        }
    }

    /// Odometry and tf as `sim ros` publishes them. The robot seam gives the true pose only,
    /// so odometry is the truth and `map → odom` is the identity.
    fn state_messages(&self, t: f64, pose: Pose2, velocity: Command) -> (Odometry, TfMessage) {
        let state = RobotState { time_s: t, pose, odometry: pose, velocity };
        (odometry_message(&state, &self.frames), tf_message(&state, &self.frames))
    }

    /// The objects when one moved or changed hands, at most at 10 Hz: a change waits for its
    /// turn (and [`Feed::flush_objects`] writes one still waiting). Comparing poses first keeps
    /// the JSON, which asks the scene for each object's bin, off the steps where nothing moved.
    pub(crate) fn objects(&mut self, sink: &mut impl Sink, scene: &dyn Scene, t: f64) {
        let objects = scene.objects();
        let unchanged = objects.len() == self.object_state.len()
            && objects.iter().zip(&self.object_state).all(|(o, (pose, held))| o.pose == *pose && o.held_by == *held);
        if !unchanged {
            self.object_state = objects.iter().map(|o| (o.pose, o.held_by)).collect();
            self.objects_changed = true;
        }
        let due = self.last_objects_s.is_none_or(|last| t - last >= OBJECTS_PERIOD_S - 1e-9);
        if self.objects_changed && due && sink.wants(Topic::Objects) {
            let text = objects_json(scene, t, &mut self.object_json);
            sink.write(Topic::Objects, t, text.as_bytes());
            self.objects_changed = false;
            self.last_objects_s = Some(t);
        }
    }

    /// Writes the objects now when a change is still waiting for its turn.
    pub(crate) fn flush_objects(&mut self, sink: &mut impl Sink, scene: &dyn Scene) {
        if self.objects_changed && sink.wants(Topic::Objects) {
            let text = objects_json(scene, self.last_time_s, &mut self.object_json);
            sink.write(Topic::Objects, self.last_time_s, text.as_bytes());
            self.objects_changed = false;
        }
    }

    /// Writes the objects now, changed or not (a live client that just subscribed needs them).
    pub(crate) fn all_objects(&mut self, sink: &mut impl Sink, scene: &dyn Scene, t: f64) {
        self.objects_changed = true;
        self.last_objects_s = None;
        self.objects(sink, scene, t);
    }

    /// A task event on its channel.
    pub(crate) fn event(&mut self, sink: &mut impl Sink, event: &TaskEvent) -> Result<()> {
        let (topic, t) = match event {
            TaskEvent::Transition { t_s, .. } => (Topic::Transitions, *t_s),
            TaskEvent::Intervention { t_s, .. } => (Topic::Interventions, *t_s),
            TaskEvent::Recovery { t_s, .. } | TaskEvent::Log { t_s, .. } => (Topic::Events, *t_s),
        };
        if !sink.wants(topic) {
            return Ok(());
        }
        let value =
            serde_json::to_value(event).map_err(|e| RecordError::Write { reason: format!("an event as JSON: {e}") })?;
        sink.write(topic, t, value.to_string().as_bytes());
        Ok(())
    }

    /// A planned path (world frame, m), stamped with the last step's time.
    pub(crate) fn path(&mut self, sink: &mut impl Sink, path: &[[f64; 2]]) {
        if !sink.wants(Topic::Plan) {
            return;
        }
        let t = self.last_time_s;
        let header = Header::at(t, &self.frames.map);
        let poses = path
            .iter()
            .enumerate()
            .map(|(i, p)| {
                // Each pose faces the next point, as nav2's planners orient theirs.
                let yaw = match (path.get(i + 1), i.checked_sub(1).map(|j| path[j])) {
                    (Some(q), _) => (q[1] - p[1]).atan2(q[0] - p[0]),
                    (None, Some(q)) => (p[1] - q[1]).atan2(p[0] - q[0]),
                    (None, None) => 0.0,
                };
                PoseStamped {
                    header: header.clone(),
                    pose: ferrobot_ros::msgs::geometry_msgs::Pose::planar(p[0], p[1], yaw),
                }
            })
            .collect();
        let message = Path { header, poses };
        sink.write(Topic::Plan, t, &message.to_cdr());
    }

    /// The map of `scene`'s statics (drawn once per world), stamped `t_s`.
    pub(crate) fn map(&mut self, sink: &mut impl Sink, scene: &dyn Scene, t_s: f64) {
        if sink.wants(Topic::Map) {
            let grid = occupancy(scene, t_s);
            sink.write(Topic::Map, t_s, &grid.to_cdr());
        }
    }
}

/// The MCAP side of a recording: channel ids, sequence numbers, the first write error.
struct McapSink<W: Write + Seek> {
    writer: mcap::Writer<W>,
    /// Channel ids, in [`Topic::ALL`] order (`None`: the robot has no such topic).
    channels: [Option<u16>; TOPICS],
    sequences: [u32; TOPICS],
    /// Simulated time the task started (s): log time 0.
    start_time_s: f64,
    error: Option<RecordError>,
}

impl<W: Write + Seek> McapSink<W> {
    /// Declares every schema, then every channel, in [`Topic::ALL`] order: the topics `robot`
    /// has (a mobile robot's recording is the ten it always had).
    fn declare(w: &mut mcap::Writer<W>, robot: &dyn Robot) -> mcap::McapResult<[Option<u16>; TOPICS]> {
        let none = BTreeMap::new();
        let mut schemas = [None; TOPICS];
        for (i, topic) in Topic::ALL.iter().enumerate() {
            if topic.present(robot) {
                let (name, encoding, data) = topic.schema();
                schemas[i] = Some(w.add_schema(name, encoding, &data)?);
            }
        }
        let mut channels = [None; TOPICS];
        for (i, topic) in Topic::ALL.iter().enumerate() {
            if let Some(schema) = schemas[i] {
                channels[i] = Some(w.add_channel(schema, topic.name(), topic.message_encoding(), &none)?);
            }
        }
        Ok(channels)
    }

    /// Log time of simulated time `t_s`: ns since the task started (never before it).
    fn log_time(&self, t_s: f64) -> u64 {
        ((t_s - self.start_time_s).max(0.0) * 1e9).round() as u64
    }
}

impl<W: Write + Seek> Sink for McapSink<W> {
    fn wants(&self, topic: Topic) -> bool {
        // Everything the robot has is recorded until the first write error; after it nothing is.
        self.error.is_none() && self.channels[topic as usize].is_some()
    }

    fn write(&mut self, topic: Topic, t_s: f64, data: &[u8]) {
        let i = topic as usize;
        let Some(channel_id) = self.channels[i].filter(|_| self.error.is_none()) else { return };
        let log_time = self.log_time(t_s);
        self.sequences[i] += 1;
        let header =
            mcap::records::MessageHeader { channel_id, sequence: self.sequences[i], log_time, publish_time: log_time };
        if let Err(error) = self.writer.write_to_known_channel(&header, data) {
            self.error = Some(RecordError::write(error));
        }
    }
}

/// Records one task as MCAP. Feed it every step and event (it is an [`Observer`]; [`Tee`]
/// puts it beside another), then [`Recorder::finish`]. A write error is kept and returned by
/// `finish`; nothing is written after it.
pub struct Recorder<W: Write + Seek> {
    sink: McapSink<W>,
    feed: Feed,
}

impl<W: Write + Seek> Recorder<W> {
    /// Starts a recording of a task about to run on `robot`: the header, schemas, channels, the
    /// `ferrobot` metadata, the map and a `running` status at log time 0.
    pub fn new(writer: W, info: &RunInfo, robot: &dyn Robot) -> Result<Recorder<W>> {
        let options = mcap::WriteOptions::new()
            .compression(None)
            .profile("ros2")
            .library(concat!("ferrobot-record ", env!("CARGO_PKG_VERSION")));
        let mut w = options.create(writer).map_err(RecordError::write)?;
        let start_time_s = robot.time_s();
        // The metadata before the schemas and channels: a metadata record closes the open chunk,
        // and a chunk of schemas and channels without messages trips indexed readers (Rerun's
        // MCAP importer stops at its empty message index).
        w.write_metadata(&mcap::records::Metadata { name: "ferrobot".into(), metadata: info.metadata(start_time_s) })
            .map_err(RecordError::write)?;
        let channels = McapSink::declare(&mut w, robot).map_err(RecordError::write)?;
        let mut sink = McapSink { writer: w, channels, sequences: [0; TOPICS], start_time_s, error: None };
        let mut feed = Feed::new(Frames::with_prefix(""), start_time_s);
        let status =
            json!({"t_s": start_time_s, "status": "running", "command": info.command, "task_id": info.task_id});
        sink.write(Topic::Status, start_time_s, status.to_string().as_bytes());
        feed.map(&mut sink, robot.scene(), start_time_s);
        feed.objects(&mut sink, robot.scene(), start_time_s);
        match sink.error.take() {
            Some(error) => Err(error),
            None => Ok(Recorder { sink, feed }),
        }
    }

    /// Records the robot after a step: tf and odometry always, the scan when there is a new
    /// one, the objects when they changed.
    pub fn step(&mut self, robot: &dyn Robot) {
        self.feed.step(&mut self.sink, robot);
    }

    /// Records a frame of a motion the robot ran inside one call (joint states and wrench).
    pub fn motion(&mut self, frame: &ferrobot_core::view3d::MotionFrame) {
        self.feed.motion(&mut self.sink, frame);
    }

    /// Records a task event on its channel.
    pub fn event(&mut self, event: &TaskEvent) {
        if let Err(error) = self.feed.event(&mut self.sink, event)
            && self.sink.error.is_none()
        {
            self.sink.error = Some(error);
        }
    }

    /// Records a planned path (world frame, m), stamped with the last step's time.
    pub fn path(&mut self, path: &[[f64; 2]]) {
        self.feed.path(&mut self.sink, path);
    }

    /// Ends the recording of a task that ran on `robot`: the objects as they ended (when a
    /// change is still waiting), the final status, the `ferrobot.outcome` metadata, the summary.
    /// Returns the writer, or the first error met while recording.
    pub fn finish(mut self, robot: &dyn Robot, outcome: &Outcome) -> Result<W> {
        let t = self.feed.last_time_s;
        self.feed.flush_objects(&mut self.sink, robot.scene());
        let mut status = serde_json::to_value(outcome).unwrap_or(Value::Null);
        if let Value::Object(map) = &mut status {
            map.insert("t_s".into(), json!(t));
        }
        self.sink.write(Topic::Status, t, status.to_string().as_bytes());
        if let Some(error) = self.sink.error.take() {
            return Err(error);
        }
        let mut metadata = BTreeMap::new();
        if let Value::Object(map) = serde_json::to_value(outcome).unwrap_or(Value::Null) {
            for (key, value) in map {
                let text = match value {
                    // No failure reason: no entry (MCAP metadata has no null).
                    Value::Null => continue,
                    Value::String(s) => s,
                    other => other.to_string(),
                };
                metadata.insert(key, text);
            }
        }
        let mut writer = self.sink.writer;
        writer
            .write_metadata(&mcap::records::Metadata { name: "ferrobot.outcome".into(), metadata })
            .map_err(RecordError::write)?;
        writer.finish().map_err(RecordError::write)?;
        Ok(writer.into_inner())
    }

    /// The first write error, if one happened (recording stopped there).
    pub fn error(&self) -> Option<&RecordError> {
        self.sink.error.as_ref()
    }
}

impl<W: Write + Seek> Observer for Recorder<W> {
    fn on_step(&mut self, robot: &dyn Robot) {
        self.step(robot);
    }
    fn on_motion(&mut self, frame: &ferrobot_core::view3d::MotionFrame) {
        self.motion(frame);
    }
    fn on_event(&mut self, event: &TaskEvent) {
        self.event(event);
    }
    fn on_path(&mut self, path: &[[f64; 2]]) {
        self.path(path);
    }
}

/// Two observers as one: both see every step, motion frame, event and path; the run is cancelled when
/// either says so.
pub struct Tee<'a>(pub &'a mut dyn Observer, pub &'a mut dyn Observer);

impl Observer for Tee<'_> {
    fn on_step(&mut self, robot: &dyn Robot) {
        self.0.on_step(robot);
        self.1.on_step(robot);
    }
    fn on_motion(&mut self, frame: &ferrobot_core::view3d::MotionFrame) {
        self.0.on_motion(frame);
        self.1.on_motion(frame);
    }
    fn on_event(&mut self, event: &TaskEvent) {
        self.0.on_event(event);
        self.1.on_event(event);
    }
    fn on_path(&mut self, path: &[[f64; 2]]) {
        self.0.on_path(path);
        self.1.on_path(path);
    }
    fn cancelled(&mut self) -> bool {
        // Both are asked (an observer may count polls), then either cancels.
        let a = self.0.cancelled();
        let b = self.1.cancelled();
        a || b
    }
}

#[cfg(test)]
mod tests {
    use ferrobot_core::scene::Scene;
    use ferrobot_ros::Message as _;
    use serde_json::{Value, json};

    /// The `/objects` message as the first version of the recorder built it: one `Value` for
    /// everything, serialized at once.
    fn whole(scene: &dyn Scene, t: f64) -> String {
        let robots = scene.robots();
        let objects: Vec<Value> = scene
            .objects()
            .iter()
            .enumerate()
            .map(|(i, o)| {
                json!({
                    "name": o.name, "kind": o.kind, "colour": o.colour_name,
                    "x": o.pose.x, "y": o.pose.y, "theta": o.pose.theta,
                    "held_by": o.held_by.map(|r| robots.get(r).map_or_else(|| r.to_string(), |v| v.name.clone())),
                    "bin": scene.bin_of(i).map(|b| scene.bins()[b].name.clone()),
                })
            })
            .collect();
        json!({"t_s": t, "objects": objects}).to_string()
    }

    #[test]
    fn the_map_is_drawn_once_per_world_and_a_wall_or_obstacle_changed_draws_it_again() {
        use ferrobot_core::Vec2;
        // Worlds of their own name: no other test shares this cache entry.
        let world = |walls: bool, obstacle: bool| {
            let mut s = ferrobot_sim::Scenario::empty(Vec2::new(0.0, 0.0), Vec2::new(2.0, 1.5));
            s.name = "map-cache-test".into();
            s.walls = walls;
            if !obstacle {
                s.obstacles.clear();
            } else {
                let mut other = ferrobot_sim::home_world(0).unwrap();
                s.obstacles = vec![other.obstacles.remove(0)];
            }
            ferrobot_sim::World::new(s, 0).unwrap()
        };
        let fresh = |w: &ferrobot_sim::World, t: f64| {
            ferrobot_ros::bridge::scene_occupancy(w, super::MAP_RESOLUTION_M, t).to_cdr()
        };
        for (walls, obstacle) in [(true, false), (true, false), (false, false), (false, true), (true, true)] {
            let w = world(walls, obstacle);
            assert_eq!(super::occupancy(&w, 1.5).to_cdr(), fresh(&w, 1.5), "walls {walls}, obstacle {obstacle}");
        }
        let (a, b) = (fresh(&world(true, false), 0.0), fresh(&world(false, false), 0.0));
        assert_ne!(a, b, "the walls show in the outer ring");
    }

    #[test]
    fn the_objects_message_is_byte_for_byte_the_whole_values_as_objects_move_and_change_hands() {
        let mut world = ferrobot_sim::home_world(0).unwrap();
        let mut cache = Vec::new();
        assert!(world.objects.len() >= 3);
        assert_eq!(super::objects_json(&world, 0.0, &mut cache), whole(&world, 0.0));
        world.objects[1].pose.x += 0.123;
        world.objects[2].held_by = Some(0);
        assert_eq!(super::objects_json(&world, 0.05, &mut cache), whole(&world, 0.05));
        assert_eq!(cache[1].1, world.objects[1].pose, "the moved object's part was written again");
        world.objects.pop();
        assert_eq!(super::objects_json(&world, 1.0 / 3.0, &mut cache), whole(&world, 1.0 / 3.0));
        assert_eq!(cache.len(), world.objects.len());
    }
}
