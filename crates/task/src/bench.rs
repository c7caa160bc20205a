//! The task benchmark: every instruction of a list in N randomized worlds.
//!
//! Each world is the default room with the objects (and two distractors of kinds and colours no
//! singular instruction names) and the robot at positions drawn from the seed, so every
//! instruction has objects to act on. Every instruction runs from the same starting state of
//! its world. Worlds run in parallel; the result is the same for a seed.

use std::path::Path;

use ferrobot_core::robot::Robot;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use std::collections::BTreeMap;

use crate::error::{Result, TaskError};
use crate::goal::{Goal, Outcome, Start, Verdict, judge_run};
use crate::metrics::{TaskMetrics, aggregate};
use crate::report::{NoObserver, Observer, TaskReport};
use crate::run_state::{Detector, RunOptions};
use crate::session::Session;
use crate::spec::ClarificationKind;

/// Builds the robot of bench world `seed` in its starting state: called once per world to check
/// it, then once per instruction, so that every instruction starts from the same state.
pub type RobotFactory<'a> = dyn Fn(u64) -> std::result::Result<Box<dyn Robot>, String> + Sync + 'a;

/// Watches every run of a bench, e.g. to record each one (`ferrobot bench tasks --record DIR`):
/// shared by the worlds' threads, it hands out one observer per run.
pub trait BenchWatch: Sync {
    /// An observer for instruction `index` of the list in bench world `world` (seed `seed`),
    /// about to run on `robot` in its starting state; `None` watches nothing.
    fn begin(
        &self,
        world: usize,
        seed: u64,
        index: usize,
        instruction: &Instruction,
        robot: &dyn Robot,
    ) -> Option<Box<dyn BenchRun>>;
}

/// One watched run of a bench: an [`Observer`] of everything the run does, told when it ends.
pub trait BenchRun: Observer {
    /// The run ended on `robot`, with its report when the instruction was understood and ran.
    fn end(self: Box<Self>, robot: &dyn Robot, report: Option<&TaskReport>);
}

/// One benchmark instruction: the text, and optionally what it is meant to achieve.
#[derive(Clone, Debug, PartialEq)]
pub struct Instruction {
    /// What the person types.
    pub text: String,
    /// The labelled goal (`<instruction> => <goal>`), when the file gives one.
    pub goal: Option<Goal>,
    /// The kind of phrasing (`## kind: polite`), when the file groups them.
    pub kind: Option<String>,
    /// 1-based line in its file.
    pub line: usize,
}

impl From<&str> for Instruction {
    fn from(text: &str) -> Instruction {
        Instruction { text: text.to_string(), goal: None, kind: None, line: 0 }
    }
}

/// Reads an instruction list: one per line, optionally `<instruction> => <goal>` (the goal
/// language of [`Goal`]); `## kind: NAME` (or `# kind: NAME`) starts a group of one kind of phrasing; blank lines
/// and other `#` comments are skipped. A goal that does not parse is an error at its line.
pub fn read_instructions(path: &Path) -> Result<Vec<Instruction>> {
    let text =
        std::fs::read_to_string(path).map_err(|e| TaskError::Io { path: path.to_path_buf(), reason: e.to_string() })?;
    parse_instructions(&text, path)
}

/// [`read_instructions`] on text already read (`path` is for messages).
pub fn parse_instructions(text: &str, path: &Path) -> Result<Vec<Instruction>> {
    let mut kind = None;
    let mut list = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = raw.trim();
        // `## kind: NAME`, or `# kind: NAME` as the second outside set writes it.
        if let Some(name) = line.strip_prefix("## kind:").or_else(|| line.strip_prefix("# kind:")) {
            kind = Some(name.trim().to_string());
            continue;
        }
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (text, goal) = match line.rsplit_once("=>") {
            Some((text, goal)) => {
                let goal: Goal = goal.parse().map_err(|message| TaskError::Parse {
                    path: path.to_path_buf(),
                    line: k + 1,
                    message,
                })?;
                (text.trim(), Some(goal))
            }
            None => (line, None),
        };
        if text.is_empty() {
            return Err(TaskError::Parse {
                path: path.to_path_buf(),
                line: k + 1,
                message: "no instruction before `=>`".into(),
            });
        }
        list.push(Instruction { text: text.to_string(), goal, kind: kind.clone(), line: k + 1 });
    }
    Ok(list)
}

/// The benchmark's result (`ferrobot bench tasks --json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchReport {
    /// Instructions in the list.
    pub instructions: usize,
    /// Worlds.
    pub worlds: usize,
    /// Seed of the first world (world k uses seed + k).
    pub seed: u64,
    /// instructions × worlds.
    pub runs: usize,
    /// Runs that succeeded.
    pub completed: usize,
    /// completed / runs.
    pub completion_rate: f64,
    /// Commands that reached a robot over a limit, over all runs.
    pub safety_violations: u64,
    /// Clamps and vetoes over all runs.
    pub safety_interventions: u64,
    /// Recoveries over all runs.
    pub retries: u64,
    /// Mean simulated time of the runs that were understood (s).
    pub mean_task_s: f64,
    /// Their 95th percentile (s).
    pub p95_task_s: f64,
    /// Runs whose instruction was not understood (or was ambiguous) in that world.
    pub parse_failures: usize,
    /// How objects were detected.
    pub detector: Detector,
    /// Up to 20 failures: world, instruction, reason.
    pub failures: Vec<(usize, String, String)>,
    /// How every run ended (`done`, `refused`, `asked`, `wrong_action`, `failed`,
    /// `not_understood`, `label_error`). Without a labelled goal a run that reached the robot is
    /// `done` when it succeeded and `failed` otherwise.
    pub outcomes: BTreeMap<Outcome, usize>,
    /// Runs that needed a "yes" to a yes/no offer first ("Did you mean …?"); the bench says
    /// yes, as the person would.
    pub confirmed: usize,
    /// Runs whose instruction has a labelled goal.
    pub labelled: usize,
    /// Labelled runs with the right answer: done as intended, refused when the goal is
    /// `refuse`, asked when it is `ask`.
    pub correct: usize,
    /// Per kind of phrasing (`## kind:` groups of the file): runs, correct, outcomes.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub by_kind: BTreeMap<String, KindReport>,
    /// Up to 40 labelled runs without the right answer: world, instruction, goal, outcome, why.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub misses: Vec<Miss>,
}

/// One kind of phrasing's figures.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct KindReport {
    /// Runs.
    pub runs: usize,
    /// Right answers.
    pub correct: usize,
    /// How they ended.
    pub outcomes: BTreeMap<Outcome, usize>,
}

/// A labelled run that did not give the right answer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Miss {
    /// World index.
    pub world: usize,
    /// The instruction.
    pub instruction: String,
    /// Its goal, in the goal language.
    pub goal: String,
    /// What happened.
    pub outcome: Outcome,
    /// Why, in words.
    pub why: String,
}

/// How a clarification counts: a refusal, a question or not understood.
fn clarification_outcome(kind: ClarificationKind) -> Outcome {
    match kind {
        ClarificationKind::NotFound | ClarificationKind::Impossible => Outcome::Refused,
        ClarificationKind::Ambiguous | ClarificationKind::Confirm | ClarificationKind::NoContext => Outcome::Asked,
        ClarificationKind::Empty | ClarificationKind::UnknownWord | ClarificationKind::Unparsed => {
            Outcome::NotUnderstood
        }
    }
}

/// Runs one instruction on a fresh robot and judges it; `watch` sees the run (the confirming
/// "yes" too) and is told its end.
fn run_one(
    instruction: &Instruction,
    k: usize,
    robot: Box<dyn Robot>,
    options: &RunOptions,
    mut watch: Option<Box<dyn BenchRun>>,
) -> TaskMetrics {
    let start = Start::of(robot.as_ref());
    let mut session = Session::new(robot);
    let text = &instruction.text;
    // The bench plays a person who says "yes" to a yes/no offer ("Did you mean …?").
    let mut confirmed = false;
    let mut none = NoObserver;
    let observer: &mut dyn Observer = match watch.as_deref_mut() {
        Some(run) => run,
        None => &mut none,
    };
    let mut answer = session.execute(text, options, &mut *observer);
    if let Err(c) = &answer
        && c.kind == ClarificationKind::Confirm
    {
        confirmed = true;
        answer = session.execute("yes", options, observer);
    }
    if let Some(run) = watch {
        run.end(session.robot(), answer.as_ref().ok());
    }
    let mut metrics = match answer {
        Ok(report) => {
            let mut m = TaskMetrics::from_report(&report, k);
            m.command = text.clone();
            let verdict = match &instruction.goal {
                Some(goal) => judge_run(goal, &start, session.robot(), report.success),
                None if report.success => Verdict { outcome: Outcome::Done, why: String::new() },
                None => Verdict { outcome: Outcome::Failed, why: report.failure_reason.clone().unwrap_or_default() },
            };
            m.outcome = Some(verdict.outcome);
            m.judged = (!verdict.why.is_empty()).then_some(verdict.why);
            m
        }
        Err(c) => {
            let mut m = TaskMetrics::parse_failure(text, k, &c.error);
            m.outcome = Some(clarification_outcome(c.kind));
            m.judged = Some(c.error.clone());
            m
        }
    };
    metrics.kind = instruction.kind.clone();
    metrics.confirmed = confirmed;
    metrics
}

/// Runs every instruction in `worlds` worlds (seeds `seed`, `seed + 1`, …, each built by
/// `make_robot`: for `ferrobot bench tasks`, randomized versions of the default world) with the
/// given detector; returns the report and every task's metrics (world-major order).
pub fn run_bench(
    instructions: &[Instruction],
    worlds: usize,
    seed: u64,
    detector: Detector,
    make_robot: &RobotFactory<'_>,
) -> Result<(BenchReport, Vec<TaskMetrics>)> {
    run_bench_watched(instructions, worlds, seed, detector, make_robot, None)
}

/// [`run_bench`] with every run watched by `watch` (recorded, say). What it watches does not
/// change the runs: the report is the same.
pub fn run_bench_watched(
    instructions: &[Instruction],
    worlds: usize,
    seed: u64,
    detector: Detector,
    make_robot: &RobotFactory<'_>,
    watch: Option<&dyn BenchWatch>,
) -> Result<(BenchReport, Vec<TaskMetrics>)> {
    let seeds: Vec<u64> = (0..worlds).map(|k| seed.wrapping_add(k as u64)).collect();
    for &s in &seeds {
        make_robot(s).map_err(|message| TaskError::BenchWorld { seed: s, message })?;
    }
    let options = RunOptions { measure_wall_clock: false, seed, detector, ..RunOptions::default() };
    let per_world: Vec<Vec<TaskMetrics>> = seeds
        .par_iter()
        .enumerate()
        .map(|(k, &world_seed)| {
            instructions
                .iter()
                .enumerate()
                .map(|(i, instruction)| match make_robot(world_seed) {
                    Ok(robot) => {
                        let run = watch.and_then(|w| w.begin(k, world_seed, i, instruction, robot.as_ref()));
                        run_one(instruction, k, robot, &options, run)
                    }
                    Err(e) => TaskMetrics::parse_failure(&instruction.text, k, &e),
                })
                .collect()
        })
        .collect();
    let tasks: Vec<TaskMetrics> = per_world.into_iter().flatten().collect();
    let a = aggregate(&tasks);
    let failures = tasks
        .iter()
        .filter(|t| !t.success)
        .take(20)
        .map(|t| (t.world, t.command.clone(), t.failure_reason.clone().unwrap_or_default()))
        .collect();
    let mut outcomes = BTreeMap::new();
    let mut by_kind: BTreeMap<String, KindReport> = BTreeMap::new();
    let (mut labelled, mut correct) = (0, 0);
    let mut misses = Vec::new();
    for (t, instruction) in tasks.iter().zip(instructions.iter().cycle()) {
        let outcome = t.outcome.unwrap_or(Outcome::Failed);
        *outcomes.entry(outcome).or_insert(0) += 1;
        let Some(goal) = &instruction.goal else { continue };
        labelled += 1;
        let right = outcome.is_correct(goal);
        correct += usize::from(right);
        if let Some(kind) = &instruction.kind {
            let entry = by_kind.entry(kind.clone()).or_default();
            entry.runs += 1;
            entry.correct += usize::from(right);
            *entry.outcomes.entry(outcome).or_insert(0) += 1;
        }
        if !right && misses.len() < 40 {
            misses.push(Miss {
                world: t.world,
                instruction: instruction.text.clone(),
                goal: goal.to_string(),
                outcome,
                why: t.judged.clone().unwrap_or_default(),
            });
        }
    }
    let report = BenchReport {
        instructions: instructions.len(),
        worlds,
        seed,
        runs: a.runs,
        completed: a.completed,
        completion_rate: a.completion_rate,
        safety_violations: a.safety_violations,
        safety_interventions: a.safety_interventions,
        retries: a.retries,
        mean_task_s: a.mean_task_s,
        p95_task_s: a.p95_task_s,
        parse_failures: a.parse_failures,
        detector,
        failures,
        outcomes,
        confirmed: tasks.iter().filter(|t| t.confirmed).count(),
        labelled,
        correct,
        by_kind,
        misses,
    };
    Ok((report, tasks))
}
