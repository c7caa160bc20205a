//! The dispatcher's book-keeping, free of any wire: the queue, the robots, who runs which
//! attempt of which task, and the choice of who takes what.
//!
//! **Policy.** A task waits in the queue until a robot is free. Whenever robots are free
//! (a robot finished, joined, or a task arrived), the dispatcher matches the free robots with
//! the oldest queued tasks — as many as the fleet has robots, so a freed robot can take the
//! task that suits it instead of whatever is oldest — by minimum total cost (Hungarian), the
//! cost being the travel time from the robot to the task's first place and through its
//! places, less a quarter of the time the task has waited (so a task far from everyone is not
//! passed over for ever). [`Policy::Greedy`] is the baseline: the oldest task to the nearest
//! free robot. Open-RMF's dispatcher instead asks every robot for a bid (its estimated finish
//! time) and takes the best; with a central queue and costs computed from one shared floor
//! plan the bids are the same numbers, without the round trip per task, so the central
//! matching is chosen here; `ferrobot bench fleet` measures it against greedy.
//!
//! **Exactly once.** An attempt is handed to one robot with a start deadline; the robot
//! acknowledges it by reporting it in its status; the dispatcher gives the task to another
//! robot (a new attempt) only when the robot is gone (its liveliness token vanished), failed
//! it, or let the deadline pass without starting. A success reported for a task already done
//! counts as a duplicate run (the figure `duplicates` that must stay 0).

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use ferrobot_core::Vec2;
use ferrobot_core::scene::Scene;
use ferrobot_swarm::{CostMatrix, hungarian};
use ferrobot_task::{Location, Step, TaskSpec};
use serde::Serialize;

use crate::floor::{DistanceField, Floor};
use crate::protocol::{AgentState, AgentStatus, Assignment, AttemptId, AttemptResult};

/// Speed the costs assume (m/s): the TurtleBot3's cruise.
pub const PLANNING_SPEED_MPS: f64 = 0.22;
/// How long a robot has to start an attempt it was handed (s).
pub const START_WINDOW_S: f64 = 3.0;
/// How many attempts of a task may fail before it fails for good. Attempts cut short because
/// their robot was lost do not count: a fleet whose robots keep dying still gets its tasks done
/// as long as some robot lives.
pub const MAX_ATTEMPTS: u32 = 3;
/// An assignment not acknowledged is sent again after this long (s).
const RESEND_S: f64 = 0.5;
/// Weight of waiting time against travel time in the matching's costs.
const AGING: f64 = 0.25;

/// How free robots and queued tasks are matched.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Policy {
    /// Minimum total cost over the free robots and the oldest tasks (see the module docs).
    Hungarian,
    /// The oldest task to the nearest free robot.
    Greedy,
}

impl std::str::FromStr for Policy {
    type Err = String;
    fn from_str(s: &str) -> Result<Policy, String> {
        match s {
            "hungarian" => Ok(Policy::Hungarian),
            "greedy" => Ok(Policy::Greedy),
            other => Err(format!("unknown dispatch policy `{other}` (choose hungarian or greedy)")),
        }
    }
}

/// Where a task stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskState {
    /// Waiting for a robot.
    Queued,
    /// Handed to a robot that has not yet said it started.
    Assigned,
    /// Running on a robot.
    Running,
    /// Done.
    Succeeded,
    /// Given up: every attempt failed, or the fleet stopped.
    Failed,
    /// Called off by whoever submitted it.
    Cancelled,
}

impl TaskState {
    /// Whether the task has ended (succeeded, failed for good or cancelled).
    pub fn is_settled(self) -> bool {
        matches!(self, TaskState::Succeeded | TaskState::Failed | TaskState::Cancelled)
    }
}

/// One attempt of a task, for the history.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AttemptRecord {
    /// Its number (from 1).
    pub attempt: u32,
    /// The robot it went to.
    pub robot: String,
    /// When it was handed out (s since the fleet started).
    pub assigned_s: f64,
    /// When the robot said it started.
    pub started_s: Option<f64>,
    /// When it ended.
    pub ended_s: Option<f64>,
    /// `succeeded`, or why not.
    pub outcome: Option<String>,
    /// It ended because its robot was lost (not the task's doing: it does not count towards
    /// [`MAX_ATTEMPTS`]).
    pub robot_lost: bool,
}

/// A task the fleet was given.
#[derive(Clone, Debug, Serialize)]
pub struct TaskEntry {
    /// Its number.
    pub id: u32,
    /// As the person said it.
    pub command: String,
    /// Parsed, when the submitter parsed it.
    #[serde(skip)]
    pub spec: Option<TaskSpec>,
    /// The places it drives through, in order (m).
    pub waypoints: Vec<[f64; 2]>,
    /// The robot it must run on, when it was asked of one robot (a direct request).
    pub robot: Option<String>,
    /// Where it stands.
    pub state: TaskState,
    /// When it was queued (s since the fleet started).
    pub queued_s: f64,
    /// Every attempt, in order.
    pub attempts: Vec<AttemptRecord>,
}

/// A robot as the dispatcher knows it.
#[derive(Clone, Debug)]
struct RobotEntry {
    alive: bool,
    status: Option<AgentStatus>,
    /// Handed out, not yet acknowledged: the attempt, when last sent, its deadline.
    pending: Option<(AttemptId, f64, f64)>,
    running: Option<AttemptId>,
}

/// Something that happened, for the fleet's log and the failover figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FleetEvent {
    /// When (s since the fleet started).
    pub at_s: f64,
    /// What, as a sentence.
    pub what: String,
    /// The task it concerns.
    pub task: Option<u32>,
    /// The robot it concerns.
    pub robot: Option<String>,
    /// Its kind: `assigned`, `started`, `succeeded`, `failed`, `requeued`, `robot_lost`,
    /// `robot_joined`, `duplicate`, `cancelled`.
    pub kind: &'static str,
}

/// The dispatcher's state.
#[derive(Debug)]
pub struct Dispatcher {
    policy: Policy,
    floor: Arc<Floor>,
    tasks: Vec<TaskEntry>,
    robots: BTreeMap<String, RobotEntry>,
    fields: HashMap<(i64, i64), Option<DistanceField>>,
    events: Vec<FleetEvent>,
    duplicates: u32,
}

/// The places a task drives through, from its spec and the scene (objects, bins, named
/// places): what the dispatcher's travel costs are measured over. Steps it cannot place (a
/// search, "all the …") add none.
pub fn waypoints_of(spec: &TaskSpec, scene: &dyn Scene) -> Vec<Vec2> {
    let place = |target: &Location| -> Option<Vec2> {
        match target {
            Location::Point { x, y } => Some(Vec2::new(*x, *y)),
            Location::Place { name } => scene.line_graph().nodes.iter().find(|n| &n.name == name).map(|n| n.position),
            Location::Bin { name, colour } => scene
                .bins()
                .iter()
                .find(|b| {
                    name.as_ref().is_some_and(|n| &b.name == n)
                        || colour.as_ref().is_some_and(|c| b.colour_name.as_deref() == Some(c.as_str()))
                })
                .map(|b| Vec2::new(b.pose.x, b.pose.y)),
            Location::Dock => scene.line_graph().nodes.iter().find(|n| n.name == "dock").map(|n| n.position),
            _ => None,
        }
    };
    let object = |q: &ferrobot_task::ObjectQuery| -> Option<Vec2> {
        let matches: Vec<_> = scene
            .objects()
            .iter()
            .filter(|o| {
                q.name.as_ref().is_none_or(|n| &o.name == n)
                    && q.colour.as_ref().is_none_or(|c| o.colour_name.as_deref() == Some(c.as_str()))
                    && q.kind.as_ref().is_none_or(|k| &o.kind == k)
            })
            .collect();
        (matches.len() == 1).then(|| Vec2::new(matches[0].pose.x, matches[0].pose.y))
    };
    let mut out = Vec::new();
    for step in &spec.steps {
        match step {
            Step::Navigate { target } | Step::FollowLine { target } => out.extend(place(target)),
            Step::Pick { object: q } => out.extend(object(q)),
            Step::Place { object: q, target } => {
                out.extend(q.as_ref().and_then(object));
                out.extend(place(target));
            }
            Step::Bring { object: q, target } => {
                out.extend(object(q));
                out.extend(place(target));
            }
            Step::Charge => out.extend(place(&Location::Dock)),
            _ => {}
        }
    }
    out
}

impl Dispatcher {
    /// A dispatcher over `floor` with `policy`.
    pub fn new(floor: Arc<Floor>, policy: Policy) -> Dispatcher {
        Dispatcher {
            policy,
            floor,
            tasks: Vec::new(),
            robots: BTreeMap::new(),
            fields: HashMap::new(),
            events: Vec::new(),
            duplicates: 0,
        }
    }

    fn log(&mut self, at_s: f64, kind: &'static str, task: Option<u32>, robot: Option<&str>, what: String) {
        self.events.push(FleetEvent { at_s, what, task, robot: robot.map(str::to_string), kind });
    }

    /// Queues a task; returns its number (the acknowledgement: from here on it is never lost).
    pub fn submit(&mut self, now_s: f64, command: &str, spec: Option<TaskSpec>, waypoints: Vec<Vec2>) -> u32 {
        self.submit_for(now_s, command, spec, waypoints, None)
    }

    /// Queues a task for one robot (`None`: whichever the matching picks); returns its number.
    pub fn submit_for(
        &mut self,
        now_s: f64,
        command: &str,
        spec: Option<TaskSpec>,
        waypoints: Vec<Vec2>,
        robot: Option<&str>,
    ) -> u32 {
        let id = self.tasks.len() as u32;
        self.tasks.push(TaskEntry {
            id,
            command: command.to_string(),
            spec,
            waypoints: waypoints.iter().map(|p| [p.x, p.y]).collect(),
            robot: robot.map(str::to_string),
            state: TaskState::Queued,
            queued_s: now_s,
            attempts: Vec::new(),
        });
        id
    }

    /// The matching policy.
    pub fn policy(&self) -> Policy {
        self.policy
    }

    /// Every task, in the order given.
    pub fn tasks(&self) -> &[TaskEntry] {
        &self.tasks
    }

    /// What happened, in order.
    pub fn events(&self) -> &[FleetEvent] {
        &self.events
    }

    /// Successes reported for tasks already done (a task run twice): must be 0.
    pub fn duplicates(&self) -> u32 {
        self.duplicates
    }

    /// The robots known, with whether each is alive.
    pub fn robots(&self) -> Vec<(String, bool, Option<AgentStatus>)> {
        self.robots.iter().map(|(n, r)| (n.clone(), r.alive, r.status.clone())).collect()
    }

    /// Whether every task has succeeded or failed for good.
    pub fn settled(&self) -> bool {
        self.tasks.iter().all(|t| t.state.is_settled())
    }

    /// A robot's agent is on the network (its liveliness token appeared).
    pub fn robot_joined(&mut self, now_s: f64, name: &str) {
        let entry = self.robots.entry(name.to_string()).or_insert(RobotEntry {
            alive: false,
            status: None,
            pending: None,
            running: None,
        });
        if !entry.alive {
            entry.alive = true;
            entry.status = None;
            self.log(now_s, "robot_joined", None, Some(name), format!("{name} joined"));
        }
    }

    /// Ends attempt `id` of its task with `outcome`; requeues the task unless it succeeded
    /// or has had its attempts (`robot_lost`: the attempt ended with its robot).
    fn end_attempt(&mut self, now_s: f64, id: AttemptId, success: bool, robot_lost: bool, outcome: String) {
        let Some(task) = self.tasks.get_mut(id.task as usize) else { return };
        let Some(record) = task.attempts.iter_mut().find(|a| a.attempt == id.attempt) else { return };
        if record.ended_s.is_some() {
            return;
        }
        record.ended_s = Some(now_s);
        record.outcome = Some(outcome.clone());
        record.robot_lost = robot_lost;
        let robot = record.robot.clone();
        let failed = task.attempts.iter().filter(|a| a.ended_s.is_some() && !a.robot_lost).count() as u32;
        if success {
            task.state = TaskState::Succeeded;
            self.log(now_s, "succeeded", Some(id.task), Some(&robot), format!("task {} done by {robot}", id.task));
        } else if failed >= MAX_ATTEMPTS {
            task.state = TaskState::Failed;
            self.log(
                now_s,
                "failed",
                Some(id.task),
                Some(&robot),
                format!("task {} failed for good after {} attempts: {outcome}", id.task, MAX_ATTEMPTS),
            );
        } else {
            task.state = TaskState::Queued;
            self.log(
                now_s,
                "requeued",
                Some(id.task),
                Some(&robot),
                format!("task {} back in the queue: {outcome}", id.task),
            );
        }
    }

    /// A robot's agent is gone (its liveliness token vanished): what it was running goes
    /// back to the queue.
    pub fn robot_lost(&mut self, now_s: f64, name: &str, reason: &str) {
        let Some(entry) = self.robots.get_mut(name) else { return };
        if !entry.alive {
            return;
        }
        entry.alive = false;
        let held: Vec<AttemptId> = entry.running.take().into_iter().chain(entry.pending.take().map(|p| p.0)).collect();
        self.log(now_s, "robot_lost", None, Some(name), format!("{name} lost: {reason}"));
        for id in held {
            self.end_attempt(now_s, id, false, true, format!("robot {name} lost: {reason}"));
        }
    }

    /// An agent's status arrived.
    pub fn on_status(&mut self, now_s: f64, status: AgentStatus) {
        let name = status.robot.clone();
        if !self.robots.get(&name).is_some_and(|r| r.alive) {
            // A status before the token (or after a restart): the agent is there.
            self.robot_joined(now_s, &name);
        }
        let Some(entry) = self.robots.get_mut(&name) else { return };
        let mut started = None;
        if let Some((pending, ..)) = entry.pending
            && status.running == Some(pending)
        {
            entry.pending = None;
            entry.running = Some(pending);
            started = Some(pending);
        }
        // A robot that reports idle while the dispatcher thinks it runs something, and has
        // not finished it, lost it (its agent restarted): the attempt ends.
        let lost = match entry.running {
            Some(running)
                if status.state == AgentState::Idle && status.running.is_none() && status.finished != Some(running) =>
            {
                entry.running = None;
                Some(running)
            }
            _ => None,
        };
        entry.status = Some(status);
        if let Some(id) = started
            && let Some(task) = self.tasks.get_mut(id.task as usize)
            && !task.state.is_settled()
        {
            task.state = TaskState::Running;
            if let Some(a) = task.attempts.iter_mut().find(|a| a.attempt == id.attempt) {
                a.started_s = Some(now_s);
            }
            self.log(now_s, "started", Some(id.task), Some(&name), format!("{name} started task {}", id.task));
        }
        if let Some(id) = lost {
            self.end_attempt(now_s, id, false, true, format!("robot {name} reported idle without finishing it"));
        }
    }

    /// An agent's result arrived.
    pub fn on_result(&mut self, now_s: f64, result: &AttemptResult) {
        let Some(task) = self.tasks.get(result.id.task as usize) else { return };
        let current = task.attempts.last().map(|a| a.attempt) == Some(result.id.attempt);
        if task.state == TaskState::Succeeded && result.success && !current {
            self.duplicates += 1;
            self.log(
                now_s,
                "duplicate",
                Some(result.id.task),
                Some(&result.robot),
                format!("task {} was run twice (attempt {} by {})", result.id.task, result.id.attempt, result.robot),
            );
            return;
        }
        if let Some(entry) = self.robots.get_mut(&result.robot) {
            if entry.running == Some(result.id) {
                entry.running = None;
            }
            if entry.pending.is_some_and(|p| p.0 == result.id) {
                entry.pending = None;
            }
        }
        let outcome = if result.success {
            "succeeded".to_string()
        } else {
            result.reason.clone().unwrap_or_else(|| "failed".into())
        };
        self.end_attempt(now_s, result.id, result.success, false, outcome);
    }

    /// Travel distance (m) from `p` through `waypoints`.
    fn travel(&mut self, p: Vec2, waypoints: &[[f64; 2]]) -> f64 {
        let mut from = p;
        let mut total = 0.0;
        for w in waypoints {
            let goal = Vec2::new(w[0], w[1]);
            let key = ((goal.x / 0.05).round() as i64, (goal.y / 0.05).round() as i64);
            let floor = &self.floor;
            let field = self.fields.entry(key).or_insert_with(|| floor.distances_to(goal));
            total += field.as_ref().and_then(|f| f.from(from)).unwrap_or(1.0e4);
            from = goal;
        }
        total
    }

    /// One round: assignments to (re)send now. `now_s` is seconds since the fleet started,
    /// `clock_s` the shared wall clock (Unix seconds) the deadlines are written in.
    pub fn tick(&mut self, now_s: f64, clock_s: f64) -> Vec<Assignment> {
        let mut out = Vec::new();
        // Handed out but never started: past the deadline (and a margin for the message on
        // its way), the robot will not start it any more.
        let expired: Vec<(String, AttemptId)> = self
            .robots
            .iter()
            .filter_map(|(n, r)| r.pending.filter(|p| clock_s > p.2 + 1.0).map(|p| (n.clone(), p.0)))
            .collect();
        for (name, id) in expired {
            if let Some(r) = self.robots.get_mut(&name) {
                r.pending = None;
            }
            self.end_attempt(
                now_s,
                id,
                false,
                false,
                format!("robot {name} did not start it within {START_WINDOW_S} s"),
            );
        }
        // Not yet acknowledged: again.
        let resend: Vec<(String, AttemptId, f64)> = self
            .robots
            .iter_mut()
            .filter(|(_, r)| r.alive)
            .filter_map(|(n, r)| {
                let (id, sent, deadline) = r.pending?;
                (clock_s - sent >= RESEND_S && clock_s < deadline).then(|| {
                    r.pending = Some((id, clock_s, deadline));
                    (n.clone(), id, deadline)
                })
            })
            .collect();
        for (robot, id, deadline) in resend {
            let task = &self.tasks[id.task as usize];
            out.push(Assignment {
                robot,
                id,
                command: task.command.clone(),
                spec: task.spec.clone(),
                start_by_s: deadline,
            });
        }
        // New matches.
        let free: Vec<(String, Vec2)> = self
            .robots
            .iter()
            .filter(|(_, r)| r.alive && r.pending.is_none() && r.running.is_none())
            .filter_map(|(n, r)| {
                let s = r.status.as_ref()?;
                (s.state == AgentState::Idle && s.running.is_none())
                    .then(|| (n.clone(), Vec2::new(s.pose[0], s.pose[1])))
            })
            .collect();
        let mut pairs: Vec<(usize, u32)> = Vec::new();
        // Direct requests first: the oldest one for each free robot named.
        let mut free_left: Vec<bool> = vec![true; free.len()];
        for t in self.tasks.iter().filter(|t| t.state == TaskState::Queued) {
            if let Some(robot) = &t.robot
                && let Some(r) = free.iter().position(|(n, _)| n == robot)
                && free_left[r]
            {
                free_left[r] = false;
                pairs.push((r, t.id));
            }
        }
        let window = self.robots.values().filter(|r| r.alive).count().max(1);
        let queued: Vec<u32> = self
            .tasks
            .iter()
            .filter(|t| t.state == TaskState::Queued && t.robot.is_none())
            .map(|t| t.id)
            .take(window)
            .collect();
        let matched: Vec<usize> = (0..free.len()).filter(|&r| free_left[r]).collect();
        let free_all = free.clone();
        let free: Vec<(String, Vec2)> = matched.iter().map(|&r| free_all[r].clone()).collect();
        let mut matched_pairs: Vec<(usize, u32)> = Vec::new();
        if free.is_empty() || queued.is_empty() {
            return self.hand_out(now_s, clock_s, &free_all, pairs, out);
        }
        let pairs_direct = pairs;
        let mut pairs: Vec<(usize, u32)> = Vec::new();
        match self.policy {
            Policy::Greedy => {
                let mut taken = vec![false; free.len()];
                for &t in &queued {
                    let waypoints = self.tasks[t as usize].waypoints.clone();
                    let first = waypoints.first().copied();
                    let best = (0..free.len()).filter(|&r| !taken[r]).min_by(|&a, &b| {
                        let da = first.map_or(0.0, |w| self.distance_cached(free[a].1, w));
                        let db = first.map_or(0.0, |w| self.distance_cached(free[b].1, w));
                        da.total_cmp(&db)
                    });
                    let Some(r) = best else { break };
                    taken[r] = true;
                    pairs.push((r, t));
                }
            }
            Policy::Hungarian => {
                let mut costs = Vec::with_capacity(free.len() * queued.len());
                for (_, p) in &free {
                    for &t in &queued {
                        let task = &self.tasks[t as usize];
                        let waited = now_s - task.queued_s;
                        let waypoints = task.waypoints.clone();
                        let travel = self.travel(*p, &waypoints) / PLANNING_SPEED_MPS;
                        costs.push(travel - AGING * waited);
                    }
                }
                let (rows, cols) = (free.len(), queued.len());
                if rows <= cols {
                    if let Ok(m) = CostMatrix::new(rows, cols, costs) {
                        for (r, c) in hungarian(&m).into_iter().enumerate() {
                            pairs.push((r, queued[c]));
                        }
                    }
                } else {
                    let transposed: Vec<f64> = (0..cols)
                        .flat_map(|c| (0..rows).map(move |r| (r, c)))
                        .map(|(r, c)| costs[r * cols + c])
                        .collect();
                    if let Ok(m) = CostMatrix::new(cols, rows, transposed) {
                        for (c, r) in hungarian(&m).into_iter().enumerate() {
                            pairs.push((r, queued[c]));
                        }
                    }
                }
            }
        }
        matched_pairs.extend(pairs.into_iter().map(|(r, t)| (matched[r], t)));
        let mut all = pairs_direct;
        all.extend(matched_pairs);
        self.hand_out(now_s, clock_s, &free_all, all, out)
    }

    /// Hands out `pairs` (index into `free`, task) as new attempts, after `out`.
    fn hand_out(
        &mut self,
        now_s: f64,
        clock_s: f64,
        free: &[(String, Vec2)],
        pairs: Vec<(usize, u32)>,
        mut out: Vec<Assignment>,
    ) -> Vec<Assignment> {
        for (r, t) in pairs {
            let robot = free[r].0.clone();
            let task = &mut self.tasks[t as usize];
            let attempt = task.attempts.len() as u32 + 1;
            let id = AttemptId { task: t, attempt };
            task.attempts.push(AttemptRecord {
                attempt,
                robot: robot.clone(),
                assigned_s: now_s,
                started_s: None,
                ended_s: None,
                outcome: None,
                robot_lost: false,
            });
            task.state = TaskState::Assigned;
            let deadline = clock_s + START_WINDOW_S;
            out.push(Assignment {
                robot: robot.clone(),
                id,
                command: task.command.clone(),
                spec: task.spec.clone(),
                start_by_s: deadline,
            });
            if let Some(entry) = self.robots.get_mut(&robot) {
                entry.pending = Some((id, clock_s, deadline));
            }
            self.log(now_s, "assigned", Some(t), Some(&robot), format!("task {t} (attempt {attempt}) to {robot}"));
        }
        out
    }

    fn distance_cached(&mut self, from: Vec2, to: [f64; 2]) -> f64 {
        self.travel(from, &[to])
    }

    /// Calls off task `task` with `reason`: a queued one never starts; a running one's attempt
    /// ends now (a late result of it changes nothing, and is not counted as a duplicate). Returns
    /// the robot and attempt to tell to stop, when one was handed it. A task already ended is
    /// left as it is.
    pub fn cancel(&mut self, now_s: f64, task: u32, reason: &str) -> Option<(String, AttemptId)> {
        let entry = self.tasks.get_mut(task as usize)?;
        if entry.state.is_settled() {
            return None;
        }
        entry.state = TaskState::Cancelled;
        let mut stop = None;
        if let Some(a) = entry.attempts.last_mut()
            && a.ended_s.is_none()
        {
            a.ended_s = Some(now_s);
            a.outcome = Some(format!("cancelled: {reason}"));
            let id = AttemptId { task, attempt: a.attempt };
            stop = Some((a.robot.clone(), id));
            if let Some(robot) = self.robots.get_mut(&a.robot) {
                if robot.pending.is_some_and(|p| p.0 == id) {
                    robot.pending = None;
                }
                if robot.running == Some(id) {
                    robot.running = None;
                }
            }
        }
        let robot = stop.as_ref().map(|(r, _)| r.clone());
        self.log(now_s, "cancelled", Some(task), robot.as_deref(), format!("task {task} cancelled: {reason}"));
        stop
    }

    /// Ends every task not yet done as failed with `reason` (the fleet is stopping).
    pub fn fail_all(&mut self, now_s: f64, reason: &str) {
        // No robot holds anything any more: a status that shows a robot starting its pending
        // attempt must not bring the task back to running.
        for robot in self.robots.values_mut() {
            robot.pending = None;
            robot.running = None;
        }
        for t in 0..self.tasks.len() {
            let task = &mut self.tasks[t];
            if task.state.is_settled() {
                continue;
            }
            if let Some(a) = task.attempts.last_mut()
                && a.ended_s.is_none()
            {
                a.ended_s = Some(now_s);
                a.outcome = Some(reason.to_string());
            }
            task.state = TaskState::Failed;
            self.log(now_s, "failed", Some(t as u32), None, format!("task {t} failed: {reason}"));
        }
    }
}
