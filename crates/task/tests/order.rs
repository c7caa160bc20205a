//! Delivery order: exact against brute force for small sets; the heuristic beyond.

use ferrobot_task::{EXACT_MAX, OrderProblem};
use proptest::prelude::*;

fn permutations(n: usize) -> Vec<Vec<usize>> {
    if n == 0 {
        return vec![vec![]];
    }
    let mut out = Vec::new();
    for p in permutations(n - 1) {
        for i in 0..=p.len() {
            let mut q = p.clone();
            q.insert(i, n - 1);
            out.push(q);
        }
    }
    out
}

fn problem(points: &[(f64, f64)], drops: &[(f64, f64)], values: &[f64]) -> OrderProblem {
    let d = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1);
    OrderProblem {
        values: values.to_vec(),
        from_start: points.iter().map(|&p| d((0.0, 0.0), p)).collect(),
        leg: points.iter().zip(drops).map(|(&p, &q)| d(p, q)).collect(),
        between: drops.iter().map(|&q| points.iter().map(|&p| d(q, p)).collect()).collect(),
    }
}

fn random_problem(n: usize) -> impl Strategy<Value = OrderProblem> {
    (
        prop::collection::vec((0.0..6.0f64, 0.0..4.5f64), n),
        prop::collection::vec((0.0..6.0f64, 0.0..4.5f64), n),
        prop::collection::vec(prop_oneof![Just(50.0), Just(75.0), Just(100.0)], n),
    )
        .prop_map(|(p, q, v)| problem(&p, &q, &v))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn the_exact_order_matches_brute_force(p in (1usize..=6).prop_flat_map(random_problem)) {
        let n = p.values.len();
        let best = permutations(n).iter().map(|o| p.objective(o)).fold(f64::NEG_INFINITY, f64::max);
        let order = p.solve();
        let mut sorted = order.clone();
        sorted.sort_unstable();
        prop_assert_eq!(sorted, (0..n).collect::<Vec<_>>());
        prop_assert!((p.objective(&order) - best).abs() < 1e-9, "{} vs {}", p.objective(&order), best);
    }

    #[test]
    fn beyond_the_exact_size_the_heuristic_visits_all_and_beats_the_given_order(p in random_problem(EXACT_MAX + 3)) {
        let n = p.values.len();
        let order = p.solve();
        let mut sorted = order.clone();
        sorted.sort_unstable();
        prop_assert_eq!(sorted, (0..n).collect::<Vec<_>>());
        let identity: Vec<usize> = (0..n).collect();
        prop_assert!(p.objective(&order) >= p.objective(&identity) - 1e-9);
    }
}

#[test]
fn eight_items_are_exact_too() {
    let pts: Vec<(f64, f64)> = (0..8).map(|k| ((k * 7 % 6) as f64, (k * 5 % 4) as f64)).collect();
    let drops: Vec<(f64, f64)> = (0..8).map(|k| ((k % 2) as f64 * 5.0, (k % 3) as f64)).collect();
    let values = [50.0, 100.0, 50.0, 75.0, 50.0, 100.0, 50.0, 75.0];
    let p = problem(&pts, &drops, &values);
    let best = permutations(8).iter().map(|o| p.objective(o)).fold(f64::NEG_INFINITY, f64::max);
    assert!((p.objective(&p.solve()) - best).abs() < 1e-9);
}

#[test]
fn value_can_beat_distance() {
    // A dumbbell (100) a little farther away than a ball (50) is fetched first.
    let p = problem(&[(1.0, 0.0), (1.5, 0.0)], &[(1.0, 0.5), (1.5, 0.5)], &[50.0, 100.0]);
    assert_eq!(p.solve(), [1, 0]);
    // With equal values the nearer one goes first.
    let p = problem(&[(1.0, 0.0), (3.0, 0.0)], &[(1.0, 0.5), (3.0, 0.5)], &[50.0, 50.0]);
    assert_eq!(p.solve(), [0, 1]);
}
