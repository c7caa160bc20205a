//! `ferrobot fleet formation …`: the formation thesis's deployment across processes — a Zenoh
//! router in this process, one world process (`ferrobot sim ros --namespaced`), one leader
//! process (`fleet formation-leader`, driving robot_0) and one process per follower robot
//! (`fleet formation-follower`), each a ROS 2 node; see `ferrobot_fleet::formation`.

use std::io::Read as _;
use std::path::PathBuf;

use std::time::{Duration, Instant};

use anyhow::Context as _;
use clap::Args;
use ferrobot_fleet::formation::{
    FollowerController, FollowerOptions, FormationSpec, FormationTarget, LeaderOptions, LeaderReport, TARGET_TOPIC,
    run_follower, run_leader,
};
use ferrobot_ros::msgs::std_msgs::StringMessage;
use ferrobot_swarm::{FormationConfig, FormationReport, Shape, run_formation, run_formation_traced};
use serde::Serialize;

use crate::fleet::{Children, free_port, spawn};
use crate::output::emit;
use crate::ros::ZenohArgs;

/// The formation's tolerance (m), as the in-process one's.
const TOLERANCE_M: f64 = 0.05;
/// The policy's hand-over distance to the slot driver (m): the training env's goal tolerance.
const POLICY_HANDOVER_M: f64 = 0.1;
/// The LiDAR beams of the formation world's robots.
const BEAMS: usize = 72;

/// The world every process of a formation builds.
#[derive(Args, Debug, Clone)]
pub struct FormationWorldArgs {
    /// Scenario YAML of the formation's world (written by `fleet formation`).
    #[arg(long)]
    world: PathBuf,
    /// Robots in it, the leader included.
    #[arg(long)]
    robots: usize,
    /// Seed of the world.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

impl FormationWorldArgs {
    fn world(&self) -> anyhow::Result<ferrobot_sim::World> {
        let scenario = ferrobot_sim::load_scenario(&self.world)?;
        let scenario = ferrobot_fleet::world::with_robots(scenario, self.robots, self.seed)?;
        Ok(ferrobot_sim::World::new(scenario, self.seed)?)
    }
}

/// `ferrobot fleet formation`.
#[derive(Args, Debug, Clone)]
pub struct FleetFormationArgs {
    /// Robots, the leader (robot_0) included.
    #[arg(long, default_value_t = 4)]
    robots: usize,
    /// line, circle, square, triangle or polygon:K.
    #[arg(long, default_value = "line")]
    shape: String,
    /// Distance between neighbouring slots (m).
    #[arg(long, default_value_t = 0.8)]
    spacing: f64,
    /// Seed of the start positions (those of `ferrobot swarm form --seed S`).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Kill follower ROBOT's process with SIGKILL SECONDS after the leader's first slot
    /// assignment (so the leader has to reassign), e.g. `robot_2@3` (repeatable).
    #[arg(long = "kill", value_name = "ROBOT@SECONDS")]
    kill: Vec<String>,
    /// Give up waiting for the shape after this many seconds.
    #[arg(long, default_value_t = 300.0)]
    timeout: f64,
    /// Write each process's log (stderr) and the world file into this directory.
    #[arg(long, value_name = "DIR")]
    logs: Option<PathBuf>,
    /// The followers' controller: `orca` (a straight wish to the slot, ORCA against the
    /// others, the LiDAR's veto) or `policy` (the learned policy of `--policy-file` on the thesis's
    /// 20-beam LiDAR observation, with the same arrival rule and veto).
    #[arg(long, default_value = "orca", value_name = "orca|policy")]
    controller: String,
    /// The learned policy file of `--controller policy`, written by `ferrobot swarm train-formation
    /// --algo ddpg --save FILE` (or td3, sac).
    #[arg(long = "policy-file", value_name = "FILE")]
    policy: Option<PathBuf>,
    /// With `--controller policy`: the slot driver takes over within this distance of the slot
    /// (m). The default is the training env's goal tolerance: the policy learned to come within
    /// 0.1 m, where its episodes end, and never saw what lies inside; with 0 it drives all the
    /// way and circles its slot (the formation's arrival needs 0.025 m).
    #[arg(long, default_value_t = POLICY_HANDOVER_M, value_name = "METRES")]
    handover: f64,
    /// Print one JSON object: the run's report.
    #[arg(long)]
    json: bool,
}

/// `ferrobot fleet formation-leader`.
#[derive(Args, Debug, Clone)]
pub struct FormationLeaderArgs {
    #[command(flatten)]
    world: FormationWorldArgs,
    /// line, circle, square, triangle or polygon:K.
    #[arg(long)]
    shape: String,
    /// Distance between neighbouring slots (m).
    #[arg(long, default_value_t = 0.8)]
    spacing: f64,
    /// Give up waiting for the shape after this many seconds.
    #[arg(long, default_value_t = 300.0)]
    timeout: f64,
    #[command(flatten)]
    zenoh: ZenohArgs,
}

/// `ferrobot fleet formation-follower`.
#[derive(Args, Debug, Clone)]
pub struct FormationFollowerArgs {
    #[command(flatten)]
    world: FormationWorldArgs,
    /// The robot this follower process drives (its topics live under `/<ROBOT>`).
    #[arg(long)]
    robot: String,
    /// Drive with this learned policy (see `fleet formation --controller policy`) instead of
    /// the slot driver.
    #[arg(long = "policy-file", value_name = "FILE")]
    policy: Option<PathBuf>,
    /// With `--policy-file`: the slot driver takes over within this distance of the slot (m).
    #[arg(long, default_value_t = 0.0, value_name = "METRES")]
    handover: f64,
    #[command(flatten)]
    zenoh: ZenohArgs,
}

/// A kill carried out.
#[derive(Clone, Debug, Serialize)]
struct KillDone {
    robot: String,
    /// Seconds after the formation's start (the leader heard every follower).
    at_s: f64,
}

/// The run's report: the leader's, the kills, and the in-process formation on the same shape,
/// robot count and start positions.
#[derive(Debug, Serialize)]
struct FleetFormationReport {
    #[serde(flatten)]
    leader: LeaderReport,
    seed: u64,
    spacing_m: f64,
    /// The followers' controller: `orca` or `policy`.
    controller: String,
    /// The policy file and what it says of its training (`--controller policy`).
    policy: Option<PolicyInfo>,
    kills: Vec<KillDone>,
    /// `ferrobot_swarm::run_formation` with TurtleBot3 Burger bodies (radius 0.105 m, 0.22 m/s),
    /// the same start positions, and the same follower going silent the same time after its
    /// first plan.
    in_process: FormationReport,
    /// This run's time over the in-process one's.
    time_ratio: f64,
    /// `ferrobot swarm form --shape S --robots N --seed S` as it is (radius 0.15 m, 0.5 m/s).
    in_process_default: FormationReport,
}

/// The policy a `--controller policy` run drove with.
#[derive(Clone, Debug, Serialize)]
struct PolicyInfo {
    file: PathBuf,
    /// The slot driver's hand-over distance (m; 0: none).
    handover_m: f64,
    algorithm: String,
    steps: usize,
    seed: u64,
}

/// Reads a policy file; what is wrong with it is one line naming the file.
fn load_policy(path: &std::path::Path) -> anyhow::Result<ferrobot_swarm::SavedFormationPolicy> {
    ferrobot_swarm::FormationPolicy::load(path).map_err(|e| anyhow::anyhow!("--policy-file {e}"))
}

fn shape_of(text: &str) -> anyhow::Result<Shape> {
    let shape = Shape::parse(text)?;
    anyhow::ensure!(
        !matches!(shape, Shape::Points(_)),
        "--shape {text}: the formation across processes takes line, circle, square, triangle or polygon:K"
    );
    Ok(shape)
}

fn spec_of(shape: &str, spacing: f64, radius_m: f64) -> anyhow::Result<FormationSpec> {
    anyhow::ensure!(
        spacing.is_finite() && spacing >= 3.0 * radius_m,
        "--spacing {spacing}: must be at least 3 robot radii ({:.3} m)",
        3.0 * radius_m
    );
    Ok(FormationSpec {
        shape: shape_of(shape)?,
        shape_name: shape.to_string(),
        spacing_m: spacing,
        radius_m,
        tolerance_m: TOLERANCE_M,
        // A SIGKILLed robot's world stops it within the 0.5 s cmd_vel watchdog: 0.11 m at 0.22 m/s.
        keep_out_slack_m: 0.2,
    })
}

fn client_context(zenoh: &ZenohArgs) -> anyhow::Result<ferrobot_ros::Context> {
    let mut options = zenoh.options();
    // Through the router only: n processes hold n links, not a peer mesh of n².
    options.client = true;
    ferrobot_ros::Context::open(&options)
        .with_context(|| format!("opening a Zenoh session to {}", zenoh.connect.join(", ")))
}

/// Runs `fleet formation-leader`: prints the leader's report as one JSON object.
pub fn leader(args: &FormationLeaderArgs) -> anyhow::Result<()> {
    let world = args.world.world()?;
    let names: Vec<String> = world.robots.iter().map(|r| r.spec.name.clone()).collect();
    anyhow::ensure!(
        names.len() >= 2,
        "a formation needs a leader and at least one follower, got {} robots",
        names.len()
    );
    let radius = world.robots[0].spec.radius_m;
    let options = LeaderOptions {
        robot: names[0].clone(),
        followers: names[1..].to_vec(),
        spec: spec_of(&args.shape, args.spacing, radius)?,
        prior: ferrobot_fleet::world::prior_scene(&world),
        step_s: world.step_s,
        join_timeout_s: 60.0,
        time_limit_s: args.timeout,
    };
    let context = client_context(&args.zenoh)?;
    eprintln!("ferrobot fleet formation-leader: {} leads {} followers", names[0], names.len() - 1);
    let report = run_leader(&context, options).context("formation leader")?;
    let _ = context.close();
    emit(true, &report)
}

/// Runs `fleet formation-follower`.
pub fn follower(args: &FormationFollowerArgs) -> anyhow::Result<()> {
    let world = args.world.world()?;
    let index = world.robots.iter().position(|r| r.spec.name == args.robot).with_context(|| {
        format!("--robot {}: the formation's world has robots robot_0 … robot_{}", args.robot, world.robots.len() - 1)
    })?;
    anyhow::ensure!(index > 0, "--robot {}: robot_0 is the leader's robot, not a follower", args.robot);
    let options = FollowerOptions {
        robot: args.robot.clone(),
        prior: ferrobot_fleet::world::prior_scene(&world),
        radius_m: world.robots[index].spec.radius_m,
        step_s: world.step_s,
        tolerance_m: TOLERANCE_M,
        leader_timeout_s: 60.0,
        controller: match &args.policy {
            Some(path) => FollowerController::Policy(Box::new(load_policy(path)?), args.handover),
            None => FollowerController::Orca,
        },
    };
    let context = client_context(&args.zenoh)?;
    eprintln!("ferrobot fleet formation-follower: {}", args.robot);
    let summary = run_follower(&context, options).with_context(|| format!("follower {}", args.robot))?;
    eprintln!("ferrobot fleet formation-follower: {} stops: {}", summary.robot, summary.reason);
    let _ = context.close();
    Ok(())
}

/// The formation's world: an open floor (walls at its bounds only) with the robots at the
/// in-process formation's start positions, facing +x.
fn world_yaml(starts: &[(f64, f64)], robots: usize, spacing: f64) -> String {
    let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
    for p in starts {
        lo = (lo.0.min(p.0), lo.1.min(p.1));
        hi = (hi.0.max(p.0), hi.1.max(p.1));
    }
    // Room for the shape around the team's centroid, grown (as the planner may grow it) past a
    // lost robot.
    let margin = 2.0 + 1.5 * robots as f64 * spacing;
    let mut yaml = format!(
        "# The formation across processes: an open floor.\nname: formation_open\nstep_s: 0.05\nbounds: {{min: [{:.3}, {:.3}], max: [{:.3}, {:.3}]}}\nrobots:\n",
        lo.0 - margin,
        lo.1 - margin,
        hi.0 + margin,
        hi.1 + margin
    );
    for (i, p) in starts.iter().enumerate() {
        yaml.push_str(&format!(
            "  - {{name: robot_{i}, pose: [{:.4}, {:.4}, 0.0], drive: {{preset: turtlebot3_burger, slip_std: 0.0}}, lidar: {{beams: {BEAMS}, range_max: 3.5, noise_std: 0.005}}}}\n",
            p.0, p.1
        ));
    }
    yaml
}

fn parse_kill(text: &str, robots: usize) -> anyhow::Result<(String, f64)> {
    let (robot, at) =
        text.split_once('@').with_context(|| format!("--kill {text}: expected ROBOT@SECONDS, e.g. robot_2@5"))?;
    let at_s: f64 = at.parse().with_context(|| format!("--kill {text}: `{at}` is not a number of seconds"))?;
    anyhow::ensure!(at_s.is_finite() && at_s >= 0.0, "--kill {text}: seconds must be ≥ 0");
    let index = robot
        .strip_prefix("robot_")
        .and_then(|k| k.parse::<usize>().ok())
        .filter(|&k| k >= 1 && k < robots)
        .with_context(|| {
            format!("--kill {text}: no follower `{robot}` (followers are robot_1 … robot_{})", robots - 1)
        })?;
    Ok((format!("robot_{index}"), at_s))
}

/// Runs `fleet formation`.
pub fn formation(args: &FleetFormationArgs) -> anyhow::Result<()> {
    let json = args.json;
    let report = run(args)?;
    if json {
        return emit(true, &report);
    }
    let r = &report.leader;
    outln!(
        "{} robots, {}: {} in {:.1} s (start-up {:.1} s, gathering {:.1} s), error {:.3} m, {} collisions, closest gap {:.3} m, {} epochs",
        r.robots,
        r.shape,
        if r.converged { "complete" } else { "NOT complete" },
        r.time_s,
        r.startup_s,
        r.gather_s,
        r.formation_error_m.unwrap_or(f64::NAN),
        r.collisions,
        r.min_clearance_m.unwrap_or(f64::NAN),
        r.epochs
    );
    outln!(
        "followers: {}; path per robot: {}",
        report.controller,
        r.path_m.iter().map(|(robot, m)| format!("{robot} {m:.2} m")).collect::<Vec<_>>().join(", ")
    );
    for l in &r.lost {
        outln!("  {} lost at {:.2} s; slots reassigned in epoch {}", l.robot, l.lost_s, l.epoch);
    }
    outln!(
        "in process (same bodies and starts): {:.1} s ({}); ratio {:.2}",
        report.in_process.time_s,
        if report.in_process.converged { "complete" } else { "not complete" },
        report.time_ratio
    );
    if let Some(why) = &r.aborted {
        outln!("  stopped early: {why}");
    }
    Ok(())
}

fn run(args: &FleetFormationArgs) -> anyhow::Result<FleetFormationReport> {
    anyhow::ensure!(args.robots >= 2, "--robots {}: a formation needs a leader and at least one follower", args.robots);
    anyhow::ensure!(args.robots <= 64, "--robots {}: at most 64 processes", args.robots);
    anyhow::ensure!(args.timeout.is_finite() && args.timeout > 0.0, "--timeout must be positive, got {}", args.timeout);
    let shape = shape_of(&args.shape)?;
    let radius = 0.105;
    spec_of(&args.shape, args.spacing, radius)?;
    let kills = args.kill.iter().map(|k| parse_kill(k, args.robots)).collect::<anyhow::Result<Vec<_>>>()?;
    let policy = match (args.controller.as_str(), &args.policy) {
        ("orca", None) => None,
        ("orca", Some(_)) => anyhow::bail!("--policy-file is for --controller policy (the controller is orca)"),
        ("policy", None) => {
            anyhow::bail!(
                "--controller policy needs --policy-file FILE (from `ferrobot swarm train-formation --save FILE`)"
            )
        }
        ("policy", Some(path)) => {
            let saved = load_policy(path)?;
            // The followers read the file themselves: a relative path must mean the same to them.
            let file = std::path::absolute(path).with_context(|| format!("--policy-file {}", path.display()))?;
            Some(PolicyInfo {
                file,
                handover_m: args.handover,
                algorithm: saved.algorithm,
                steps: saved.steps,
                seed: saved.seed,
            })
        }
        (other, _) => anyhow::bail!("--controller {other}: expected orca or policy"),
    };
    anyhow::ensure!(
        args.handover.is_finite() && args.handover >= 0.0,
        "--handover {}: must be a distance ≥ 0 m",
        args.handover
    );

    // The in-process formation with the same bodies: its start positions are the world's.
    let mut config = FormationConfig::new(shape.clone(), args.robots, args.seed);
    config.radius_m = radius;
    config.max_speed_mps = 0.22;
    config.spacing_m = args.spacing;
    // Its start positions are the world's; its first plan's time is where its kill counts from.
    let (undisturbed, trace) = run_formation_traced(&config, 1)?;
    let starts = trace.frames.first().map(|f| f.positions.clone()).unwrap_or_default();
    let first_plan_s = trace.frames.iter().find(|f| f.slots.iter().any(Option::is_some)).map_or(0.0, |f| f.time_s);
    let in_process = match kills.first() {
        Some((robot, at)) => {
            let index: usize = robot.trim_start_matches("robot_").parse().unwrap_or(1);
            config.silent_robot = Some((index, first_plan_s + at));
            run_formation(&config)?
        }
        None => undisturbed,
    };
    let mut default_config = FormationConfig::new(shape, args.robots, args.seed);
    default_config.silent_robot = config.silent_robot;
    let in_process_default = run_formation(&default_config)?;

    let dir = match &args.logs {
        Some(dir) => dir.clone(),
        None => std::env::temp_dir().join(format!("ferrobot-formation-{}", std::process::id())),
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let world_path = dir.join("world.yaml");
    std::fs::write(&world_path, world_yaml(&starts, args.robots, args.spacing))
        .with_context(|| format!("writing {}", world_path.display()))?;
    let logs = args.logs.as_deref();

    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let router = ferrobot_ros::Router::start(std::slice::from_ref(&endpoint), None)
        .with_context(|| format!("starting the formation's Zenoh router on {endpoint}"))?;
    let context = ferrobot_ros::Context::open(&ferrobot_ros::ContextOptions {
        connect: vec![endpoint.clone()],
        client: true,
        ..ferrobot_ros::ContextOptions::default()
    })
    .context("opening this process's Zenoh session")?;
    let probe = context.node("/", "formation_run")?;
    let targets = probe.subscription::<StringMessage>(TARGET_TOPIC, ferrobot_ros::wire::Qos::reliable(100))?;

    let world_flags = [
        "--world".to_string(),
        world_path.display().to_string(),
        "--robots".into(),
        args.robots.to_string(),
        "--seed".into(),
        args.seed.to_string(),
    ];
    let mut children = Children(Vec::new());
    let mut cmd = vec!["sim".to_string(), "ros".into(), "--namespaced".into(), "--connect".into(), endpoint.clone()];
    cmd.extend(world_flags.iter().cloned());
    children.0.push(("world".into(), spawn(&cmd, logs, "world", false)?));
    for i in 1..args.robots {
        let name = format!("robot_{i}");
        let mut cmd = vec!["fleet".to_string(), "formation-follower".into(), "--robot".into(), name.clone()];
        cmd.extend(world_flags.iter().cloned());
        if let Some(p) = &policy {
            cmd.extend(["--policy-file".to_string(), p.file.display().to_string()]);
            cmd.extend(["--handover".to_string(), args.handover.to_string()]);
        }
        cmd.extend(["--connect".to_string(), endpoint.clone()]);
        children.0.push((name.clone(), spawn(&cmd, logs, &name, false)?));
    }
    let mut cmd = vec![
        "fleet".to_string(),
        "formation-leader".into(),
        "--shape".into(),
        args.shape.clone(),
        "--spacing".into(),
        args.spacing.to_string(),
        "--timeout".into(),
        args.timeout.to_string(),
    ];
    cmd.extend(world_flags.iter().cloned());
    cmd.extend(["--connect".to_string(), endpoint.clone()]);
    let mut leader = spawn(&cmd, logs, "leader", true)?;
    eprintln!("ferrobot fleet formation: {} robots, {}, router {endpoint}", args.robots, args.shape);

    let mut pending = kills;
    let mut done_kills = Vec::new();
    let mut elapsed: Option<f64> = None;
    let mut planned: Option<Instant> = None;
    let begun = Instant::now();
    let status = loop {
        for r in targets.drain() {
            if let Ok(t) = serde_json::from_str::<FormationTarget>(&r.message.data) {
                elapsed = t.elapsed_s.or(elapsed);
                if t.epoch >= 1 && planned.is_none() {
                    planned = Some(Instant::now());
                }
            }
        }
        if let Some(since_plan) = planned.map(|t| t.elapsed().as_secs_f64()) {
            let now = elapsed.unwrap_or(0.0);
            let due: Vec<(String, f64)> = pending.iter().filter(|k| k.1 <= since_plan).cloned().collect();
            pending.retain(|k| k.1 > since_plan);
            for (robot, _) in due {
                if let Some((_, child)) = children.0.iter_mut().find(|(n, _)| *n == robot) {
                    // Child::kill is SIGKILL on Unix: no goodbye, the token goes with the socket.
                    let _ = child.kill();
                    let _ = child.wait();
                    eprintln!("ferrobot fleet formation: killed {robot} (SIGKILL) at {now:.1} s");
                    done_kills.push(KillDone { robot, at_s: now });
                }
            }
        }
        if let Some(status) = leader.try_wait().context("waiting for the leader process")? {
            break status;
        }
        if begun.elapsed().as_secs_f64() > args.timeout + 90.0 {
            let _ = leader.kill();
            let _ = leader.wait();
            anyhow::bail!("the leader process did not finish within {:.0} s", args.timeout + 90.0);
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut out = String::new();
    if let Some(mut stdout) = leader.stdout.take() {
        stdout.read_to_string(&mut out).context("reading the leader's report")?;
    }
    drop(children);
    let _ = context.close();
    let _ = router.close();
    let where_log = match logs {
        Some(dir) => format!("see {}", dir.join("leader.log").display()),
        None => "run with --logs DIR to keep its log".to_string(),
    };
    anyhow::ensure!(status.success(), "the leader process failed ({status}); {where_log}");
    let leader: LeaderReport = serde_json::from_str(out.trim())
        .with_context(|| format!("the leader's report is not one JSON object: {:?}", out.trim()))?;
    if args.logs.is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    Ok(FleetFormationReport {
        time_ratio: leader.time_s / in_process.time_s.max(1e-9),
        leader,
        seed: args.seed,
        spacing_m: args.spacing,
        controller: args.controller.clone(),
        policy,
        kills: done_kills,
        in_process,
        in_process_default,
    })
}
