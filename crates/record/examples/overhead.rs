//! What recording costs a task run: every instruction of a list in N randomized default worlds
//! (as `ferrobot bench tasks` builds them: `random_home_world(seed + k)`, robot 0, its options),
//! once with no observer and once recorded to `task-<n>.mcap` files, alternating, `--repeat`
//! times; the best wall time of each. Also the recordings' size per simulated minute.
//!
//! `cargo run --release -p ferrobot-record --example overhead -- crates/task/instructions/bench.txt 2 1 3`
//! (instructions, worlds, first seed, repeats; a fifth argument, a folder, keeps the last
//! repeat's recordings there, to compare their bytes across versions). Prints one JSON object.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::time::Instant;

use ferrobot_record::{Outcome, Recorder, RunInfo};
use ferrobot_task::{NoObserver, RunOptions, Session};

/// This thread's time on a CPU (s), from Linux's schedstat (ns): unlike wall time it does not
/// count the time other processes on a shared machine take; `None` elsewhere.
fn cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(text.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let list = ferrobot_task::read_instructions(Path::new(
        args.first().ok_or("usage: overhead INSTRUCTIONS [WORLDS] [SEED] [REPEAT]")?,
    ))?;
    let worlds: u64 = args.get(1).map_or(Ok(2), |s| s.parse())?;
    let seed: u64 = args.get(2).map_or(Ok(1), |s| s.parse())?;
    let repeat: usize = args.get(3).map_or(Ok(3), |s| s.parse())?;
    let built: Vec<_> = (0..worlds).map(|k| ferrobot_sim::random_home_world(seed + k)).collect::<Result<_, _>>()?;
    let keep = args.get(4).map(std::path::PathBuf::from);
    let dir = keep
        .clone()
        .unwrap_or_else(|| std::env::temp_dir().join(format!("ferrobot-record-overhead-{}", std::process::id())));
    std::fs::create_dir_all(&dir)?;
    let options = RunOptions { measure_wall_clock: false, seed, ..RunOptions::default() };
    let (mut plain_s, mut recorded_s) = (f64::INFINITY, f64::INFINITY);
    let (mut plain_cpu_s, mut recorded_cpu_s) = (f64::INFINITY, f64::INFINITY);
    let (mut bytes, mut sim_s, mut files) = (0u64, 0.0f64, 0usize);
    for _ in 0..repeat {
        let (start, cpu) = (Instant::now(), cpu_s());
        for world in &built {
            for instruction in &list {
                let mut session = Session::new(Box::new(ferrobot_sim::SimulatedRobot::new(world.clone(), 0)?));
                let _ = session.execute(&instruction.text, &options, &mut NoObserver);
            }
        }
        plain_s = plain_s.min(start.elapsed().as_secs_f64());
        plain_cpu_s = plain_cpu_s.min(cpu_s().zip(cpu).map_or(f64::NAN, |(b, a)| b - a));
        let (start, cpu) = (Instant::now(), cpu_s());
        (bytes, sim_s, files) = (0, 0.0, 0);
        for world in &built {
            for instruction in &list {
                let mut session = Session::new(Box::new(ferrobot_sim::SimulatedRobot::new(world.clone(), 0)?));
                let info =
                    RunInfo { source: "bench".into(), seed, command: instruction.text.clone(), ..RunInfo::default() };
                let path = dir.join(format!("task-{files}.mcap"));
                let mut recorder = Recorder::new(
                    BufWriter::with_capacity(ferrobot_record::WRITE_BUFFER_BYTES, File::create(&path)?),
                    &info,
                    session.robot(),
                )?;
                let report = session.execute(&instruction.text, &options, &mut recorder);
                let outcome = match &report {
                    Ok(r) => Outcome::of(r, if r.success { "succeeded" } else { "failed" }),
                    Err(_) => Outcome { status: "not understood".into(), ..Outcome::default() },
                };
                drop(recorder.finish(session.robot(), &outcome)?);
                sim_s += report.map_or(0.0, |r| r.sim_time_s);
                bytes += std::fs::metadata(&path)?.len();
                files += 1;
            }
        }
        recorded_s = recorded_s.min(start.elapsed().as_secs_f64());
        recorded_cpu_s = recorded_cpu_s.min(cpu_s().zip(cpu).map_or(f64::NAN, |(b, a)| b - a));
    }
    if keep.is_none() {
        std::fs::remove_dir_all(&dir)?;
    }
    println!(
        "{}",
        serde_json::json!({
            "tasks": files,
            "repeat": repeat,
            "wall_s_without": plain_s,
            "wall_s_with": recorded_s,
            "overhead_percent": 100.0 * (recorded_s / plain_s - 1.0),
            "cpu_s_without": plain_cpu_s,
            "cpu_s_with": recorded_cpu_s,
            "cpu_overhead_percent": 100.0 * (recorded_cpu_s / plain_cpu_s - 1.0),
            "recorded_bytes": bytes,
            "simulated_s": sim_s,
            "bytes_per_simulated_minute": bytes as f64 * 60.0 / sim_s.max(1e-9),
        })
    );
    Ok(())
}
