//! ferrobot-task's integration tests: one binary, one module per area.

mod bench;
mod books;
mod estop;
mod exec;
mod lang;
mod layering;
mod llm;
mod metrics;
mod order;
mod paraphrase;
mod perception;
mod recovery;
mod resolve;
mod safety;
mod seam;
mod session;
mod truth;
// (test modules: add `mod <name>;` lines above this one, files in tests/<name>.rs)

use ferrobot_task::{TaskEvent, TaskReport};

use ferrobot_core::robot::Robot;
use ferrobot_sim::{SimulatedRobot, World};
use ferrobot_task::{EStop, Observer, Plan, RunOptions, Session, TaskSpec};

/// The default world (the simulator's `home_world`).
pub(crate) fn default_world(seed: u64) -> ferrobot_sim::Result<World> {
    ferrobot_sim::home_world(seed)
}

/// A randomized default world, as `bench tasks` builds them.
pub(crate) fn random_world(seed: u64) -> ferrobot_sim::Result<World> {
    ferrobot_sim::random_home_world(seed)
}

/// A session on robot 0 of `world`, through the robot seam.
pub(crate) fn session(world: World) -> Session {
    Session::new(Box::new(SimulatedRobot::new(world, 0).expect("the world has a robot 0")))
}

/// The simulated world behind a robot.
pub(crate) fn robot_world(robot: &dyn Robot) -> &World {
    SimulatedRobot::world_of(robot).expect("a simulated robot")
}

/// The simulated world behind a session's robot.
pub(crate) fn world(session: &Session) -> &World {
    robot_world(session.robot())
}

/// [`ferrobot_task::run_plan`] on robot `robot` of `world`, leaving `world` as the run left it.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_plan(
    world: &mut World,
    robot: usize,
    command: &str,
    spec: &TaskSpec,
    plan: &Plan,
    options: &RunOptions,
    estop: &EStop,
    observer: &mut dyn Observer,
) -> TaskReport {
    let sim = SimulatedRobot::new(world.clone(), robot).expect("robot index in range");
    let (report, robot) = ferrobot_task::run_plan(Box::new(sim), command, spec, plan, options, estop, observer);
    *world = robot_world(robot.as_ref()).clone();
    report
}

/// The kinds of the recoveries a run went through, in order.
pub(crate) fn recoveries(report: &TaskReport) -> Vec<String> {
    report
        .events
        .iter()
        .filter_map(|e| match e {
            TaskEvent::Recovery { kind, .. } => Some(kind.clone()),
            _ => None,
        })
        .collect()
}
