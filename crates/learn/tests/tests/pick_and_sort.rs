//! The pick-and-sort robot: Q-learning's greedy order equals the brute-force optimum.

use ferrobot_learn::{
    Env, FiniteMdp, PickAndSort, Schedule, ShortestPaths, TabularConfig, q_learning, value_iteration,
};
use std::path::Path;

fn config(seed: u64, steps: usize) -> TabularConfig {
    // Deterministic transitions: alpha = 1 makes each update exact; pure exploration visits
    // every reachable state-action pair (Q-learning is off-policy).
    TabularConfig {
        total_steps: steps,
        alpha: Schedule::Constant(1.0),
        gamma: 1.0,
        epsilon: Schedule::Constant(1.0),
        seed,
    }
}

#[test]
fn floyd_warshall_finds_shortest_paths_and_their_nodes() {
    let paths = ShortestPaths::floyd_warshall(4, &[(0, 1, 1.0), (1, 2, 1.0), (0, 2, 5.0), (2, 3, 2.0)]);
    assert_eq!(paths.distance(0, 3), 4.0);
    assert_eq!(paths.path(0, 3), vec![0, 1, 2, 3]);
    assert_eq!(paths.path(3, 0), vec![3, 2, 1, 0]);
    let disconnected = ShortestPaths::floyd_warshall(3, &[(0, 1, 1.0)]);
    assert!(disconnected.distance(0, 2).is_infinite());
    assert!(disconnected.path(0, 2).is_empty());
}

#[test]
fn shipped_example_file_matches_the_built_in_one() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pick_and_sort_example.txt");
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(PickAndSort::parse(&text, &path).unwrap(), PickAndSort::example());
}

#[test]
fn q_learning_matches_brute_force_on_the_shipped_example() {
    let task = PickAndSort::example();
    assert_eq!(task.n_states(), 10 * 16);
    let (best_order, best_return) = task.brute_force();
    let outcome = q_learning(&mut task.clone(), &config(0, 20_000)).unwrap();
    let order = task.greedy_order(&outcome.q);
    assert_eq!(order, best_order);
    assert!((task.order_return(&order) - best_return).abs() < 1e-9);
    // Converged: the learned start value is the optimum.
    assert!((outcome.q.max(task.start_state()) - best_return).abs() < 1e-9);
    // The node sequence walks real edges from the start through every object and bin.
    let nodes = task.node_sequence(&order);
    assert_eq!(nodes[0], 0);
    let walked: f64 = nodes.windows(2).map(|w| task.paths().distance(w[0], w[1])).sum();
    let values: f64 = task.objects().iter().map(|o| o.value).sum();
    assert!((values - walked - best_return).abs() < 1e-9);
}

#[test]
fn q_learning_matches_brute_force_on_random_instances_up_to_six_objects() {
    for m in 1..=6 {
        for seed in 0..3 {
            let task = PickAndSort::random(8, m, 2, 100 * m as u64 + seed).unwrap();
            let (_, best_return) = task.brute_force();
            let steps = 4_000 * (1 << m);
            let outcome = q_learning(&mut task.clone(), &config(seed, steps)).unwrap();
            let order = task.greedy_order(&outcome.q);
            assert_eq!(order.len(), m, "m {m} seed {seed}: incomplete order {order:?}");
            assert!(
                (task.order_return(&order) - best_return).abs() < 1e-9,
                "m {m} seed {seed}: learned {} vs optimum {best_return}",
                task.order_return(&order)
            );
        }
    }
}

#[test]
fn value_iteration_agrees_with_brute_force() {
    let task = PickAndSort::random(8, 5, 3, 9).unwrap();
    let solution = value_iteration(&task, 1.0, 0.0, 100);
    assert!((solution.values[task.start_state()] - task.brute_force().1).abs() < 1e-9);
}

#[test]
fn choosing_a_sorted_object_is_a_costly_no_op() {
    let mut task = PickAndSort::example();
    let (start, _) = task.reset(None);
    let first = task.step(&0);
    assert!(!first.terminated);
    let again = task.step(&0);
    assert_eq!(again.obs, first.obs);
    assert_eq!(again.reward, -task.invalid_penalty());
    assert_ne!(start, first.obs);
}

#[test]
fn instance_errors_name_the_line() {
    let error = PickAndSort::parse("nodes 3\nedge 0 1 x\n", Path::new("map.txt")).unwrap_err();
    assert_eq!(error.to_string(), "map.txt:2: field 4 of `edge 0 1 x` must be a number");
    let error =
        PickAndSort::parse("nodes 2\nedge 0 1 1\nobject ball red 50 1\nbin blue 0\n", Path::new("m")).unwrap_err();
    assert_eq!(error.to_string(), "invalid parameter `objects`: the red ball has no red bin");
}
