//! `ferrobot bench …`: figures measured side by side with the baseline a user would pick,
//! after verifying every result against the known answer.

use crate::output::{MachineInfo, emit};
use anyhow::{Context, bail};
use clap::Subcommand;
use ferrobot_core::{Cell, GridMap, movingai, seeded_rng};
use ferrobot_plan::grid::{
    AStar, AStarBuffers, Connectivity, DStarLite, GridPlanner, JumpPointSearch, SearchGrid, SearchLimits,
};
use rand::Rng;
use serde::Serialize;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// `ferrobot bench [<name>]`: without a name, the list of every benchmark.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    #[command(subcommand)]
    command: Option<BenchCommand>,
}

/// Benchmark commands (the area benchmarks of [`BENCHMARKS`] are reached by rewriting the
/// arguments before parsing, see `main`).
#[derive(Subcommand, Debug)]
pub enum BenchCommand {
    /// List every benchmark with a one-line description (the same as `ferrobot bench`).
    List {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Our A* and JPS against the `pathfinding` crate's A* on every scenario of a MovingAI file.
    Grid {
        /// The map (a MovingAI .map file).
        #[arg(long)]
        map: PathBuf,
        /// Its scenario file.
        #[arg(long)]
        scen: PathBuf,
        /// Timed rounds (each runs every planner once over all scenarios, order rotating).
        #[arg(long, default_value_t = 7)]
        rounds: usize,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// The CPU rasterizer on the shelf scene (a table, a 3-shelf bookcase, 40 titled books, an
    /// 8-link arm): ms per RGB-D frame from an overhead and a wrist camera.
    Render {
        /// Frames timed per camera.
        #[arg(long, default_value_t = 200)]
        frames: usize,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Incremental D* Lite against fresh A* while cells on the path close.
    Replan {
        /// The map (a MovingAI .map file).
        #[arg(long)]
        map: PathBuf,
        /// Seed for the start/goal pairs and blocked cells.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Number of start/goal pairs.
        #[arg(long, default_value_t = 20)]
        pairs: usize,
        /// Replans per pair.
        #[arg(long, default_value_t = 10)]
        replans: usize,
        /// Timed rounds of the whole sequence (the median is reported).
        #[arg(long, default_value_t = 5)]
        rounds: usize,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Our hand-gesture recogniser against the seed's rules on seeded synthetic landmark sequences.
    Gestures(crate::gesture::GesturesArgs),
    /// Book spines photographed by a wrist camera (rendered, seven typefaces, noise), read by
    /// Tesseract 5 alone and by ferrobot's reader (the crop made ready, snapped to the catalogue).
    Spines {
        /// How many spines (distinct books of the bundled catalogue).
        #[arg(long, default_value_t = 100)]
        spines: usize,
        /// Seed for the books, their looks, the camera's pose and the noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The camera's image size, WIDTHxHEIGHT.
        #[arg(long, default_value = "640x480")]
        pixels: String,
        /// The camera's distance to the spine, metres: one value or NEAR-FAR.
        #[arg(long, default_value = "0.25-0.40")]
        distance: String,
        /// Sensor noise, grey levels (standard deviation).
        #[arg(long, default_value_t = 2.0)]
        noise: f64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

/// Runs a benchmark, or lists them.
pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    match args.command.unwrap_or(BenchCommand::List { json: false }) {
        BenchCommand::List { json } => list(json),
        BenchCommand::Grid { map, scen, rounds, json } => bench_grid(map, scen, rounds, json),
        BenchCommand::Render { frames, json } => bench_render(frames, json),
        BenchCommand::Replan { map, seed, pairs, replans, rounds, json } => {
            bench_replan(map, seed, pairs, replans, rounds, json)
        }
        BenchCommand::Gestures(args) => crate::gesture::run(args),
        BenchCommand::Spines { spines, seed, pixels, distance, noise, json } => {
            crate::books::spines_bench(spines, seed, &pixels, &distance, noise, json)
        }
    }
}

/// One benchmark `ferrobot bench` offers.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Benchmark {
    /// Its name: `ferrobot bench <name>`.
    pub name: &'static str,
    /// The area command it is also reachable as (`bt` for `ferrobot bt bench`), or none for
    /// the benchmarks that live under `bench` only.
    pub area: Option<&'static str>,
    /// What it measures, in one line.
    pub description: &'static str,
}

/// Every benchmark of the CLI. `ferrobot bench <name> …` for one with an area runs
/// `ferrobot <area> bench …` with the same flags.
pub const BENCHMARKS: [Benchmark; 19] = [
    Benchmark {
        name: "grid",
        area: None,
        description: "our A* and JPS against the pathfinding crate's A* on every scenario of a MovingAI file",
    },
    Benchmark {
        name: "replan",
        area: None,
        description: "incremental D* Lite against fresh A* while cells on the path close",
    },
    Benchmark {
        name: "render",
        area: None,
        description: "the CPU RGB-D rasterizer on the shelf scene: ms per 320×240 frame from an overhead and a wrist camera",
    },
    Benchmark {
        name: "sample",
        area: Some("plan"),
        description: "RRT-Connect and RRT* against C++ OMPL's on one OMPL problem, same validity rule and time limit",
    },
    Benchmark {
        name: "arm",
        area: Some("kin"),
        description: "arm planning among work-cell boxes: closed-form IK, RRT-Connect, timing, checked trajectories",
    },
    Benchmark {
        name: "arm-tasks",
        area: Some("arm"),
        description: "the capstone's table on the 3-D physics: grasp success per category, planning success, pick-and-place time, faults, safety",
    },
    Benchmark {
        name: "bt",
        area: Some("bt"),
        description: "ns per node tick on a deep and a wide behavior tree, with py_trees on the same trees",
    },
    Benchmark {
        name: "sim",
        area: Some("sim"),
        description: "simulator throughput: wandering robots with LiDARs in a cluttered room, one core",
    },
    Benchmark {
        name: "orca",
        area: Some("swarm"),
        description: "ORCA step time at the given agent counts, with RVO2 on the same scenes",
    },
    Benchmark {
        name: "rl",
        area: Some("rl"),
        description: "CartPole-v1 steps per second, single and 8-env vector, next to Gymnasium's",
    },
    Benchmark {
        name: "perception",
        area: Some("perceive"),
        description: "object detection on rendered scenes scored against the simulator's ground truth",
    },
    Benchmark {
        name: "tasks",
        area: Some("task"),
        description: "every instruction of a list in randomized worlds: completion, judged outcomes against labelled goals, safety, task time",
    },
    Benchmark {
        name: "server",
        area: Some("client"),
        description: "closed-loop load of reads and task submissions on a running `ferrobot serve`",
    },
    Benchmark {
        name: "ros",
        area: Some("ros"),
        description: "ROS 2 over Zenoh: 10 robots' scans, odometry and tf (loss, latency), Twist throughput against raw Zenoh",
    },
    Benchmark {
        name: "fleet",
        area: Some("fleet"),
        description: "a fleet of robot processes over ROS 2: 8 robots and 40 tasks by dispatch policy, failover after SIGKILL, scale",
    },
    Benchmark {
        name: "speech",
        area: Some("voice"),
        description: "instruction lists spoken by espeak-ng in 6 voices × 3 speeds, clean and in noise: word error rate and task success against typed input",
    },
    Benchmark {
        name: "gestures",
        area: None,
        description: "hand gestures from landmarks: our recogniser against the seed's rules on rotated, noisy synthetic hands (accuracy, false triggers per minute)",
    },
    Benchmark {
        name: "book-search",
        area: Some("books"),
        description: "the catalogue searched by meaning: recall@1/@5 of embedding (all-MiniLM-L6-v2 in Rust), BM25 and hybrid on a labelled query set",
    },
    Benchmark {
        name: "spines",
        area: None,
        description: "book spines seen by a wrist camera, read by Tesseract 5 alone and by ferrobot's reader (made ready, snapped to the catalogue): titles named right, character accuracy",
    },
];

/// The area command behind `ferrobot bench <name>`, if `name` is one of the area benchmarks.
pub fn area_of(name: &str) -> Option<&'static str> {
    BENCHMARKS.iter().find(|b| b.name == name).and_then(|b| b.area)
}

/// The catalogue as people read it: one line per benchmark, for `bench list` and `bench --help`.
pub fn catalogue_text() -> String {
    let width = BENCHMARKS.iter().map(|b| b.name.len()).max().unwrap_or(0);
    let mut text = String::from("Benchmarks (`ferrobot bench <name> --help` for each one's flags):\n");
    for b in &BENCHMARKS {
        let same = b.area.map(|a| format!(" (= `ferrobot {a} bench`)")).unwrap_or_default();
        text.push_str(&format!("  {:width$}  {}{same}\n", b.name, b.description));
    }
    text
}

#[derive(Serialize)]
struct Listing {
    benchmarks: Vec<ListedBenchmark>,
}

#[derive(Serialize)]
struct ListedBenchmark {
    name: &'static str,
    /// The command that runs it.
    command: String,
    /// The same benchmark under its area, if it has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    area_command: Option<String>,
    description: &'static str,
}

fn list(json: bool) -> anyhow::Result<()> {
    if !json {
        outln!("{}", catalogue_text().trim_end());
        return Ok(());
    }
    let benchmarks = BENCHMARKS
        .iter()
        .map(|b| ListedBenchmark {
            name: b.name,
            command: format!("ferrobot bench {}", b.name),
            area_command: b.area.map(|a| format!("ferrobot {a} bench")),
            description: b.description,
        })
        .collect();
    emit(true, &Listing { benchmarks })
}

/// The median of a benchmark's rounds; NaN (JSON null) for none.
fn median(values: &[f64]) -> f64 {
    ferrobot_core::stats::median(values).unwrap_or(f64::NAN)
}

/// Fixed-point unit for the `pathfinding` baseline, which needs integer (`Ord`) costs:
/// 1e9 per cell keeps the rounding of √2 below 1e-6 cells on the longest benchmark paths.
const UNIT: u64 = 1_000_000_000;
const DIAGONAL: u64 = 1_414_213_562;

/// The `pathfinding` crate's A* with the same successor rule (8-connected, no corner cutting)
/// and the same octile heuristic in fixed point. Successors come from a fixed array, no
/// allocation per expansion, to give the baseline its best showing.
struct PathfindingAstar<'m> {
    width: usize,
    height: usize,
    free: &'m [bool],
}

impl PathfindingAstar<'_> {
    fn plan(&self, start: (usize, usize), goal: (usize, usize)) -> Option<(Vec<(usize, usize)>, u64)> {
        let (w, h, free) = (self.width as i64, self.height as i64, self.free);
        let open = |x: i64, y: i64| x >= 0 && y >= 0 && x < w && y < h && free[(y * w + x) as usize];
        pathfinding::directed::astar::astar(
            &start,
            |&(x, y)| {
                let (x, y) = (x as i64, y as i64);
                let mut out = [((0usize, 0usize), 0u64); 8];
                let mut n = 0;
                let (on, os, ow, oe) = (open(x, y - 1), open(x, y + 1), open(x - 1, y), open(x + 1, y));
                let mut push = |nx: i64, ny: i64, c: u64| {
                    out[n] = ((nx as usize, ny as usize), c);
                    n += 1;
                };
                if on {
                    push(x, y - 1, UNIT);
                }
                if os {
                    push(x, y + 1, UNIT);
                }
                if ow {
                    push(x - 1, y, UNIT);
                }
                if oe {
                    push(x + 1, y, UNIT);
                }
                if on && ow && open(x - 1, y - 1) {
                    push(x - 1, y - 1, DIAGONAL);
                }
                if on && oe && open(x + 1, y - 1) {
                    push(x + 1, y - 1, DIAGONAL);
                }
                if os && ow && open(x - 1, y + 1) {
                    push(x - 1, y + 1, DIAGONAL);
                }
                if os && oe && open(x + 1, y + 1) {
                    push(x + 1, y + 1, DIAGONAL);
                }
                out.into_iter().take(n)
            },
            |&(x, y)| {
                let (dx, dy) = (x.abs_diff(goal.0) as u64, y.abs_diff(goal.1) as u64);
                let (small, large) = if dx < dy { (dx, dy) } else { (dy, dx) };
                large * UNIT + small * (DIAGONAL - UNIT)
            },
            |&p| p == goal,
        )
    }
}

#[derive(Serialize)]
struct PlannerFigures {
    median_ms: f64,
    ms_per_path: f64,
    expansions: usize,
    rounds_ms: Vec<f64>,
}

#[derive(Serialize)]
struct GridBench {
    map: String,
    scenarios: usize,
    verified: bool,
    ours_astar: PlannerFigures,
    ours_jps: PlannerFigures,
    pathfinding_astar: PlannerFigures,
    astar_speedup_vs_pathfinding: f64,
    jps_speedup_vs_astar: f64,
    jps_speedup_vs_pathfinding: f64,
    machine: MachineInfo,
}

fn bench_grid(map_path: PathBuf, scen_path: PathBuf, rounds: usize, json: bool) -> anyhow::Result<()> {
    if rounds < 5 {
        bail!("--rounds must be at least 5 (the median of fewer is too noisy on a shared machine)");
    }
    let map = GridMap::load(&map_path)?;
    let scenarios = movingai::read_scenarios(&scen_path)?;
    scenarios.validate(&map)?;
    let queries: Vec<_> =
        scenarios.scenarios.iter().map(|s| (s.start, s.goal, s.optimal_length, s.tolerance, s.line)).collect();
    let grid = SearchGrid::new(&map, Connectivity::Eight);
    // The baseline's passability: the start's class only, as in our search.
    let free: Vec<bool> = map.cells().iter().map(|c| matches!(c, Cell::Free | Cell::Cost(_))).collect();
    let baseline = PathfindingAstar { width: map.width(), height: map.height(), free: &free };
    let mut astar = AStar::new(&grid);
    let mut jps = JumpPointSearch::new(&grid)?;

    // Correctness first: every planner's every path is checked against the known optimum.
    let mut expansions = [0usize; 2];
    for &(start, goal, optimal, tolerance, line) in &queries {
        for (k, planner) in [&mut astar as &mut dyn GridPlanner, &mut jps].into_iter().enumerate() {
            let path = planner
                .plan(start, goal, &SearchLimits::NONE)
                .with_context(|| format!("{}:{line}", scen_path.display()))?;
            let measured =
                grid.verify_path(&path.cells).map_err(|e| anyhow::anyhow!("{}:{line}: {e}", scen_path.display()))?;
            if (measured - optimal).abs() > tolerance {
                bail!("{}:{line}: {} found {measured}, optimum {optimal}", scen_path.display(), planner.name());
            }
            expansions[k] += path.expansions;
        }
        let (cells, cost) = baseline
            .plan(start, goal)
            .with_context(|| format!("{}:{line}: pathfinding found no path", scen_path.display()))?;
        let measured = grid
            .verify_path(&cells)
            .map_err(|e| anyhow::anyhow!("{}:{line}: pathfinding: {e}", scen_path.display()))?;
        if (measured - optimal).abs() > tolerance || (cost as f64 / UNIT as f64 - optimal).abs() > tolerance {
            bail!("{}:{line}: pathfinding found {measured}, optimum {optimal}", scen_path.display());
        }
    }

    // Timing: rounds rotate the order (A B C, B C A, …) so no planner always runs on a warm cache.
    let mut times: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    let mut sink = 0.0f64;
    for round in 0..rounds {
        for slot in 0..3 {
            let which = (slot + round) % 3;
            let began = Instant::now();
            for &(start, goal, ..) in &queries {
                sink += match which {
                    0 => astar.plan(start, goal, &SearchLimits::NONE).map(|p| p.length).unwrap_or(0.0),
                    1 => jps.plan(start, goal, &SearchLimits::NONE).map(|p| p.length).unwrap_or(0.0),
                    _ => baseline.plan(start, goal).map(|p| p.1 as f64).unwrap_or(0.0),
                };
            }
            times[which].push(began.elapsed().as_secs_f64() * 1e3);
        }
    }
    std::hint::black_box(sink);
    let n = queries.len().max(1) as f64;
    let figures = |rounds_ms: &Vec<f64>, expansions: usize| {
        let median_ms = median(rounds_ms);
        PlannerFigures { median_ms, ms_per_path: median_ms / n, expansions, rounds_ms: rounds_ms.clone() }
    };
    let ours_astar = figures(&times[0], expansions[0]);
    let ours_jps = figures(&times[1], expansions[1]);
    let pathfinding_astar = figures(&times[2], 0);
    emit(
        json,
        &GridBench {
            map: map_path.display().to_string(),
            scenarios: queries.len(),
            verified: true,
            astar_speedup_vs_pathfinding: pathfinding_astar.median_ms / ours_astar.median_ms,
            jps_speedup_vs_astar: ours_astar.median_ms / ours_jps.median_ms,
            jps_speedup_vs_pathfinding: pathfinding_astar.median_ms / ours_jps.median_ms,
            ours_astar,
            ours_jps,
            pathfinding_astar,
            machine: MachineInfo::read(),
        },
    )
}

#[derive(Serialize)]
struct ReplanBench {
    map: String,
    seed: u64,
    pairs: usize,
    replans: usize,
    blocked_cells: usize,
    verified_equal_lengths: usize,
    fresh_astar_ms: f64,
    dstar_lite_ms: f64,
    dstar_lite_initial_ms: f64,
    astar_expansions: usize,
    dstar_lite_expansions: usize,
    dstar_lite_speedup_vs_astar: f64,
    machine: MachineInfo,
}

/// One scripted episode: the robot walks along its path; every few steps it discovers cells
/// just ahead of it blocked (as a robot's sensors would) and both planners replan.
struct Episode {
    start: (usize, usize),
    goal: (usize, usize),
}

fn bench_replan(
    map_path: PathBuf,
    seed: u64,
    pairs: usize,
    replans: usize,
    rounds: usize,
    json: bool,
) -> anyhow::Result<()> {
    let map = GridMap::load(&map_path)?;
    let base = SearchGrid::new(&map, Connectivity::Eight);
    let free: Vec<(usize, usize)> = (0..map.height())
        .flat_map(|y| (0..map.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| map.is_traversable(x, y))
        .collect();
    if free.len() < 2 {
        bail!("{}: the map needs at least two free cells", map_path.display());
    }
    // Pairs far apart (≥ a quarter of the map's diagonal) and connected.
    let mut rng = seeded_rng(seed);
    let mut episodes = Vec::new();
    let min_distance = (map.width() + map.height()) / 4;
    let mut probe = AStar::new(&base);
    while episodes.len() < pairs {
        let start = free[rng.random_range(0..free.len())];
        let goal = free[rng.random_range(0..free.len())];
        if start.0.abs_diff(goal.0) + start.1.abs_diff(goal.1) < min_distance {
            continue;
        }
        if probe.plan(start, goal, &SearchLimits::NONE).is_ok() {
            episodes.push(Episode { start, goal });
        }
    }
    let mut astar_runs = Vec::new();
    let mut dstar_runs = Vec::new();
    let mut report = None;
    for _ in 0..rounds {
        let mut astar_time = Duration::ZERO;
        let mut dstar_time = Duration::ZERO;
        let mut initial_time = Duration::ZERO;
        let (mut verified, mut blocked, mut astar_expansions, mut dstar_expansions, mut replans_done) = (0, 0, 0, 0, 0);
        let mut block_rng = seeded_rng(seed ^ 0x9e37_79b9_7f4a_7c15);
        // A* keeps its buffers across replans, as a replanning robot would: no fresh allocation
        // (and first-touch page faults) inside the timed region.
        let mut buffers = AStarBuffers::default();
        for episode in &episodes {
            let mut grid = base.clone();
            let mut dstar = DStarLite::new(base.clone());
            let began = Instant::now();
            let mut path = dstar.replan(episode.start, episode.goal, &SearchLimits::NONE)?;
            initial_time += began.elapsed();
            for _ in 0..replans {
                // Walk 5–15 cells, then find 2–4 cells 3–12 steps ahead blocked.
                let walk = block_rng.random_range(5..=15).min(path.cells.len().saturating_sub(1));
                let robot = path.cells[walk];
                let ahead: Vec<(usize, usize)> =
                    path.cells[walk..].iter().copied().skip(3).take(10).filter(|&c| c != episode.goal).collect();
                if ahead.len() < 4 {
                    break;
                }
                let count = block_rng.random_range(2..=4);
                let first = block_rng.random_range(0..ahead.len() - count);
                let changes: Vec<_> = ahead[first..first + count].iter().map(|&c| (c, Cell::Lethal)).collect();
                for &(c, cell) in &changes {
                    grid.update(c.0, c.1, cell);
                }
                blocked += changes.len();
                let mut fresh = AStar::with_buffers(&grid, std::mem::take(&mut buffers));
                let began = Instant::now();
                let fresh_result = fresh.plan(robot, episode.goal, &SearchLimits::NONE);
                astar_time += began.elapsed();
                buffers = fresh.into_buffers();
                let began = Instant::now();
                dstar.update_cells(&changes);
                let repaired = dstar.replan(robot, episode.goal, &SearchLimits::NONE);
                dstar_time += began.elapsed();
                replans_done += 1;
                match (fresh_result, repaired) {
                    (Ok(a), Ok(d)) => {
                        let measured =
                            grid.verify_path(&d.cells).map_err(|e| anyhow::anyhow!("D* Lite path invalid: {e}"))?;
                        if (a.length - d.length).abs() > 1e-6 || (measured - d.length).abs() > 1e-6 {
                            bail!(
                                "D* Lite length {} differs from A* {} (robot {robot:?}, goal {:?})",
                                d.length,
                                a.length,
                                episode.goal
                            );
                        }
                        verified += 1;
                        astar_expansions += a.expansions;
                        dstar_expansions += d.expansions;
                        path = d;
                    }
                    (Err(ferrobot_plan::PlanError::NoPath { .. }), Err(ferrobot_plan::PlanError::NoPath { .. })) => {
                        verified += 1;
                        break;
                    }
                    (a, d) => bail!("A* and D* Lite disagree: {:?} vs {:?}", a.map(|p| p.length), d.map(|p| p.length)),
                }
            }
        }
        astar_runs.push(astar_time.as_secs_f64() * 1e3);
        dstar_runs.push(dstar_time.as_secs_f64() * 1e3);
        report = Some((
            verified,
            blocked,
            astar_expansions,
            dstar_expansions,
            replans_done,
            initial_time.as_secs_f64() * 1e3,
        ));
    }
    let Some((verified, blocked, astar_expansions, dstar_expansions, replans_done, initial_ms)) = report else {
        bail!("--rounds must be at least 1");
    };
    let fresh_astar_ms = median(&astar_runs);
    let dstar_lite_ms = median(&dstar_runs);
    emit(
        json,
        &ReplanBench {
            map: map_path.display().to_string(),
            seed,
            pairs,
            replans: replans_done,
            blocked_cells: blocked,
            verified_equal_lengths: verified,
            fresh_astar_ms,
            dstar_lite_ms,
            dstar_lite_initial_ms: initial_ms,
            astar_expansions,
            dstar_lite_expansions: dstar_expansions,
            dstar_lite_speedup_vs_astar: fresh_astar_ms / dstar_lite_ms,
            machine: MachineInfo::read(),
        },
    )
}

#[derive(Serialize)]
struct RenderBenchOutput {
    benchmark: &'static str,
    machine: MachineInfo,
    #[serde(flatten)]
    report: ferrobot_render::BenchReport,
}

/// `ferrobot bench render`.
fn bench_render(frames: usize, json: bool) -> anyhow::Result<()> {
    anyhow::ensure!((1..=100_000).contains(&frames), "--frames: must be 1–100000, got {frames}");
    let config = ferrobot_render::BenchConfig { frames, ..Default::default() };
    let report = ferrobot_render::run_bench(&config).map_err(|e| anyhow::anyhow!("{e}"))?;
    emit(json, &RenderBenchOutput { benchmark: "render", machine: MachineInfo::read(), report })
}
