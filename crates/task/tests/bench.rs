//! The benchmark's instruction list and randomized worlds.

use ferrobot_task::{Session, random_world, read_instructions};

fn instructions() -> Vec<String> {
    read_instructions(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/instructions/bench.txt")))
        .expect("bench.txt")
}

#[test]
fn the_list_has_at_least_sixty_instructions() {
    assert!(instructions().len() >= 60, "{}", instructions().len());
}

#[test]
fn every_instruction_is_understood_in_every_randomized_world() {
    let list = instructions();
    let mut failures = Vec::new();
    for seed in 1..=5 {
        let world = random_world(seed).expect("random world");
        let mut session = Session::new(world, 0).expect("session");
        for text in &list {
            if let Err(c) = session.parse(text) {
                failures.push(format!("world {seed}: {text:?}: {}", c.error));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn randomized_worlds_are_deterministic_and_differ() {
    let a = random_world(3).expect("world");
    let b = random_world(3).expect("world");
    let c = random_world(4).expect("world");
    let poses = |w: &ferrobot_sim::World| w.objects.iter().map(|o| (o.pose.x, o.pose.y)).collect::<Vec<_>>();
    assert_eq!(poses(&a), poses(&b));
    assert_ne!(poses(&a), poses(&c));
}

#[test]
#[ignore = "the full benchmark; run with --ignored"]
fn debug_bench() {
    let (report, tasks) =
        ferrobot_task::run_bench(&instructions(), 2, 1, ferrobot_task::Detector::GroundTruth).expect("bench");
    for t in &tasks {
        println!(
            "{} {:>6.1}s r{} i{} {:?} | {}",
            if t.success { "OK  " } else { "FAIL" },
            t.sim_time_s,
            t.retries,
            t.safety_interventions,
            t.failure_reason,
            t.command
        );
    }
    println!("{}", serde_json::to_string(&report).unwrap());
}
