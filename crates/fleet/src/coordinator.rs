//! The dispatcher on the wire: hears the agents' statuses and results and their liveliness
//! tokens, hands out assignments, notices a robot whose process died and a world that is gone,
//! and keeps the figures of the run (collisions, clearances, failover times).

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;
use std::time::Instant;

use ferrobot_core::Vec2;
use ferrobot_ros::msgs::std_msgs::StringMessage;
use ferrobot_ros::wire::Qos;
use ferrobot_ros::{Context, Node, NodeWatch, Publisher, Subscription};
use ferrobot_task::TaskSpec;
use serde::Serialize;

use crate::contacts::Contacts;
use crate::dispatch::{Dispatcher, FleetEvent, Policy, TaskEntry, TaskState};
use crate::error::Result;
use crate::floor::Floor;
use crate::protocol::{
    AGENT_NODE_PREFIX, ASSIGNMENT_TOPIC, AgentState, AgentStatus, AttemptId, AttemptResult, CONTROL_TOPIC, Control,
    DISPATCHER_NODE, RESULT_TOPIC, STATUS_TOPIC, now_s,
};

/// How often an order not yet carried out (a cancel, the e-stop) is sent again (s).
const CONTROL_RESEND_S: f64 = 0.5;
/// How long a cancel is repeated to a robot that still runs the attempt (s).
const CANCEL_FOR_S: f64 = 10.0;

/// A robot lost and its task handed on.
#[derive(Clone, Debug, Serialize)]
pub struct Failover {
    /// The robot.
    pub robot: String,
    /// When it was killed, if this process killed it (s since the fleet started).
    pub killed_s: Option<f64>,
    /// When its liveliness token vanished here.
    pub lost_s: f64,
    /// The task it held, if any.
    pub task: Option<u32>,
    /// When that task went to another robot.
    pub redispatched_s: Option<f64>,
    /// Kill (or loss) to re-dispatch (s).
    pub latency_s: Option<f64>,
}

/// What a fleet run did.
#[derive(Clone, Debug, Serialize)]
pub struct FleetReport {
    /// The dispatch policy.
    pub policy: Policy,
    /// Robots that took part.
    pub robots: usize,
    /// Tasks given.
    pub tasks: usize,
    /// Tasks done.
    pub succeeded: usize,
    /// Tasks given up.
    pub failed: usize,
    /// Tasks run twice (must be 0).
    pub duplicates: u32,
    /// Attempts handed out in all.
    pub attempts: usize,
    /// From the first assignment to the last task's end (s).
    pub makespan_s: f64,
    /// Times two robots' footprints overlapped (from their statuses, brought to one instant).
    pub collisions: u32,
    /// The smallest gap seen between two robots' footprints (m).
    pub min_clearance_m: f64,
    /// Robots lost and their tasks' re-dispatch.
    pub failovers: Vec<Failover>,
    /// Times a robot waited outside a narrow passage for another.
    pub holds: u32,
    /// Why the run ended early, if it did.
    pub aborted: Option<String>,
    /// Every task with its attempts.
    pub task_history: Vec<TaskEntry>,
    /// Every event.
    pub events: Vec<FleetEvent>,
}

/// The dispatcher's process side.
pub struct Coordinator {
    _node: Node,
    assignments: Publisher<StringMessage>,
    control: Publisher<StringMessage>,
    statuses: Subscription<StringMessage>,
    results: Subscription<StringMessage>,
    watch: NodeWatch,
    dispatcher: Dispatcher,
    start: Instant,
    latest: BTreeMap<String, AgentStatus>,
    /// The publisher (GID) of each robot's latest status, and those of robots seen lost: a
    /// status sent just before its agent died can be heard after the loss, and must not bring
    /// the dead agent back (until its token is seen again: a robot cut off by the network
    /// comes back with the same publisher).
    status_gids: BTreeMap<String, [u8; 16]>,
    dead_gids: BTreeMap<[u8; 16], String>,
    contacts: Contacts,
    world_nodes: BTreeSet<String>,
    world_seen: bool,
    kills: BTreeMap<String, f64>,
    failovers: Vec<Failover>,
    aborted: Option<String>,
    first_assignment_s: Option<f64>,
    holds: u32,
    /// Every attempt's result as its agent sent it.
    results_heard: BTreeMap<AttemptId, AttemptResult>,
    /// Cancels to repeat while their robot still runs the attempt: robot, attempt, reason,
    /// first sent, last sent.
    cancels: Vec<(String, AttemptId, String, f64, f64)>,
    /// The emergency stop as last set (`None`: never pressed), and when it was last sent.
    estop: Option<(bool, f64)>,
}

impl std::fmt::Debug for Coordinator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Coordinator").finish_non_exhaustive()
    }
}

impl Coordinator {
    /// A dispatcher node in `context` over `floor`; `world_nodes` are the world process's
    /// node names (its robots), watched to notice the world is gone.
    pub fn new(context: &Context, floor: Arc<Floor>, policy: Policy, world_nodes: &[String]) -> Result<Coordinator> {
        let node = context.node("/", DISPATCHER_NODE)?;
        let assignments = node.publisher(ASSIGNMENT_TOPIC, Qos::reliable(200))?;
        let control = node.publisher(CONTROL_TOPIC, Qos::reliable(100))?;
        let statuses = node.subscription(STATUS_TOPIC, Qos::reliable(1000))?;
        let results = node.subscription(RESULT_TOPIC, Qos::reliable(200))?;
        let watch = context.watch_nodes()?;
        Ok(Coordinator {
            _node: node,
            assignments,
            control,
            statuses,
            results,
            watch,
            dispatcher: Dispatcher::new(floor, policy),
            start: Instant::now(),
            latest: BTreeMap::new(),
            status_gids: BTreeMap::new(),
            dead_gids: BTreeMap::new(),
            contacts: Contacts::new(),
            world_nodes: world_nodes.iter().cloned().collect(),
            world_seen: false,
            kills: BTreeMap::new(),
            failovers: Vec::new(),
            aborted: None,
            first_assignment_s: None,
            holds: 0,
            results_heard: BTreeMap::new(),
            cancels: Vec::new(),
            estop: None,
        })
    }

    /// Seconds since the coordinator started.
    pub fn elapsed_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// Queues a task (see [`Dispatcher::submit`]).
    pub fn submit(&mut self, command: &str, spec: Option<TaskSpec>, waypoints: Vec<Vec2>) -> u32 {
        let now = self.elapsed_s();
        self.dispatcher.submit(now, command, spec, waypoints)
    }

    /// Queues a task for robot `robot` alone (see [`Dispatcher::submit_for`]).
    pub fn submit_for(&mut self, command: &str, spec: Option<TaskSpec>, waypoints: Vec<Vec2>, robot: &str) -> u32 {
        let now = self.elapsed_s();
        self.dispatcher.submit_for(now, command, spec, waypoints, Some(robot))
    }

    /// Notes that this process killed `robot`'s agent now (for the failover figures).
    pub fn note_kill(&mut self, robot: &str) {
        let now = self.elapsed_s();
        self.kills.insert(robot.to_string(), now);
    }

    /// The dispatcher's state.
    pub fn dispatcher(&self) -> &Dispatcher {
        &self.dispatcher
    }

    /// Whether every task has ended, or the run was aborted.
    pub fn finished(&self) -> bool {
        self.aborted.is_some() || (self.dispatcher.settled() && !self.dispatcher.tasks().is_empty())
    }

    /// The robot running a task now with the smallest name, if any (a kill that must hit a
    /// robot holding a task).
    pub fn busy_robot(&self) -> Option<String> {
        self.dispatcher
            .tasks()
            .iter()
            .filter(|t| t.state == TaskState::Running)
            .filter_map(|t| t.attempts.last().map(|a| a.robot.clone()))
            .min()
    }

    /// Why the run was aborted (the world process is gone, or it was stopped), if it was.
    pub fn aborted(&self) -> Option<&str> {
        self.aborted.as_deref()
    }

    /// Robots alive now.
    pub fn alive(&self) -> usize {
        self.dispatcher.robots().iter().filter(|r| r.1).count()
    }

    /// One round: hear, decide, send. Call it at the agents' control rate.
    pub fn step(&mut self) -> Result<()> {
        let now = self.elapsed_s();
        for event in self.watch.drain() {
            let at = event.at.saturating_duration_since(self.start).as_secs_f64();
            let name = &event.node.node;
            if let Some(robot) = name.strip_prefix(AGENT_NODE_PREFIX) {
                if event.alive {
                    self.dead_gids.retain(|_, r| r != robot);
                    self.dispatcher.robot_joined(at, robot);
                } else {
                    let held: Option<u32> = self
                        .dispatcher
                        .tasks()
                        .iter()
                        .find(|t| {
                            matches!(t.state, TaskState::Assigned | TaskState::Running)
                                && t.attempts.last().is_some_and(|a| a.robot == robot && a.ended_s.is_none())
                        })
                        .map(|t| t.id);
                    self.dispatcher.robot_lost(at, robot, "its liveliness token vanished (process gone)");
                    self.latest.remove(robot);
                    if let Some(gid) = self.status_gids.remove(robot) {
                        self.dead_gids.insert(gid, robot.to_string());
                    }
                    self.failovers.push(Failover {
                        robot: robot.to_string(),
                        killed_s: self.kills.get(robot).copied(),
                        lost_s: at,
                        task: held,
                        redispatched_s: None,
                        latency_s: None,
                    });
                }
            } else if self.world_nodes.contains(name) {
                if event.alive {
                    self.world_seen = true;
                } else if self.world_seen && self.aborted.is_none() {
                    let reason = format!("the world process is gone (its node /{name} left the graph)");
                    self.dispatcher.fail_all(at, &reason);
                    self.aborted = Some(reason);
                }
            }
        }
        for received in self.statuses.drain() {
            if self.dead_gids.contains_key(&received.attachment.gid) {
                continue;
            }
            if let Ok(status) = serde_json::from_str::<AgentStatus>(&received.message.data) {
                self.status_gids.insert(status.robot.clone(), received.attachment.gid);
                let was = self.latest.get(&status.robot).map(|s| s.state);
                if status.state == AgentState::Holding && was != Some(AgentState::Holding) {
                    self.holds += 1;
                }
                self.latest.insert(status.robot.clone(), status.clone());
                self.dispatcher.on_status(now, status);
            }
        }
        for received in self.results.drain() {
            if let Ok(result) = serde_json::from_str::<AttemptResult>(&received.message.data) {
                self.dispatcher.on_result(now, &result);
                self.results_heard.insert(result.id, result);
            }
        }
        self.measure_clearance();
        self.resend_controls(now)?;
        // While the e-stop is pressed nothing new is handed out (every robot is braked).
        if self.aborted.is_some() || self.estop_pressed() {
            return Ok(());
        }
        for assignment in self.dispatcher.tick(now, now_s()) {
            self.first_assignment_s.get_or_insert(now);
            if let Some(f) = self.failovers.iter_mut().find(|f| {
                f.redispatched_s.is_none() && f.task == Some(assignment.id.task) && f.robot != assignment.robot
            }) {
                f.redispatched_s = Some(now);
                f.latency_s = Some(now - f.killed_s.unwrap_or(f.lost_s));
            }
            if let Ok(data) = serde_json::to_string(&assignment) {
                self.assignments.publish(&StringMessage { data })?;
            }
        }
        Ok(())
    }

    /// Calls off task `task` (see [`Dispatcher::cancel`]); the robot running it is told to stop
    /// (again every 0.5 s while its status still shows the attempt).
    pub fn cancel(&mut self, task: u32, reason: &str) -> Result<()> {
        let now = self.elapsed_s();
        if let Some((robot, id)) = self.dispatcher.cancel(now, task, reason) {
            self.send_control(Control {
                robot: Some(robot.clone()),
                cancel: Some(id),
                reason: Some(reason.to_string()),
                estop: None,
            })?;
            self.cancels.push((robot, id, reason.to_string(), now, now));
        }
        Ok(())
    }

    /// Presses (`true`) or releases the emergency stop of every robot. While it is pressed no
    /// task is handed out; the state is sent again every 0.5 s, so an agent that joins later
    /// (or missed it) is stopped too.
    pub fn set_estop(&mut self, pressed: bool) -> Result<()> {
        let now = self.elapsed_s();
        self.estop = Some((pressed, now));
        self.send_control(Control { robot: None, cancel: None, reason: None, estop: Some(pressed) })
    }

    /// Whether the emergency stop is pressed.
    pub fn estop_pressed(&self) -> bool {
        self.estop.is_some_and(|(pressed, _)| pressed)
    }

    /// The result an agent sent for attempt `id`, with its task report.
    pub fn result_of(&self, id: AttemptId) -> Option<&AttemptResult> {
        self.results_heard.get(&id)
    }

    /// The latest status of every robot heard from (and not lost).
    pub fn statuses(&self) -> &BTreeMap<String, AgentStatus> {
        &self.latest
    }

    fn send_control(&mut self, control: Control) -> Result<()> {
        if let Ok(data) = serde_json::to_string(&control) {
            self.control.publish(&StringMessage { data })?;
        }
        Ok(())
    }

    /// Cancels whose robot still runs the attempt, and the e-stop's state, sent again.
    fn resend_controls(&mut self, now: f64) -> Result<()> {
        let latest = &self.latest;
        self.cancels.retain(|(robot, id, _, first, _)| {
            now - first < CANCEL_FOR_S && latest.get(robot).is_none_or(|s| s.running == Some(*id))
        });
        let due: Vec<Control> = self
            .cancels
            .iter_mut()
            .filter(|c| now - c.4 >= CONTROL_RESEND_S)
            .map(|c| {
                c.4 = now;
                Control { robot: Some(c.0.clone()), cancel: Some(c.1), reason: Some(c.2.clone()), estop: None }
            })
            .collect();
        for control in due {
            self.send_control(control)?;
        }
        if let Some((pressed, sent)) = self.estop
            && now - sent >= CONTROL_RESEND_S
        {
            self.estop = Some((pressed, now));
            self.send_control(Control { robot: None, cancel: None, reason: None, estop: Some(pressed) })?;
        }
        Ok(())
    }

    /// Robots' footprints against each other, from their latest statuses moved to one instant.
    fn measure_clearance(&mut self) {
        let t = now_s();
        let placed: Vec<(String, Vec2, f64)> = self
            .latest
            .values()
            .filter(|s| t - s.stamp_s < 0.5)
            .map(|s| {
                let dt = (t - s.stamp_s).max(0.0);
                (s.robot.clone(), Vec2::new(s.pose[0] + s.velocity[0] * dt, s.pose[1] + s.velocity[1] * dt), s.radius_m)
            })
            .collect();
        self.contacts.measure(&placed);
    }

    /// Ends the run: tasks not done fail with `reason`.
    pub fn stop(&mut self, reason: &str) {
        let now = self.elapsed_s();
        if !self.dispatcher.settled() {
            self.dispatcher.fail_all(now, reason);
            self.aborted.get_or_insert_with(|| reason.to_string());
        }
    }

    /// The run's figures so far.
    pub fn report(&self) -> FleetReport {
        let tasks = self.dispatcher.tasks();
        let last_end = tasks.iter().filter_map(|t| t.attempts.last().and_then(|a| a.ended_s)).fold(0.0f64, f64::max);
        FleetReport {
            policy: self.policy(),
            robots: self.dispatcher.robots().len(),
            tasks: tasks.len(),
            succeeded: tasks.iter().filter(|t| t.state == TaskState::Succeeded).count(),
            failed: tasks.iter().filter(|t| t.state == TaskState::Failed).count(),
            duplicates: self.dispatcher.duplicates(),
            attempts: tasks.iter().map(|t| t.attempts.len()).sum(),
            makespan_s: (last_end - self.first_assignment_s.unwrap_or(0.0)).max(0.0),
            collisions: self.contacts.collisions,
            min_clearance_m: if self.contacts.min_clearance_m.is_finite() {
                self.contacts.min_clearance_m
            } else {
                f64::NAN
            },
            failovers: self.failovers.clone(),
            holds: self.holds,
            aborted: self.aborted.clone(),
            task_history: tasks.to_vec(),
            events: self.dispatcher.events().to_vec(),
        }
    }

    fn policy(&self) -> Policy {
        self.dispatcher.policy()
    }
}
