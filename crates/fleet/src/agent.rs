//! One robot's agent process: the task layer driving a robot over ROS 2, with the fleet's
//! traffic layer between its skills and its wheels, taking tasks from the dispatcher.
//!
//! [`FleetRobot`] wraps any [`Robot`] (here a [`RosRobot`]) behind the same seam: skills see the
//! other robots in its scene and command its drive as usual; at every control step it hears
//! the other agents' statuses, lets [`Traffic`] turn the skill's command into one that avoids
//! them (ORCA) and takes narrow passages in turn, and publishes its own status. [`run_agent`]
//! is the process's loop.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ferrobot_core::hardware::{
    Camera, CameraSpec, ColorImage, Command, DriveBase, ForceTorqueSensor, LaserScan, LaserScanner, Manipulator,
    ManipulatorSpec,
};
use ferrobot_core::robot::{Capabilities, Robot, TrafficState};
use ferrobot_core::scene::{Object, RobotView, Scene, SceneData, Thing};
use ferrobot_core::{Pose2, Result as CoreResult, Twist2, Vec2};
use ferrobot_ros::msgs::std_msgs::StringMessage;
use ferrobot_ros::wire::Qos;
use ferrobot_ros::{Context, Node, NodeWatch, Publisher, RosRobot, RosRobotOptions, Subscription};
use ferrobot_task::{EStop, Observer, RunOptions, Session};

use crate::error::Result;
use crate::floor::Floor;
use crate::protocol::{
    ASSIGNMENT_TOPIC, AgentState, AgentStatus, Assignment, AttemptId, AttemptResult, CONTROL_TOPIC, Control,
    DISPATCHER_NODE, RESULT_TOPIC, STATUS_TOPIC, agent_node_name, now_s, thin_path,
};
use crate::traffic::{Neighbour, Traffic};

/// How often an agent publishes its status (s).
pub const STATUS_PERIOD_S: f64 = 0.1;
/// A neighbour not heard from for this long is not avoided any more (s).
const NEIGHBOUR_STALE_S: f64 = 1.0;

/// What the agent shares between its loop and its robot.
#[derive(Debug, Default)]
struct Shared {
    running: Option<AttemptId>,
    finished: Option<AttemptId>,
    done: u32,
    path: Vec<Vec2>,
}

/// The drive as the skills see it: it keeps their command for the traffic layer.
#[derive(Debug)]
struct FleetDrive {
    desired: Command,
    brake: Option<f64>,
    odometry: Pose2,
    velocity: Twist2,
}

impl DriveBase for FleetDrive {
    fn send_velocity(&mut self, twist: &Twist2) -> CoreResult<()> {
        self.desired = Command::new(twist.linear, twist.angular);
        Ok(())
    }
    fn send_command(&mut self, command: &Command) -> CoreResult<()> {
        self.desired = *command;
        Ok(())
    }
    fn odometry(&self) -> CoreResult<Pose2> {
        Ok(self.odometry)
    }
    fn current_velocity(&self) -> CoreResult<Twist2> {
        Ok(self.velocity)
    }
    fn emergency_brake(&mut self, decel_mps2: f64) -> CoreResult<()> {
        self.brake = Some(decel_mps2);
        self.desired = Command::STOP;
        Ok(())
    }
    fn release_brake(&mut self) -> CoreResult<()> {
        self.brake = None;
        Ok(())
    }
}

/// A robot in a fleet: another robot behind the traffic layer (see the module docs).
pub struct FleetRobot {
    inner: Box<dyn Robot>,
    name: String,
    drive: FleetDrive,
    traffic: Traffic,
    scene: SceneData,
    statuses: Subscription<StringMessage>,
    status_out: Publisher<StringMessage>,
    neighbours: HashMap<String, (AgentStatus, Instant)>,
    shared: Arc<Mutex<Shared>>,
    last_status: Option<Instant>,
    holding: bool,
    last_claim: Option<u32>,
}

impl std::fmt::Debug for FleetRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FleetRobot").field("name", &self.name).finish_non_exhaustive()
    }
}

impl FleetRobot {
    /// Wraps `inner` (whose scene's first robot is itself) for the fleet, publishing and
    /// hearing statuses through `node`.
    fn new(
        inner: Box<dyn Robot>,
        node: &Node,
        floor: Arc<Floor>,
        prior: SceneData,
        shared: Arc<Mutex<Shared>>,
    ) -> Result<FleetRobot> {
        let name = inner.name().to_string();
        let statuses = node.subscription(STATUS_TOPIC, Qos::reliable(200))?;
        let status_out = node.publisher(STATUS_TOPIC, Qos::reliable(10))?;
        let mut scene = prior;
        if let Some(map) = inner.scene().static_map() {
            scene.map = Some(map.clone());
        }
        scene.objects = inner.scene().objects().to_vec();
        scene.robots = inner.scene().robots().into_iter().take(1).collect();
        let traffic = Traffic::new(&name, floor, inner.footprint_radius_m(), inner.step_s());
        let pose = inner.pose();
        Ok(FleetRobot {
            name,
            drive: FleetDrive { desired: Command::STOP, brake: None, odometry: pose, velocity: Twist2::new(0.0, 0.0) },
            traffic,
            scene,
            statuses,
            status_out,
            neighbours: HashMap::new(),
            shared,
            last_status: None,
            holding: false,
            last_claim: None,
            inner,
        })
    }

    fn world_velocity(&self) -> Vec2 {
        let v = self.inner.velocity();
        let theta = self.inner.pose().theta;
        Vec2::new(v.vx * theta.cos() - v.vy * theta.sin(), v.vx * theta.sin() + v.vy * theta.cos())
    }

    fn hear(&mut self) {
        for received in self.statuses.drain() {
            let Ok(status) = serde_json::from_str::<AgentStatus>(&received.message.data) else { continue };
            if status.robot != self.name {
                self.neighbours.insert(status.robot.clone(), (status, Instant::now()));
            }
        }
        self.neighbours.retain(|_, (_, at)| at.elapsed().as_secs_f64() < NEIGHBOUR_STALE_S);
    }

    fn publish_status(&mut self) {
        if self.last_status.is_some_and(|t| t.elapsed().as_secs_f64() < STATUS_PERIOD_S) {
            return;
        }
        self.last_status = Some(Instant::now());
        let pose = self.inner.pose();
        let v = self.world_velocity();
        let (running, finished, done, path) = self
            .shared
            .lock()
            .map(|s| (s.running, s.finished, s.done, s.path.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>()))
            .unwrap_or((None, None, 0, Vec::new()));
        let goal = path.last().copied();
        let state = match (running, self.holding) {
            (None, _) => AgentState::Idle,
            (Some(_), true) => AgentState::Holding,
            (Some(_), false) => AgentState::Busy,
        };
        let status = AgentStatus {
            robot: self.name.clone(),
            stamp_s: now_s(),
            pose: [pose.x, pose.y, pose.theta],
            velocity: [v.x, v.y],
            radius_m: self.inner.footprint_radius_m(),
            state,
            running,
            finished,
            claim: self.traffic.claim(),
            goal: if running.is_some() { goal } else { None },
            done,
            path: if running.is_some() { thin_path(&path) } else { Vec::new() },
        };
        if let Ok(data) = serde_json::to_string(&status) {
            // A status lost is replaced 0.1 s later: not worth failing a step for.
            let _ = self.status_out.publish(&StringMessage { data });
        }
    }
}

impl Robot for FleetRobot {
    fn name(&self) -> &str {
        &self.name
    }
    fn capabilities(&self) -> Capabilities {
        self.inner.capabilities()
    }
    fn footprint_radius_m(&self) -> f64 {
        self.inner.footprint_radius_m()
    }
    fn time_s(&self) -> f64 {
        self.inner.time_s()
    }
    fn step_s(&self) -> f64 {
        self.inner.step_s()
    }
    fn step(&mut self) -> CoreResult<()> {
        self.hear();
        let neighbours: Vec<Neighbour> = self
            .neighbours
            .values()
            .map(|(s, _)| Neighbour {
                name: s.robot.clone(),
                position: Vec2::new(s.pose[0], s.pose[1]),
                velocity: Vec2::new(s.velocity[0], s.velocity[1]),
                radius_m: s.radius_m,
                claim: s.claim,
            })
            .collect();
        let (path, running) = self.shared.lock().map(|s| (s.path.clone(), s.running.is_some())).unwrap_or_default();
        let path = if running { path } else { Vec::new() };
        let velocity = self.world_velocity();
        let pose = self.inner.pose();
        let desired = if running || self.drive.brake.is_some() {
            self.drive.desired
        } else {
            let goals: Vec<Vec2> =
                self.neighbours.values().filter_map(|(s, _)| s.goal.map(|g| Vec2::new(g[0], g[1]))).collect();
            self.traffic.make_way(pose, &goals).unwrap_or(self.drive.desired)
        };
        let decision = self.traffic.decide(now_s(), pose, velocity, desired, &path, &neighbours);
        if decision.holding != self.holding || decision.claim.map(|c| c.lane) != self.last_claim {
            // The agent's log: every change of passage claim or hold.
            let others: Vec<String> = neighbours
                .iter()
                .filter_map(|n| n.claim.map(|c| format!("{} claims passage {}", n.name, c.lane)))
                .collect();
            eprintln!(
                "{} at ({:.2}, {:.2}): {}{}",
                self.name,
                pose.x,
                pose.y,
                match (decision.claim, decision.holding) {
                    (_, true) => "waits for a narrow passage".to_string(),
                    (Some(c), false) => format!("claims narrow passage {}", c.lane),
                    (None, false) => "claims no passage".to_string(),
                },
                if others.is_empty() { String::new() } else { format!(" ({})", others.join(", ")) }
            );
            self.last_claim = decision.claim.map(|c| c.lane);
        }
        self.holding = decision.holding;
        if let Some(drive) = self.inner.drive() {
            match self.drive.brake {
                Some(decel) => drive.emergency_brake(decel)?,
                None => {
                    drive.release_brake()?;
                    drive.send_command(&decision.command)?;
                }
            }
        }
        self.inner.step()?;
        if let Some(drive) = self.inner.drive() {
            self.drive.odometry = drive.odometry()?;
            self.drive.velocity = drive.current_velocity()?;
        }
        self.scene.objects.clear();
        self.scene.objects.extend_from_slice(self.inner.scene().objects());
        let mut robots: Vec<RobotView> = self.inner.scene().robots().into_iter().take(1).collect();
        robots.extend(self.neighbours.values().map(|(s, _)| RobotView {
            name: s.robot.clone(),
            pose: Pose2::new(s.pose[0], s.pose[1], s.pose[2]),
            radius_m: s.radius_m,
            velocity: Command::STOP,
            scan: None,
            path: Vec::new(),
        }));
        self.scene.robots = robots;
        self.publish_status();
        Ok(())
    }
    fn pose(&self) -> Pose2 {
        self.inner.pose()
    }
    fn velocity(&self) -> Command {
        self.inner.velocity()
    }
    fn scene(&self) -> &dyn Scene {
        &self.scene
    }
    fn scene_index(&self) -> usize {
        0
    }
    fn in_contact(&self) -> bool {
        self.inner.in_contact()
    }
    fn contacts(&self) -> Vec<Thing> {
        self.inner.contacts()
    }
    fn drive(&mut self) -> Option<&mut dyn DriveBase> {
        Some(&mut self.drive)
    }
    fn laser(&mut self) -> Option<&mut dyn LaserScanner> {
        self.inner.laser()
    }
    fn last_scan(&self) -> Option<LaserScan> {
        self.inner.last_scan()
    }
    fn camera(&mut self) -> Option<&mut dyn Camera> {
        self.inner.camera()
    }
    fn camera_spec(&self) -> Option<CameraSpec> {
        self.inner.camera_spec()
    }
    fn overhead_view(&mut self, spec: CameraSpec) -> CoreResult<ColorImage> {
        self.inner.overhead_view(spec)
    }
    fn manipulator(&mut self) -> Option<&mut dyn Manipulator> {
        self.inner.manipulator()
    }
    fn manipulator_state(&self) -> Option<(ManipulatorSpec, Option<usize>)> {
        self.inner.manipulator_state()
    }
    fn force_torque(&mut self) -> Option<&mut dyn ForceTorqueSensor> {
        self.inner.force_torque()
    }
    fn traffic(&self) -> Option<TrafficState> {
        Some(TrafficState { holding: self.holding })
    }
    fn spawn_obstacle(&mut self, obstacle: Object) -> CoreResult<()> {
        self.inner.spawn_obstacle(obstacle)
    }
}

/// Whether the dispatcher is on the network, from its liveliness token.
struct DispatcherWatch {
    watch: NodeWatch,
    seen: bool,
    gone_since: Option<Instant>,
}

impl DispatcherWatch {
    fn update(&mut self) {
        for event in self.watch.drain() {
            if event.node.node == DISPATCHER_NODE {
                if event.alive {
                    self.seen = true;
                    self.gone_since = None;
                } else {
                    self.gone_since = Some(event.at);
                }
            }
        }
    }

    /// The dispatcher was here and has been gone for `for_s` seconds.
    fn gone(&self, for_s: f64) -> bool {
        self.seen && self.gone_since.is_some_and(|t| t.elapsed().as_secs_f64() >= for_s)
    }
}

/// The dispatcher's orders to this agent: attempts called off, and the emergency stop.
struct Orders {
    control: Subscription<StringMessage>,
    robot: String,
    estop: EStop,
    cancelled: HashMap<AttemptId, String>,
}

impl Orders {
    /// Takes the orders that arrived: a cancel is remembered (an attempt called off before it
    /// started never starts), the e-stop is pressed or released on the session's latch.
    fn update(&mut self) {
        for received in self.control.drain() {
            let Ok(order) = serde_json::from_str::<Control>(&received.message.data) else { continue };
            if order.robot.as_ref().is_some_and(|r| r != &self.robot) {
                continue;
            }
            if let Some(id) = order.cancel {
                self.cancelled.entry(id).or_insert_with(|| order.reason.clone().unwrap_or_else(|| "cancelled".into()));
            }
            match order.estop {
                Some(true) => self.estop.press(),
                Some(false) if self.estop.is_pressed() => self.estop.reset(),
                _ => {}
            }
        }
    }
}

/// What a task's run tells the agent: the path (for the traffic layer's passage claims) and
/// whether to stop (the dispatcher is gone, so the task may already be someone else's).
struct AgentObserver<'a> {
    shared: Arc<Mutex<Shared>>,
    dispatcher: &'a mut DispatcherWatch,
    orders: &'a mut Orders,
    attempt: AttemptId,
}

impl Observer for AgentObserver<'_> {
    fn on_path(&mut self, path: &[[f64; 2]]) {
        if let Ok(mut s) = self.shared.lock() {
            s.path = path.iter().map(|p| Vec2::new(p[0], p[1])).collect();
        }
    }
    fn cancelled(&mut self) -> bool {
        self.dispatcher.update();
        self.orders.update();
        self.dispatcher.gone(1.0) || self.orders.cancelled.contains_key(&self.attempt)
    }
}

/// How an agent reaches its robot and the fleet.
#[derive(Clone, Debug)]
pub struct AgentOptions {
    /// The robot's name (its topics live under `/<name>`).
    pub robot: String,
    /// What the robot knows of the world before it moves: the world file's map, places, bins
    /// and objects.
    pub prior: SceneData,
    /// Footprint radius (m).
    pub radius_m: f64,
    /// Control period (s).
    pub step_s: f64,
    /// The arm, when the robot has one behind `manipulator/command` (picks and places).
    pub manipulator: Option<ManipulatorSpec>,
    /// Stop after this many tasks (`None`: run until killed).
    pub max_tasks: Option<u32>,
}

/// The agent's loop: connects to robot `options.robot` over ROS 2 in `context`, then runs
/// every assignment addressed to it, one at a time, until killed (or `max_tasks`).
pub fn run_agent(context: &Context, options: AgentOptions) -> Result<()> {
    let node = context.node("/", &agent_node_name(&options.robot))?;
    let assignments: Subscription<StringMessage> = node.subscription(ASSIGNMENT_TOPIC, Qos::reliable(200))?;
    let results: Publisher<StringMessage> = node.publisher(RESULT_TOPIC, Qos::reliable(100))?;
    let mut dispatcher = DispatcherWatch { watch: context.watch_nodes()?, seen: false, gone_since: None };
    let mut ros_options = RosRobotOptions::new(&options.robot, &format!("/{}", options.robot));
    ros_options.radius_m = options.radius_m;
    ros_options.step_s = options.step_s;
    ros_options.manipulator = options.manipulator;
    let robot = RosRobot::connect(context, ros_options, options.prior.clone())?;
    let floor = Arc::new(Floor::new(&options.prior, options.radius_m));
    let shared = Arc::new(Mutex::new(Shared::default()));
    let fleet = FleetRobot::new(Box::new(robot), &node, floor, options.prior.clone(), shared.clone())?;
    let mut session = Session::new(Box::new(fleet));
    let mut orders = Orders {
        control: node.subscription(CONTROL_TOPIC, Qos::reliable(100))?,
        robot: options.robot.clone(),
        estop: session.estop(),
        cancelled: HashMap::new(),
    };
    let mut finished: Vec<AttemptId> = Vec::new();
    let mut failing_since: Option<Instant> = None;
    loop {
        dispatcher.update();
        orders.update();
        let next = assignments
            .drain()
            .into_iter()
            .filter_map(|r| serde_json::from_str::<Assignment>(&r.message.data).ok())
            .filter(|a| {
                a.robot == options.robot
                    && !finished.contains(&a.id)
                    && !orders.cancelled.contains_key(&a.id)
                    && a.start_by_s >= now_s()
            })
            .min_by_key(|a| a.id);
        let Some(assignment) = next else {
            match session.step_idle() {
                Ok(()) => failing_since = None,
                Err(e) => {
                    // The robot's process is gone (odometry stopped): keep trying for a while
                    // (it may be restarting), then give up with the reason.
                    let since = *failing_since.get_or_insert_with(Instant::now);
                    if since.elapsed() > Duration::from_secs(10) {
                        return Err(crate::FleetError::Parameter {
                            name: "robot",
                            message: format!("robot {} unreachable for 10 s: {e}", options.robot),
                        });
                    }
                    std::thread::sleep(Duration::from_millis(50));
                }
            }
            continue;
        };
        if let Ok(mut s) = shared.lock() {
            s.running = Some(assignment.id);
            s.path.clear();
        }
        let started = Instant::now();
        let spec = match assignment.spec.clone() {
            Some(spec) => Ok(spec),
            None => session.parse(&assignment.command).map_err(|c| c.error),
        };
        let result = match spec {
            Err(reason) => AttemptResult {
                robot: options.robot.clone(),
                id: assignment.id,
                success: false,
                reason: Some(format!("not understood: {reason}")),
                duration_s: 0.0,
                distance_m: 0.0,
                safety_violations: 0,
                report: None,
            },
            Ok(spec) => {
                let mut observer = AgentObserver {
                    shared: shared.clone(),
                    dispatcher: &mut dispatcher,
                    orders: &mut orders,
                    attempt: assignment.id,
                };
                let report = session.run(&assignment.command, &spec, &RunOptions::default(), &mut observer);
                // Called off by the dispatcher: say so rather than the tree's "cancelled".
                let reason = match orders.cancelled.get(&assignment.id) {
                    Some(why) if !report.success => Some(format!("cancelled: {why}")),
                    _ => report.failure_reason.clone(),
                };
                AttemptResult {
                    robot: options.robot.clone(),
                    id: assignment.id,
                    success: report.success,
                    reason,
                    duration_s: started.elapsed().as_secs_f64(),
                    distance_m: report.distance_m,
                    safety_violations: report.safety_violations,
                    report: Some(report),
                }
            }
        };
        finished.push(assignment.id);
        if let Ok(mut s) = shared.lock() {
            s.running = None;
            s.finished = Some(assignment.id);
            s.done += 1;
            s.path.clear();
        }
        if let Ok(data) = serde_json::to_string(&result) {
            results.publish(&StringMessage { data })?;
        }
        if options.max_tasks.is_some_and(|m| finished.len() as u32 >= m) {
            return Ok(());
        }
    }
}
