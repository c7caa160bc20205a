//! `ferrobot plan …`: run planners over benchmark scenarios.

use crate::map::unknown_algorithm;
use crate::output::emit;
use anyhow::Context;
use clap::Subcommand;
use ferrobot_core::{GridMap, movingai};
use ferrobot_plan::grid::{Algorithm, Connectivity, SearchGrid, SearchLimits};
use serde::Serialize;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Planning commands.
#[derive(Subcommand, Debug)]
pub enum PlanCommand {
    /// Solve every scenario of a MovingAI .scen file and compare with the known optima.
    Grid {
        /// The map (.map, .yaml, .png or .txt).
        #[arg(long)]
        map: PathBuf,
        /// The MovingAI scenario file.
        #[arg(long)]
        scen: PathBuf,
        /// astar, dijkstra, jps, theta-star, dstar-lite or wastar:W.
        #[arg(long, default_value = "astar")]
        algo: String,
        /// Give up on a scenario after this many expansions.
        #[arg(long)]
        max_expansions: Option<usize>,
        /// Give up on a scenario after this many milliseconds.
        #[arg(long)]
        deadline_ms: Option<u64>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Serialize)]
struct GridReport {
    map: String,
    algo: String,
    scenarios: usize,
    solved: usize,
    optimal: usize,
    /// Largest |length − optimum| over solved scenarios (for theta-star: only where longer).
    max_abs_error: f64,
    no_path: usize,
    limit_reached: usize,
    expansions: usize,
    total_ms: f64,
}

/// Runs a planning command.
pub fn run(command: PlanCommand) -> anyhow::Result<()> {
    match command {
        PlanCommand::Grid { map: map_path, scen, algo, max_expansions, deadline_ms, json } => {
            let algorithm = Algorithm::parse(&algo).with_context(|| unknown_algorithm(&algo))?;
            let map = GridMap::load(&map_path)?;
            let scenarios = movingai::read_scenarios(&scen)?;
            scenarios.validate(&map)?;
            let grid = SearchGrid::new(&map, Connectivity::Eight);
            let mut planner = algorithm.planner(&grid)?;
            let any_angle = algorithm == Algorithm::ThetaStar;
            let mut report = GridReport {
                map: map_path.display().to_string(),
                algo,
                scenarios: scenarios.scenarios.len(),
                solved: 0,
                optimal: 0,
                max_abs_error: 0.0,
                no_path: 0,
                limit_reached: 0,
                expansions: 0,
                total_ms: 0.0,
            };
            let mut total = Duration::ZERO;
            for s in &scenarios.scenarios {
                let limits = SearchLimits {
                    max_expansions,
                    deadline: deadline_ms.map(|ms| Instant::now() + Duration::from_millis(ms)),
                };
                let began = Instant::now();
                let result = planner.plan(s.start, s.goal, &limits);
                total += began.elapsed();
                match result {
                    Ok(path) => {
                        report.solved += 1;
                        report.expansions += path.expansions;
                        // Verify before counting: a wrong path must not score.
                        let verified = if any_angle {
                            grid.verify_any_angle_path(&path.cells)
                        } else {
                            grid.verify_path(&path.cells)
                        };
                        let verified = verified.map_err(|e| {
                            anyhow::anyhow!(
                                "{}:{}: {} returned an invalid path: {e}",
                                scen.display(),
                                s.line,
                                planner.name()
                            )
                        })?;
                        if (verified - path.length).abs() > 1e-6 {
                            anyhow::bail!(
                                "{}:{}: reported length {} but the path measures {verified}",
                                scen.display(),
                                s.line,
                                path.length
                            );
                        }
                        let error = if any_angle {
                            (path.length - s.optimal_length).max(0.0)
                        } else {
                            (path.length - s.optimal_length).abs()
                        };
                        report.max_abs_error = report.max_abs_error.max(error);
                        if error <= s.tolerance {
                            report.optimal += 1;
                        }
                    }
                    Err(ferrobot_plan::PlanError::NoPath { .. }) => report.no_path += 1,
                    Err(ferrobot_plan::PlanError::LimitReached { .. }) => report.limit_reached += 1,
                    Err(other) => return Err(other).with_context(|| format!("{}:{}", scen.display(), s.line)),
                }
            }
            report.total_ms = total.as_secs_f64() * 1e3;
            emit(json, &report)
        }
    }
}
