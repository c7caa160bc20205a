//! `ferrobot task …`: plain-language robot tasks in the simulator: run one, parse one, talk to
//! the robot in a shell, and benchmark a list of instructions in randomized worlds.

use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::Subcommand;
use ferrobot_core::robot::Robot;
use ferrobot_sim::{EpisodeRecorder, RenderOptions, SimulatedRobot, World};
use ferrobot_task::{
    Detector, Faults, LlmPlanner, NoObserver, Observer, RunOptions, Session, TaskEvent, TaskMetrics, TaskReport,
    TaskSpec, read_instructions,
};
use serde_json::json;

/// Task commands.
#[derive(Subcommand, Debug)]
pub enum TaskCommand {
    /// Run one English command in a world: parse, plan a behavior tree, execute it in the
    /// simulator under the safety monitor; prints the report. Exits 2 (after the report, with
    /// one error line) when the command was not understood or the task failed.
    Run {
        /// The command, e.g. "put the red ball in the red bin".
        command: String,
        /// Scenario YAML (default: the built-in world, crates/sim/worlds/home.yaml).
        #[arg(long)]
        world: Option<PathBuf>,
        /// Seed of the world's noise.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Write the run as an animated GIF.
        #[arg(long)]
        gif: Option<PathBuf>,
        /// Capture a GIF frame every N steps.
        #[arg(long, default_value_t = 5)]
        gif_every: u64,
        /// Inject a fault: detector-miss:K, grasp-fail:K, block-corridor, force-limit:K, planner-fail:K (repeatable).
        #[arg(long)]
        fault: Vec<String>,
        /// Append the run's events and metrics as JSON lines to this file.
        #[arg(long)]
        log: Option<PathBuf>,
        /// Record the run as MCAP (ROS 2 channels and the task's events; `ferrobot replay`
        /// reads it, `ferrobot replay --check` re-runs it).
        #[arg(long, value_name = "FILE.mcap")]
        record: Option<PathBuf>,
        /// Simulated time limit (s).
        #[arg(long, default_value_t = 300.0)]
        time_limit: f64,
        /// `rules` (the built-in parser) or `llm` (an OpenAI-compatible endpoint).
        #[arg(long, default_value = "rules")]
        planner: String,
        /// The chat-completions endpoint for `--planner llm`.
        #[arg(long)]
        llm_url: Option<String>,
        /// The model name for `--planner llm`.
        #[arg(long)]
        model: Option<String>,
        /// How Detect sees: `ground_truth` (line of sight), `camera` (colour segmentation of
        /// the robot's camera image with ferrobot-perception), or `perception` (the world model's
        /// objects come only from camera detections; `find` searches viewpoints).
        #[arg(long, default_value = "ground_truth")]
        detector: String,
        /// Include every event and the behavior tree's XML in the JSON.
        #[arg(long)]
        verbose: bool,
        /// Say the outcome aloud with espeak-ng ("Done: …" or "Sorry, I could not …"): played
        /// on the audio device, or written to ferrobot-speech.wav when there is none.
        #[arg(long)]
        speak: bool,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Answer a question about the world from the world model: "how many balls are there?",
    /// "what is in the red bin?", "where is the yellow dumbbell?", "what can you do?".
    Ask {
        /// The question.
        question: String,
        /// Scenario YAML (default: the built-in world).
        #[arg(long)]
        world: Option<PathBuf>,
        /// Seed of the world's noise.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Print one JSON object: `{"question", "answer"}`.
        #[arg(long)]
        json: bool,
    },
    /// Parse one command (and ground it in the world): the TaskSpec, or what is wrong.
    Parse {
        /// The command.
        command: String,
        /// Scenario YAML (default: the built-in world).
        #[arg(long)]
        world: Option<PathBuf>,
        /// `rules` or `llm`.
        #[arg(long, default_value = "rules")]
        planner: String,
        /// The chat-completions endpoint for `--planner llm`.
        #[arg(long)]
        llm_url: Option<String>,
        /// The model name for `--planner llm`.
        #[arg(long)]
        model: Option<String>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// A small REPL: type commands, see (and with --speak hear) replies. Reads stdin, so it
    /// also works with piped input.
    Shell {
        /// Scenario YAML (default: the built-in world).
        #[arg(long)]
        world: Option<PathBuf>,
        /// Seed of the world's noise.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Read replies aloud with espeak-ng: played on the audio device, or written to
        /// ferrobot-speech.wav when there is none.
        #[arg(long)]
        speak: bool,
    },
    /// Run every instruction of a list in N randomized worlds.
    Bench {
        /// Instructions, one a line (the repo ships crates/task/instructions/bench.txt).
        #[arg(long)]
        instructions: PathBuf,
        /// Randomized worlds.
        #[arg(long, default_value_t = 5)]
        worlds: usize,
        /// Seed of the first world.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Write every task's metrics as JSON lines to this file.
        #[arg(long)]
        log: Option<PathBuf>,
        /// `ground_truth`, `camera` or `perception`.
        #[arg(long, default_value = "ground_truth")]
        detector: String,
        /// Also time the grammar: every instruction parsed 20 times, wall clock (`parse_ms`
        /// in the JSON; off by default so the report is the same bytes for a seed).
        #[arg(long)]
        parse_timing: bool,
        /// Record every run as MCAP into this directory (`w<world>-<n>.mcap`, as `task run
        /// --record` records one; the report is the same with or without).
        #[arg(long, value_name = "DIR")]
        record: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

/// Runs a task command.
pub fn run(command: TaskCommand) -> anyhow::Result<()> {
    match command {
        TaskCommand::Run {
            command,
            world,
            seed,
            gif,
            gif_every,
            fault,
            log,
            record,
            time_limit,
            planner,
            llm_url,
            model,
            detector,
            verbose,
            speak,
            json,
        } => {
            let detector = parse_detector(&detector)?;
            let faults = Faults::parse(&fault)?;
            anyhow::ensure!(
                time_limit > 0.0 && time_limit.is_finite(),
                "--time-limit must be a positive number of seconds"
            );
            let llm = llm_planner(&planner, llm_url, model)?;
            let mut session = Session::new(load(world.as_deref(), seed)?);
            let spec = match understand(&mut session, &command, llm.as_ref()) {
                Ok(spec) => spec,
                Err((error, suggestions)) => {
                    let value = json!({
                        "command": command, "parsed": null, "success": false, "failure_reason": error,
                        "suggestions": suggestions, "sim_time_s": 0.0, "retries": 0, "safety_violations": 0,
                        "safety_interventions": 0,
                    });
                    crate::output::emit(json, &value)?;
                    anyhow::bail!("not understood: {error}");
                }
            };
            let options = RunOptions { faults, time_limit_s: time_limit, seed, detector, ..RunOptions::default() };
            let mut recorder = match &gif {
                Some(_) => {
                    let world = sim_world(&session)?;
                    let mut r = EpisodeRecorder::new(world, RenderOptions::default()).context("GIF recorder")?;
                    r.capture(world);
                    Some(r)
                }
                None => None,
            };
            let mut observer = Watch { recorder: recorder.as_mut(), every: gif_every.max(1), steps: 0 };
            let report = match &record {
                Some(path) => {
                    let info = crate::replay::run_info(world.as_deref(), seed, &command, &spec, &options, &fault)?;
                    let (report, bytes) =
                        crate::replay::record_run(&mut session, &spec, &options, &info, &mut observer)?;
                    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))?;
                    report
                }
                None => session.run(&command, &spec, &options, &mut observer),
            };
            if let (Some(path), Some(r)) = (&gif, recorder.as_mut()) {
                r.capture(sim_world(&session)?);
                r.write_gif(path).with_context(|| format!("writing {}", path.display()))?;
                eprintln!("wrote {} ({} frames)", path.display(), r.frame_count());
            }
            if let Some(path) = &log {
                write_log(path, &report)?;
            }
            crate::output::emit(json, &report_json(&report, seed, detector, verbose))?;
            if speak {
                let sentence = if report.success {
                    format!("Done: {}.", command.trim())
                } else {
                    format!(
                        "Sorry, I could not {}: {}.",
                        command.trim(),
                        report.failure_reason.as_deref().unwrap_or("it did not finish")
                    )
                };
                let audio = ferrobot_voice::speak(&sentence, &ferrobot_voice::Voice::default())?;
                crate::voice::play_or_write(&audio, None)?;
            }
            // The report is printed either way; the exit code says whether the task was done
            // (2, as `client submit` answers a command it could not run).
            if !report.success {
                anyhow::bail!("task failed: {}", report.failure_reason.as_deref().unwrap_or("unknown reason"));
            }
            Ok(())
        }
        TaskCommand::Ask { question, world, seed, json } => {
            let session = Session::new(load(world.as_deref(), seed)?);
            let answer = session
                .ask(&question)
                .with_context(|| format!("'{question}' is not a question I can answer from the world model; ask e.g. 'how many balls are there?', 'what is in the red bin?', 'where is the yellow dumbbell?' or 'what can you do?'"))?;
            if json {
                crate::output::emit(true, &json!({"question": question, "answer": answer}))
            } else {
                println!("{answer}");
                Ok(())
            }
        }
        TaskCommand::Parse { command, world, planner, llm_url, model, json } => {
            let llm = llm_planner(&planner, llm_url, model)?;
            let mut session = Session::new(load(world.as_deref(), 0)?);
            match understand(&mut session, &command, llm.as_ref()) {
                Ok(spec) => crate::output::emit(json, &spec),
                Err((error, suggestions)) => {
                    crate::output::emit(json, &json!({"error": error, "suggestions": suggestions}))
                }
            }
        }
        TaskCommand::Shell { world, seed, speak } => shell(load(world.as_deref(), seed)?, speak),
        TaskCommand::Bench { instructions, worlds, seed, log, detector, parse_timing, record, json } => {
            let detector = parse_detector(&detector)?;
            anyhow::ensure!(worlds >= 1, "--worlds must be at least 1");
            let list = read_instructions(&instructions)?;
            anyhow::ensure!(!list.is_empty(), "{}: no instructions", instructions.display());
            eprintln!("running {} instructions in {worlds} worlds…", list.len());
            // Each world is built once; every instruction starts from a copy of it.
            let built: Vec<(u64, World)> = (0..worlds as u64)
                .map(|k| seed.wrapping_add(k))
                .map(|s| ferrobot_sim::random_home_world(s).map(|w| (s, w)))
                .collect::<Result<_, _>>()?;
            let make = |s: u64| -> Result<Box<dyn Robot>, String> {
                let (_, world) = built.iter().find(|(k, _)| *k == s).ok_or_else(|| format!("no world {s}"))?;
                Ok(Box::new(SimulatedRobot::new(world.clone(), 0).map_err(|e| e.to_string())?))
            };
            let recorder = match &record {
                Some(dir) => {
                    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
                    Some(BenchRecorder { dir: dir.clone(), detector })
                }
                None => None,
            };
            let watch = recorder.as_ref().map(|r| r as &dyn ferrobot_task::BenchWatch);
            let (report, tasks) = ferrobot_task::run_bench_watched(&list, worlds, seed, detector, &make, watch)?;
            if let Some(path) = &log {
                let mut text = String::new();
                for t in &tasks {
                    text.push_str(&t.to_json_line());
                    text.push('\n');
                }
                std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
            }
            // The grammar's own cost, apart from the runs: every instruction parsed 20 times
            // (wall clock on this machine; the report above is simulated time only).
            let mut out = serde_json::to_value(&report)?;
            if !parse_timing {
                return crate::output::emit(json, &out);
            }
            let mut times: Vec<f64> = Vec::with_capacity(list.len() * 20);
            let context = ferrobot_task::Context::default();
            for _ in 0..20 {
                for instruction in &list {
                    let t = std::time::Instant::now();
                    let _ = std::hint::black_box(ferrobot_task::parse_command(&instruction.text, &context));
                    times.push(t.elapsed().as_secs_f64() * 1e3);
                }
            }
            out["parse_ms"] = json!({
                "p50": ferrobot_task::percentile(&times, 50.0),
                "p99": ferrobot_task::percentile(&times, 99.0),
                "max": times.iter().copied().fold(0.0, f64::max),
                "samples": times.len(),
            });
            crate::output::emit(json, &out)
        }
    }
}

/// The first robot of the world file, or of the built-in world.
fn load(path: Option<&Path>, seed: u64) -> anyhow::Result<Box<dyn Robot>> {
    let world = match path {
        Some(p) => ferrobot_sim::load_world(p, seed)?,
        None => ferrobot_sim::home_world(seed)?,
    };
    Ok(Box::new(SimulatedRobot::new(world, 0)?))
}

/// The simulated world behind a session's robot (the CLI's robots always are simulated).
fn sim_world(session: &Session) -> anyhow::Result<&World> {
    SimulatedRobot::world_of(session.robot()).context("the robot is not simulated: no world to draw")
}

fn parse_detector(name: &str) -> anyhow::Result<Detector> {
    match name {
        "ground_truth" | "ground-truth" => Ok(Detector::GroundTruth),
        "camera" => Ok(Detector::Camera),
        "perception" => Ok(Detector::Perception),
        other => anyhow::bail!("unknown detector `{other}`: use `ground_truth`, `camera` or `perception`"),
    }
}

fn llm_planner(planner: &str, url: Option<String>, model: Option<String>) -> anyhow::Result<Option<LlmPlanner>> {
    match planner {
        "rules" => Ok(None),
        "llm" => {
            let url = url.context("--planner llm needs --llm-url URL")?;
            let model = model.context("--planner llm needs --model NAME")?;
            Ok(Some(LlmPlanner { url, model, api_key: std::env::var("OPENAI_API_KEY").ok() }))
        }
        other => anyhow::bail!("unknown planner `{other}`: use `rules` or `llm`"),
    }
}

/// Parses (with the rules or the language model) and grounds a command.
fn understand(
    session: &mut Session,
    command: &str,
    llm: Option<&LlmPlanner>,
) -> Result<TaskSpec, (String, Vec<String>)> {
    match llm {
        None => session.parse(command).map_err(|c| (c.error, c.suggestions)),
        Some(planner) => {
            let spec = planner.plan(command, &session.model()).map_err(|e| (e.to_string(), Vec::new()))?;
            let mut context = session.context().clone();
            ferrobot_task::resolve(&spec, &session.model(), &mut context).map_err(|c| (c.error, c.suggestions))?;
            Ok(spec)
        }
    }
}

/// The `task run --json` object: the contract's fields first, then the details.
fn report_json(report: &TaskReport, seed: u64, detector: Detector, verbose: bool) -> serde_json::Value {
    let recoveries: Vec<serde_json::Value> = report
        .events
        .iter()
        .filter_map(|e| match e {
            TaskEvent::Recovery { t_s, kind, cause } => Some(json!({"t_s": t_s, "kind": kind, "cause": cause})),
            _ => None,
        })
        .collect();
    let interventions: Vec<serde_json::Value> = report
        .events
        .iter()
        .filter_map(|e| match e {
            TaskEvent::Intervention { t_s, action, reason } => {
                Some(json!({"t_s": t_s, "action": action, "reason": reason}))
            }
            _ => None,
        })
        .collect();
    let mut value = json!({
        "command": report.command,
        "parsed": report.parsed,
        "success": report.success,
        "failure_reason": report.failure_reason,
        "sim_time_s": report.sim_time_s,
        "retries": report.retries,
        "safety_violations": report.safety_violations,
        "safety_interventions": report.safety_interventions,
        "distance_m": report.distance_m,
        "detection_s": report.detection_s,
        "planning_s": report.planning_s,
        "execution_s": report.execution_s,
        "model_source": report.model_source,
        "detector": detector,
        "seed": seed,
        "recoveries": recoveries,
        "interventions": interventions,
        "events": report.events.len(),
    });
    if verbose && let serde_json::Value::Object(map) = &mut value {
        map.insert("event_log".into(), serde_json::to_value(&report.events).unwrap_or_default());
        map.insert("tree_xml".into(), report.tree_xml.clone().into());
    }
    value
}

/// Appends a run's events and its metrics to a JSONL file.
fn write_log(path: &Path, report: &TaskReport) -> anyhow::Result<()> {
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .with_context(|| format!("opening {}", path.display()))?;
    for e in &report.events {
        writeln!(file, "{}", serde_json::to_string(e)?)?;
    }
    writeln!(file, "{}", json!({"metrics": TaskMetrics::from_report(report, 0)}))?;
    Ok(())
}

/// Captures GIF frames while a task runs.
struct Watch<'a> {
    recorder: Option<&'a mut EpisodeRecorder>,
    every: u64,
    steps: u64,
}

impl Observer for Watch<'_> {
    fn on_step(&mut self, robot: &dyn Robot) {
        self.steps += 1;
        if self.steps % self.every == 0
            && let Some(r) = self.recorder.as_mut()
            && let Some(world) = SimulatedRobot::world_of(robot)
        {
            r.capture(world);
        }
    }
}

/// The REPL.
fn shell(robot: Box<dyn Robot>, speak: bool) -> anyhow::Result<()> {
    let mut session = Session::new(robot);
    let voice = if speak {
        match ferrobot_voice::available() {
            Ok(()) => true,
            Err(e) => {
                eprintln!("note: replies are printed only: {e}");
                false
            }
        }
    } else {
        false
    };
    // Without a sound card each reply overwrites one WAV under the temp dir (said once).
    let fallback = std::env::temp_dir().join("ferrobot-speech.wav");
    let told = std::cell::Cell::new(false);
    let say = |text: &str| {
        outln!("{text}");
        let _ = std::io::stdout().flush();
        if voice
            && let Ok(audio) = ferrobot_voice::speak(text, &ferrobot_voice::Voice::default())
            && !crate::voice::play(&audio).unwrap_or(false)
            && crate::voice::write_wav(&audio, &fallback).is_ok()
            && !told.get()
        {
            told.set(true);
            eprintln!("no audio device to play on: each reply is written to {}", fallback.display());
        }
    };
    say(&format!("Hello. I can: {}. Type `help` or `quit`.", ferrobot_task::vocabulary().join(", ")));
    let stdin = std::io::stdin();
    for line in stdin.lock().lines() {
        let line = line?;
        let text = line.trim();
        match text {
            "" => continue,
            "quit" | "exit" | "bye" => {
                say("Bye.");
                break;
            }
            "help" | "?" => {
                say(&format!(
                    "I can: {}. Try: put the red ball in the red bin.",
                    ferrobot_task::vocabulary().join(", ")
                ));
                continue;
            }
            "reset" => {
                session.estop().reset();
                say("Emergency stop cleared.");
                continue;
            }
            _ => {}
        }
        if let Some(answer) = session.ask(text) {
            say(&answer);
            continue;
        }
        let spec = match session.parse(text) {
            Ok(spec) => spec,
            Err(c) => {
                let extra = if c.suggestions.is_empty() {
                    String::new()
                } else {
                    format!(" (try: {})", c.suggestions.join("; "))
                };
                say(&format!("{}{extra}", c.error));
                continue;
            }
        };
        let report = session.run(text, &spec, &RunOptions::default(), &mut NoObserver);
        let recoveries = if report.retries > 0 { format!(", {} recoveries", report.retries) } else { String::new() };
        if report.success {
            say(&format!("Done: {text} ({:.1} s, {:.1} m{recoveries}).", report.sim_time_s, report.distance_m));
        } else {
            say(&format!("I could not do that: {}.", report.failure_reason.as_deref().unwrap_or("unknown reason")));
        }
    }
    Ok(())
}

/// `bench tasks --record DIR`: each run's MCAP recording, `DIR/w<world>-<n>.mcap` (world
/// index, instruction number from 1). A recording that cannot be written is reported on
/// stderr and skipped: it never changes the bench.
struct BenchRecorder {
    dir: PathBuf,
    detector: ferrobot_task::Detector,
}

/// One run being recorded.
struct BenchRecording {
    recorder: ferrobot_record::Recorder<std::io::BufWriter<std::fs::File>>,
    path: PathBuf,
}

impl ferrobot_task::BenchWatch for BenchRecorder {
    fn begin(
        &self,
        world: usize,
        seed: u64,
        index: usize,
        instruction: &ferrobot_task::Instruction,
        robot: &dyn Robot,
    ) -> Option<Box<dyn ferrobot_task::BenchRun>> {
        let path = self.dir.join(format!("w{world}-{:03}.mcap", index + 1));
        let info = ferrobot_record::RunInfo {
            source: "bench tasks".into(),
            world: format!("random_home_world({seed})"),
            seed,
            command: instruction.text.clone(),
            time_limit_s: RunOptions::default().time_limit_s,
            detector: serde_json::to_value(self.detector).ok()?.as_str().unwrap_or("ground_truth").to_string(),
            ..ferrobot_record::RunInfo::default()
        };
        let started = std::fs::File::create(&path).map_err(anyhow::Error::from).and_then(|file| {
            let writer = std::io::BufWriter::with_capacity(ferrobot_record::WRITE_BUFFER_BYTES, file);
            Ok(ferrobot_record::Recorder::new(writer, &info, robot)?)
        });
        match started {
            Ok(recorder) => Some(Box::new(BenchRecording { recorder, path })),
            Err(error) => {
                eprintln!("bench tasks: recording {}: {error:#}", path.display());
                None
            }
        }
    }
}

impl ferrobot_task::Observer for BenchRecording {
    fn on_step(&mut self, robot: &dyn Robot) {
        self.recorder.step(robot);
    }
    fn on_event(&mut self, event: &ferrobot_task::TaskEvent) {
        self.recorder.event(event);
    }
    fn on_path(&mut self, path: &[[f64; 2]]) {
        self.recorder.path(path);
    }
}

impl ferrobot_task::BenchRun for BenchRecording {
    fn end(self: Box<Self>, robot: &dyn Robot, report: Option<&ferrobot_task::TaskReport>) {
        let outcome = match report {
            Some(report) => ferrobot_record::Outcome::of(report, if report.success { "succeeded" } else { "failed" }),
            None => ferrobot_record::Outcome { status: "not run".into(), ..ferrobot_record::Outcome::default() },
        };
        let done = self
            .recorder
            .finish(robot, &outcome)
            .map_err(anyhow::Error::from)
            .and_then(|mut writer| Ok(writer.flush()?));
        if let Err(error) = done {
            eprintln!("bench tasks: recording {}: {error:#}", self.path.display());
        }
    }
}
