//! The production executor and parser: `ferrobot_task::Session`, `parse_command` and `resolve`.

use std::sync::{Mutex, RwLock};

use ferrobot_sim::World;
use ferrobot_task::{Clarification, EStop, Observer, RunOptions, Session, TaskReport, TaskSpec, WorldModel};

use crate::executor::{CommandParser, Executor, ExecutorFactory};

/// The production executor: a [`ferrobot_task::Session`].
pub struct SessionExecutor {
    session: Session,
    robot: usize,
    options: RunOptions,
}

impl SessionExecutor {
    /// A session over `world`, tasks done by robot `robot`.
    pub fn new(world: World, robot: usize) -> Result<SessionExecutor, String> {
        let session = Session::new(world, robot).map_err(|e| e.to_string())?;
        Ok(SessionExecutor { session, robot, options: RunOptions::default() })
    }

    /// A factory for [`crate::Server::start`]: the world is built on the worker thread by `world`.
    pub fn factory(world: impl FnOnce() -> Result<World, String> + Send + 'static, robot: usize) -> ExecutorFactory {
        Box::new(move || Ok(Box::new(SessionExecutor::new(world()?, robot)?) as Box<dyn Executor>))
    }
}

impl Executor for SessionExecutor {
    fn world(&self) -> &World {
        self.session.world()
    }
    fn robot(&self) -> usize {
        self.robot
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
    fn step_idle(&mut self) {
        self.session.step_idle();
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
