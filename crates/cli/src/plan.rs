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
    /// Run a sampling-based planner many times on an OMPL problem (env .txt grid world).
    Sample(sample::SampleArgs),
    /// A time-optimal 1-D motion profile: trapezoidal, or S-curve (jerk-limited) with --max-jerk.
    Trajectory(trajectory::TrajectoryArgs),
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
        PlanCommand::Sample(args) => sample::run(args),
        PlanCommand::Trajectory(args) => trajectory::run(args),
    }
}

/// `ferrobot plan sample`: repeated runs of a sampling-based planner on one problem.
mod sample {
    use crate::output::emit;
    use anyhow::Context;
    use ferrobot_plan::sampling::{OmplGridEnv, PlannerLimits, Prm, Rrt, RrtConnect, RrtStar, SamplingError, shortcut};
    use serde::Serialize;
    use std::path::PathBuf;
    use std::time::{Duration, Instant};

    /// Options of `plan sample`.
    #[derive(clap::Args, Debug)]
    pub struct SampleArgs {
        /// The problem: an OMPL grid world (`env1.txt`, `env2.txt`).
        #[arg(long)]
        problem: PathBuf,
        /// rrt, rrt-connect, rrt-star, prm or prm-star.
        #[arg(long, default_value = "rrt-connect")]
        planner: String,
        /// Independent runs; run i uses the seed's stream i.
        #[arg(long, default_value_t = 100)]
        runs: usize,
        /// Planning time per run in seconds (solve only; shortcutting comes after).
        #[arg(long, default_value_t = 1.0)]
        time_limit: f64,
        /// Base seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Motion-check step as a fraction of the space's extent (OMPL's grid tests: 0.016).
        #[arg(long, default_value_t = ferrobot_plan::sampling::OMPL_GRID_RESOLUTION)]
        resolution: f64,
        /// Report raw planner paths instead of shortcut ones (OMPL's test simplifies).
        #[arg(long)]
        no_simplify: bool,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    }

    #[derive(Serialize)]
    struct SampleReport {
        problem: String,
        planner: String,
        simplified: bool,
        resolution: f64,
        time_limit_s: f64,
        runs: usize,
        solved: usize,
        success_rate: f64,
        /// Mean over solved runs of solve + shortcut time.
        mean_time_s: Option<f64>,
        median_time_s: Option<f64>,
        mean_length: Option<f64>,
        best_length: Option<f64>,
    }

    /// Shortcut attempts per solved path (OMPL's simplifier does a similar few hundred).
    const SHORTCUT_ATTEMPTS: usize = 200;

    pub fn run(args: SampleArgs) -> anyhow::Result<()> {
        if !(args.time_limit > 0.0 && args.time_limit.is_finite()) {
            anyhow::bail!("--time-limit must be > 0 seconds, got {}", args.time_limit);
        }
        if args.runs == 0 {
            anyhow::bail!("--runs must be at least 1");
        }
        let is_txt = args.problem.extension().is_some_and(|e| e == "txt");
        if !is_txt {
            anyhow::bail!("{}: only OMPL grid worlds (.txt) are supported so far", args.problem.display());
        }
        let env = OmplGridEnv::load(&args.problem)?;
        let problem = env.problem_at(args.resolution)?;
        let limits = PlannerLimits::time(Duration::from_secs_f64(args.time_limit));
        let mut times = Vec::new();
        let mut lengths = Vec::new();
        for i in 0..args.runs as u64 {
            // Distinct, reproducible streams per run: seed·2³² + i never collides across runs.
            let seed = args.seed.wrapping_mul(1 << 32).wrapping_add(i);
            let began = Instant::now();
            let result = match args.planner.as_str() {
                "rrt" => Rrt::default().solve(&problem, &limits, seed),
                "rrt-connect" => RrtConnect::default().solve(&problem, &limits, seed),
                "rrt-star" => RrtStar::default().solve(&problem, &limits, seed),
                "prm" => Prm::default().solve(&problem, &limits, seed),
                "prm-star" => Prm { star: true, ..Prm::default() }.solve(&problem, &limits, seed),
                other => anyhow::bail!("unknown planner `{other}` (rrt, rrt-connect, rrt-star, prm, prm-star)"),
            };
            let solution = match result {
                Ok(s) => s,
                Err(SamplingError::NotSolved { .. }) => continue,
                Err(e) => return Err(e).context(args.problem.display().to_string()),
            };
            let path = if args.no_simplify {
                solution.path
            } else {
                shortcut(&problem, &solution.path, SHORTCUT_ATTEMPTS, seed)
            };
            let elapsed = began.elapsed().as_secs_f64();
            // Verify before counting: an invalid path must not score.
            if !problem.path_valid(&path)
                || path.first() != Some(problem.start())
                || path.last() != Some(problem.goal())
            {
                anyhow::bail!("{} returned an invalid path on run {i}", args.planner);
            }
            times.push(elapsed);
            lengths.push(problem.path_length(&path));
        }
        let solved = times.len();
        let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
        let median = |v: &[f64]| {
            let mut v = v.to_vec();
            v.sort_by(f64::total_cmp);
            let n = v.len();
            (n > 0).then(|| if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) })
        };
        let report = SampleReport {
            problem: args.problem.display().to_string(),
            planner: args.planner,
            simplified: !args.no_simplify,
            resolution: args.resolution,
            time_limit_s: args.time_limit,
            runs: args.runs,
            solved,
            success_rate: solved as f64 / args.runs as f64,
            mean_time_s: mean(&times),
            median_time_s: median(&times),
            mean_length: mean(&lengths),
            best_length: lengths.iter().copied().reduce(f64::min),
        };
        emit(args.json, &report)
    }
}

/// `ferrobot plan trajectory`: one rest-to-rest motion profile under velocity/acceleration
/// (and optionally jerk) limits.
mod trajectory {
    use crate::output::emit;
    use ferrobot_plan::trajectory::{Limits, MotionProfile, ProfileShape};
    use serde::Serialize;

    /// Options of `plan trajectory`.
    #[derive(clap::Args, Debug)]
    pub struct TrajectoryArgs {
        /// Velocity limit (units/s).
        #[arg(long)]
        max_vel: f64,
        /// Acceleration limit (units/s²).
        #[arg(long)]
        max_acc: f64,
        /// Jerk limit (units/s³): gives a seven-segment S-curve instead of a trapezoid.
        #[arg(long)]
        max_jerk: Option<f64>,
        /// Start position.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        from: f64,
        /// Goal position.
        #[arg(long, allow_negative_numbers = true)]
        to: f64,
        /// Also report this many evenly spaced samples (t, position, velocity, acceleration).
        #[arg(long, default_value_t = 0)]
        samples: usize,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    }

    #[derive(Serialize)]
    struct Sample {
        t_s: f64,
        position: f64,
        velocity: f64,
        acceleration: f64,
    }

    #[derive(Serialize)]
    struct TrajectoryReport {
        profile: &'static str,
        shape: &'static str,
        from: f64,
        to: f64,
        duration_s: f64,
        peak_velocity: f64,
        reaches_max_velocity: bool,
        reaches_max_acceleration: bool,
        samples: Vec<Sample>,
    }

    pub fn run(args: TrajectoryArgs) -> anyhow::Result<()> {
        let profile = match args.max_jerk {
            Some(jerk) => {
                MotionProfile::s_curve(args.from, args.to, Limits::with_jerk(args.max_vel, args.max_acc, jerk))?
            }
            None => MotionProfile::trapezoidal(args.from, args.to, Limits::new(args.max_vel, args.max_acc))?,
        };
        let (shape, reaches_max_velocity, reaches_max_acceleration) = match profile.shape() {
            ProfileShape::Stationary => ("stationary", false, false),
            ProfileShape::Trapezoidal => ("trapezoidal", true, true),
            ProfileShape::Triangular => ("triangular", false, true),
            ProfileShape::Stretched => ("stretched", false, true),
            ProfileShape::SCurve { reaches_max_velocity, reaches_max_acceleration } => {
                ("s-curve", reaches_max_velocity, reaches_max_acceleration)
            }
        };
        let samples = (0..args.samples)
            .map(|i| {
                let t_s =
                    if args.samples == 1 { 0.0 } else { profile.duration() * i as f64 / (args.samples - 1) as f64 };
                let s = profile.sample(t_s);
                Sample { t_s, position: s.position, velocity: s.velocity, acceleration: s.acceleration }
            })
            .collect();
        let report = TrajectoryReport {
            profile: if args.max_jerk.is_some() { "s-curve" } else { "trapezoidal" },
            shape,
            from: args.from,
            to: args.to,
            duration_s: profile.duration(),
            peak_velocity: profile.peak_velocity(),
            reaches_max_velocity,
            reaches_max_acceleration,
            samples,
        };
        emit(args.json, &report)
    }
}
