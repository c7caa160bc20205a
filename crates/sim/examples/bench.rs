//! Quick throughput check: `cargo run --release -p ferrobot-sim --example bench -- R B STEPS`.
fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (r, b, s) = (*args.first().unwrap_or(&1), *args.get(1).unwrap_or(&360), *args.get(2).unwrap_or(&2000));
    let report = ferrobot_sim::run_benchmark(r, b, s as u64, 1);
    println!("{report:?}");
}
