//! `ferrobot spec …`: the AI System Planner's specs — check one against this build, export it as
//! a document, and run what it names (tasks on a robot, a fleet, a formation, a training run, a
//! behavior tree, a state machine) through the same code the other commands use.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context as _, bail};
use clap::Subcommand;
use ferrobot_core::robot::Robot;
use ferrobot_sysplan::{
    ExportFormat, Format, Launch, Problem, SafetySection, Sight, SysplanError, SystemSpec, TreeSource, launches,
};
use ferrobot_task::{Detector, NoObserver, RunOptions, SafetyLimits, Session};
use serde_json::{Value, json};

/// Spec commands.
#[derive(Subcommand, Debug)]
pub enum SpecCommand {
    /// Check a system spec (YAML or JSON) against this build: every choice, every range, every
    /// task parsed in the spec's world, every tree loaded; problems name the field and line.
    Check {
        /// The spec file (`.yaml`, `.yml` or `.json`).
        file: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Write a spec as a document (docx, xlsx, pdf) or as data (yaml, json).
    Export {
        /// The spec file.
        file: PathBuf,
        /// docx, xlsx, pdf, yaml or json (default: the output file's extension).
        #[arg(long)]
        format: Option<String>,
        /// Output file.
        #[arg(short, long = "output")]
        output: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Start what a spec names — its tasks on the robot in its world, its fleet, its formation,
    /// its tree and state machine, its training run — after checking it; exits 2 (after the
    /// report) when something it started did not succeed.
    Run {
        /// The spec file.
        file: PathBuf,
        /// Cap every training run at this many environment steps (quick runs; default: the
        /// spec's own budget).
        #[arg(long)]
        steps: Option<usize>,
        /// Output folder for the training run's checkpoint and curve (default: a folder in the
        /// system's temporary directory).
        #[arg(short, long = "output")]
        output: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

/// Runs a spec command.
pub fn run(command: SpecCommand) -> anyhow::Result<()> {
    match command {
        SpecCommand::Check { file, json } => {
            let loaded = load(&file, json)?;
            let value = json!({
                "file": file.display().to_string(),
                "valid": true,
                "name": loaded.spec.name,
                "launches": launches(&loaded.spec).iter().map(Launch::name).collect::<Vec<_>>(),
            });
            crate::output::emit(json, &value)
        }
        SpecCommand::Export { file, format, output, json } => {
            let loaded = load(&file, false)?;
            let name = match format {
                Some(f) => f,
                None => output.extension().and_then(|e| e.to_str()).unwrap_or_default().to_string(),
            };
            let format = ExportFormat::parse(&name).context("--format")?;
            let start = std::time::Instant::now();
            let bytes = ferrobot_sysplan::export(&loaded.spec, format)?;
            let export_ms = start.elapsed().as_secs_f64() * 1e3;
            std::fs::write(&output, &bytes).with_context(|| format!("writing {}", output.display()))?;
            crate::output::emit(
                json,
                &json!({
                    "file": file.display().to_string(),
                    "format": format,
                    "output": output.display().to_string(),
                    "bytes": bytes.len(),
                    "export_ms": export_ms,
                }),
            )
        }
        SpecCommand::Run { file, steps, output, json } => {
            let loaded = load(&file, false)?;
            let (value, failures) = run_spec(&loaded, steps, output.as_deref())?;
            crate::output::emit(json, &value)?;
            if !failures.is_empty() {
                bail!("spec run {}: {}", file.display(), failures.join("; "));
            }
            Ok(())
        }
    }
}

/// A spec read from a file, with the text it came from (to locate later problems).
pub(crate) struct Loaded {
    pub(crate) spec: SystemSpec,
    text: String,
    format: Format,
    path: PathBuf,
}

impl Loaded {
    /// A file next to the spec (trees, worlds): relative paths are the spec folder's.
    fn beside(&self, name: &str) -> PathBuf {
        let p = Path::new(name);
        if p.is_absolute() { p.to_path_buf() } else { self.path.parent().unwrap_or(Path::new(".")).join(p) }
    }

    /// `file:line: field: message` for a problem found after validation.
    fn located(&self, field: &str, message: impl std::fmt::Display) -> SysplanError {
        let mut problems = vec![Problem { field: field.to_string(), line: 0, message: message.to_string() }];
        if self.format == Format::Yaml {
            ferrobot_sysplan::locate_problems(&self.text, &mut problems);
        }
        SysplanError::Invalid { origin: self.path.display().to_string(), problems }
    }
}

/// Reads, validates and deep-checks a spec: its world loads, its tasks parse in that world, its
/// tree loads. With `json`, a spec with problems prints `{"valid": false, "problems": […]}` first.
pub(crate) fn load(path: &Path, json: bool) -> anyhow::Result<Loaded> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let format = Format::of_path(path);
    let spec = match ferrobot_sysplan::read_spec(&text, format, &path.display().to_string()) {
        Ok(spec) => spec,
        Err(error) => {
            if json {
                let problems = match &error {
                    SysplanError::Invalid { problems, .. } => serde_json::to_value(problems)?,
                    other => json!([{"field": "spec", "line": 0, "message": other.to_string()}]),
                };
                crate::output::emit(
                    true,
                    &json!({"file": path.display().to_string(), "valid": false, "problems": problems}),
                )?;
            }
            return Err(error.into());
        }
    };
    let loaded = Loaded { spec, text, format, path: path.to_path_buf() };
    if let Err(error) = deep_check(&loaded) {
        if json {
            let problems = match error.downcast_ref::<SysplanError>() {
                Some(SysplanError::Invalid { problems, .. }) => serde_json::to_value(problems)?,
                _ => json!([{"field": "spec", "line": 0, "message": format!("{error:#}")}]),
            };
            crate::output::emit(
                true,
                &json!({"file": path.display().to_string(), "valid": false, "problems": problems}),
            )?;
        }
        return Err(error);
    }
    Ok(loaded)
}

/// The checks that need the robot's world: the world loads, every task parses there, the tree loads.
fn deep_check(loaded: &Loaded) -> anyhow::Result<()> {
    let spec = &loaded.spec;
    for launch in launches(spec) {
        match launch {
            Launch::Tasks { robot, world, seed, tasks, .. } => {
                let mut session = Session::new(build_robot(loaded, &robot, world.as_deref(), seed)?);
                check_tasks(loaded, &mut session, &tasks)?;
            }
            Launch::FleetTasks { world, seed, tasks, .. } => {
                let world = mobile_world(loaded, world.as_deref(), seed)?;
                let mut session = Session::new(Box::new(ferrobot_sim::SimulatedRobot::new(world, 0)?));
                check_tasks(loaded, &mut session, &tasks)?;
            }
            Launch::BehaviorTree { source, mock, tree } => {
                behavior_tree(loaded, &source, mock.as_ref(), tree.as_deref(), false)?;
            }
            Launch::Training { algorithm, env, steps, seed, eval_episodes } => {
                ferrobot_learn::TrainRequest::new(&env, &algorithm, steps, seed, eval_episodes)
                    .map_err(|e| loaded.located("learning", e))?;
            }
            Launch::Formation { .. } | Launch::StateMachine(_) => {}
        }
    }
    Ok(())
}

fn check_tasks(loaded: &Loaded, session: &mut Session, tasks: &[String]) -> anyhow::Result<()> {
    for (i, task) in tasks.iter().enumerate() {
        if let Err(c) = session.parse(task) {
            let mut message = c.error;
            if !c.suggestions.is_empty() {
                message.push_str(&format!(" (try: {})", c.suggestions.join("; ")));
            }
            return Err(loaded.located(&format!("decision.tasks[{i}]"), format!("\"{task}\": {message}")).into());
        }
    }
    Ok(())
}

/// Scenario text of the catalogue's named 2-D worlds (embedded: the command works anywhere).
fn named_world(name: &str) -> Option<(&'static str, &'static str)> {
    match name {
        "home" => Some((ferrobot_sim::HOME_WORLD_YAML, "crates/sim/worlds/home.yaml")),
        "pick-and-sort" => {
            Some((include_str!("../../sim/scenarios/pick_and_sort.yaml"), "crates/sim/scenarios/pick_and_sort.yaml"))
        }
        "open" => Some((include_str!("../../fleet/worlds/open.yaml"), "crates/fleet/worlds/open.yaml")),
        _ => None,
    }
}

/// The 2-D world of a mobile robot or a fleet.
fn mobile_world(loaded: &Loaded, world: Option<&str>, seed: u64) -> anyhow::Result<ferrobot_sim::World> {
    let name = world.unwrap_or("home");
    match named_world(name) {
        Some((text, path)) => {
            let scenario = ferrobot_sim::parse_scenario(text, Path::new(path))?;
            Ok(ferrobot_sim::World::new(scenario, seed)?)
        }
        None => {
            ferrobot_sim::load_world(loaded.beside(name), seed).map_err(|e| loaded.located("robot.world", e).into())
        }
    }
}

/// The robot a `Tasks` launch runs on.
fn build_robot(loaded: &Loaded, kind: &str, world: Option<&str>, seed: u64) -> anyhow::Result<Box<dyn Robot>> {
    Ok(match kind {
        "arm" => {
            let file = world.filter(|w| *w != "bookshelf").map(|w| loaded.beside(w));
            let world = crate::arm_world::load(file.as_deref(), seed).map_err(|e| loaded.located("robot.world", e))?;
            Box::new(ferrobot_sim3d::ArmRobot::new(world)?)
        }
        _ => Box::new(ferrobot_sim::SimulatedRobot::new(mobile_world(loaded, world, seed)?, 0)?),
    })
}

/// The robot's own limits with the spec's overrides.
fn limits_for(robot: &dyn Robot, safety: &SafetySection) -> Option<SafetyLimits> {
    let overrides = [
        safety.max_speed_mps,
        safety.max_yaw_rate_radps,
        safety.max_accel_mps2,
        safety.min_clearance_m,
        safety.max_grip_force_n,
    ];
    if overrides.iter().all(Option::is_none) {
        return None;
    }
    let b = robot.scene().bounds();
    let mut limits = SafetyLimits::for_robot([b.min.x, b.min.y], [b.max.x, b.max.y], robot.footprint_radius_m());
    if let Some(v) = safety.max_speed_mps {
        limits.max_linear_mps = v;
    }
    if let Some(v) = safety.max_yaw_rate_radps {
        limits.max_angular_radps = v;
    }
    if let Some(v) = safety.max_accel_mps2 {
        limits.max_linear_accel_mps2 = v;
    }
    if let Some(v) = safety.min_clearance_m {
        limits.min_obstacle_m = v;
    }
    if let Some(v) = safety.max_grip_force_n {
        limits.max_grip_force_n = v;
    }
    Some(limits)
}

/// Runs every launch of a spec; the report and what failed.
pub(crate) fn run_spec(
    loaded: &Loaded,
    cap_steps: Option<usize>,
    output: Option<&Path>,
) -> anyhow::Result<(Value, Vec<String>)> {
    let mut results = Vec::new();
    let mut failures = Vec::new();
    for launch in launches(&loaded.spec) {
        eprintln!("ferrobot spec run: starting {}", launch.name());
        let (value, failure) = match &launch {
            Launch::Tasks { robot, world, seed, tasks, sight, safety } => {
                run_tasks(loaded, robot, world.as_deref(), *seed, tasks, *sight, safety)?
            }
            Launch::FleetTasks { robots, world, seed, tasks } => {
                run_fleet(loaded, *robots, world.as_deref(), *seed, tasks)?
            }
            Launch::Training { algorithm, env, steps, seed, eval_episodes } => {
                let steps = cap_steps.map_or(*steps, |cap| cap.min(*steps));
                let request = ferrobot_learn::TrainRequest::new(env, algorithm, steps, *seed, *eval_episodes)?;
                let dir = match output {
                    Some(dir) => dir.to_path_buf(),
                    None => std::env::temp_dir().join(format!("ferrobot-spec-{}-{}", std::process::id(), env)),
                };
                let summary = ferrobot_learn::train_run_with(
                    &request,
                    &ferrobot_learn::TrainOptions::default(),
                    &dir,
                    &ferrobot_learn::NoProgress,
                )?;
                let mut value = serde_json::to_value(&summary)?;
                value["output"] = json!(dir.display().to_string());
                let failure =
                    (!summary.eval_mean_return.is_finite()).then(|| "training gave no finite return".to_string());
                (value, failure)
            }
            Launch::Formation { robots, shape, assignment, seed, time_limit_s } => {
                let mut config =
                    ferrobot_swarm::FormationConfig::new(ferrobot_swarm::Shape::parse(shape)?, *robots, *seed);
                config.assignment = match assignment.as_str() {
                    "auction" => ferrobot_swarm::AssignmentMethod::Auction,
                    _ => ferrobot_swarm::AssignmentMethod::Hungarian,
                };
                config.time_limit_s = *time_limit_s;
                let report = ferrobot_swarm::run_formation(&config)?;
                let failure = if !report.converged {
                    Some(format!("the {shape} formation did not form within {time_limit_s} s"))
                } else if report.collisions > 0 {
                    Some(format!("the {shape} formation had {} collisions", report.collisions))
                } else {
                    None
                };
                (serde_json::to_value(&report)?, failure)
            }
            Launch::BehaviorTree { source, mock, tree } => {
                behavior_tree(loaded, source, mock.as_ref(), tree.as_deref(), true)?
            }
            Launch::StateMachine(fsm) => state_machine(fsm),
        };
        if let Some(f) = &failure {
            failures.push(format!("{}: {f}", launch.name()));
        }
        let mut entry = json!({"launch": launch.name(), "ok": failure.is_none()});
        if let (Value::Object(map), Value::Object(more)) = (&mut entry, value) {
            map.extend(more);
        }
        results.push(entry);
    }
    let value = json!({
        "file": loaded.path.display().to_string(),
        "name": loaded.spec.name,
        "ok": failures.is_empty(),
        "launches": results,
    });
    Ok((value, failures))
}

fn run_tasks(
    loaded: &Loaded,
    kind: &str,
    world: Option<&str>,
    seed: u64,
    tasks: &[String],
    sight: Sight,
    safety: &SafetySection,
) -> anyhow::Result<(Value, Option<String>)> {
    let mut session = Session::new(build_robot(loaded, kind, world, seed)?);
    let limits = limits_for(session.robot(), safety);
    let detector = match sight {
        Sight::GroundTruth => Detector::GroundTruth,
        Sight::Camera => Detector::Camera,
        Sight::Perception => Detector::Perception,
    };
    let options = RunOptions {
        time_limit_s: safety.task_time_limit_s.unwrap_or(300.0),
        seed,
        detector,
        limits,
        measure_wall_clock: false,
        ..RunOptions::default()
    };
    let mut reports = Vec::new();
    let mut failure = None;
    for (i, task) in tasks.iter().enumerate() {
        let spec = session.parse(task).map_err(|c| loaded.located(&format!("decision.tasks[{i}]"), c.error))?;
        let report = session.run(task, &spec, &options, &mut NoObserver);
        eprintln!(
            "ferrobot spec run: \"{task}\": {} in {:.1} simulated s",
            if report.success { "done" } else { "failed" },
            report.sim_time_s
        );
        if !report.success && failure.is_none() {
            failure =
                Some(format!("\"{task}\" failed: {}", report.failure_reason.as_deref().unwrap_or("unknown reason")));
        }
        reports.push(json!({
            "task": task,
            "parsed": report.parsed,
            "success": report.success,
            "failure_reason": report.failure_reason,
            "sim_time_s": report.sim_time_s,
            "distance_m": report.distance_m,
            "retries": report.retries,
            "safety_violations": report.safety_violations,
            "safety_interventions": report.safety_interventions,
        }));
        if !report.success {
            break;
        }
    }
    let violations: u64 = reports.iter().filter_map(|r| r["safety_violations"].as_u64()).sum();
    if violations > 0 && failure.is_none() {
        failure = Some(format!("{violations} safety violations"));
    }
    let value = json!({
        "robot": kind,
        "detector": detector,
        "limits": limits,
        "tasks": reports,
        "succeeded": reports.iter().filter(|r| r["success"] == true).count(),
    });
    Ok((value, failure))
}

#[cfg(feature = "ros")]
fn run_fleet(
    loaded: &Loaded,
    robots: usize,
    world: Option<&str>,
    seed: u64,
    tasks: &[String],
) -> anyhow::Result<(Value, Option<String>)> {
    use clap::Parser as _;
    /// `fleet run`'s own flags, parsed as that command parses them.
    #[derive(clap::Parser)]
    struct Flags {
        #[command(flatten)]
        run: crate::fleet::FleetRunArgs,
    }
    let mut args = vec!["fleet".to_string(), "--robots".into(), robots.to_string(), "--seed".into(), seed.to_string()];
    // The processes a fleet starts read the world from a file.
    let file = match world.map(|w| (w, named_world(w))) {
        None | Some(("home", _)) => None,
        Some((_, Some((text, path)))) => {
            let file =
                std::env::temp_dir().join(format!("ferrobot-spec-{}-{}", std::process::id(), path.replace('/', "_")));
            std::fs::write(&file, text).with_context(|| format!("writing {}", file.display()))?;
            Some(file)
        }
        Some((w, None)) => Some(loaded.beside(w)),
    };
    if let Some(file) = &file {
        args.extend(["--world".to_string(), file.display().to_string()]);
    }
    for task in tasks {
        args.extend(["--task".to_string(), task.clone()]);
    }
    args.extend(["--timeout".to_string(), "600".into(), "--brief".into()]);
    let flags = Flags::try_parse_from(&args).context("building the fleet's flags")?;
    let report = crate::fleet::run_fleet(&flags.run)?;
    let failure = if report.failed > 0 || report.succeeded < report.tasks {
        Some(format!(
            "{} of {} fleet tasks done{}",
            report.succeeded,
            report.tasks,
            report.aborted.as_deref().map(|a| format!(" ({a})")).unwrap_or_default()
        ))
    } else if report.collisions > 0 {
        Some(format!("{} collisions between robots", report.collisions))
    } else {
        None
    };
    Ok((serde_json::to_value(&report)?, failure))
}

#[cfg(not(feature = "ros"))]
fn run_fleet(
    _: &Loaded,
    robots: usize,
    _: Option<&str>,
    _: u64,
    _: &[String],
) -> anyhow::Result<(Value, Option<String>)> {
    bail!("a fleet of {robots} robot processes needs the `ros` feature; this ferrobot was built without it")
}

/// Loads (and, with `tick`, runs) a spec's behavior tree with its scripted leaves.
fn behavior_tree(
    loaded: &Loaded,
    source: &TreeSource,
    mock: Option<&Value>,
    tree: Option<&str>,
    tick: bool,
) -> anyhow::Result<(Value, Option<String>)> {
    let field = "decision.behavior_tree";
    let mock_text = mock.map_or_else(|| "{}".to_string(), Value::to_string);
    let mock = ferrobot_bt::MockSpec::from_json(&mock_text).map_err(|e| loaded.located(&format!("{field}.mock"), e))?;
    let mut factory = ferrobot_bt::BehaviorTreeFactory::new();
    ferrobot_bt::register_nav2_nodes(&mut factory);
    mock.install(&mut factory);
    match source {
        TreeSource::File(name) => factory
            .register_behavior_tree_from_file(&loaded.beside(name))
            .map_err(|e| loaded.located(&format!("{field}.file"), e))?,
        TreeSource::Xml(xml) => {
            factory.register_behavior_tree_from_text(xml).map_err(|e| loaded.located(&format!("{field}.xml"), e))?
        }
    };
    let id = match tree.map(str::to_string).or_else(|| factory.main_tree_id()) {
        Some(id) => id,
        None => {
            return Err(loaded
                .located(
                    &format!("{field}.tree"),
                    format!("no main tree: the XML defines {}; name one", factory.tree_ids().join(", ")),
                )
                .into());
        }
    };
    let mut t = factory
        .create_tree_with(&id, ferrobot_bt::Blackboard::new(), ferrobot_bt::Clock::manual())
        .map_err(|e| loaded.located(field, e))?;
    mock.prepare(&t).map_err(|e| loaded.located(&format!("{field}.mock"), e))?;
    if !tick {
        return Ok((Value::Null, None));
    }
    let status = t.tick_while_running_limited(Duration::from_secs_f64(mock.tick_period_s), mock.max_ticks)?;
    let failure = (status != ferrobot_bt::NodeStatus::Success).then(|| format!("the tree `{id}` ended {status}"));
    let value = json!({
        "tree": id,
        "status": status,
        "ticks": t.tick_count(),
        "sim_time_s": t.clock().now().as_secs_f64(),
        "nodes": t.node_count(),
        "activations": mock.activations(),
    });
    Ok((value, failure))
}

/// Replays a spec's events through its state machine.
fn state_machine(fsm: &ferrobot_sysplan::FsmSpec) -> (Value, Option<String>) {
    let mut states: Vec<&str> = vec![fsm.initial.as_str()];
    let mut events: Vec<&str> = Vec::new();
    for t in &fsm.transitions {
        for s in [t.from.as_str(), t.to.as_str()] {
            if !states.contains(&s) {
                states.push(s);
            }
        }
    }
    for e in fsm.transitions.iter().map(|t| t.event.as_str()).chain(fsm.events.iter().map(String::as_str)) {
        if !events.contains(&e) {
            events.push(e);
        }
    }
    let index = |list: &[&str], name: &str| list.iter().position(|s| *s == name).unwrap_or(0);
    let mut machine = ferrobot_bt::StateMachine::new(0usize, ());
    for t in &fsm.transitions {
        machine.add(ferrobot_bt::FsmTransition::new(
            index(&states, &t.from),
            index(&events, &t.event),
            index(&states, &t.to),
        ));
    }
    let mut unhandled = Vec::new();
    for e in &fsm.events {
        if machine.fire(index(&events, e)).is_err() {
            unhandled.push(json!({"state": states[*machine.state()], "event": e}));
        }
    }
    let end = states[*machine.state()];
    let path: Vec<Value> =
        machine.history().iter().map(|(from, e, to)| json!([states[*from], events[*e], states[*to]])).collect();
    let failure = match &fsm.expect_final {
        Some(want) if want != end => Some(format!("the state machine ended in `{end}`, not `{want}`")),
        _ => None,
    };
    (json!({"final_state": end, "transitions": path, "unhandled": unhandled}), failure)
}
