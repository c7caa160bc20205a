//! `ferrobot fleet carry …`: cooperative transport across processes — a Zenoh router in this
//! process, the carry world (`fleet carry-world`: the simulator with the beam on two robots)
//! and one carrier process per robot (`fleet carrier`), each a ROS 2 node; see
//! `ferrobot_fleet::carry`. The fleet's other commands are `fleet.rs`'s, flattened in here.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use clap::{Args, Subcommand};
use ferrobot_core::Vec2;
use ferrobot_fleet::carry::{
    BEAM_TOPIC, Beam, BeamState, CARRY_WORLD_YAML, CarrierOptions, CarrierState, FOLLOWER_TOPIC, LEADER_TOPIC,
    PairLimits, Phase, Role, WorldOptions, parse_carry, run_carrier, run_carry_world,
};
use ferrobot_ros::msgs::std_msgs::StringMessage;
use serde::Serialize;

use crate::fleet::{Children, free_port, spawn};
use crate::output::emit;
use crate::ros::ZenohArgs;

/// The task when none is given.
const DEFAULT_TASK: &str = "carry the long beam to the kitchen";

/// Every `ferrobot fleet` command: `fleet.rs`'s and the carry's.
#[derive(Subcommand, Debug)]
pub enum FleetCommands {
    #[command(flatten)]
    Fleet(crate::fleet::FleetCommand),
    /// Two robot processes carry a 1.5 m beam through a doorway: the world holds the beam and
    /// drops it if the robots' spacing strays past ±5 cm or their headings part; the pair plans
    /// as one body; either carrier lost stops both.
    Carry(FleetCarryArgs),
    /// The carry's world process: the simulator's robots on ROS 2 and the beam on robot_0 and
    /// robot_1 (what `fleet carry` starts).
    CarryWorld(CarryWorldArgs),
    /// One carrier robot's process: robot_0 plans and leads, robot_1 follows (what `fleet
    /// carry` starts for each).
    Carrier(CarrierArgs),
}

/// The world every process of a carry builds.
#[derive(Args, Debug, Clone)]
pub struct CarryWorldFlags {
    /// Scenario YAML of the carry's world (default: the fleet's carry world — two rooms, a door
    /// 0.6 m wide, robot_0 and robot_1 holding the beam 1.5 m apart).
    #[arg(long)]
    world: Option<PathBuf>,
    /// Seed of the world and of the pair's planner.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

impl CarryWorldFlags {
    fn world(&self) -> anyhow::Result<ferrobot_sim::World> {
        let scenario = match &self.world {
            Some(path) => ferrobot_sim::load_scenario(path)?,
            None => ferrobot_sim::parse_scenario(CARRY_WORLD_YAML, Path::new("crates/fleet/worlds/carry.yaml"))?,
        };
        let world = ferrobot_sim::World::new(scenario, self.seed)?;
        anyhow::ensure!(
            world.robots.len() >= 2,
            "world `{}` has {} robot(s); a carry needs two (the first two hold the beam)",
            world.name,
            world.robots.len()
        );
        Ok(world)
    }

    fn flags(&self) -> Vec<String> {
        let mut flags = vec!["--seed".to_string(), self.seed.to_string()];
        if let Some(path) = &self.world {
            flags.push("--world".into());
            flags.push(path.display().to_string());
        }
        flags
    }
}

/// `ferrobot fleet carry`.
#[derive(Args, Debug, Clone)]
pub struct FleetCarryArgs {
    #[command(flatten)]
    world: CarryWorldFlags,
    /// A plain-language task for the pair: carry the beam to a place or a point.
    #[arg(long, value_name = "TEXT", default_value = DEFAULT_TASK)]
    task: String,
    /// Kill carrier ROBOT's process with SIGKILL SECONDS after the pair starts moving, e.g.
    /// `robot_1@3`.
    #[arg(long = "kill", value_name = "ROBOT@SECONDS")]
    kill: Option<String>,
    /// Give up waiting for the beam to arrive after this many seconds.
    #[arg(long, default_value_t = 120.0)]
    timeout: f64,
    /// Write each process's log (stderr) into this directory.
    #[arg(long, value_name = "DIR")]
    logs: Option<PathBuf>,
    /// Print one JSON object: the run's report.
    #[arg(long)]
    json: bool,
}

/// `ferrobot fleet carry-world`.
#[derive(Args, Debug, Clone)]
pub struct CarryWorldArgs {
    #[command(flatten)]
    world: CarryWorldFlags,
    #[command(flatten)]
    zenoh: ZenohArgs,
}

/// `ferrobot fleet carrier`.
#[derive(Args, Debug, Clone)]
pub struct CarrierArgs {
    #[command(flatten)]
    world: CarryWorldFlags,
    /// The robot this carrier drives (its topics live under `/<ROBOT>`): the world's first
    /// robot leads, its second follows.
    #[arg(long)]
    robot: String,
    /// Where the beam's centre goes, `X,Y` in metres (the leader's; the follower ignores it).
    #[arg(long, value_name = "X,Y")]
    beam_goal: Option<String>,
    /// Give up waiting for the beam to arrive after this many seconds of carrying.
    #[arg(long, default_value_t = 120.0)]
    timeout: f64,
    #[command(flatten)]
    zenoh: ZenohArgs,
}

/// Runs a `ferrobot fleet` command.
pub fn run(command: FleetCommands) -> anyhow::Result<()> {
    match command {
        FleetCommands::Fleet(command) => crate::fleet::run(command),
        FleetCommands::Carry(args) => carry(&args),
        FleetCommands::CarryWorld(args) => world(&args),
        FleetCommands::Carrier(args) => carrier(&args),
    }
}

fn client_context(zenoh: &ZenohArgs) -> anyhow::Result<ferrobot_ros::Context> {
    let mut options = zenoh.options();
    // Through the router only, as the fleet's other processes.
    options.client = true;
    ferrobot_ros::Context::open(&options)
        .with_context(|| format!("opening a Zenoh session to {}", zenoh.connect.join(", ")))
}

fn world(args: &CarryWorldArgs) -> anyhow::Result<()> {
    let world = args.world.world()?;
    let context = client_context(&args.zenoh)?;
    let options = WorldOptions { leader: 0, follower: 1, beam: Beam::LONG, cmd_timeout_s: 0.5, duration_s: None };
    run_carry_world(&context, world, options).context("carry world")?;
    let _ = context.close();
    Ok(())
}

fn parse_point(text: &str) -> anyhow::Result<Vec2> {
    let parsed = text.split_once(',').and_then(|(x, y)| Some((x.trim().parse().ok()?, y.trim().parse().ok()?)));
    match parsed {
        Some((x, y)) if f64::is_finite(x) && f64::is_finite(y) => Ok(Vec2::new(x, y)),
        _ => anyhow::bail!("--beam-goal {text}: expected X,Y in metres, e.g. 3.5,1.2"),
    }
}

fn carrier(args: &CarrierArgs) -> anyhow::Result<()> {
    let world = args.world.world()?;
    let names: Vec<String> = world.robots.iter().map(|r| r.spec.name.clone()).collect();
    let (role, partner) = if args.robot == names[0] {
        (Role::Leader, names[1].clone())
    } else if args.robot == names[1] {
        (Role::Follower, names[0].clone())
    } else {
        anyhow::bail!("--robot {}: the carriers are {} (leader) and {} (follower)", args.robot, names[0], names[1]);
    };
    let goal = args.beam_goal.as_deref().map(parse_point).transpose()?;
    anyhow::ensure!(
        role == Role::Follower || goal.is_some(),
        "--robot {}: the leader needs --beam-goal X,Y",
        args.robot
    );
    let options = CarrierOptions {
        robot: args.robot.clone(),
        partner,
        role,
        goal,
        prior: ferrobot_fleet::world::prior_scene(&world),
        radius_m: world.robots[0].spec.radius_m,
        step_s: world.step_s,
        beam: Beam::LONG,
        limits: PairLimits::default(),
        seed: args.world.seed,
        join_timeout_s: 60.0,
        time_limit_s: args.timeout,
    };
    let context = client_context(&args.zenoh)?;
    eprintln!("ferrobot fleet carrier: {} ({role:?})", args.robot);
    let summary = run_carrier(&context, options).with_context(|| format!("carrier {}", args.robot))?;
    eprintln!("ferrobot fleet carrier: {} ends: {:?}", summary.robot, summary.phase);
    let _ = context.close();
    Ok(())
}

/// A kill carried out.
#[derive(Clone, Debug, Serialize)]
struct KillDone {
    robot: String,
    /// Seconds after the pair started moving.
    at_s: f64,
    /// From the kill until this process heard the run end (the other carrier's stop, with its
    /// reason) (s).
    stopped_after_s: Option<f64>,
}

/// A carrier's last word.
#[derive(Clone, Debug, Serialize)]
struct CarrierEnd {
    robot: String,
    #[serde(flatten)]
    phase: Phase,
}

/// The run's report.
#[derive(Debug, Serialize)]
struct CarryReport {
    task: String,
    destination: String,
    goal: [f64; 2],
    /// The beam arrived at the goal, held all the way.
    done: bool,
    /// Why the run ended: arrival, or the first failure heard (a carrier's or the beam's).
    reason: String,
    /// From the pair's start to the end (s, wall clock; none if it never started).
    duration_s: Option<f64>,
    /// From this command's start until the pair started moving (s): processes, connection,
    /// planning.
    startup_s: Option<f64>,
    /// Largest |distance between the holding points − 1.5 m| while the beam was held, from the
    /// robots' true poses in the world process (m).
    max_spacing_error_m: f64,
    spacing_tolerance_m: f64,
    /// Largest difference of the two robots' true headings while held (rad).
    max_heading_difference_rad: f64,
    heading_tolerance_rad: f64,
    /// Robot contacts (walls, each other) and beam-wall contacts in the world.
    collisions: u64,
    /// The planned path of the beam's centre (m) and its turning about the centre (rad).
    path_length_m: Option<f64>,
    turning_rad: Option<f64>,
    plan_pieces: Option<usize>,
    planned_duration_s: Option<f64>,
    planning_s: Option<f64>,
    /// The world still had the beam on both robots at the end, and why it fell if it did.
    beam_held: bool,
    beam_dropped: Option<String>,
    /// Where the beam's centre ended (true poses): x, y (m), axis (rad).
    beam_pose: Option<[f64; 3]>,
    carriers: Vec<CarrierEnd>,
    kills: Vec<KillDone>,
}

fn parse_kill(text: &str, names: &[String]) -> anyhow::Result<(String, f64)> {
    let (robot, at) =
        text.split_once('@').with_context(|| format!("--kill {text}: expected ROBOT@SECONDS, e.g. robot_1@3"))?;
    let at_s: f64 = at.parse().with_context(|| format!("--kill {text}: `{at}` is not a number of seconds"))?;
    anyhow::ensure!(at_s.is_finite() && at_s >= 0.0, "--kill {text}: seconds must be ≥ 0");
    anyhow::ensure!(
        names.iter().take(2).any(|n| n == robot),
        "--kill {text}: no carrier `{robot}` (the carriers are {} and {})",
        names[0],
        names[1]
    );
    Ok((robot.to_string(), at_s))
}

fn carry(args: &FleetCarryArgs) -> anyhow::Result<()> {
    let json = args.json;
    let report = run_carry(args)?;
    if json {
        return emit(true, &report);
    }
    outln!(
        "{}: {} — {}; {:.1} s, spacing error ≤ {:.3} m, heading difference ≤ {:.3} rad, {} collisions, path {:.2} m",
        report.task,
        if report.done { "done" } else { "FAILED" },
        report.reason,
        report.duration_s.unwrap_or(f64::NAN),
        report.max_spacing_error_m,
        report.max_heading_difference_rad,
        report.collisions,
        report.path_length_m.unwrap_or(f64::NAN)
    );
    Ok(())
}

fn run_carry(args: &FleetCarryArgs) -> anyhow::Result<CarryReport> {
    anyhow::ensure!(args.timeout.is_finite() && args.timeout > 0.0, "--timeout must be positive, got {}", args.timeout);
    let world = args.world.world()?;
    let names: Vec<String> = world.robots.iter().map(|r| r.spec.name.clone()).collect();
    let task = parse_carry(&args.task, &world).map_err(|e| anyhow::anyhow!("--task: {e}"))?;
    let mut kill = args.kill.as_deref().map(|k| parse_kill(k, &names)).transpose()?;
    // The beam must be on the robots before anything starts.
    Beam::LONG.check(world.robots[0].pose, world.robots[1].pose).map_err(|why| {
        anyhow::anyhow!("world `{}`: {} and {} do not start holding the beam: {why}", world.name, names[0], names[1])
    })?;
    let logs = args.logs.as_deref();
    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let router = ferrobot_ros::Router::start(std::slice::from_ref(&endpoint), None)
        .with_context(|| format!("starting the carry's Zenoh router on {endpoint}"))?;
    let context = ferrobot_ros::Context::open(&ferrobot_ros::ContextOptions {
        connect: vec![endpoint.clone()],
        client: true,
        ..ferrobot_ros::ContextOptions::default()
    })
    .context("opening this process's Zenoh session")?;
    let probe = context.node("/", "carry_run")?;
    let qos = ferrobot_ros::wire::Qos::reliable(1000);
    let beams = probe.subscription::<StringMessage>(BEAM_TOPIC, qos)?;
    let leaders = probe.subscription::<StringMessage>(LEADER_TOPIC, qos)?;
    let followers = probe.subscription::<StringMessage>(FOLLOWER_TOPIC, qos)?;

    let begun = Instant::now();
    let mut children = Children(Vec::new());
    let connect = ["--connect".to_string(), endpoint.clone()];
    let mut cmd = vec!["fleet".to_string(), "carry-world".into()];
    cmd.extend(args.world.flags());
    cmd.extend(connect.iter().cloned());
    children.0.push(("world".into(), spawn(&cmd, logs, "world", false)?));
    for (i, name) in names.iter().take(2).enumerate() {
        let mut cmd = vec!["fleet".to_string(), "carrier".into(), "--robot".into(), name.clone()];
        if i == 0 {
            cmd.extend(["--beam-goal".to_string(), format!("{},{}", task.goal.x, task.goal.y)]);
        }
        cmd.extend(["--timeout".to_string(), args.timeout.to_string()]);
        cmd.extend(args.world.flags());
        cmd.extend(connect.iter().cloned());
        children.0.push((name.clone(), spawn(&cmd, logs, name, false)?));
    }
    eprintln!("ferrobot fleet carry: {:?} → ({:.2}, {:.2}), router {endpoint}", task.text, task.goal.x, task.goal.y);

    let mut beam: Option<BeamState> = None;
    let mut leader: Option<CarrierState> = None;
    let mut follower: Option<CarrierState> = None;
    let mut moving: Option<(Instant, f64)> = None;
    let mut kills = Vec::new();
    let mut ended: Option<(bool, String, Option<BeamState>)> = None;
    while ended.is_none() {
        for r in beams.drain() {
            if let Ok(s) = serde_json::from_str::<BeamState>(&r.message.data) {
                beam = Some(s);
            }
        }
        for (sub, slot) in [(&leaders, &mut leader), (&followers, &mut follower)] {
            for r in sub.drain() {
                if let Ok(s) = serde_json::from_str::<CarrierState>(&r.message.data) {
                    *slot = Some(s);
                }
            }
        }
        if moving.is_none() && leader.as_ref().is_some_and(|l| l.phase != Phase::Waiting) {
            moving = Some((Instant::now(), begun.elapsed().as_secs_f64()));
        }
        // The first word of an end: a carrier's failure, the beam's fall, the leader's arrival.
        for s in [&leader, &follower].into_iter().flatten() {
            if let Phase::Failed(why) = &s.phase
                && ended.is_none()
            {
                ended = Some((false, why.clone(), beam.clone()));
            }
        }
        if ended.is_none()
            && let Some(why) = beam.as_ref().and_then(|b| b.dropped.clone())
        {
            ended = Some((false, format!("carry: {why}"), beam.clone()));
        }
        if ended.is_none() && leader.as_ref().is_some_and(|l| l.phase == Phase::Done) {
            ended = Some((true, format!("the beam is at {}", task.destination), beam.clone()));
        }
        if ended.is_none() && begun.elapsed().as_secs_f64() > args.timeout {
            ended =
                Some((false, format!("carry: the beam was not at the goal after {:.0} s", args.timeout), beam.clone()));
        }
        if let Some((robot, at)) = &kill
            && let Some((since, _)) = moving
            && since.elapsed().as_secs_f64() >= *at
        {
            if let Some((_, child)) = children.0.iter_mut().find(|(n, _)| n == robot) {
                // Child::kill is SIGKILL on Unix: no goodbye, the token goes with the socket.
                let _ = child.kill();
                let _ = child.wait();
                let at_s = since.elapsed().as_secs_f64();
                eprintln!("ferrobot fleet carry: killed {robot} (SIGKILL) at {at_s:.1} s");
                kills.push(KillDone { robot: robot.clone(), at_s, stopped_after_s: None });
            }
            kill = None;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let (done, reason, at_end) = ended.unwrap_or((false, String::new(), None));
    let ended_after = moving.map(|(since, _)| since.elapsed().as_secs_f64());
    if let Some(k) = kills.first_mut() {
        k.stopped_after_s = ended_after.map(|t| t - k.at_s);
    }
    // The other carrier's last word (it stops too), for half a second.
    let linger = Instant::now();
    while linger.elapsed() < Duration::from_millis(500) {
        for (sub, slot) in [(&leaders, &mut leader), (&followers, &mut follower)] {
            for r in sub.drain() {
                if let Ok(s) = serde_json::from_str::<CarrierState>(&r.message.data) {
                    *slot = Some(s);
                }
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    // The leader's own clock for an arrival; this process's for a stop.
    let duration_s = if done { leader.as_ref().and_then(|l| l.elapsed_s).or(ended_after) } else { ended_after };
    let plan = leader.as_ref().and_then(|l| l.plan);
    let measured = at_end.or(beam);
    drop(children);
    drop(probe);
    let _ = context.close();
    let _ = router.close();
    let mut carriers = Vec::new();
    for s in [leader, follower].into_iter().flatten() {
        carriers.push(CarrierEnd { robot: s.robot, phase: s.phase });
    }
    let beam_spec = Beam::LONG;
    Ok(CarryReport {
        task: task.text.clone(),
        destination: task.destination.clone(),
        goal: [task.goal.x, task.goal.y],
        done,
        reason,
        duration_s,
        startup_s: moving.map(|(_, at)| at),
        max_spacing_error_m: measured.as_ref().map_or(0.0, |b| b.max_spacing_error_m),
        spacing_tolerance_m: beam_spec.spacing_tolerance_m,
        max_heading_difference_rad: measured.as_ref().map_or(0.0, |b| b.max_heading_difference_rad),
        heading_tolerance_rad: beam_spec.heading_tolerance_rad,
        collisions: measured.as_ref().map_or(0, |b| b.collisions),
        path_length_m: plan.map(|p| p.length_m),
        turning_rad: plan.map(|p| p.turning_rad),
        plan_pieces: plan.map(|p| p.pieces),
        planned_duration_s: plan.map(|p| p.duration_s),
        planning_s: plan.map(|p| p.planning_s),
        beam_held: measured.as_ref().is_some_and(|b| b.held),
        beam_dropped: measured.as_ref().and_then(|b| b.dropped.clone()),
        beam_pose: measured.as_ref().map(|b| b.pose),
        carriers,
        kills,
    })
}
