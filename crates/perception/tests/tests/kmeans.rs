//! k-means on telemetry-like data with three operating modes of very different feature scales.

use ferrobot_perception::*;
use rand::Rng;

fn telemetry(seed: u64) -> (Vec<Vec<f64>>, Vec<usize>) {
    let mut rng = ferrobot_core::seeded_rng(seed);
    // [motor current (A), temperature (°C), vibration (g)]: idle, cruising, climbing.
    let modes = [[0.2, 30.0, 0.01], [1.5, 45.0, 0.05], [3.0, 60.0, 0.12]];
    let (mut rows, mut truth) = (Vec::new(), Vec::new());
    for i in 0..150 {
        let m = i % 3;
        rows.push(vec![
            modes[m][0] + rng.random_range(-0.2..0.2),
            modes[m][1] + rng.random_range(-3.0..3.0),
            modes[m][2] + rng.random_range(-0.01..0.01),
        ]);
        truth.push(m);
    }
    (rows, truth)
}

#[test]
fn kmeans_separates_three_modes_and_scores_anomalies() {
    let (rows, truth) = telemetry(1);
    let model = KMeans::fit(&rows, 3, 100, 9).unwrap();
    // Every true mode maps to exactly one cluster.
    for m in 0..3 {
        let clusters: std::collections::BTreeSet<usize> =
            truth.iter().zip(&model.assignments).filter(|(t, _)| **t == m).map(|(_, a)| *a).collect();
        assert_eq!(clusters.len(), 1, "mode {m}: {clusters:?}");
    }
    let distinct: std::collections::BTreeSet<usize> = model.assignments.iter().copied().collect();
    assert_eq!(distinct.len(), 3);
    // A failing joint: cruising current with a vibration far beyond any mode.
    let (_, normal) = model.predict(&[1.5, 45.0, 0.05]);
    let (_, anomaly) = model.predict(&[1.5, 45.0, 0.4]);
    assert!(anomaly > 5.0 * normal.max(0.1), "{normal} vs {anomaly}");
    assert_eq!(KMeans::fit(&rows, 3, 100, 9).unwrap(), model);
}

#[test]
fn kmeans_rejects_bad_input() {
    assert!(matches!(KMeans::fit(&[vec![1.0]], 0, 10, 0), Err(PerceptionError::InvalidParameter { field: "k", .. })));
    assert!(matches!(KMeans::fit(&[vec![1.0]], 2, 10, 0), Err(PerceptionError::TooFewPoints { .. })));
    assert!(KMeans::fit(&[vec![1.0], vec![1.0, 2.0]], 1, 10, 0).is_err());
    assert!(KMeans::fit(&[vec![f64::NAN], vec![1.0]], 1, 10, 0).is_err());
    let s = Scaler::fit(&[vec![2.0, 1.0], vec![4.0, 1.0]]).unwrap();
    assert_eq!(s.transform(&[3.0, 1.0]), vec![0.0, 0.0]);
}

#[test]
fn restarts_never_do_worse_and_recover_the_tutorial_modes() {
    // On the tutorial's 200/70/30 telemetry with seed 2 a single k-means++ start merges two
    // modes (purity 0.90); the best of 10 restarts finds all three.
    let (rows, _) = tutorial_telemetry(2);
    let one = KMeans::fit(&rows, 3, 300, 2).unwrap();
    let best = KMeans::fit_restarts(&rows, 3, 300, 10, 2).unwrap();
    assert!(best.inertia < one.inertia, "{} vs {}", best.inertia, one.inertia);
    assert_eq!(KMeans::fit_restarts(&rows, 3, 300, 1, 2).unwrap(), one);
    let modes = mode_separation(2).unwrap();
    assert!(modes.all_modes_found && modes.purity > 0.95, "{modes:?}");
    assert_eq!(modes.clusters.iter().map(|c| c.size).sum::<usize>(), 300);
}
