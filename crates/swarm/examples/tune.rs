//! Scratch tuning (removed before hand-off).
fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("bench") {
        let only: Option<usize> = args.get(2).and_then(|s| s.parse().ok());
        for w in [ferrobot_swarm::BenchWorkload::Circle, ferrobot_swarm::BenchWorkload::Crowd] {
            for n in [1000, 10000] {
                if only.is_some_and(|o| o != n) {
                    continue;
                }
                let r = ferrobot_swarm::bench_orca(w, n, 100, 1).unwrap();
                println!("{}", serde_json::to_string(&r).unwrap());
            }
        }
        return;
    }
    if args.get(1).map(String::as_str) == Some("mapf") {
        let inst = ferrobot_swarm::MapfInstance::load(args[2].as_ref(), args[3].as_ref(), args[4].parse().unwrap()).unwrap();
        let solver: ferrobot_swarm::MapfSolver = args[5].parse().unwrap();
        let (r, _) = ferrobot_swarm::solve_mapf(&inst, solver, args[6].parse().unwrap(), 1);
        println!("{}", serde_json::to_string(&r).unwrap());
        return;
    }
    if args.get(1).map(String::as_str) == Some("form") {
        let shape = ferrobot_swarm::Shape::parse(&args[2]).unwrap();
        let mut c = ferrobot_swarm::FormationConfig::new(shape, args[3].parse().unwrap(), args[4].parse().unwrap());
        if let Some(s) = args.get(5) { c.silent_robot = Some((s.parse().unwrap(), args[6].parse().unwrap())); }
        let r = ferrobot_swarm::run_formation(&c).unwrap();
        println!("{}", serde_json::to_string(&r).unwrap());
        return;
    }
    if args.get(1).map(String::as_str) == Some("flock") {
        let r = ferrobot_swarm::run_flock(args[2].parse().unwrap(), args[3].parse().unwrap(), 1).unwrap();
        println!("{}", serde_json::to_string(&r).unwrap());
        return;
    }
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(250);
    let margin: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.1);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut c = ferrobot_swarm::CircleScenario::rvo2(n, seed);
    c.params.safety_margin = margin;
    c.substeps = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1);
    let r = ferrobot_swarm::run_circle(&c).unwrap();
    println!("{}", serde_json::to_string(&r).unwrap());
}
#[allow(dead_code)]
fn bench() {}
