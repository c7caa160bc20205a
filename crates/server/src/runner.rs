//! The two traits the server runs tasks and parses commands through, so it needs no particular
//! robot or parser (`session_runner.rs` implements both on a `ferrobot_task::Session`). The task
//! worker thread owns an [`Executor`] (the robot is driven from one thread only); request
//! handlers understand commands through a [`CommandParser`], which must answer while a task is
//! running, so it reads a snapshot of the world model the worker publishes instead of waiting
//! for the executor.

use ferrobot_core::robot::Robot;
use ferrobot_task::{Clarification, EStop, Observer, TaskReport, TaskSpec, WorldModel};

/// Runs tasks on a robot. Lives on the worker thread.
pub trait Executor {
    /// The robot that does the tasks (read-only), for live views of it and its scene.
    fn robot(&self) -> &dyn Robot;
    /// What the task layer knows now (objects, bins, places).
    fn model(&self) -> WorldModel;
    /// The emergency stop the runs obey.
    fn estop(&self) -> EStop;
    /// Runs one task to its end; the observer paces it, watches it and may cancel it.
    fn run(&mut self, command: &str, spec: &TaskSpec, observer: &mut dyn Observer) -> TaskReport;
    /// One control step with the robot commanded still.
    fn step_idle(&mut self) -> Result<(), String>;
    /// Where the robot hands the frames of motions that run inside one call (see
    /// `Robot::set_motion_sink`); ignored by default.
    fn set_motion_sink(&mut self, sink: Option<ferrobot_core::view3d::MotionSink>) {
        let _ = sink;
    }
}

/// Builds the executor on the worker thread (so it need not be `Send`).
pub type ExecutorFactory = Box<dyn FnOnce() -> Result<Box<dyn Executor>, String> + Send>;

/// What a command was understood as.
#[derive(Clone, Debug, PartialEq)]
pub struct Parsed {
    /// The spec.
    pub spec: TaskSpec,
    /// Whether the command answered the session's open question ("the one near n5" after
    /// "which cube?"): the task then stores the whole command the spec says, not the answer.
    pub answered_question: bool,
}

/// Understands a command, against the latest world model the worker published. Conversation
/// context ("it", "there", an open "which one?") belongs to a session: a client that sends no
/// session id has none, and sessions never see each other's.
pub trait CommandParser: Send + Sync {
    /// The spec a command means in `session`'s conversation, or the question to ask back.
    fn parse(&self, session: Option<&str>, command: &str) -> Result<Parsed, Clarification>;
    /// Checks a spec submitted as such with the same checks a typed command gets: it fits the
    /// world (objects, places, points) as the latest model knows it. The default accepts all.
    fn check(&self, spec: &TaskSpec) -> Result<(), Clarification> {
        let _ = spec;
        Ok(())
    }
    /// The answer to a question about the world ("how many balls are there?"), when `text`
    /// is one; a question never becomes a task. The default answers none.
    fn answer(&self, text: &str) -> Option<String> {
        let _ = text;
        None
    }
    /// The worker's newest world model (after each task, and at start).
    fn update_model(&self, model: WorldModel);
}

/// A fleet: robots in processes of their own, and a dispatcher that decides which robot runs
/// which task. The server hands it tasks from its queue instead of running them on one robot
/// (`ferrobot serve --fleet N`: the fleet of `ferrobot-fleet`, over ROS 2 / Zenoh). Lives on
/// the fleet worker thread, which calls [`Fleet::step`] ten times a second.
pub trait Fleet {
    /// The floor the robots share (map, bins, places, objects as first known): the dashboard's
    /// world.
    fn scene(&self) -> &dyn ferrobot_core::scene::Scene;
    /// What the task layer knows of that world (objects, bins, places), for the parser.
    fn model(&self) -> WorldModel;
    /// How many more queued tasks it wants to consider now: the server shows it that many more
    /// of the oldest queued tasks. They stay `queued` (visible, cancellable) until the fleet
    /// gives one to a robot ([`FleetUpdate::Assigned`]); only then is it claimed (`running`).
    fn room(&self) -> usize;
    /// Shows it queued task `task`; an error fails the task at once with that reason.
    fn submit(&mut self, task: i64, command: &str, spec: &TaskSpec) -> Result<(), String>;
    /// Calls task `task` off: one still waiting is dropped (nothing is reported), a robot
    /// running it stops (it finishes as cancelled).
    fn cancel(&mut self, task: i64, reason: &str);
    /// Presses (`true`) or releases every robot's emergency stop.
    fn set_estop(&mut self, pressed: bool);
    /// One round: hear the robots, decide, send; what happened to the server's tasks since.
    fn step(&mut self) -> Result<Vec<FleetUpdate>, String>;
    /// Every robot as last heard, for the live view.
    fn robots(&self) -> Vec<FleetRobotView>;
    /// Seconds since the fleet started.
    fn time_s(&self) -> f64;
}

/// Builds the fleet on the fleet worker thread.
pub type FleetFactory = Box<dyn FnOnce() -> Result<Box<dyn Fleet>, String> + Send>;

/// What happened to one of the server's tasks in the fleet.
#[derive(Clone, Debug, PartialEq)]
pub enum FleetUpdate {
    /// A robot was given the task: it leaves the queue (`running`). Should a client have
    /// cancelled it just before, the server calls it off again ([`Fleet::cancel`]).
    Assigned {
        /// The server's task id.
        task: i64,
        /// The robot.
        robot: String,
    },
    /// Something to show in the task's event log (assigned to a robot, started, robot lost,
    /// back in the queue …).
    Event {
        /// The server's task id.
        task: i64,
        /// The event.
        event: ferrobot_task::TaskEvent,
    },
    /// The task ended.
    Finished {
        /// The server's task id.
        task: i64,
        /// The robot that ran its last attempt, if any did.
        robot: Option<String>,
        /// Whether it was called off (else success or failure, by the report).
        cancelled: bool,
        /// The report: the last attempt's run as its robot's task layer reported it, with the
        /// fleet's events (attempts, robots lost) in front of its own.
        report: Box<TaskReport>,
    },
}

/// One robot of a fleet, for the live view.
#[derive(Clone, Debug, PartialEq)]
pub struct FleetRobotView {
    /// Its name.
    pub name: String,
    /// Where it is: x, y (m), yaw (rad), map frame.
    pub pose: [f64; 3],
    /// Its speed over the floor (m/s).
    pub speed_mps: f64,
    /// `idle`, `busy`, `holding` (waiting for another robot at a narrow passage) or `lost`.
    pub state: String,
    /// The server's task it runs, if any.
    pub task: Option<i64>,
    /// The path it follows (m).
    pub path: Vec<[f64; 2]>,
}
