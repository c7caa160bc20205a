//! `ferrobot swarm …`: ORCA crowds, formations with a leader, flocking and multi-agent path
//! finding.

use crate::output::{MachineInfo, emit};
use anyhow::Context;
use clap::Subcommand;
use ferrobot_swarm::{
    AssignmentMethod, BenchWorkload, CircleScenario, FormationConfig, MapfInstance, MapfSolver, Shape, bench_orca,
    run_circle, run_flock, run_formation, solve_mapf,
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
        SwarmCommand::Form { shape, robots, seed, silent, assignment, json } => {
            let mut config = FormationConfig::new(Shape::parse(&shape)?, robots, seed);
            config.silent_robot = silent.as_deref().map(parse_silent).transpose()?;
            config.assignment = match assignment.as_str() {
                "hungarian" => AssignmentMethod::Hungarian,
                "auction" => AssignmentMethod::Auction,
                other => anyhow::bail!("unknown assignment `{other}` (choose hungarian or auction)"),
            };
            emit(json, &run_formation(&config)?)
        }
        SwarmCommand::Flock { agents, steps, seed, json } => emit(json, &run_flock(agents, steps, seed)?),
    }
}
