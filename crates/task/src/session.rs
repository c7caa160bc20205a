//! A task session: one robot, one conversation. Parse a command (ambiguity is
//! answered before anything moves), run it, and keep "it"/"there" for the next one.

use std::sync::{Arc, Mutex};

use ferrobot_core::robot::Robot;
use ferrobot_core::view3d::{MotionFrame, MotionReply, MotionSink};

use crate::exec::run_plan_perceiving;
use crate::lang::Context;
use crate::report::{EStop, Observer, TaskReport};
use crate::resolve::resolve;
use crate::run_state::{Detector, RunOptions};
use crate::spec::{Clarification, TaskSpec};
use crate::understand::understand;
use crate::world_model::{ObjectInfo, WorldModel};

/// A robot taking commands one after another. The robot is anything behind ferrobot-core's
/// [`Robot`] seam: the simulator's [`SimulatedRobot`](https://docs.rs/ferrobot-sim), a ROS 2
/// driver, a test's scripted robot.
///
/// ```
/// use ferrobot_sim::{SimulatedRobot, home_world};
/// use ferrobot_task::{NoObserver, RunOptions, Session};
/// let mut session = Session::new(Box::new(SimulatedRobot::new(home_world(1)?, 0)?));
/// let spec = session.parse("wait 1 second").expect("understood");
/// let report = session.run("wait 1 second", &spec, &RunOptions::default(), &mut NoObserver);
/// assert!(report.success);
/// assert_eq!(report.safety_violations, 0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Session {
    /// Always `Some` between runs; a run borrows it.
    robot: Option<Box<dyn Robot>>,
    home: [f64; 3],
    context: Context,
    estop: EStop,
    /// What perception has detected so far (kept between commands).
    perceived: Vec<ObjectInfo>,
    /// The robot's motion frames: kept for the run's observer, and passed to the sink a live
    /// view set (see [`Session::set_motion_sink`]).
    motion: Arc<Mutex<Motion>>,
}

/// What the session's motion sink shares with the session.
#[derive(Default)]
struct Motion {
    /// Frames not yet handed to the run's observer (kept only while a run is on).
    frames: Vec<MotionFrame>,
    running: bool,
    /// The live view's own sink (pacing, e-stop), if one was set.
    outer: Option<MotionSink>,
}

/// The run's observer, handed the robot's motion frames before each step.
struct MotionRelay<'a> {
    inner: &'a mut dyn Observer,
    motion: Arc<Mutex<Motion>>,
}

impl Observer for MotionRelay<'_> {
    fn on_step(&mut self, robot: &dyn Robot) {
        let frames = std::mem::take(&mut self.motion.lock().unwrap_or_else(|e| e.into_inner()).frames);
        for frame in &frames {
            self.inner.on_motion(frame);
        }
        self.inner.on_step(robot);
    }
    fn on_motion(&mut self, frame: &MotionFrame) {
        self.inner.on_motion(frame);
    }
    fn on_event(&mut self, event: &crate::TaskEvent) {
        self.inner.on_event(event);
    }
    fn on_path(&mut self, path: &[[f64; 2]]) {
        self.inner.on_path(path);
    }
    fn on_planned(&mut self, seconds: f64) {
        self.inner.on_planned(seconds);
    }
    fn cancelled(&mut self) -> bool {
        self.inner.cancelled()
    }
}

impl Session {
    /// A session for `robot`; where it stands now is "home".
    pub fn new(mut robot: Box<dyn Robot>) -> Session {
        let p = robot.pose();
        let home = [p.x, p.y, p.theta];
        let motion = Arc::new(Mutex::new(Motion::default()));
        let shared = motion.clone();
        let estop = EStop::new();
        let pressed = estop.clone();
        // A robot with long motions (an arm) hands their frames here: kept for the run's
        // observer (a recording), and passed on to the live view's sink, which may stop them;
        // the session's e-stop stops them too (the arm brakes within the step it is seen in).
        robot.set_motion_sink(Some(Box::new(move |frame: &MotionFrame| {
            let mut motion = shared.lock().unwrap_or_else(|e| e.into_inner());
            if motion.running {
                motion.frames.push(frame.clone());
            }
            let reply = match motion.outer.as_mut() {
                Some(outer) => outer(frame),
                None => MotionReply { go_on: true, views: false },
            };
            MotionReply { go_on: reply.go_on && !pressed.is_pressed(), ..reply }
        })));
        Session { robot: Some(robot), home, context: Context::default(), estop, perceived: Vec::new(), motion }
    }

    /// The robot, read-only (its scene is the world as it knows it now).
    pub fn robot(&self) -> &dyn Robot {
        self.robot.as_deref().expect("the robot is back after every run")
    }

    /// Hands the frames of the robot's long motions (an arm's pick runs inside one call) to
    /// `sink`: see [`Robot::set_motion_sink`]. A live view sets it between runs.
    pub fn set_motion_sink(&mut self, sink: Option<MotionSink>) {
        self.motion.lock().unwrap_or_else(|e| e.into_inner()).outer = sink;
    }

    /// The robot back, when the session ends.
    pub fn into_robot(self) -> Box<dyn Robot> {
        self.robot.expect("the robot is back after every run")
    }

    /// What the task layer knows now (from the robot's scene).
    pub fn model(&self) -> WorldModel {
        WorldModel::from_robot(self.robot(), self.home)
    }

    /// What the task layer knows from perception alone ([`Detector::Perception`] runs): the
    /// objects the camera has detected so far, nothing from the simulator's object list.
    pub fn perception_model(&self) -> WorldModel {
        WorldModel::from_perception(self.robot(), self.home, &self.perceived)
    }

    /// The answer to a question about the world ("how many balls are there?", "where is the
    /// yellow dumbbell?", "what can you do?"), from the world model as the robot knows it;
    /// `None` when `text` is not such a question (it may be a request).
    pub fn ask(&self, text: &str) -> Option<String> {
        crate::question::answer_question(text, &self.model())
    }

    /// The conversation's context ("it", "them", "there").
    pub fn context(&self) -> &Context {
        &self.context
    }

    /// A handle on the session's emergency stop (pressing it halts a run within one step).
    pub fn estop(&self) -> EStop {
        self.estop.clone()
    }

    /// Parses `command` and grounds it against the current world, so that an ambiguous,
    /// unknown or impossible command is answered before anything moves. The context is not
    /// changed (that happens when the command runs).
    pub fn parse(&mut self, command: &str) -> std::result::Result<TaskSpec, Clarification> {
        let model = self.model();
        understand(command, &model, &mut self.context).map(|u| u.spec)
    }

    /// Runs a parsed command: resolve → order → behavior tree → tick and step the world under
    /// the safety monitor. Fails with "emergency stop" while the e-stop is latched and with
    /// "cancelled" when the observer cancels.
    pub fn run(
        &mut self,
        command: &str,
        spec: &TaskSpec,
        options: &RunOptions,
        observer: &mut dyn Observer,
    ) -> TaskReport {
        if self.estop.is_pressed() {
            return TaskReport::not_run(command, spec, "emergency stop".into());
        }
        let model = if options.detector == Detector::Perception { self.perception_model() } else { self.model() };
        let plan = match resolve(spec, &model, &mut self.context) {
            Ok(plan) => plan,
            Err(c) => {
                let mut report = TaskReport::not_run(command, spec, c.error);
                report.model_source = model.source;
                return report;
            }
        };
        let robot = self.robot.take().expect("the robot is back after every run");
        self.motion.lock().unwrap_or_else(|e| e.into_inner()).running = true;
        let mut relay = MotionRelay { inner: observer, motion: self.motion.clone() };
        let (report, robot) =
            run_plan_perceiving(robot, command, spec, &plan, options, &self.estop, &mut relay, &mut self.perceived);
        drop(relay);
        {
            let mut motion = self.motion.lock().unwrap_or_else(|e| e.into_inner());
            motion.running = false;
            // Frames after the last step (a run that ended inside a pick) still reach it.
            for frame in std::mem::take(&mut motion.frames) {
                observer.on_motion(&frame);
            }
        }
        self.robot = Some(robot);
        report
    }

    /// Parses and runs a command; a clarification comes back as the error.
    pub fn execute(
        &mut self,
        command: &str,
        options: &RunOptions,
        observer: &mut dyn Observer,
    ) -> std::result::Result<TaskReport, Clarification> {
        let spec = self.parse(command)?;
        Ok(self.run(command, &spec, options, observer))
    }

    /// One control step with the robot commanded still (a live view between tasks). While the
    /// e-stop is latched the drive's emergency brake stays engaged (at
    /// [`ESTOP_DECEL_MPS2`](crate::ESTOP_DECEL_MPS2)); once reset it is released.
    pub fn step_idle(&mut self) -> crate::Result<()> {
        let pressed = self.estop.is_pressed();
        let Some(robot) = self.robot.as_mut() else { return Ok(()) };
        if let Some(drive) = robot.drive() {
            drive.stop()?;
            if pressed {
                drive.emergency_brake(crate::safety::ESTOP_DECEL_MPS2)?;
            } else {
                drive.release_brake()?;
            }
        }
        robot.step()?;
        Ok(())
    }
}

impl std::fmt::Debug for Session {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("robot", &self.robot.as_ref().map(|r| r.name().to_string()))
            .field("home", &self.home)
            .field("context", &self.context)
            .finish_non_exhaustive()
    }
}
