//! The production executor and parser: `ferrobot_task::Session`, `parse_command` and `resolve`.

use std::sync::{Mutex, RwLock};

use ferrobot_core::robot::Robot;
use ferrobot_task::{Clarification, EStop, Observer, RunOptions, Session, TaskReport, TaskSpec, WorldModel};

use crate::executor::{CommandParser, Executor, ExecutorFactory};

/// The production executor: a [`ferrobot_task::Session`] on a robot.
pub struct SessionExecutor {
    session: Session,
    options: RunOptions,
}

/// Builds the robot the server drives, on the worker thread (a simulator's world need not be
/// `Send`-built elsewhere; a driver opens its connection there).
pub type RobotFactory = Box<dyn FnOnce() -> Result<Box<dyn Robot>, String> + Send>;

impl SessionExecutor {
    /// A session on `robot`.
    pub fn new(robot: Box<dyn Robot>) -> SessionExecutor {
        SessionExecutor { session: Session::new(robot), options: RunOptions::default() }
    }

    /// A factory for [`crate::Server::start`]: the robot is built on the worker thread by `robot`.
    pub fn factory(robot: RobotFactory) -> ExecutorFactory {
        Box::new(move || Ok(Box::new(SessionExecutor::new(robot()?)) as Box<dyn Executor>))
    }
}

impl Executor for SessionExecutor {
    fn robot(&self) -> &dyn Robot {
        self.session.robot()
    }
    fn model(&self) -> WorldModel {
        self.session.model()
    }
    fn estop(&self) -> EStop {
        self.session.estop()
    }
    fn run(&mut self, command: &str, spec: &TaskSpec, observer: &mut dyn Observer) -> TaskReport {
        self.session.run(command, spec, &self.options, observer)
    }
    fn step_idle(&mut self) -> Result<(), String> {
        self.session.step_idle().map_err(|e| e.to_string())
    }
}

/// The production parser: `ferrobot_task::parse_command` then `resolve` against the latest
/// model, with one conversation context for the whole server ("it", "them", "there" refer to
/// the previous command, whoever sent it).
#[derive(Default)]
pub struct SessionParser {
    model: RwLock<Option<WorldModel>>,
    context: Mutex<ferrobot_task::Context>,
}

impl SessionParser {
    /// A parser with no model yet (the worker publishes one at start).
    pub fn new() -> SessionParser {
        SessionParser::default()
    }
}

impl CommandParser for SessionParser {
    fn parse(&self, command: &str) -> Result<TaskSpec, Clarification> {
        let model = self.model.read().unwrap_or_else(|e| e.into_inner()).clone();
        let mut context = self.context.lock().unwrap_or_else(|e| e.into_inner());
        let spec = ferrobot_task::parse_command(command, &context)?;
        if let Some(model) = model {
            // Resolving now reports ambiguity and missing objects before anything is queued;
            // the worker resolves again at run time against the world as it is then.
            let mut trial = context.clone();
            if let Err(clarification) = ferrobot_task::resolve(&spec, &model, &mut trial) {
                // Keep a "which one?" question open so a bare reply ("the one near n2")
                // completes it.
                context.pending = trial.pending;
                return Err(clarification);
            }
            *context = trial;
        }
        Ok(spec)
    }

    fn update_model(&self, model: WorldModel) {
        *self.model.write().unwrap_or_else(|e| e.into_inner()) = Some(model);
    }
}
