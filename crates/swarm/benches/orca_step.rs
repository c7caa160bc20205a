//! ORCA step time on one thread: `cargo bench -p ferrobot-swarm --bench orca_step [-- AGENTS...]`.
//!
//! Runs `bench_orca` on both workloads a few times per agent count and prints the median ms per
//! step (the machine is shared, so the median of repeats is the figure to compare). No criterion:
//! one ORCA step at 10,000 agents takes milliseconds and the workload's state evolves, so a
//! fixed warm-up followed by a fixed number of timed steps is the meaningful measurement.

use ferrobot_swarm::{BenchWorkload, bench_orca};

fn main() {
    let mut agents: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    if agents.is_empty() {
        agents = vec![1000, 10000];
    }
    let repeats = 5;
    for workload in [BenchWorkload::Circle, BenchWorkload::Crowd, BenchWorkload::CrowdObstacles] {
        for &n in &agents {
            let steps = if n >= 5000 { 40 } else { 100 };
            let reports: Vec<_> = (0..repeats)
                .map(|_| match bench_orca(workload, n, steps, 0) {
                    Ok(report) => report,
                    Err(e) => panic!("bench_orca failed: {e}"),
                })
                .collect();
            let hash = &reports[0].state_hash;
            assert!(reports.iter().all(|r| &r.state_hash == hash), "runs differ: not deterministic");
            let mut ms: Vec<f64> = reports.iter().map(|r| r.ms_per_step).collect();
            ms.sort_by(f64::total_cmp);
            let runs: Vec<String> = ms.iter().map(|m| format!("{m:.3}")).collect();
            println!("{workload:?} {n}: median {:.3} ms/step (runs {}) state {hash}", ms[repeats / 2], runs.join(" "));
        }
    }
}
