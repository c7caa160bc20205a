//! `ferrobot swarm …`: ORCA crowds, formations with a leader, flocking and multi-agent path
//! finding.

use crate::output::{MachineInfo, emit};
use anyhow::Context;
use clap::Subcommand;
use ferrobot_swarm::{
    AssignmentMethod, BenchWorkload, CircleScenario, FormationConfig, FormationReport, MapfInstance, MapfSolver,
    RenderOptions, Shape, bench_orca, formation_gif, formation_png, run_circle, run_flock, run_formation,
    run_formation_traced, solve_mapf,
};
use serde::Serialize;
use std::path::PathBuf;

/// Swarm commands.
#[derive(Subcommand, Debug)]
pub enum SwarmCommand {
    /// ORCA on RVO2's antipodal circle swap (250 agents on a 200 m circle by default).
    Orca {
        /// Scenario (only `circle` for now).
        #[arg(long, default_value = "circle")]
        scenario: String,
        /// Number of agents (the circle radius keeps RVO2's spacing: 0.8 m per agent).
        #[arg(long, default_value_t = 250)]
        agents: usize,
        /// Seed of the tiny preferred-velocity perturbation.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Half-plane safety margin, a fraction of the radius (default: the tuned 0.1).
        #[arg(long)]
        margin: Option<f64>,
        /// ORCA updates per 0.25 s step (default: the tuned 3; 1 = RVO2).
        #[arg(long)]
        substeps: Option<usize>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// ORCA step time on one core at the given agent counts (RVO2's parameters).
    Bench {
        /// Comma-separated agent counts.
        #[arg(long, default_value = "1000,10000", value_delimiter = ',')]
        agents: Vec<usize>,
        /// Timed steps per count (after 10 warm-up steps).
        #[arg(long, default_value_t = 100)]
        steps: usize,
        /// Seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Multi-agent path finding on a MovingAI map with the first N agents of a scenario.
    Mapf {
        /// The .map file.
        #[arg(long)]
        map: PathBuf,
        /// The .scen file.
        #[arg(long)]
        scen: PathBuf,
        /// Number of agents (the first N of the scenario).
        #[arg(long)]
        agents: usize,
        /// Solver: cbs (optimal), pp (prioritized) or lacam (fast, suboptimal).
        #[arg(long, default_value = "lacam")]
        solver: String,
        /// Time limit (s).
        #[arg(long, default_value_t = 30.0)]
        time_limit: f64,
        /// Seed (prioritized restarts, LaCAM tie-breaks).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Shape formation with a leader over a message bus (assignment + ORCA).
    Form {
        /// circle, line, square, triangle, polygon:K, or a point-set file (.png or `x y` text).
        #[arg(long)]
        shape: String,
        /// Robots including the leader.
        #[arg(long, default_value_t = 10)]
        robots: usize,
        /// Seed of the start positions.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Make follower ROBOT go silent at time T: `ROBOT@T` (e.g. `3@8`).
        #[arg(long)]
        silent: Option<String>,
        /// Assignment: hungarian or auction.
        #[arg(long, default_value = "hungarian")]
        assignment: String,
        /// Write an animated GIF of the run here.
        #[arg(long)]
        gif: Option<PathBuf>,
        /// Write one moment of the run as a PNG here (the last, or the one `--png-at` names).
        #[arg(long)]
        png: Option<PathBuf>,
        /// The moment `--png` draws (s of simulated time; default: the end).
        #[arg(long)]
        png_at: Option<f64>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Several formations one after another in one animated GIF (the README's picture).
    Gallery {
        /// Comma-separated shapes, played in this order.
        #[arg(long, default_value = "line,circle,square,triangle", value_delimiter = ',')]
        shapes: Vec<String>,
        /// Robots including the leader (13: twelve followers fill every corner of the square and the triangle).
        #[arg(long, default_value_t = 13)]
        robots: usize,
        /// Seed of the start positions (the same for every shape).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The GIF to write.
        #[arg(long)]
        gif: PathBuf,
        /// Picture width and height (pixels).
        #[arg(long, default_value_t = 360)]
        size: u32,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Trains the thesis's follower policy (DDPG on 20 LiDAR beams) and compares it with
    /// assignment + ORCA on the same formations and seeds.
    TrainFormation {
        /// Environment steps to train.
        #[arg(long, default_value_t = 50_000)]
        steps: usize,
        /// Seed of the training run.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Learner: ddpg (the thesis's) or td3.
        #[arg(long, default_value = "ddpg")]
        algo: String,
        /// Robots per evaluation formation (leader included).
        #[arg(long, default_value_t = 6)]
        robots: usize,
        /// Evaluation seeds per shape (1..=N).
        #[arg(long, default_value_t = 5)]
        eval_seeds: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Reynolds flocking with a spatial hash.
    Flock {
        /// Number of agents.
        #[arg(long, default_value_t = 1000)]
        agents: usize,
        /// Steps to simulate.
        #[arg(long, default_value_t = 500)]
        steps: usize,
        /// Seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Serialize)]
struct ControllerSummary {
    runs: usize,
    converged: usize,
    mean_formation_error_m: f64,
    max_formation_error_m: f64,
    collisions: usize,
    mean_time_to_form_s: f64,
    per_run: Vec<ferrobot_swarm::PolicyFormationReport>,
}

fn summarize(runs: Vec<ferrobot_swarm::PolicyFormationReport>) -> ControllerSummary {
    let n = runs.len().max(1) as f64;
    let formed: Vec<f64> = runs.iter().filter(|r| r.converged).map(|r| r.time_to_form_s).collect();
    ControllerSummary {
        runs: runs.len(),
        converged: formed.len(),
        mean_formation_error_m: runs.iter().map(|r| r.formation_error_m).sum::<f64>() / n,
        max_formation_error_m: runs.iter().map(|r| r.formation_error_m).fold(0.0, f64::max),
        collisions: runs.iter().map(|r| r.collisions).sum(),
        mean_time_to_form_s: if formed.is_empty() {
            f64::NAN
        } else {
            formed.iter().sum::<f64>() / formed.len() as f64
        },
        per_run: runs,
    }
}

#[derive(Serialize)]
struct TrainFormationOutput {
    training: ferrobot_swarm::FormationTrainingReport,
    train_seconds: f64,
    shapes: Vec<&'static str>,
    robots: usize,
    eval_seeds: u64,
    tolerance_m: f64,
    learned: ControllerSummary,
    heading_controller: ControllerSummary,
    assignment_orca: ControllerSummary,
    note: &'static str,
    machine: MachineInfo,
}

#[derive(Serialize)]
struct GalleryOutput {
    shapes: Vec<String>,
    runs: Vec<FormationReport>,
    gif: PathBuf,
    gif_bytes: usize,
}

/// Records a GIF frame every this many 0.1 s control steps (the renderer thins them further).
const TRACE_EVERY_STEPS: usize = 2;

fn write_file(path: &std::path::Path, bytes: &[u8]) -> anyhow::Result<()> {
    std::fs::write(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

#[derive(Serialize)]
struct BenchOutput {
    workload_note: &'static str,
    results: Vec<ferrobot_swarm::BenchReport>,
    machine: MachineInfo,
}

fn parse_silent(text: &str) -> anyhow::Result<(usize, f64)> {
    let (robot, time) =
        text.split_once('@').with_context(|| format!("--silent `{text}`: expected ROBOT@SECONDS, e.g. 3@8"))?;
    let robot = robot.trim().parse().with_context(|| format!("--silent `{text}`: robot must be an integer"))?;
    let time: f64 =
        time.trim().parse().with_context(|| format!("--silent `{text}`: time must be a number of seconds"))?;
    anyhow::ensure!(time.is_finite() && time >= 0.0, "--silent `{text}`: time must be ≥ 0 s");
    Ok((robot, time))
}

/// Runs a swarm command.
pub fn run(command: SwarmCommand) -> anyhow::Result<()> {
    match command {
        SwarmCommand::Orca { scenario, agents, seed, margin, substeps, json } => {
            anyhow::ensure!(scenario == "circle", "unknown scenario `{scenario}` (only `circle` exists)");
            let mut config = CircleScenario::rvo2(agents, seed);
            if let Some(m) = margin {
                config.params.safety_margin = m;
            }
            if let Some(s) = substeps {
                config.substeps = s;
            }
            emit(json, &run_circle(&config)?)
        }
        SwarmCommand::Bench { agents, steps, seed, json } => {
            let mut results = Vec::new();
            for workload in [BenchWorkload::Circle, BenchWorkload::Crowd] {
                for &n in &agents {
                    eprintln!("orca bench: {workload:?} with {n} agents…");
                    results.push(bench_orca(workload, n, steps, seed)?);
                }
            }
            emit(
                json,
                &BenchOutput {
                    workload_note: "circle = RVO2's Circle spacing (≈4 neighbours each); crowd = 4 m lattice crossing \
                                    through the centre (all 10 neighbours from the start); one thread, one ORCA \
                                    update per step, margin 0.1",
                    results,
                    machine: MachineInfo::read(),
                },
            )
        }
        SwarmCommand::Mapf { map, scen, agents, solver, time_limit, seed, json } => {
            let solver: MapfSolver = solver.parse()?;
            anyhow::ensure!(time_limit.is_finite() && time_limit > 0.0, "--time-limit must be positive seconds");
            let instance = MapfInstance::load(&map, &scen, agents)?;
            let (report, _) = solve_mapf(&instance, solver, time_limit, seed);
            if let Some(v) = &report.violation {
                anyhow::bail!("solver returned an invalid solution: {v:?}");
            }
            emit(json, &report)
        }
        SwarmCommand::Form { shape, robots, seed, silent, assignment, gif, png, png_at, json } => {
            let mut config = FormationConfig::new(Shape::parse(&shape)?, robots, seed);
            config.silent_robot = silent.as_deref().map(parse_silent).transpose()?;
            config.assignment = match assignment.as_str() {
                "hungarian" => AssignmentMethod::Hungarian,
                "auction" => AssignmentMethod::Auction,
                other => anyhow::bail!("unknown assignment `{other}` (choose hungarian or auction)"),
            };
            if gif.is_none() && png.is_none() {
                return emit(json, &run_formation(&config)?);
            }
            let (report, trace) = run_formation_traced(&config, TRACE_EVERY_STEPS)?;
            let options = RenderOptions::default();
            if let Some(path) = &gif {
                write_file(path, &formation_gif(&[&trace], &options)?)?;
                eprintln!("wrote {}", path.display());
            }
            if let Some(path) = &png {
                let index = match png_at {
                    Some(t) => trace.frames.iter().position(|f| f.time_s >= t).unwrap_or(usize::MAX),
                    None => usize::MAX,
                };
                write_file(path, &formation_png(&trace, index, &options)?)?;
                eprintln!("wrote {}", path.display());
            }
            emit(json, &report)
        }
        SwarmCommand::Gallery { shapes, robots, seed, gif, size, json } => {
            let mut runs = Vec::new();
            let mut traces = Vec::new();
            for shape in &shapes {
                let (report, trace) =
                    run_formation_traced(&FormationConfig::new(Shape::parse(shape)?, robots, seed), TRACE_EVERY_STEPS)?;
                eprintln!("{shape}: converged {} in {} s", report.converged, report.time_s);
                runs.push(report);
                traces.push(trace);
            }
            let options = RenderOptions { size_px: size, ..RenderOptions::default() };
            let bytes = formation_gif(&traces.iter().collect::<Vec<_>>(), &options)?;
            write_file(&gif, &bytes)?;
            emit(json, &GalleryOutput { shapes, runs, gif, gif_bytes: bytes.len() })
        }
        SwarmCommand::TrainFormation { steps, seed, algo, robots, eval_seeds, json } => {
            let twin = match algo.as_str() {
                "ddpg" => false,
                "td3" => true,
                other => anyhow::bail!("unknown --algo `{other}` (choose ddpg or td3)"),
            };
            anyhow::ensure!(steps >= 1000, "--steps must be at least 1000, got {steps}");
            anyhow::ensure!(robots >= 2, "--robots must be at least 2 (a leader and a follower), got {robots}");
            let start = std::time::Instant::now();
            eprintln!("training {algo} for {steps} steps…");
            let (agent, training) = ferrobot_swarm::train_formation_policy(steps, seed, twin)?;
            let train_seconds = start.elapsed().as_secs_f64();
            let shapes = ["line", "circle", "square", "triangle"];
            let tolerance_m = ferrobot_swarm::FormationEnvConfig::default().goal_tolerance_m;
            let (mut learned, mut heading, mut orca) = (Vec::new(), Vec::new(), Vec::new());
            for shape in shapes {
                for s in 1..=eval_seeds {
                    let mut config = FormationConfig::new(Shape::parse(shape)?, robots, s);
                    config.tolerance_m = tolerance_m;
                    learned.push(ferrobot_swarm::run_formation_with_policy(&config, &|obs| agent.act(obs))?);
                    heading.push(ferrobot_swarm::run_formation_with_policy(&config, &ferrobot_swarm::heading_policy)?);
                    orca.push(ferrobot_swarm::analytic_formation_report(&config)?);
                }
            }
            emit(
                json,
                &TrainFormationOutput {
                    training,
                    train_seconds,
                    shapes: shapes.to_vec(),
                    robots,
                    eval_seeds,
                    tolerance_m,
                    learned: summarize(learned),
                    heading_controller: summarize(heading),
                    assignment_orca: summarize(orca),
                    note: "learned and heading_controller drive unicycles (v 0.2-0.5 m/s, |w| <= pi) on the 24-value \
                           LiDAR observation, one policy per robot, leader at the centroid; assignment_orca is the \
                           leader protocol with holonomic ORCA robots, timed from the leader's broadcast",
                    machine: MachineInfo::read(),
                },
            )
        }
        SwarmCommand::Flock { agents, steps, seed, json } => emit(json, &run_flock(agents, steps, seed)?),
    }
}
