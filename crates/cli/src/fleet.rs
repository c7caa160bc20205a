//! `ferrobot fleet …`: a fleet across processes on ROS 2 / Zenoh — `run` starts a router, one
//! world process (`ferrobot sim ros --robots N`) and one agent process per robot, dispatches
//! the tasks from this process and reports; `agent` is one robot's agent process; `bench` the
//! fleet's figures.

use std::path::{Path, PathBuf};
use std::process::{Child, Command as Process, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use clap::{Args, Subcommand};
use ferrobot_core::Vec2;
use ferrobot_fleet::{Coordinator, FleetReport, Floor, Policy};
use ferrobot_sim::{Scenario, SimulatedRobot, World};
use ferrobot_task::{Location, Session, Step, TaskSpec};
use serde::Serialize;

use crate::output::emit;
use crate::ros::ZenohArgs;

/// Fleet commands.
#[derive(Subcommand, Debug)]
pub enum FleetCommand {
    /// Run a fleet: a Zenoh router and the dispatcher in this process, the world and one agent
    /// per robot as their own processes; every task dispatched, then the report.
    Run(FleetRunArgs),
    /// One robot's agent process: the task layer on robot ROBOT over ROS 2, taking tasks from
    /// the fleet's dispatcher (what `fleet run` starts for each robot).
    Agent(FleetAgentArgs),
    /// The fleet's benchmark: 8 robots and 40 tasks (Hungarian, greedy, one robot), failover
    /// after SIGKILL, and the largest fleet this machine runs.
    Bench(FleetBenchArgs),
    /// The thesis's formation across processes: a leader process and one process per follower
    /// robot over ROS 2, slots reassigned when a follower's process dies.
    Formation(crate::fleet_formation::FleetFormationArgs),
    /// The formation's leader process (what `fleet formation` starts; prints its report).
    FormationLeader(crate::fleet_formation::FormationLeaderArgs),
    /// One follower robot's formation process (what `fleet formation` starts for each).
    FormationFollower(crate::fleet_formation::FormationFollowerArgs),
}

/// The world a fleet runs in.
#[derive(Args, Debug, Clone)]
pub struct FleetWorldArgs {
    /// Scenario YAML (default: the built-in home world); its first robot is copied to make up
    /// the fleet.
    #[arg(long)]
    world: Option<PathBuf>,
    /// Robots in the fleet.
    #[arg(long, default_value_t = 4)]
    robots: usize,
    /// Seed of the world (robot start poses, randomization) and of the generated tasks.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Where the world process streams every robot live over Foxglove (`fleet run --foxglove`,
    /// `serve --fleet N --foxglove`); agents have no such flag.
    #[arg(skip)]
    foxglove: Option<std::net::SocketAddr>,
}

impl FleetWorldArgs {
    /// The fleet of `robots` robots in `world` (the home world when `None`), seeded by `seed`.
    pub(crate) fn new(
        world: Option<PathBuf>,
        robots: usize,
        seed: u64,
        foxglove: Option<std::net::SocketAddr>,
    ) -> FleetWorldArgs {
        FleetWorldArgs { world, robots, seed, foxglove }
    }

    fn scenario(&self) -> anyhow::Result<Scenario> {
        let scenario = match &self.world {
            Some(path) => ferrobot_sim::load_scenario(path)?,
            None => ferrobot_sim::parse_scenario(ferrobot_sim::HOME_WORLD_YAML, Path::new("worlds/home.yaml"))?,
        };
        Ok(ferrobot_fleet::world::with_robots(scenario, self.robots, self.seed)?)
    }

    pub(crate) fn world(&self) -> anyhow::Result<World> {
        Ok(World::new(self.scenario()?, self.seed)?)
    }
}

/// `ferrobot fleet run`.
#[derive(Args, Debug, Clone)]
pub struct FleetRunArgs {
    #[command(flatten)]
    world: FleetWorldArgs,
    /// Generated go-to tasks at free floor points (seeded); default twice the robots when no
    /// --task is given.
    #[arg(long)]
    tasks: Option<usize>,
    /// Also stream every robot's topics live over the Foxglove WebSocket protocol on this
    /// address, from the world process (e.g. 127.0.0.1:8765; open it in Foxglove or Lichtblick).
    #[arg(long, value_name = "ADDR")]
    foxglove: Option<std::net::SocketAddr>,
    /// A plain-language task for the fleet (repeatable), e.g. "go to the kitchen".
    #[arg(long = "task", value_name = "TEXT")]
    task: Vec<String>,
    /// A plain-language task for one robot (repeatable), e.g. `robot_0=go to the kitchen`.
    #[arg(long = "task-for", value_name = "ROBOT=TEXT")]
    task_for: Vec<String>,
    /// How free robots and queued tasks are matched: `hungarian` or `greedy`.
    #[arg(long, default_value = "hungarian")]
    policy: Policy,
    /// Release the tasks to the dispatcher this many at a time (a client submitting work as
    /// it comes), instead of queueing them all at the start.
    #[arg(long, value_name = "K")]
    open_tasks: Option<usize>,
    /// Kill robot ROBOT's agent with SIGKILL at SECONDS after the start (repeatable), e.g.
    /// `robot_1@20`; ROBOT `busy` kills a robot that is running a task then.
    #[arg(long = "kill", value_name = "ROBOT@SECONDS")]
    kill: Vec<String>,
    /// Start a killed agent again this many seconds after its kill (it rejoins the fleet).
    #[arg(long, value_name = "SECONDS")]
    restart_after: Option<f64>,
    /// Kill the world process at this many seconds (its robots' tasks end as failed).
    #[arg(long, value_name = "SECONDS")]
    kill_world_at: Option<f64>,
    /// Give up waiting for the tasks after this many seconds (those not done fail with the
    /// reason).
    #[arg(long, default_value_t = 900.0)]
    timeout: f64,
    /// The endpoint for the fleet's router to listen on (default: loopback, a free port).
    #[arg(long, value_name = "ENDPOINT")]
    listen: Option<String>,
    /// Do not start agents: wait for the robots' agents started elsewhere (other machines or network
    /// namespaces) to join, connecting to --listen.
    #[arg(long)]
    external_agents: bool,
    /// Write each process's log (stderr) into this directory.
    #[arg(long, value_name = "DIR")]
    logs: Option<PathBuf>,
    /// Leave the task history and the event log out of the report.
    #[arg(long)]
    brief: bool,
    /// Print one JSON object: the run's report.
    #[arg(long)]
    json: bool,
}

/// `ferrobot fleet agent`.
#[derive(Args, Debug, Clone)]
pub struct FleetAgentArgs {
    #[command(flatten)]
    world: FleetWorldArgs,
    /// The robot this agent drives (its topics live under `/<ROBOT>`).
    #[arg(long)]
    robot: String,
    #[command(flatten)]
    zenoh: ZenohArgs,
}

/// `ferrobot fleet bench`.
#[derive(Args, Debug, Clone)]
pub struct FleetBenchArgs {
    /// A small run: 4 robots and 12 tasks, 4 kills, scale up to 16 agents.
    #[arg(long)]
    quick: bool,
    /// Write each process's log into this directory.
    #[arg(long, value_name = "DIR")]
    logs: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Runs a `ferrobot fleet` command.
pub fn run(command: FleetCommand) -> anyhow::Result<()> {
    match command {
        FleetCommand::Run(args) => {
            let json = args.json;
            let report = run_fleet(&args)?;
            if json {
                return emit(true, &report);
            }
            print_report(&report);
            Ok(())
        }
        FleetCommand::Agent(args) => agent(&args),
        FleetCommand::Bench(args) => bench(&args),
        FleetCommand::Formation(args) => crate::fleet_formation::formation(&args),
        FleetCommand::FormationLeader(args) => crate::fleet_formation::leader(&args),
        FleetCommand::FormationFollower(args) => crate::fleet_formation::follower(&args),
    }
}

fn agent(args: &FleetAgentArgs) -> anyhow::Result<()> {
    let world = args.world.world()?;
    let index = world.robots.iter().position(|r| r.spec.name == args.robot).with_context(|| {
        format!("--robot {}: the fleet's world has robots robot_0 … robot_{}", args.robot, world.robots.len() - 1)
    })?;
    let spec = &world.robots[index].spec;
    // The arm the robot has, from the world file (the world process answers its
    // `manipulator/command`).
    let manipulator = if spec.arm.is_some() {
        let mut robot = SimulatedRobot::new(world.clone(), index)?;
        ferrobot_core::robot::Robot::manipulator(&mut robot).map(|m| m.spec())
    } else {
        None
    };
    let options = ferrobot_fleet::AgentOptions {
        manipulator,
        robot: args.robot.clone(),
        prior: ferrobot_fleet::world::prior_scene(&world),
        radius_m: spec.radius_m,
        step_s: world.step_s,
        max_tasks: None,
    };
    let mut zenoh = args.zenoh.options();
    // Through the router only: a fleet of n agents holds n links, not a peer mesh of n².
    zenoh.client = true;
    let context = ferrobot_ros::Context::open(&zenoh)
        .with_context(|| format!("opening a Zenoh session to {}", args.zenoh.connect.join(", ")))?;
    eprintln!("ferrobot fleet agent: {} on domain {}", args.robot, context.domain());
    ferrobot_fleet::run_agent(&context, options).with_context(|| format!("agent {}", args.robot))?;
    Ok(())
}

/// The tasks of a run: the --task commands parsed against the world, then generated ones.
fn tasks_of(args: &FleetRunArgs, world: &World) -> anyhow::Result<Vec<QueuedTask>> {
    let mut out = Vec::new();
    if !args.task.is_empty() || !args.task_for.is_empty() {
        let mut session = Session::new(Box::new(SimulatedRobot::new(world.clone(), 0)?));
        for (i, text) in args.task.iter().enumerate() {
            let spec = session.parse(text).map_err(|c| anyhow::anyhow!("--task {} ({text:?}): {}", i + 1, c.error))?;
            let waypoints = ferrobot_fleet::waypoints_of(&spec, world);
            out.push((text.clone(), spec, waypoints, None));
        }
        for (i, given) in args.task_for.iter().enumerate() {
            let (robot, text) = given
                .split_once('=')
                .with_context(|| format!("--task-for {} ({given:?}): expected ROBOT=TEXT", i + 1))?;
            anyhow::ensure!(
                world.robots.iter().any(|r| r.spec.name == robot),
                "--task-for {} ({given:?}): no robot `{robot}` (robots are robot_0 … robot_{})",
                i + 1,
                world.robots.len() - 1
            );
            let spec =
                session.parse(text).map_err(|c| anyhow::anyhow!("--task-for {} ({given:?}): {}", i + 1, c.error))?;
            let waypoints = ferrobot_fleet::waypoints_of(&spec, world);
            out.push((text.to_string(), spec, waypoints, Some(robot.to_string())));
        }
    }
    let given = args.task.len() + args.task_for.len();
    let generated = args.tasks.unwrap_or(if given == 0 { 2 * args.world.robots } else { 0 });
    let radius = world.robots.first().map_or(0.105, |r| r.spec.radius_m);
    let points = ferrobot_fleet::world::point_tasks(world, generated, radius, args.world.seed);
    anyhow::ensure!(
        points.len() == generated,
        "only {} free task points found in world `{}` (asked for {generated})",
        points.len(),
        world.name
    );
    for (text, p) in points {
        let spec = TaskSpec { steps: vec![Step::Navigate { target: Location::Point { x: p.x, y: p.y } }] };
        out.push((text, spec, vec![p], None));
    }
    Ok(out)
}

/// A task as the run submits it: its words, its spec, the places it drives through, and the
/// robot it was asked of.
type QueuedTask = (String, TaskSpec, Vec<Vec2>, Option<String>);

/// A kill the run carries out.
#[derive(Clone, Debug)]
struct Kill {
    robot: String,
    at_s: f64,
}

fn parse_kill(text: &str) -> anyhow::Result<Kill> {
    let (robot, at) =
        text.split_once('@').with_context(|| format!("--kill {text}: expected ROBOT@SECONDS, e.g. robot_1@20"))?;
    let at_s: f64 = at.parse().with_context(|| format!("--kill {text}: `{at}` is not a number of seconds"))?;
    anyhow::ensure!(at_s.is_finite() && at_s >= 0.0, "--kill {text}: seconds must be ≥ 0");
    Ok(Kill { robot: robot.to_string(), at_s })
}

/// A Zenoh router listening on `endpoint` in this process, and this process's session to it
/// (client mode: through the router only). `what` names the run in errors ("fleet").
pub(crate) fn router_and_session(
    endpoint: &str,
    what: &str,
) -> anyhow::Result<(ferrobot_ros::Router, ferrobot_ros::Context)> {
    let router = ferrobot_ros::Router::start(&[endpoint.to_string()], None)
        .with_context(|| format!("starting the {what}'s Zenoh router on {endpoint}"))?;
    let context = ferrobot_ros::Context::open(&ferrobot_ros::ContextOptions {
        connect: vec![endpoint.to_string()],
        client: true,
        ..ferrobot_ros::ContextOptions::default()
    })
    .with_context(|| format!("opening the {what}'s Zenoh session to its router"))?;
    Ok((router, context))
}

/// A free TCP port on loopback for a router.
pub(crate) fn free_port() -> anyhow::Result<u16> {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").context("finding a free port for the router")?;
    Ok(listener.local_addr()?.port())
}

/// Starts `ferrobot ARGS…` with its stderr in `logs/NAME.log` (or nowhere), its stdout piped
/// when `pipe_stdout` (a child whose report this process reads).
pub(crate) fn spawn(args: &[String], logs: Option<&Path>, name: &str, pipe_stdout: bool) -> anyhow::Result<Child> {
    let exe = std::env::current_exe().context("finding the ferrobot executable")?;
    let stderr = match logs {
        Some(dir) => {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            let path = dir.join(format!("{name}.log"));
            Stdio::from(std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?)
        }
        None => Stdio::null(),
    };
    Process::new(&exe)
        .args(args)
        .stdin(Stdio::null())
        .stdout(if pipe_stdout { Stdio::piped() } else { Stdio::null() })
        .stderr(stderr)
        .spawn()
        .with_context(|| format!("starting {} {}", exe.display(), args.join(" ")))
}

/// The world flags every child process gets, so they build the same fleet.
pub(crate) fn world_flags(world: &FleetWorldArgs) -> Vec<String> {
    let mut flags = vec!["--robots".to_string(), world.robots.to_string(), "--seed".into(), world.seed.to_string()];
    if let Some(path) = &world.world {
        flags.push("--world".into());
        flags.push(path.display().to_string());
    }
    flags
}

/// The world process's command line: `sim ros` with every robot namespaced, on `endpoint`.
pub(crate) fn world_process_args(world: &FleetWorldArgs, endpoint: &str) -> Vec<String> {
    let mut args = vec!["sim".to_string(), "ros".into(), "--namespaced".into(), "--connect".into(), endpoint.into()];
    args.extend(world_flags(world));
    if let Some(address) = world.foxglove {
        args.extend(["--foxglove".to_string(), address.to_string()]);
    }
    args
}

pub(crate) fn agent_args(world: &FleetWorldArgs, robot: &str, endpoint: &str) -> Vec<String> {
    let mut args = vec!["fleet".to_string(), "agent".into(), "--robot".into(), robot.to_string()];
    args.extend(world_flags(world));
    args.extend(["--connect".to_string(), endpoint.to_string()]);
    args
}

/// Kills every child still running.
pub(crate) struct Children(pub(crate) Vec<(String, Child)>);

impl Drop for Children {
    fn drop(&mut self) {
        for (_, child) in &mut self.0 {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Runs a fleet and returns its report.
pub fn run_fleet(args: &FleetRunArgs) -> anyhow::Result<FleetReport> {
    anyhow::ensure!(args.timeout.is_finite() && args.timeout > 0.0, "--timeout must be positive, got {}", args.timeout);
    let world = args.world.world()?;
    let names: Vec<String> = world.robots.iter().map(|r| r.spec.name.clone()).collect();
    let kills = args.kill.iter().map(|k| parse_kill(k)).collect::<anyhow::Result<Vec<_>>>()?;
    for k in &kills {
        anyhow::ensure!(
            names.contains(&k.robot) || k.robot == "busy",
            "--kill {}@{}: no robot `{}` (robots are {}, or `busy`)",
            k.robot,
            k.at_s,
            k.robot,
            names.join(", ")
        );
    }
    let tasks = tasks_of(args, &world)?;
    let endpoint = match &args.listen {
        Some(e) => e.clone(),
        None => format!("tcp/127.0.0.1:{}", free_port()?),
    };
    let (router, context) = router_and_session(&endpoint, "fleet")?;
    let radius = world.robots.first().map_or(0.105, |r| r.spec.radius_m);
    let floor = Arc::new(Floor::new(&world, radius));
    let mut coordinator = Coordinator::new(&context, floor, args.policy, &names)?;
    let logs = args.logs.as_deref();
    let mut children = Children(Vec::new());
    let world_args = world_process_args(&FleetWorldArgs { foxglove: args.foxglove, ..args.world.clone() }, &endpoint);
    children.0.push(("world".into(), spawn(&world_args, logs, "world", false)?));
    if !args.external_agents {
        for name in &names {
            children.0.push((name.clone(), spawn(&agent_args(&args.world, name, &endpoint), logs, name, false)?));
        }
    }
    eprintln!(
        "ferrobot fleet run: {} robots in `{}`, {} tasks, router {endpoint}{}",
        names.len(),
        world.name,
        tasks.len(),
        if args.external_agents { " (waiting for external agents)" } else { "" }
    );
    if let Some(k) = args.open_tasks {
        anyhow::ensure!(k > 0, "--open-tasks must be at least 1");
    }
    let mut held_back: std::collections::VecDeque<QueuedTask> = tasks.into();
    let release = |coordinator: &mut Coordinator, held_back: &mut std::collections::VecDeque<QueuedTask>| {
        let open = coordinator.dispatcher().tasks().iter().filter(|t| !t.state.is_settled()).count();
        let room = args.open_tasks.map_or(usize::MAX, |k| k.saturating_sub(open));
        for _ in 0..room {
            let Some((text, spec, waypoints, robot)) = held_back.pop_front() else { break };
            match robot {
                Some(robot) => coordinator.submit_for(&text, Some(spec), waypoints, &robot),
                None => coordinator.submit(&text, Some(spec), waypoints),
            };
        }
    };
    release(&mut coordinator, &mut held_back);
    let mut pending_kills = kills;
    let mut restarts: Vec<(String, f64)> = Vec::new();
    let mut world_killed = false;
    let start = Instant::now();
    loop {
        coordinator.step()?;
        release(&mut coordinator, &mut held_back);
        if coordinator.finished() && held_back.is_empty() {
            break;
        }
        let t = start.elapsed().as_secs_f64();
        if t > args.timeout {
            coordinator.stop(&format!("the run timed out after {:.0} s", args.timeout));
            break;
        }
        let due: Vec<Kill> = pending_kills.iter().filter(|k| k.at_s <= t).cloned().collect();
        pending_kills.retain(|k| k.at_s > t);
        for mut k in due {
            if k.robot == "busy" {
                match coordinator.busy_robot() {
                    Some(robot) => k.robot = robot,
                    None => {
                        // Nobody runs anything this instant: try again in a moment.
                        pending_kills.push(Kill { robot: "busy".into(), at_s: t + 0.2 });
                        continue;
                    }
                }
            }
            if let Some((_, child)) = children.0.iter_mut().find(|(n, _)| *n == k.robot) {
                // Child::kill is SIGKILL on Unix: no goodbye, the token goes with the socket.
                let _ = child.kill();
                let _ = child.wait();
                coordinator.note_kill(&k.robot);
                eprintln!("ferrobot fleet run: killed {} (SIGKILL) at {t:.1} s", k.robot);
                if let Some(after) = args.restart_after {
                    restarts.push((k.robot.clone(), t + after));
                }
            }
        }
        let due: Vec<String> = restarts.iter().filter(|r| r.1 <= t).map(|r| r.0.clone()).collect();
        restarts.retain(|r| r.1 > t);
        for robot in due {
            let child = spawn(&agent_args(&args.world, &robot, &endpoint), logs, &format!("{robot}-restarted"), false)?;
            if let Some(slot) = children.0.iter_mut().find(|(n, _)| *n == robot) {
                slot.1 = child;
            }
            eprintln!("ferrobot fleet run: restarted {robot} at {t:.1} s");
        }
        if let Some(at) = args.kill_world_at
            && !world_killed
            && t >= at
            && let Some((_, child)) = children.0.iter_mut().find(|(n, _)| n == "world")
        {
            let _ = child.kill();
            let _ = child.wait();
            world_killed = true;
            eprintln!("ferrobot fleet run: killed the world process at {t:.1} s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let mut report = coordinator.report();
    drop(children);
    drop(coordinator);
    let _ = context.close();
    let _ = router.close();
    if args.brief {
        report.task_history.clear();
        report.events.clear();
    }
    Ok(report)
}

fn print_report(r: &FleetReport) {
    outln!(
        "{} robots, {} tasks ({:?}): {} done, {} failed, {} run twice; {} attempts; makespan {:.1} s; {} collisions, closest {:.3} m",
        r.robots,
        r.tasks,
        r.policy,
        r.succeeded,
        r.failed,
        r.duplicates,
        r.attempts,
        r.makespan_s,
        r.collisions,
        r.min_clearance_m
    );
    for f in &r.failovers {
        outln!(
            "  {} lost at {:.2} s (task {}): re-dispatched {}",
            f.robot,
            f.lost_s,
            f.task.map_or("none".to_string(), |t| t.to_string()),
            f.latency_s.map_or("never".to_string(), |l| format!("{l:.3} s after the kill"))
        );
    }
    if let Some(why) = &r.aborted {
        outln!("  stopped early: {why}");
    }
}

/// The benchmark's report.
#[derive(Serialize)]
struct FleetBench {
    robots: usize,
    tasks: usize,
    hungarian: FleetReport,
    greedy: FleetReport,
    one_robot: FleetReport,
    makespan_vs_one_robot: f64,
    makespan_vs_greedy: f64,
    failover: FailoverFigures,
    passages: Vec<PassageRun>,
    scale: Vec<ScalePoint>,
}

/// Robots sent through a passage one robot wide from both sides.
#[derive(Serialize)]
struct PassageRun {
    world: &'static str,
    robots: usize,
    succeeded: usize,
    collisions: u32,
    /// Times a robot waited for the passage.
    holds: u32,
    /// From the first hand-out to the last robot through (s).
    makespan_s: f64,
    min_clearance_m: f64,
}

#[derive(Serialize)]
struct FailoverFigures {
    kills: usize,
    redispatched: usize,
    latency_s: Vec<f64>,
    median_s: f64,
    max_s: f64,
    duplicates: u32,
    succeeded: usize,
    tasks: usize,
}

#[derive(Serialize)]
struct ScalePoint {
    agents: usize,
    /// Every agent joined and reported within the wait.
    joined: usize,
    /// Statuses the dispatcher heard per second, against the 10 per agent they send.
    statuses_per_s: f64,
    /// Fraction of agents whose status was fresh (< 0.5 s old) at the end: the fleet keeps up.
    fresh: f64,
    /// Resident memory of one agent process (MiB), from /proc.
    agent_rss_mib: Option<f64>,
    /// The world process's CPU use over the window (cores).
    world_cpu: Option<f64>,
    /// All agents' CPU use over the window (cores).
    agents_cpu: Option<f64>,
}

fn bench(args: &FleetBenchArgs) -> anyhow::Result<()> {
    let (robots, tasks, kills, scales) =
        if args.quick { (4, 12, 4, vec![4, 8, 16]) } else { (8, 40, 20, vec![8, 16, 32, 50]) };
    let base = |robots: usize, tasks: usize, policy: Policy| FleetRunArgs {
        world: FleetWorldArgs { world: None, robots, seed: 0, foxglove: None },
        foxglove: None,
        tasks: Some(tasks),
        task: Vec::new(),
        task_for: Vec::new(),
        open_tasks: None,
        policy,
        kill: Vec::new(),
        restart_after: None,
        kill_world_at: None,
        timeout: 1800.0,
        listen: None,
        external_agents: false,
        logs: args.logs.clone(),
        brief: true,
        json: true,
    };
    eprintln!("fleet bench: {robots} robots, {tasks} tasks, Hungarian");
    let hungarian = run_fleet(&base(robots, tasks, Policy::Hungarian))?;
    eprintln!("fleet bench: {robots} robots, {tasks} tasks, greedy");
    let greedy = run_fleet(&base(robots, tasks, Policy::Greedy))?;
    eprintln!("fleet bench: 1 robot, {tasks} tasks");
    let one_robot = run_fleet(&base(1, tasks, Policy::Hungarian))?;
    // Failover: kills spread over the run, each agent restarted 2 s later so the fleet keeps
    // its size; the latency is from SIGKILL to the held task's next assignment.
    eprintln!("fleet bench: failover, {kills} kills");
    let mut failover_args = base(robots, tasks, Policy::Hungarian);
    failover_args.restart_after = Some(2.0);
    // Half the fleet's worth of work open at a time: a robot is free when another dies, so
    // the figure is the failover's own latency, not the wait for a robot to finish.
    failover_args.open_tasks = Some(robots / 2);
    failover_args.kill = (0..kills).map(|k| format!("busy@{}", 8.0 + 4.0 * k as f64)).collect();
    let failed_over = run_fleet(&failover_args)?;
    let latency: Vec<f64> = failed_over.failovers.iter().filter_map(|f| f.latency_s).collect();
    let failover = FailoverFigures {
        kills,
        redispatched: latency.len(),
        median_s: ferrobot_core::stats::median(&latency).unwrap_or(f64::NAN),
        max_s: latency.iter().copied().fold(0.0, f64::max),
        latency_s: latency,
        duplicates: failed_over.duplicates,
        succeeded: failed_over.succeeded,
        tasks: failed_over.tasks,
    };
    // Narrow passages: two robots swapping ends of a one-robot corridor, four robots crossing
    // one door both ways.
    let mut passages = Vec::new();
    let fleet_world = |name: &str| Path::new(env!("CARGO_MANIFEST_DIR")).join("../fleet/worlds").join(name);
    for (world, robots, tasks) in [
        ("corridor", 2, vec!["robot_0=go to (4.5, 1.5)", "robot_1=go to (0.5, 1.5)"]),
        (
            "doorway",
            4,
            vec![
                "robot_0=go to (4.2, 2.7)",
                "robot_1=go to (4.2, 1.3)",
                "robot_2=go to (0.8, 2.7)",
                "robot_3=go to (0.8, 1.3)",
            ],
        ),
    ] {
        eprintln!("fleet bench: {world}");
        let mut run = base(robots, 0, Policy::Hungarian);
        run.world.world = Some(fleet_world(&format!("{world}.yaml")));
        run.tasks = Some(0);
        run.task_for = tasks.iter().map(|t| t.to_string()).collect();
        let r = run_fleet(&run)?;
        passages.push(PassageRun {
            world,
            robots,
            succeeded: r.succeeded,
            collisions: r.collisions,
            holds: r.holds,
            makespan_s: r.makespan_s,
            min_clearance_m: r.min_clearance_m,
        });
    }
    let mut scale = Vec::new();
    for agents in scales {
        eprintln!("fleet bench: scale, {agents} agents");
        scale.push(scale_point(agents, args.logs.as_deref())?);
    }
    let report = FleetBench {
        robots,
        tasks,
        makespan_vs_one_robot: one_robot.makespan_s / hungarian.makespan_s.max(1e-9),
        makespan_vs_greedy: greedy.makespan_s / hungarian.makespan_s.max(1e-9),
        hungarian,
        greedy,
        one_robot,
        failover,
        passages,
        scale,
    };
    if args.json {
        return emit(true, &report);
    }
    outln!(
        "{} robots, {} tasks: makespan {:.1} s Hungarian, {:.1} s greedy, {:.1} s one robot ({:.2}× faster than one robot, {:.2}× against greedy)",
        robots,
        tasks,
        report.hungarian.makespan_s,
        report.greedy.makespan_s,
        report.one_robot.makespan_s,
        report.makespan_vs_one_robot,
        report.makespan_vs_greedy
    );
    outln!(
        "failover: {} of {} kills re-dispatched, median {:.3} s, max {:.3} s; {} duplicates",
        report.failover.redispatched,
        report.failover.kills,
        report.failover.median_s,
        report.failover.max_s,
        report.failover.duplicates
    );
    for p in &report.passages {
        outln!(
            "{}: {} robots, {} done, {} collisions, {} waits, {:.1} s",
            p.world,
            p.robots,
            p.succeeded,
            p.collisions,
            p.holds,
            p.makespan_s
        );
    }
    for s in &report.scale {
        outln!(
            "scale: {} agents, {} joined, {:.0} statuses/s heard, {:.0} % fresh",
            s.agents,
            s.joined,
            s.statuses_per_s,
            100.0 * s.fresh
        );
    }
    Ok(())
}

/// CPU seconds (user + system) a process has used, from /proc (Linux).
fn cpu_seconds(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let after = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn rss_mib(pid: u32) -> Option<f64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Starts `agents` robots with no tasks and measures, over 10 s once they joined, whether the
/// fleet keeps up: statuses heard per second and how fresh each agent's is.
fn scale_point(agents: usize, logs: Option<&Path>) -> anyhow::Result<ScalePoint> {
    let world_args = FleetWorldArgs { world: None, robots: agents, seed: 0, foxglove: None };
    let world = world_args.world()?;
    let names: Vec<String> = world.robots.iter().map(|r| r.spec.name.clone()).collect();
    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let router = ferrobot_ros::Router::start(std::slice::from_ref(&endpoint), None)?;
    let context = ferrobot_ros::Context::open(&ferrobot_ros::ContextOptions {
        connect: vec![endpoint.clone()],
        client: true,
        ..ferrobot_ros::ContextOptions::default()
    })?;
    let node = context.node("/", "fleet_scale_probe")?;
    let statuses = node.subscription::<ferrobot_ros::msgs::std_msgs::StringMessage>(
        ferrobot_fleet::protocol::STATUS_TOPIC,
        ferrobot_ros::wire::Qos::reliable(10_000),
    )?;
    let mut children = Children(Vec::new());
    let world_cmd = world_process_args(&world_args, &endpoint);
    children.0.push(("world".into(), spawn(&world_cmd, logs, &format!("scale{agents}-world"), false)?));
    for name in &names {
        children.0.push((
            name.clone(),
            spawn(&agent_args(&world_args, name, &endpoint), logs, &format!("scale{agents}-{name}"), false)?,
        ));
    }
    // Wait (up to 60 s) for every agent to be heard.
    let mut heard = std::collections::BTreeMap::<String, f64>::new();
    let wait = Instant::now();
    while heard.len() < agents && wait.elapsed() < Duration::from_secs(60) {
        for r in statuses.drain() {
            if let Ok(s) = serde_json::from_str::<ferrobot_fleet::protocol::AgentStatus>(&r.message.data) {
                heard.insert(s.robot.clone(), s.stamp_s);
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let joined = heard.len();
    let pids: Vec<u32> = children.0.iter().map(|(_, c)| c.id()).collect();
    let cpu0: Vec<Option<f64>> = pids.iter().map(|&p| cpu_seconds(p)).collect();
    let window = Duration::from_secs(10);
    let t0 = Instant::now();
    let mut count = 0usize;
    while t0.elapsed() < window {
        for r in statuses.drain() {
            count += 1;
            if let Ok(s) = serde_json::from_str::<ferrobot_fleet::protocol::AgentStatus>(&r.message.data) {
                heard.insert(s.robot.clone(), s.stamp_s);
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let elapsed = t0.elapsed().as_secs_f64();
    let cpu1: Vec<Option<f64>> = pids.iter().map(|&p| cpu_seconds(p)).collect();
    let now = ferrobot_fleet::protocol::now_s();
    let fresh = heard.values().filter(|&&stamp| now - stamp < 0.5).count() as f64 / agents as f64;
    let used = |i: usize| -> Option<f64> { Some((cpu1[i]? - cpu0[i]?) / elapsed) };
    let agents_cpu: Option<f64> = (1..pids.len()).map(used).sum();
    let point = ScalePoint {
        agents,
        joined,
        statuses_per_s: count as f64 / elapsed,
        fresh,
        agent_rss_mib: pids.get(1).and_then(|&p| rss_mib(p)),
        world_cpu: used(0),
        agents_cpu,
    };
    drop(children);
    let _ = context.close();
    let _ = router.close();
    Ok(point)
}
