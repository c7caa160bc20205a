//! Exercise 1: Q-learning on the terrain grid finds the cheapest path (Dijkstra's optimum).

use ferrobot_learn::{
    GRID_MOVES, GridWorld, Schedule, TabularConfig, Terrain, evaluate_greedy, q_learning, sarsa, value_iteration,
};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Dijkstra over cells, edge cost = terrain cost of the entered cell (integer costs here).
fn dijkstra(world: &GridWorld) -> f64 {
    let (w, h) = (world.width(), world.height());
    let mut best = vec![u64::MAX; w * h];
    let start = world.index(world.start());
    best[start] = 0;
    let mut heap = BinaryHeap::from([Reverse((0u64, start))]);
    while let Some(Reverse((cost, index))) = heap.pop() {
        if cost > best[index] {
            continue;
        }
        let (row, col) = world.cell(index);
        for (dr, dc) in GRID_MOVES {
            let (r, c) = (row as isize + dr, col as isize + dc);
            if r < 0 || c < 0 || r >= h as isize || c >= w as isize {
                continue;
            }
            let next = (r as usize, c as usize);
            if let Some(step) = world.terrain(next).cost() {
                let total = cost + step as u64;
                if total < best[world.index(next)] {
                    best[world.index(next)] = total;
                    heap.push(Reverse((total, world.index(next))));
                }
            }
        }
    }
    best[world.index(world.goal())] as f64
}

fn config(seed: u64) -> TabularConfig {
    TabularConfig {
        total_steps: 60_000,
        alpha: Schedule::Constant(0.2),
        gamma: 1.0,
        epsilon: Schedule::Linear { start: 0.5, end: 0.01, fraction: 0.8 },
        seed,
    }
}

#[test]
fn exercise_grid_has_the_seed_obstacles_and_a_detour_optimum() {
    let world = GridWorld::exercise();
    for cell in [(1, 1), (2, 3), (3, 1)] {
        assert_eq!(world.terrain(cell), Terrain::Obstacle);
    }
    assert_eq!(dijkstra(&world), 10.0);
}

#[test]
fn q_learning_greedy_path_costs_dijkstras_optimum() {
    let world = GridWorld::exercise();
    let optimum = dijkstra(&world);
    for seed in 0..3 {
        let mut env = world.clone().with_time_limit(100);
        let outcome = q_learning(&mut env, &config(seed)).unwrap();
        let path = world.greedy_path(&outcome.q).expect("the greedy policy reaches the goal");
        assert_eq!(world.path_cost(&path), optimum, "seed {seed}: path {path:?}");
        assert_eq!(path.len(), 11, "the cheapest path takes 10 moves, not the 8 of the shortest");
        let returns = evaluate_greedy(&mut env, &outcome.q, 3, 0);
        assert!(returns.iter().all(|&r| r == -optimum));
    }
}

#[test]
fn sarsa_learns_the_cheapest_path_too() {
    let world = GridWorld::exercise();
    let mut env = world.clone().with_time_limit(100);
    let outcome = sarsa(&mut env, &config(7)).unwrap();
    let path = world.greedy_path(&outcome.q).expect("the greedy policy reaches the goal");
    assert_eq!(world.path_cost(&path), dijkstra(&world));
}

#[test]
fn value_iteration_gives_the_exact_optimum() {
    let world = GridWorld::exercise();
    let solution = value_iteration(&world, 1.0, 1e-12, 1000);
    assert_eq!(solution.values[world.index(world.start())], -10.0);
    let path = world.greedy_path(&solution.q).unwrap();
    assert_eq!(world.path_cost(&path), 10.0);
}

#[test]
fn training_is_deterministic_per_seed() {
    let world = GridWorld::exercise();
    let a = q_learning(&mut world.clone().with_time_limit(100), &config(3)).unwrap();
    let b = q_learning(&mut world.clone().with_time_limit(100), &config(3)).unwrap();
    assert_eq!(a, b);
}

#[test]
fn bad_grids_get_a_sentence() {
    let error = GridWorld::parse("rrx\n", (0, 0), (0, 1)).unwrap_err();
    assert_eq!(error.to_string(), "<grid>:1: unknown terrain in `rrx` (use r . g s w #)");
    let error = GridWorld::parse("rw\n", (0, 0), (0, 1)).unwrap_err();
    assert!(error.to_string().contains("`goal`"), "{error}");
}

#[test]
fn epsilon_decays_linearly_then_stays() {
    let schedule = Schedule::Linear { start: 0.5, end: 0.01, fraction: 0.5 };
    assert_eq!(schedule.value(0, 100), 0.5);
    assert!((schedule.value(25, 100) - 0.255).abs() < 1e-12);
    assert_eq!(schedule.value(50, 100), 0.01);
    assert_eq!(schedule.value(99, 100), 0.01);
}
