//! `ferrobot serve --fleet N`: the task server on a fleet. A Zenoh router, the world process and
//! one agent process per robot start as `fleet run` starts them; the server's queue feeds the
//! fleet's dispatcher ([`ferrobot_fleet::Coordinator`]) through [`ferrobot_server::Fleet`].
//! An agent process that dies is noticed by its liveliness token (its task goes to another
//! robot) and started again a second later; a world process that dies fails the fleet's tasks
//! with the reason, and every task after them, while the server stays up.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ferrobot_fleet::protocol::{AgentState, AttemptId};
use ferrobot_fleet::{Coordinator, Floor, Policy, TaskState};
use ferrobot_server::{Fleet, FleetRobotView, FleetUpdate};
use ferrobot_sim::{SimulatedRobot, World};
use ferrobot_task::{Session, TaskEvent, TaskReport, TaskSpec, WorldModel};

use crate::fleet::{Children, FleetWorldArgs, agent_args, free_port, router_and_session, spawn, world_process_args};

/// How long after an agent process exits it is started again.
const RESTART_AFTER: Duration = Duration::from_secs(1);

/// The server's fleet: the processes, the dispatcher, and which server task is which fleet task.
pub struct ServeFleet {
    // Dropped first: the processes go before the router they talk through.
    children: Children,
    coordinator: Coordinator,
    _context: ferrobot_ros::Context,
    _router: ferrobot_ros::Router,
    args: FleetWorldArgs,
    endpoint: String,
    logs: Option<PathBuf>,
    world: World,
    model: WorldModel,
    /// Fleet task number → server task id, for the tasks not yet ended (only these are looked
    /// at each round: the dispatcher keeps every task it was ever given).
    ids: BTreeMap<u32, i64>,
    /// The fleet's events of those tasks so far, for their reports.
    task_events: BTreeMap<u32, Vec<TaskEvent>>,
    /// Events of the dispatcher already passed on.
    events_seen: usize,
    /// Agents whose process exited, and when.
    exited: BTreeMap<String, Instant>,
    /// Ends to report at the next step (tasks refused after the world died).
    pending: Vec<FleetUpdate>,
}

impl ServeFleet {
    /// Starts the router, the world and the agents of `args`' fleet; tasks are matched by
    /// `policy`. Each process's log goes to `logs/NAME.log` when given.
    pub fn start(args: FleetWorldArgs, policy: Policy, logs: Option<PathBuf>) -> anyhow::Result<ServeFleet> {
        let world = args.world()?;
        let names: Vec<String> = world.robots.iter().map(|r| r.spec.name.clone()).collect();
        let model = Session::new(Box::new(SimulatedRobot::new(world.clone(), 0)?)).model();
        let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
        let (router, context) = router_and_session(&endpoint, "fleet")?;
        let radius = world.robots.first().map_or(0.105, |r| r.spec.radius_m);
        let coordinator = Coordinator::new(&context, Arc::new(Floor::new(&world, radius)), policy, &names)?;
        let mut children = Children(Vec::new());
        let world_args = world_process_args(&args, &endpoint);
        children.0.push(("world".into(), spawn(&world_args, logs.as_deref(), "world", false)?));
        for name in &names {
            children.0.push((name.clone(), spawn(&agent_args(&args, name, &endpoint), logs.as_deref(), name, false)?));
        }
        eprintln!(
            "ferrobot serve: a fleet of {} robots in `{}` ({} dispatch), one process each, router {endpoint}",
            names.len(),
            world.name,
            serde_json::to_value(policy).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default(),
        );
        Ok(ServeFleet {
            children,
            coordinator,
            _context: context,
            _router: router,
            args,
            endpoint,
            logs,
            world,
            model,
            ids: BTreeMap::new(),
            task_events: BTreeMap::new(),
            events_seen: 0,
            exited: BTreeMap::new(),
            pending: Vec::new(),
        })
    }

    /// Agents whose process ended are started again after [`RESTART_AFTER`] (they rejoin the
    /// fleet); the world is not (its death ends the fleet's tasks, as the issue of a lost
    /// world demands a person).
    fn supervise(&mut self) {
        if self.coordinator.aborted().is_some() {
            // The world is gone: agents have nothing to drive.
            return;
        }
        for (name, child) in &mut self.children.0 {
            if name != "world"
                && !self.exited.contains_key(name)
                && let Ok(Some(status)) = child.try_wait()
            {
                eprintln!("ferrobot serve: the agent of {name} exited ({status}); starting it again");
                self.exited.insert(name.clone(), Instant::now());
            }
        }
        let due: Vec<String> =
            self.exited.iter().filter(|(_, at)| at.elapsed() >= RESTART_AFTER).map(|(n, _)| n.clone()).collect();
        for name in due {
            self.exited.remove(&name);
            match spawn(&agent_args(&self.args, &name, &self.endpoint), self.logs.as_deref(), &name, false) {
                Ok(child) => {
                    if let Some(slot) = self.children.0.iter_mut().find(|(n, _)| n == &name) {
                        slot.1 = child;
                    }
                }
                Err(error) => eprintln!("ferrobot serve: restarting the agent of {name}: {error:#}"),
            }
        }
    }

    /// The server's report of fleet task `id`: its last attempt's run as the robot reported
    /// it, with the fleet's events for the task in front.
    fn report_of(&mut self, id: u32) -> Option<(TaskReport, Option<String>, bool)> {
        let task = self.coordinator.dispatcher().tasks().get(id as usize)?;
        let last = task.attempts.last();
        let heard = last.and_then(|a| self.coordinator.result_of(AttemptId { task: id, attempt: a.attempt }));
        let spec = task.spec.clone().unwrap_or(TaskSpec { steps: Vec::new() });
        let mut report = heard
            .and_then(|r| r.report.clone())
            .unwrap_or_else(|| TaskReport::not_run(&task.command, &spec, String::new()));
        let success = task.state == TaskState::Succeeded;
        report.success = success;
        report.failure_reason = if success {
            None
        } else {
            Some(last.and_then(|a| a.outcome.clone()).unwrap_or_else(|| "failed".to_owned()))
        };
        let mut events = self.task_events.remove(&id).unwrap_or_default();
        events.append(&mut report.events);
        report.events = events;
        Some((report, last.map(|a| a.robot.clone()), task.state == TaskState::Cancelled))
    }
}

fn fleet_event(at_s: f64, what: &str) -> TaskEvent {
    TaskEvent::Log { t_s: at_s, message: format!("fleet: {what}") }
}

impl Fleet for ServeFleet {
    fn scene(&self) -> &dyn ferrobot_core::scene::Scene {
        &self.world
    }

    fn model(&self) -> WorldModel {
        self.model.clone()
    }

    fn room(&self) -> usize {
        if self.coordinator.aborted().is_some() {
            // The world is gone: take every task, to fail it with the reason at once.
            return 64;
        }
        let tasks = self.coordinator.dispatcher().tasks();
        let queued =
            self.ids.keys().filter(|&&id| tasks.get(id as usize).is_some_and(|t| t.state == TaskState::Queued)).count();
        self.coordinator.alive().saturating_sub(queued)
    }

    fn submit(&mut self, task: i64, command: &str, spec: &TaskSpec) -> Result<(), String> {
        if let Some(reason) = self.coordinator.aborted() {
            let report = TaskReport::not_run(command, spec, reason.to_owned());
            self.pending.push(FleetUpdate::Finished { task, robot: None, cancelled: false, report: Box::new(report) });
            return Ok(());
        }
        let waypoints = ferrobot_fleet::waypoints_of(spec, &self.world);
        let id = self.coordinator.submit(command, Some(spec.clone()), waypoints);
        self.ids.insert(id, task);
        Ok(())
    }

    fn cancel(&mut self, task: i64, reason: &str) {
        if let Some((&id, _)) = self.ids.iter().find(|(_, t)| **t == task)
            && let Err(error) = self.coordinator.cancel(id, reason)
        {
            eprintln!("ferrobot serve: cancelling task {task}: {error}");
        }
    }

    fn set_estop(&mut self, pressed: bool) {
        if let Err(error) = self.coordinator.set_estop(pressed) {
            eprintln!("ferrobot serve: e-stop: {error}");
        }
    }

    fn step(&mut self) -> Result<Vec<FleetUpdate>, String> {
        self.supervise();
        let was_aborted = self.coordinator.aborted().is_some();
        self.coordinator.step().map_err(|e| e.to_string())?;
        if !was_aborted && let Some(reason) = self.coordinator.aborted() {
            eprintln!("ferrobot serve: {reason}; every task fails from now on");
        }
        let mut out = std::mem::take(&mut self.pending);
        let events = self.coordinator.dispatcher().events();
        for e in &events[self.events_seen..] {
            if let Some(&task) = e.task.and_then(|id| self.ids.get(&id)) {
                if e.kind == "assigned"
                    && let Some(robot) = &e.robot
                {
                    out.push(FleetUpdate::Assigned { task, robot: robot.clone() });
                }
                let event = fleet_event(e.at_s, &e.what);
                self.task_events.entry(e.task.unwrap_or_default()).or_default().push(event.clone());
                out.push(FleetUpdate::Event { task, event });
            }
        }
        self.events_seen = events.len();
        let tasks = self.coordinator.dispatcher().tasks();
        let ended: Vec<u32> = self
            .ids
            .keys()
            .copied()
            .filter(|&id| tasks.get(id as usize).is_some_and(|t| t.state.is_settled()))
            .collect();
        for id in ended {
            let Some(task) = self.ids.remove(&id) else { continue };
            if let Some((report, robot, cancelled)) = self.report_of(id) {
                out.push(FleetUpdate::Finished { task, robot, cancelled, report: Box::new(report) });
            }
        }
        Ok(out)
    }

    fn robots(&self) -> Vec<FleetRobotView> {
        let statuses = self.coordinator.statuses();
        self.coordinator
            .dispatcher()
            .robots()
            .into_iter()
            .map(|(name, alive, status)| {
                let status = statuses.get(&name).cloned().or(status);
                let (pose, speed, path, running, state) = match &status {
                    Some(s) => (
                        s.pose,
                        s.velocity[0].hypot(s.velocity[1]),
                        s.path.clone(),
                        s.running,
                        match s.state {
                            AgentState::Idle => "idle",
                            AgentState::Busy => "busy",
                            AgentState::Holding => "holding",
                        },
                    ),
                    None => ([f64::NAN; 3], 0.0, Vec::new(), None, "idle"),
                };
                FleetRobotView {
                    name,
                    pose,
                    speed_mps: speed,
                    state: if alive { state.to_owned() } else { "lost".to_owned() },
                    task: running.and_then(|id| self.ids.get(&id.task).copied()),
                    path,
                }
            })
            .filter(|r| r.pose.iter().all(|v| v.is_finite()))
            .collect()
    }

    fn time_s(&self) -> f64 {
        self.coordinator.elapsed_s()
    }
}
