//! `ferrobot sim …`: run scenarios of the 2-D simulator and measure its throughput.

use crate::output::{MachineInfo, emit};
use anyhow::Context;
use clap::Subcommand;
use ferrobot_sim::{EpisodeRecorder, RenderOptions, load_world, run_benchmark, write_png};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// Simulator commands.
#[derive(Subcommand, Debug)]
pub enum SimCommand {
    /// Run a YAML scenario for N steps; robots follow their `line_route` (PID line following),
    /// `path` (pure pursuit), `command` or `wander` from the scenario.
    Run {
        /// The scenario file (see crates/sim/scenarios/).
        scenario: PathBuf,
        /// Steps to run.
        #[arg(long, default_value_t = 1000)]
        steps: u64,
        /// Seed for every random process (noise, slip, randomization).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Write the episode as an animated GIF.
        #[arg(long)]
        gif: Option<PathBuf>,
        /// Number of GIF frames (evenly spaced over the run).
        #[arg(long, default_value_t = 150)]
        gif_frames: u64,
        /// Write the final state as a PNG.
        #[arg(long)]
        png: Option<PathBuf>,
        /// Picture scale (pixels per metre).
        #[arg(long, default_value_t = 80.0)]
        pixels_per_m: f32,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Every robot of a world as a ROS 2 node over Zenoh (rmw_zenoh's wire): `scan`, `odom`,
    /// `tf`, `camera/image_raw`, `joint_states`, a latched `map`; obeys `cmd_vel` through the
    /// safety monitor.
    #[cfg(feature = "ros")]
    Ros(crate::ros::SimRosArgs),
    /// Throughput: R wandering robots with B-beam LiDARs in a cluttered 10 m room, one core.
    Bench {
        /// Robots.
        #[arg(long, default_value_t = 1)]
        robots: usize,
        /// LiDAR beams per robot.
        #[arg(long, default_value_t = 360)]
        beams: usize,
        /// Steps to time.
        #[arg(long, default_value_t = 5000)]
        steps: u64,
        /// Seed for the world layout.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Serialize)]
struct RunReport {
    steps: u64,
    sim_time_s: f64,
    wall_s: f64,
    collisions: u64,
    trajectory_hash: String,
    robots: usize,
    objects_sorted: usize,
    real_time_factor: f64,
    gif_frames: usize,
}

#[derive(Serialize)]
struct BenchOutput {
    #[serde(flatten)]
    report: ferrobot_sim::BenchReport,
    threads: usize,
    machine: MachineInfo,
}

/// Runs a simulator command.
pub fn run(command: SimCommand) -> anyhow::Result<()> {
    match command {
        SimCommand::Run { scenario, steps, seed, gif, gif_frames, png, pixels_per_m, json } => {
            let mut world = load_world(&scenario, seed)?;
            let pictures = gif.is_some() || png.is_some();
            world.record_trails = pictures;
            let options = RenderOptions { pixels_per_m, ..RenderOptions::default() };
            let mut recorder = match &gif {
                Some(_) => Some(EpisodeRecorder::new(&world, options.clone())?),
                None => None,
            };
            let every = steps.div_ceil(gif_frames.max(1)).max(1);
            if let Some(r) = recorder.as_mut() {
                r.delay_cs = ((world.step_s * every as f64 * 100.0 / 4.0).round() as u16).clamp(2, 100); // 4× real time
                r.capture(&world);
            }
            let mut wall_s = 0.0;
            for step in 1..=steps {
                let start = Instant::now();
                world.step();
                wall_s += start.elapsed().as_secs_f64();
                if step % every == 0
                    && let Some(r) = recorder.as_mut()
                {
                    r.capture(&world);
                }
            }
            if let (Some(path), Some(r)) = (&gif, &recorder) {
                r.write_gif(path).with_context(|| format!("writing {}", path.display()))?;
                eprintln!("wrote {} ({} frames)", path.display(), r.frame_count());
            }
            if let Some(path) = &png {
                write_png(&world, &options, path)?;
                eprintln!("wrote {}", path.display());
            }
            emit(
                json,
                &RunReport {
                    steps,
                    sim_time_s: world.time_s(),
                    wall_s,
                    collisions: world.collisions(),
                    trajectory_hash: format!("{:016x}", world.trajectory_hash()),
                    robots: world.robots.len(),
                    objects_sorted: world.sorted_count(),
                    real_time_factor: world.time_s() / wall_s.max(1e-9),
                    gif_frames: recorder.as_ref().map_or(0, |r| r.frame_count()),
                },
            )
        }
        #[cfg(feature = "ros")]
        SimCommand::Ros(args) => crate::ros::sim_ros(args),
        SimCommand::Bench { robots, beams, steps, seed, json } => {
            anyhow::ensure!(robots >= 1, "--robots must be at least 1");
            anyhow::ensure!(beams >= 1, "--beams must be at least 1");
            let report = run_benchmark(robots, beams, steps, seed);
            emit(json, &BenchOutput { report, threads: 1, machine: MachineInfo::read() })
        }
    }
}
