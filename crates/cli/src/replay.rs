//! `ferrobot replay FILE.mcap`: what a task recording holds (channels, counts, duration, the
//! run it came from), its messages played back at N×, and `--check`: the task re-run from the
//! recorded world, seed and command, and the new recording compared byte for byte.
//!
//! Recordings come from `ferrobot task run --record FILE.mcap` and from `ferrobot serve`
//! (one per task, `--record DIR`); [`record_run`] is the one way both the first run and the
//! check's re-run are recorded, so they cannot drift apart.

use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use ferrobot_record::{Outcome, Recorder, Recording, RunInfo, Tee, first_difference, read_recording};
use ferrobot_sim::SimulatedRobot;
use ferrobot_task::{Detector, Faults, Observer, RunOptions, Session, TaskReport, TaskSpec};
use serde_json::{Value, json};

/// Summarize, play or check a task recording.
#[derive(clap::Args, Debug)]
pub struct ReplayCommand {
    /// The recording (`ferrobot task run --record`, or a `task-<id>.mcap` of `ferrobot serve`).
    file: PathBuf,
    /// Simulated seconds per wall-clock second: play the messages back on stdout at that pace,
    /// one line each (JSON channels print their JSON).
    #[arg(long, value_name = "N")]
    speed: Option<f64>,
    /// Re-run the task from the recorded world, seed and command, and compare the new
    /// recording with this one byte for byte: prints `{"identical": …}` and, when not, the
    /// first message that differs. Exits 2 when they differ.
    #[arg(long)]
    check: bool,
    /// Stream the recording over the Foxglove WebSocket protocol on this address (e.g.
    /// 127.0.0.1:8765; port 0 picks a free one): every channel with its recorded schema, the
    /// messages at their recorded pace / --speed (default 1×), once a client subscribes (waits
    /// up to --timeout seconds). Open it in Foxglove or Lichtblick as a live connection.
    #[arg(long, value_name = "ADDR")]
    foxglove: Option<std::net::SocketAddr>,
    /// With --foxglove: give up waiting for a client to subscribe after this many seconds.
    #[arg(long, default_value_t = 60.0, value_name = "S")]
    timeout: f64,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Runs `ferrobot replay`.
pub fn run(command: ReplayCommand) -> anyhow::Result<()> {
    let path = &command.file;
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let recording = read_recording(&bytes).with_context(|| path.display().to_string())?;
    if command.check {
        anyhow::ensure!(command.speed.is_none(), "--check re-runs the task; --speed plays it: pick one");
        return check(path, &bytes, &recording);
    }
    if let Some(address) = command.foxglove {
        let speed = command.speed.unwrap_or(1.0);
        anyhow::ensure!(speed.is_finite() && speed > 0.0, "--speed must be a positive factor, got {speed}");
        anyhow::ensure!(
            command.timeout.is_finite() && command.timeout >= 0.0,
            "--timeout must be a number of seconds, got {}",
            command.timeout
        );
        let report = stream(&recording, address, speed, Duration::from_secs_f64(command.timeout))?;
        return crate::output::emit(command.json, &report);
    }
    if let Some(speed) = command.speed {
        anyhow::ensure!(speed.is_finite() && speed > 0.0, "--speed must be a positive factor, got {speed}");
        anyhow::ensure!(!command.json, "--speed plays the messages line by line; --json prints the summary: pick one");
        return play(&recording, speed);
    }
    crate::output::emit(command.json, &summary(path, bytes.len(), &recording))
}

/// Channels, counts, duration, size and the metadata (the scenario's text as its length).
fn summary(path: &Path, size: usize, recording: &Recording) -> Value {
    let duration_s = recording.duration_ns() as f64 * 1e-9;
    let mut metadata = serde_json::Map::new();
    for (name, map) in &recording.metadata {
        let mut fields = serde_json::Map::new();
        for (key, value) in map {
            let value = match key.as_str() {
                "world_yaml" => json!(format!("{} bytes", value.len())),
                "spec" | "faults" => serde_json::from_str(value).unwrap_or_else(|_| json!(value)),
                _ => json!(value),
            };
            fields.insert(key.clone(), value);
        }
        metadata.insert(name.clone(), Value::Object(fields));
    }
    json!({
        "file": path.display().to_string(),
        "bytes": size,
        "profile": recording.profile,
        "library": recording.library,
        "duration_s": duration_s,
        "messages": recording.messages.len(),
        "bytes_per_sim_minute": if duration_s > 0.0 { (size as f64 * 60.0 / duration_s).round() } else { 0.0 },
        "channels": recording.channels,
        "metadata": metadata,
    })
}

/// Prints every message at its log time / `speed`.
fn play(recording: &Recording, speed: f64) -> anyhow::Result<()> {
    let start = Instant::now();
    for m in &recording.messages {
        let due = Duration::from_secs_f64(m.log_time_ns as f64 * 1e-9 / speed);
        if let Some(wait) = due.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        let t = m.log_time_ns as f64 * 1e-9;
        let body = match std::str::from_utf8(&m.data) {
            Ok(text) if m.data.first() == Some(&b'{') => text.to_string(),
            _ => format!("{} bytes of CDR", m.data.len()),
        };
        // As every printing command: a closed pipe (`| head`) ends the program quietly.
        outln!("{t:9.3} {} #{} {body}", m.topic, m.sequence);
    }
    Ok(())
}

/// Serves `recording` on a Foxglove WebSocket at `address`: its channels as recorded (schema
/// name, encoding and text), then, once a client subscribes to one (within `wait`), every
/// message at its log time / `speed`, stamped with the wall clock of its turn.
fn stream(recording: &Recording, address: std::net::SocketAddr, speed: f64, wait: Duration) -> anyhow::Result<Value> {
    let server = ferrobot_record::FoxgloveServer::start(address, "ferrobot replay")?;
    eprintln!("ferrobot replay: Foxglove WebSocket on ws://{}:{}", address.ip(), server.port());
    for channel in &recording.channels {
        let schema = recording
            .schemas
            .get(&channel.schema)
            .map(|text| (channel.schema.as_str(), channel.schema_encoding.as_str(), text.as_bytes()));
        server.advertise_raw(&channel.topic, &channel.message_encoding, schema)?;
    }
    let subscribed = || recording.channels.iter().any(|c| server.wanted(&c.topic));
    let waiting = Instant::now();
    while !subscribed() {
        anyhow::ensure!(
            waiting.elapsed() < wait,
            "no Foxglove client subscribed to the recording's channels within {} s (--timeout)",
            wait.as_secs_f64()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // A client subscribes to its channels one message after another: give it a moment.
    std::thread::sleep(Duration::from_millis(300));
    let start = Instant::now();
    let wall_start_ns =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64);
    let mut sent = 0u64;
    for m in &recording.messages {
        let offset_ns = (m.log_time_ns as f64 / speed).round() as u64;
        if let Some(wait) = Duration::from_nanos(offset_ns).checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        server.log_raw(&m.topic, &m.data, wall_start_ns + offset_ns)?;
        sent += 1;
    }
    let wall_s = start.elapsed().as_secs_f64();
    // The server sends from queues of its own: give them a second to drain before it closes.
    std::thread::sleep(Duration::from_secs(1));
    Ok(json!({
        "foxglove_port": server.port(),
        "messages": sent,
        "channels": recording.channels.len(),
        "speed": speed,
        "duration_s": recording.duration_ns() as f64 * 1e-9,
        "wall_s": wall_s,
        "clients": server.clients(),
    }))
}

/// Re-runs the recorded task and compares.
fn check(path: &Path, bytes: &[u8], recording: &Recording) -> anyhow::Result<()> {
    let meta = recording.metadata.get("ferrobot").with_context(|| {
        format!("{}: no `ferrobot` metadata record: not a ferrobot recording, nothing to re-run", path.display())
    })?;
    let info = RunInfo::from_metadata(meta).with_context(|| path.display().to_string())?;
    if info.source != "task run" {
        anyhow::bail!(
            "{}: recorded by `ferrobot {}`{}, on a world that earlier tasks and idle steps had already changed, so it cannot be re-run from the recording alone; `--check` re-runs recordings of `ferrobot task run --record`",
            path.display(),
            info.source,
            info.task_id.map(|id| format!(" (task {id})")).unwrap_or_default()
        );
    }
    let mut session = Session::new(robot_of(&info)?);
    let spec: TaskSpec = match &info.spec {
        Some(spec) => ferrobot_task::spec_from_json(spec).map_err(|e| anyhow::anyhow!("the recorded spec: {e}"))?,
        None => session
            .parse(&info.command)
            .map_err(|c| anyhow::anyhow!("the recorded command is not understood now: {}", c.error))?,
    };
    let options = run_options(&info)?;
    let (_, rerun) = record_run(&mut session, &spec, &options, &info, &mut ferrobot_task::NoObserver)?;
    let identical = rerun == bytes;
    let difference = if identical {
        None
    } else {
        first_difference(recording, &read_recording(&rerun).context("reading the re-run's recording")?)
    };
    let value = json!({
        "file": path.display().to_string(),
        "identical": identical,
        "bytes": bytes.len(),
        "rerun_bytes": rerun.len(),
        "messages": recording.messages.len(),
        "command": info.command,
        "seed": info.seed,
        "first_difference": difference,
    });
    crate::output::emit(true, &value)?;
    anyhow::ensure!(identical, "the re-run recorded different bytes");
    Ok(())
}

/// The robot a recording's world gives: the recorded scenario text (written to a temporary
/// file, as the simulator loads scenarios from files) or the built-in world, with its seed.
fn robot_of(info: &RunInfo) -> anyhow::Result<Box<dyn ferrobot_core::robot::Robot>> {
    let world = match &info.world_yaml {
        Some(yaml) => {
            // Beside the original name, so relative paths inside the scenario (a map image)
            // resolve as they did when it was recorded.
            let original = Path::new(&info.world);
            let dir = original.parent().filter(|p| p.is_dir()).map_or_else(std::env::temp_dir, Path::to_path_buf);
            let file = dir.join(format!(".ferrobot-replay-{}.yaml", std::process::id()));
            std::fs::write(&file, yaml).with_context(|| format!("writing {}", file.display()))?;
            let world = ferrobot_sim::load_world(&file, info.seed);
            let _ = std::fs::remove_file(&file);
            world.with_context(|| format!("the recorded world ({})", info.world))?
        }
        None => ferrobot_sim::home_world(info.seed)?,
    };
    Ok(Box::new(SimulatedRobot::new(world, 0)?))
}

/// The run options a recording was made with.
fn run_options(info: &RunInfo) -> anyhow::Result<RunOptions> {
    let detector: Detector = serde_json::from_value(json!(info.detector))
        .with_context(|| format!("the recorded detector `{}`", info.detector))?;
    Ok(RunOptions {
        faults: Faults::parse(&info.faults)?,
        time_limit_s: info.time_limit_s,
        seed: info.seed,
        detector,
        ..RunOptions::default()
    })
}

/// What `task run --record` stores about its run.
pub fn run_info(
    world: Option<&Path>,
    seed: u64,
    command: &str,
    spec: &TaskSpec,
    options: &RunOptions,
    faults: &[String],
) -> anyhow::Result<RunInfo> {
    let world_yaml = match world {
        Some(path) => Some(std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?),
        None => None,
    };
    Ok(RunInfo {
        source: "task run".into(),
        world: world.map(|p| p.display().to_string()).unwrap_or_default(),
        world_yaml,
        seed,
        command: command.into(),
        spec: Some(serde_json::to_value(spec)?),
        time_limit_s: options.time_limit_s,
        detector: serde_json::to_value(options.detector)?.as_str().unwrap_or("ground_truth").to_string(),
        faults: faults.to_vec(),
        task_id: None,
    })
}

/// Runs a task on `session` recorded (beside `observer`): the report and the recording's bytes.
pub fn record_run(
    session: &mut Session,
    spec: &TaskSpec,
    options: &RunOptions,
    info: &RunInfo,
    observer: &mut dyn Observer,
) -> anyhow::Result<(TaskReport, Vec<u8>)> {
    let mut recorder = Recorder::new(Cursor::new(Vec::new()), info, session.robot())?;
    let report = session.run(&info.command, spec, options, &mut Tee(&mut recorder, observer));
    let status = if report.success { "succeeded" } else { "failed" };
    let bytes = recorder.finish(session.robot(), &Outcome::of(&report, status))?.into_inner();
    Ok((report, bytes))
}
