//! The production implementations of `runner.rs`'s traits: [`SessionExecutor`], a
//! `ferrobot_task::Session` on a robot, and [`SessionParser`], `parse_command` then `resolve`
//! against the worker's latest world model, with one conversation per session id.

use std::collections::HashMap;
use std::sync::{Mutex, RwLock};
use std::time::{Duration, Instant};

use ferrobot_core::robot::Robot;
use ferrobot_task::{Clarification, EStop, Observer, RunOptions, Session, TaskReport, TaskSpec, WorldModel};

use crate::runner::{CommandParser, Executor, ExecutorFactory, Parsed};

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
    fn set_motion_sink(&mut self, sink: Option<ferrobot_core::view3d::MotionSink>) {
        self.session.set_motion_sink(sink);
    }
}

/// How long a session's conversation context is kept after its last command.
pub const SESSION_TTL: Duration = Duration::from_secs(30 * 60);
/// Most sessions kept at once; the least recently used goes first.
const MAX_SESSIONS: usize = 10_000;

/// The production parser: `ferrobot_task::parse_command` then `resolve` against the latest
/// model, with one conversation context per session id ("it", "them", "there" refer to that
/// session's previous command), forgotten after [`SESSION_TTL`] of silence.
#[derive(Default)]
pub struct SessionParser {
    model: RwLock<Option<WorldModel>>,
    sessions: Mutex<HashMap<String, (ferrobot_task::Context, Instant)>>,
}

impl SessionParser {
    /// A parser with no model yet (the worker publishes one at start).
    pub fn new() -> SessionParser {
        SessionParser::default()
    }

    /// The context of `session` (a fresh one for none or an unknown id).
    fn context(&self, session: Option<&str>) -> ferrobot_task::Context {
        let Some(id) = session else { return ferrobot_task::Context::default() };
        let sessions = self.sessions.lock().unwrap_or_else(|e| e.into_inner());
        // An expired session reads as a new one; expired entries are swept only when the map is
        // full (in `store`), so a request never walks every session.
        sessions.get(id).filter(|(_, seen)| seen.elapsed() < SESSION_TTL).map(|(c, _)| c.clone()).unwrap_or_default()
    }

    fn store(&self, session: Option<&str>, context: ferrobot_task::Context) {
        let Some(id) = session else { return };
        let mut sessions = self.sessions.lock().unwrap_or_else(|e| e.into_inner());
        if sessions.len() >= MAX_SESSIONS && !sessions.contains_key(id) {
            sessions.retain(|_, (_, seen)| seen.elapsed() < SESSION_TTL);
        }
        if sessions.len() >= MAX_SESSIONS && !sessions.contains_key(id) {
            let oldest = sessions.iter().min_by_key(|(_, (_, seen))| *seen).map(|(k, _)| k.clone());
            if let Some(k) = oldest {
                sessions.remove(&k);
            }
        }
        sessions.insert(id.to_owned(), (context, Instant::now()));
    }
}

impl CommandParser for SessionParser {
    fn parse(&self, session: Option<&str>, command: &str) -> Result<Parsed, Clarification> {
        let model = self.model.read().unwrap_or_else(|e| e.into_inner()).clone();
        let mut context = self.context(session);
        let answering = context.pending.is_some() || context.offer.is_some();
        let spec = match &model {
            // Grounding now reports ambiguity and missing objects before anything is queued
            // (the worker resolves again at run time against the world as it is then), offers
            // a spelling correction, and reads "yes" as the answer to an offer.
            // What "it" and "there" mean from now on is the context as the command was grounded.
            Some(model) => match ferrobot_task::understand(command, model, &mut context) {
                Ok(understood) => {
                    context = understood.grounded;
                    understood.spec
                }
                Err(clarification) => {
                    self.store(session, context);
                    return Err(clarification);
                }
            },
            None => ferrobot_task::parse_command(command, &context)?,
        };
        let answered_question = answering && context.pending.is_none() && context.offer.is_none();
        self.store(session, context);
        Ok(Parsed { spec, answered_question })
    }

    fn check(&self, spec: &TaskSpec) -> Result<(), Clarification> {
        let Some(model) = self.model.read().unwrap_or_else(|e| e.into_inner()).clone() else { return Ok(()) };
        spec.validate(&model).map_err(|e| Clarification {
            error: e.to_string(),
            kind: ferrobot_task::ClarificationKind::Impossible,
            suggestions: Vec::new(),
        })?;
        // Grounding reports missing objects, ambiguity and points outside the world before
        // anything is queued; the conversation's context is not touched by a spec.
        ferrobot_task::resolve(spec, &model, &mut ferrobot_task::Context::default()).map(|_| ())
    }

    fn answer(&self, question: &str) -> Option<String> {
        // Read in place: every command is asked this first, and the model is not small.
        let model = self.model.read().unwrap_or_else(|e| e.into_inner());
        ferrobot_task::answer_question(question, model.as_ref()?)
    }

    fn update_model(&self, model: WorldModel) {
        *self.model.write().unwrap_or_else(|e| e.into_inner()) = Some(model);
    }
}
