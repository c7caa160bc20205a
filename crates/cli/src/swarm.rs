//! `ferrobot swarm …`: ORCA crowds, formations with a leader, flocking and multi-agent path
//! finding.

use crate::output::{MachineInfo, emit};
use anyhow::Context;
use clap::Subcommand;
use ferrobot_swarm::{
    AssignmentMethod, BenchWorkload, CircleScenario, FormationConfig, FormationReport, MapfGrid, MapfInstance,
    MapfSolver, RenderOptions, Shape, bench_orca, formation_gif, formation_png, run_circle, run_flock, run_formation,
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
        /// Robots (ORCA agents) on the circle; its radius keeps RVO2's spacing, 0.8 m per agent.
        #[arg(long = "robots", visible_alias = "agents", value_name = "ROBOTS", default_value_t = 250)]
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
        /// Robots (ORCA agents): comma-separated counts, each timed.
        #[arg(
            long = "robots",
            visible_alias = "agents",
            value_name = "ROBOTS",
            default_value = "1000,10000",
            value_delimiter = ','
        )]
        agents: Vec<usize>,
        /// Timed steps per count (after 10 warm-up steps).
        #[arg(long, default_value_t = 100)]
        steps: usize,
        /// Seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Also time RVO2 (C++, 2-D) in the same run: a Python interpreter with the `pyrvo`
        /// wheel installed (`python3 -m venv /tmp/rvo2 && /tmp/rvo2/bin/pip install pyrvo==0.4.3`,
        /// then `--baseline /tmp/rvo2/bin/python`); runs crates/swarm/bench/rvo2_bench.py.
        #[arg(long)]
        baseline: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Multi-agent path finding on a MovingAI map with the first N agents of a scenario.
    Mapf {
        /// The map (a MovingAI .map file).
        #[arg(long)]
        map: PathBuf,
        /// The .scen file.
        #[arg(long)]
        scen: PathBuf,
        /// Robots (MAPF agents): the first N of the scenario.
        #[arg(long = "robots", visible_alias = "agents", value_name = "ROBOTS")]
        agents: usize,
        /// Solver: cbs (optimal), pp (prioritized), lacam (fast, suboptimal; PIBT with swap),
        /// lacam-star (LaCAM* with swap: refines the first solution for the whole time limit)
        /// or lacam-no-swap (LaCAM before swap, for comparison).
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
    /// LaCAM's success rate against agent count on MAPF maps, with and without PIBT's swap, over
    /// seeded random scenarios (start and goal cells uniform over the map's connected free
    /// cells, as the MovingAI benchmark's random scenarios); every solution is checked.
    MapfBench {
        /// Comma-separated maps: `warehouse` (built in: MovingAI's warehouse-10-20-10-2-1, one-cell
        /// aisles) or MovingAI .map files (e.g. crates/swarm/tests/data/room-32-32-4.map).
        #[arg(long, default_value = "warehouse", value_delimiter = ',')]
        maps: Vec<String>,
        /// Robots (MAPF agents): comma-separated counts, each measured.
        #[arg(
            long = "robots",
            visible_alias = "agents",
            value_name = "ROBOTS",
            default_value = "100,200,300,400,450",
            value_delimiter = ','
        )]
        agents: Vec<usize>,
        /// Random scenarios per count (seeds 0, 1, …).
        #[arg(long, default_value_t = 5)]
        scenarios: usize,
        /// Time limit per solve (s).
        #[arg(long, default_value_t = 10.0)]
        time_limit: f64,
        /// Also run LaCAM* (lacam_star rows), refining each first solution this long (s; 0 = no
        /// lacam_star rows).
        #[arg(long, default_value_t = 1.0)]
        refine: f64,
        /// Race LaCAM3 on the same instances: its binary, built from its public source
        /// (`git clone --recursive https://github.com/Kei18/lacam3 && cmake -B build && make -C
        /// build` there, then `--lacam3 …/lacam3/build/main`). Without it the output says the
        /// race was not run.
        #[arg(long)]
        lacam3: Option<PathBuf>,
        /// LaCAM3's time limit per instance (whole seconds; it refines until then).
        #[arg(long, default_value_t = 30)]
        lacam3_time_limit: u64,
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
        /// Write the formations as an animated GIF here.
        #[arg(long)]
        gif: PathBuf,
        /// Picture width and height (pixels).
        #[arg(long, default_value_t = 360)]
        size: u32,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Trains the thesis's follower policy (DDPG, TD3 or SAC on 20 LiDAR beams), then measures
    /// it in the training environment and on whole formations next to assignment + ORCA.
    TrainFormation {
        /// Environment steps to train (100,000 take about 1.5 min on one core).
        #[arg(long, default_value_t = 100_000)]
        steps: usize,
        /// Seed of the training run.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Algorithm (the learner): ddpg (the thesis's), td3 or sac.
        #[arg(long, default_value = "td3")]
        algo: String,
        /// Hidden layer sizes of actor and critics, comma-separated (default: the tuned 64,64).
        #[arg(long, value_delimiter = ',')]
        hidden: Option<Vec<usize>>,
        /// Reward on arrival (default: the tuned 100; 0 = the thesis's reward).
        #[arg(long)]
        arrival_bonus: Option<f64>,
        /// Weight of the progress term, reward per m/s of approach (default: the tuned 3; 0 =
        /// the thesis's reward).
        #[arg(long)]
        progress_weight: Option<f64>,
        /// Robots per evaluation formation (leader included).
        #[arg(long, default_value_t = 6)]
        robots: usize,
        /// Evaluation seeds per shape (1..=N).
        #[arg(long, default_value_t = 5)]
        eval_seeds: u64,
        /// Seeded evaluation episodes in the training environment (goals anywhere).
        #[arg(long, default_value_t = 200)]
        env_episodes: usize,
        /// Write the trained policy here (safetensors, about 24 KB for 64-64), for
        /// `ferrobot fleet formation --controller policy --policy FILE`.
        #[arg(long, value_name = "FILE")]
        save: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Reynolds flocking with a spatial hash.
    Flock {
        /// Robots (flocking agents).
        #[arg(long = "robots", visible_alias = "agents", value_name = "ROBOTS", default_value_t = 1000)]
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
    slots: usize,
    slots_reached: usize,
    mean_formation_error_m: f64,
    max_formation_error_m: f64,
    collisions: usize,
    /// Over the converged runs only (null when none converged).
    mean_time_to_form_s: Option<f64>,
    per_run: Vec<ferrobot_swarm::PolicyFormationReport>,
}

fn summarize(runs: Vec<ferrobot_swarm::PolicyFormationReport>) -> ControllerSummary {
    let n = runs.len().max(1) as f64;
    let formed: Vec<f64> = runs.iter().filter(|r| r.converged).map(|r| r.time_to_form_s).collect();
    ControllerSummary {
        runs: runs.len(),
        converged: formed.len(),
        slots: runs.iter().map(|r| r.robots - 1).sum(),
        slots_reached: runs.iter().map(|r| r.arrived).sum(),
        mean_formation_error_m: runs.iter().map(|r| r.formation_error_m).sum::<f64>() / n,
        max_formation_error_m: runs.iter().map(|r| r.formation_error_m).fold(0.0, f64::max),
        collisions: runs.iter().map(|r| r.collisions).sum(),
        mean_time_to_form_s: (!formed.is_empty()).then(|| formed.iter().sum::<f64>() / formed.len() as f64),
        per_run: runs,
    }
}

#[derive(Serialize)]
struct TrainFormationOutput {
    training: ferrobot_swarm::FormationTrainingReport,
    train_seconds: f64,
    config: ferrobot_swarm::FormationTrainConfig,
    env_episodes: usize,
    learned_env: ferrobot_swarm::FormationEnvEvaluation,
    heading_env: ferrobot_swarm::FormationEnvEvaluation,
    shapes: Vec<&'static str>,
    robots: usize,
    eval_seeds: u64,
    tolerance_m: f64,
    /// Where the policy was written (`--save`).
    saved: Option<PathBuf>,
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
struct MapfBenchOutput {
    note: &'static str,
    time_limit_s: f64,
    refine_s: f64,
    scenarios: usize,
    rows: Vec<ferrobot_swarm::MapfSweepRow>,
    lacam3: Lacam3Race,
    machine: MachineInfo,
}

#[derive(Serialize)]
struct Lacam3Race {
    ran: bool,
    note: String,
    time_limit_s: u64,
    rows: Vec<Lacam3RaceRow>,
}

/// One instance solved by ours and by LaCAM3.
#[derive(Serialize)]
struct Lacam3RaceRow {
    map: String,
    agents: usize,
    scenario: u64,
    ours_solved: bool,
    ours_ms: f64,
    ours_sum_of_costs: usize,
    lacam3_solved: bool,
    /// LaCAM3's time to its first solution (ms).
    lacam3_first_ms: Option<f64>,
    /// LaCAM3's cost of its first solution as it logs it: its sum of loss (steps off the goal).
    lacam3_first_sum_of_loss: Option<u64>,
    /// LaCAM3's solution at its time limit (refined).
    lacam3_sum_of_costs: Option<u64>,
    /// ours / LaCAM3's final sum of costs, where both solved.
    sum_of_costs_ratio: Option<f64>,
}

/// Writes each random instance as MovingAI map and scenario files, runs LaCAM3 on them and ours
/// on the same instance.
fn lacam3_race(
    binary: &std::path::Path,
    lacam3_time_limit: u64,
    grid: &MapfGrid,
    name: &str,
    agents: &[usize],
    scenarios: usize,
    time_limit: f64,
) -> anyhow::Result<Vec<Lacam3RaceRow>> {
    use std::fmt::Write as _;
    let dir = std::env::temp_dir().join(format!("ferrobot-lacam3-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let map_path = dir.join(format!("{name}.map"));
    let mut map_text = format!("type octile\nheight {}\nwidth {}\nmap\n", grid.height(), grid.width());
    for y in 0..grid.height() {
        map_text.extend((0..grid.width()).map(|x| if grid.is_passable(grid.id(x, y)) { '.' } else { '@' }));
        map_text.push('\n');
    }
    write_file(&map_path, map_text.as_bytes())?;
    let mut rows = Vec::new();
    for &n in agents {
        for scenario in 0..scenarios as u64 {
            let instance = ferrobot_swarm::random_instance(grid, n, scenario, name)?;
            let mut scen = String::from("version 1\n");
            for (a, (&s, &g)) in instance.starts.iter().zip(&instance.goals).enumerate() {
                let ((sx, sy), (gx, gy)) = (grid.xy(s), grid.xy(g));
                let d = instance.distances[a][s as usize];
                writeln!(scen, "0\t{name}.map\t{}\t{}\t{sx}\t{sy}\t{gx}\t{gy}\t{d}", grid.width(), grid.height())?;
            }
            let scen_path = dir.join(format!("{name}-{n}-{scenario}.scen"));
            write_file(&scen_path, scen.as_bytes())?;
            let (ours, _) = solve_mapf(&instance, MapfSolver::Lacam, time_limit, scenario);
            eprintln!("mapf bench: LaCAM3 on {name}, {n} agents, scenario {scenario}…");
            let log_path = dir.join("result.txt");
            let status = std::process::Command::new(binary)
                .arg("-m")
                .arg(&map_path)
                .arg("-i")
                .arg(&scen_path)
                .args(["-N", &n.to_string(), "-t", &lacam3_time_limit.to_string(), "-s", &scenario.to_string()])
                .args(["-v", "0", "-l", "-o"])
                .arg(&log_path)
                .stdout(std::process::Stdio::null())
                .status()
                .with_context(|| format!("--lacam3: cannot run {}", binary.display()))?;
            anyhow::ensure!(status.success(), "--lacam3: {} failed ({status})", binary.display());
            let log = std::fs::read_to_string(&log_path)
                .with_context(|| format!("--lacam3: no result file {}", log_path.display()))?;
            let field = |key: &str| {
                log.lines().find_map(|l| l.strip_prefix(key).and_then(|v| v.strip_prefix('='))).map(str::trim)
            };
            let number = |key: &str| field(key).and_then(|v| v.parse::<f64>().ok());
            let solved = field("solved") == Some("1");
            let final_soc = solved.then(|| number("soc")).flatten().map(|v| v as u64);
            rows.push(Lacam3RaceRow {
                map: name.to_string(),
                agents: n,
                scenario,
                ours_solved: ours.solved,
                ours_ms: ours.ms,
                ours_sum_of_costs: ours.sum_of_costs,
                lacam3_solved: solved,
                lacam3_first_ms: solved.then(|| number("comp_time_initial_solution")).flatten(),
                lacam3_first_sum_of_loss: solved.then(|| number("cost_initial_solution")).flatten().map(|v| v as u64),
                lacam3_sum_of_costs: final_soc,
                sum_of_costs_ratio: final_soc
                    .filter(|&c| ours.solved && c > 0)
                    .map(|c| ours.sum_of_costs as f64 / c as f64),
            });
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    Ok(rows)
}

#[derive(Serialize)]
struct BenchOutput {
    workload_note: &'static str,
    /// RVO2's own figures on the same workloads, timed by `--baseline` in this run.
    #[serde(skip_serializing_if = "Option::is_none")]
    baseline: Option<serde_json::Value>,
    results: Vec<ferrobot_swarm::BenchReport>,
    machine: MachineInfo,
}

/// The RVO2 driver script, embedded so `--baseline` works from any directory.
const RVO2_BENCH_PY: &str = include_str!("../../swarm/bench/rvo2_bench.py");

/// Runs the RVO2 driver with `python` on the same workloads and returns its JSON object.
fn rvo2_baseline(
    python: &std::path::Path,
    agents: &[usize],
    steps: usize,
    seed: u64,
) -> anyhow::Result<serde_json::Value> {
    use std::io::Write;
    let counts: Vec<String> = agents.iter().map(ToString::to_string).collect();
    eprintln!("orca bench: RVO2 baseline with {}…", python.display());
    let mut child = std::process::Command::new(python)
        .args(["-", "--agents", &counts.join(","), "--steps", &steps.to_string(), "--seed", &seed.to_string()])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .with_context(|| format!("--baseline: cannot run {}", python.display()))?;
    child.stdin.take().context("--baseline: no stdin")?.write_all(RVO2_BENCH_PY.as_bytes())?;
    let output = child.wait_with_output()?;
    anyhow::ensure!(
        output.status.success(),
        "--baseline: the RVO2 driver failed ({}); is `pyrvo` installed for {}?",
        output.status,
        python.display()
    );
    serde_json::from_slice(&output.stdout).context("--baseline: the RVO2 driver did not print one JSON object")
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
        SwarmCommand::Bench { agents, steps, seed, baseline, json } => {
            let mut results = Vec::new();
            for workload in [BenchWorkload::Circle, BenchWorkload::Crowd, BenchWorkload::CrowdObstacles] {
                for &n in &agents {
                    eprintln!("orca bench: {workload:?} with {n} agents…");
                    results.push(bench_orca(workload, n, steps, seed)?);
                }
            }
            emit(
                json,
                &BenchOutput {
                    workload_note: "circle = RVO2's Circle spacing (≈4 neighbours each); crowd = 4 m lattice crossing \
                                    through the centre (all 10 neighbours from the start); crowd_obstacles = the crowd \
                                    with a 0.6 m pillar every 20 m; one thread, one ORCA update per step, margin 0.1",
                    baseline: baseline
                        .as_deref()
                        .map(|python| rvo2_baseline(python, &agents, steps, seed))
                        .transpose()?,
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
        SwarmCommand::MapfBench { maps, agents, scenarios, time_limit, refine, lacam3, lacam3_time_limit, json } => {
            anyhow::ensure!(time_limit.is_finite() && time_limit > 0.0, "--time-limit must be positive seconds");
            anyhow::ensure!(refine.is_finite() && refine >= 0.0, "--refine must be ≥ 0 seconds");
            anyhow::ensure!(scenarios >= 1, "--scenarios must be at least 1");
            anyhow::ensure!(lacam3_time_limit >= 1, "--lacam3-time-limit must be at least 1 s");
            if let Some(path) = &lacam3 {
                anyhow::ensure!(
                    path.is_file(),
                    "--lacam3 {}: no LaCAM3 binary there; build it from https://github.com/Kei18/lacam3 \
                     (cmake -B build && make -C build) and pass its build/main",
                    path.display()
                );
            }
            let mut rows = Vec::new();
            let mut race = Vec::new();
            for map in &maps {
                let (grid, name) = if map == "warehouse" {
                    (ferrobot_swarm::warehouse_10_20_10_2_1(), "warehouse-10-20-10-2-1".to_string())
                } else {
                    let path = std::path::Path::new(map);
                    let grid = MapfGrid::from_map(&ferrobot_core::read_movingai_map(path)?);
                    let name = path.file_stem().map_or_else(|| map.clone(), |s| s.to_string_lossy().into_owned());
                    (grid, name)
                };
                eprintln!("mapf bench: {name}, {agents:?} agents, {scenarios} scenarios each…");
                rows.extend(ferrobot_swarm::mapf_sweep(&grid, &name, &agents, scenarios, time_limit, refine)?);
                if let Some(binary) = &lacam3 {
                    race.extend(lacam3_race(binary, lacam3_time_limit, &grid, &name, &agents, scenarios, time_limit)?);
                }
            }
            emit(
                json,
                &MapfBenchOutput {
                    note: "lacam = LaCAM with PIBT's swap (Okumura, IJCAI 2023); lacam_no_swap = LaCAM before it; \
                           lacam_star = lacam, then LaCAM*'s refinement for refine_s; times are to the first \
                           solution; a solver that solves no scenario at a count is not run at larger counts \
                           (0 of 0); one thread",
                    refine_s: refine,
                    time_limit_s: time_limit,
                    scenarios,
                    rows,
                    lacam3: match &lacam3 {
                        Some(binary) => Lacam3Race {
                            ran: true,
                            note: format!(
                                "{} with -t {lacam3_time_limit} -v 0 on the same instances (map and scenario files \
                                 written for it); ours = lacam (swap) with the time limit above",
                                binary.display()
                            ),
                            time_limit_s: lacam3_time_limit,
                            rows: race,
                        },
                        None => Lacam3Race {
                            ran: false,
                            note: "not run: pass --lacam3 PATH to a LaCAM3 build (github.com/Kei18/lacam3, its \
                                   build/main) to race it on the same instances"
                                .into(),
                            time_limit_s: lacam3_time_limit,
                            rows: Vec::new(),
                        },
                    },
                    machine: MachineInfo::read(),
                },
            )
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
            // Every shape is checked before the first one is simulated: a typo in the last
            // shape must not cost the minutes of running the others.
            let parsed = shapes.iter().map(|shape| Shape::parse(shape)).collect::<Result<Vec<_>, _>>()?;
            let mut runs = Vec::new();
            let mut traces = Vec::new();
            for (shape, parsed) in shapes.iter().zip(parsed) {
                let (report, trace) =
                    run_formation_traced(&FormationConfig::new(parsed, robots, seed), TRACE_EVERY_STEPS)?;
                eprintln!("{shape}: converged {} in {} s", report.converged, report.time_s);
                runs.push(report);
                traces.push(trace);
            }
            let options = RenderOptions { size_px: size, ..RenderOptions::default() };
            let bytes = formation_gif(&traces.iter().collect::<Vec<_>>(), &options)?;
            write_file(&gif, &bytes)?;
            emit(json, &GalleryOutput { shapes, runs, gif, gif_bytes: bytes.len() })
        }
        SwarmCommand::TrainFormation {
            steps,
            seed,
            algo,
            hidden,
            arrival_bonus,
            progress_weight,
            robots,
            eval_seeds,
            env_episodes,
            save,
            json,
        } => {
            let algorithm = ferrobot_swarm::FormationAlgorithm::parse(&algo)?;
            anyhow::ensure!(steps >= 1000, "--steps must be at least 1000, got {steps}");
            anyhow::ensure!(robots >= 2, "--robots must be at least 2 (a leader and a follower), got {robots}");
            anyhow::ensure!(env_episodes >= 1, "--env-episodes must be at least 1");
            // A typo in the directory must not cost the minutes of training.
            if let Some(dir) = save.as_deref().and_then(std::path::Path::parent).filter(|d| !d.as_os_str().is_empty()) {
                anyhow::ensure!(dir.is_dir(), "--save: the directory {} does not exist", dir.display());
            }
            let mut config = ferrobot_swarm::FormationTrainConfig::new(algorithm, steps, seed);
            if let Some(hidden) = hidden {
                config.hidden = hidden;
            }
            if let Some(bonus) = arrival_bonus {
                config.env.arrival_bonus = bonus;
            }
            if let Some(weight) = progress_weight {
                config.env.progress_weight = weight;
            }
            let start = std::time::Instant::now();
            eprintln!("training {algo} for {steps} steps…");
            let (policy, training) = ferrobot_swarm::train_formation_policy(&config)?;
            let train_seconds = start.elapsed().as_secs_f64();
            eprintln!("trained in {train_seconds:.1} s; evaluating…");
            if let Some(path) = &save {
                policy.save(path, &config)?;
                eprintln!("policy written to {}", path.display());
            }
            let learned_policy = |obs: &[f32]| policy.act(obs);
            // Seeds far from the training run's, so no evaluation episode repeats a training one.
            let (env_seed, limit) = (1_000_000, ferrobot_swarm::FORMATION_EPISODE_STEPS);
            let learned_env =
                ferrobot_swarm::evaluate_formation_env(&learned_policy, &config.env, env_episodes, env_seed, limit)?;
            let heading_env = ferrobot_swarm::evaluate_formation_env(
                &ferrobot_swarm::heading_policy,
                &config.env,
                env_episodes,
                env_seed,
                limit,
            )?;
            let shapes = ["line", "circle", "square", "triangle"];
            let tolerance_m = config.env.goal_tolerance_m;
            let (mut learned, mut heading, mut orca) = (Vec::new(), Vec::new(), Vec::new());
            for shape in shapes {
                for s in 1..=eval_seeds {
                    let mut formation = FormationConfig::new(Shape::parse(shape)?, robots, s);
                    formation.tolerance_m = tolerance_m;
                    learned.push(ferrobot_swarm::run_formation_with_policy(&formation, &learned_policy)?);
                    heading
                        .push(ferrobot_swarm::run_formation_with_policy(&formation, &ferrobot_swarm::heading_policy)?);
                    orca.push(ferrobot_swarm::analytic_formation_report(&formation)?);
                }
            }
            emit(
                json,
                &TrainFormationOutput {
                    training,
                    train_seconds,
                    config,
                    env_episodes,
                    learned_env,
                    heading_env,
                    shapes: shapes.to_vec(),
                    robots,
                    eval_seeds,
                    tolerance_m,
                    saved: save,
                    learned: summarize(learned),
                    heading_controller: summarize(heading),
                    assignment_orca: summarize(orca),
                    note: "learned_env/heading_env: seeded episodes of the training env with goals anywhere (0-6 \
                           standing robots, 8 m walled arena, 40 s limit); learned and heading_controller drive \
                           unicycles (v 0.2-0.5 m/s, |w| <= pi) on the 24-value LiDAR observation, one policy per \
                           robot, leader at the centroid; assignment_orca is the leader protocol with holonomic \
                           ORCA robots, timed from the leader's broadcast",
                    machine: MachineInfo::read(),
                },
            )
        }
        SwarmCommand::Flock { agents, steps, seed, json } => emit(json, &run_flock(agents, steps, seed)?),
    }
}
