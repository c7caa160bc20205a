//! Telemetry windows with injected faults and the four anomaly detectors.

use ferrobot_perception::*;
use rand::Rng;

fn blob(n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ferrobot_core::seeded_rng(seed);
    (0..n).map(|_| vec![rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]).collect()
}

#[test]
fn generator_is_seeded_and_injects_what_it_says() {
    let w = telemetry_windows(400, 0.5, 3).unwrap();
    assert_eq!(w, telemetry_windows(400, 0.5, 3).unwrap());
    assert!(w.iter().all(|w| w.readings.len() == 20 && w.mode < 3));
    let faulty = w.iter().filter(|w| w.fault.is_some()).count();
    assert!((150..250).contains(&faulty), "{faulty}");
    for kind in FAULT_KINDS {
        assert!(w.iter().any(|w| w.fault.map(|f| f.0) == Some(kind)), "{kind:?} never drawn");
    }
    // A stuck channel has zero spread; healthy channels never do.
    for win in &w {
        let f = window_features(&win.readings);
        for c in 0..4 {
            let stuck = win.fault == Some((FaultKind::Stuck, c));
            assert_eq!(f[4 + c] < 1e-9, stuck);
        }
    }
    assert!(telemetry_windows(50, 0.0, 1).unwrap().iter().all(|w| w.fault.is_none()));
    assert!(telemetry_windows(50, 1.0, 1).unwrap().iter().all(|w| w.fault.is_some()));
    assert!(matches!(
        telemetry_windows(5, 1.5, 1),
        Err(PerceptionError::InvalidParameter { field: "fault_fraction", .. })
    ));
    let (rows, modes) = tutorial_telemetry(42);
    assert_eq!((rows.len(), modes.iter().filter(|m| **m == 2).count()), (300, 30));
}

#[test]
fn isolation_forest_scores_an_outlier_high() {
    let mut rows = blob(500, 1);
    rows.push(vec![6.0, 6.0]);
    let model = IsolationForest::fit(&rows, 100, 256, 4).unwrap();
    let outlier = model.score(&[6.0, 6.0]).unwrap();
    let centre = model.score(&[0.0, 0.0]).unwrap();
    assert!(outlier > 0.6 && centre < 0.5, "outlier {outlier}, centre {centre}");
    let single = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    assert_eq!(single.install(|| IsolationForest::fit(&rows, 100, 256, 4).unwrap()), model);
    assert!(model.score(&[1.0]).is_err());
    assert!(matches!(
        IsolationForest::fit(&rows, 0, 256, 0),
        Err(PerceptionError::InvalidParameter { field: "trees", .. })
    ));
    assert!(matches!(IsolationForest::fit(&rows[..1], 10, 256, 0), Err(PerceptionError::TooFewPoints { .. })));
}

#[test]
fn mahalanobis_follows_the_covariance() {
    // Strongly correlated pairs (b ≈ a): a step along the diagonal is ordinary, across it is not.
    let mut rng = ferrobot_core::seeded_rng(2);
    let rows: Vec<Vec<f64>> = (0..2000)
        .map(|_| {
            let a: f64 = rng.random_range(-1.0..1.0);
            vec![a, a + rng.random_range(-0.05..0.05)]
        })
        .collect();
    let model = ClusterMahalanobis::fit(&rows, 1, 0).unwrap();
    let along = model.score(&[0.8, 0.8]).unwrap();
    let across = model.score(&[0.4, -0.4]).unwrap();
    assert!(along < 3.0 && across > 10.0 * along, "along {along}, across {across}");
    // Two clusters: the distance is to the nearer one.
    let mut two = blob(300, 3);
    two.extend(blob(300, 4).into_iter().map(|r| vec![r[0] + 20.0, r[1]]));
    let model = ClusterMahalanobis::fit(&two, 2, 1).unwrap();
    assert!(model.score(&[20.0, 0.0]).unwrap() < 1.0);
    assert!(model.score(&[10.0, 0.0]).unwrap() > 10.0);
}

#[test]
fn robust_z_by_hand() {
    let rows: Vec<Vec<f64>> = [1.0, 2.0, 3.0, 4.0, 100.0].iter().map(|&x| vec![x, 7.0]).collect();
    let model = RobustZ::fit(&rows).unwrap();
    // median 3, MAD 1 → scale 1.4826; the constant column passes through with scale 1.
    assert!((model.score(&[3.0 + 2.0 * 1.4826, 7.0]).unwrap() - 2.0).abs() < 1e-12);
    assert_eq!(model.score(&[3.0, 10.0]).unwrap(), 3.0);
}

#[test]
fn a_perfect_scorer_scores_perfectly() {
    struct Oracle;
    impl AnomalyScorer for Oracle {
        fn score(&self, row: &[f64]) -> Result<f64> {
            Ok(row[0])
        }
    }
    let calibration: Vec<Vec<f64>> = (0..100).map(|i| vec![f64::from(i) / 100.0]).collect();
    let test = vec![vec![0.5], vec![0.2], vec![5.0], vec![7.0]];
    let faults = [None, None, Some(FaultKind::Spike), Some(FaultKind::Offset)];
    let s = score_detector("oracle", &Oracle, &calibration, 0.99, &test, &faults).unwrap();
    assert_eq!((s.precision, s.recall, s.f1, s.roc_auc, s.false_positive_rate), (1.0, 1.0, 1.0, 1.0, 0.0));
    assert!((s.threshold - 0.9801).abs() < 1e-12);
    assert_eq!(s.recall_per_fault, vec![(FaultKind::Spike, 1.0), (FaultKind::Offset, 1.0)]);
    assert!(score_detector("oracle", &Oracle, &calibration, 0.99, &test, &faults[..2]).is_err());
}

#[test]
fn experiment_separates_modes_and_flags_faults() {
    let e = anomaly_experiment(1000, 2000, 0.1, 1).unwrap();
    assert_eq!((e.train_windows, e.calibration_windows, e.test_windows), (1000, 250, 2000));
    assert!(e.modes.purity > 0.95 && e.modes.all_modes_found, "{:?}", e.modes);
    let main = &e.detectors[0];
    assert_eq!(main.detector, "cluster_mahalanobis");
    assert!(main.roc_auc > 0.95 && main.f1 > 0.8, "{main:?}");
    // Stuck sensors and noise bursts are what the per-mode covariance sees best.
    let stuck = main.recall_per_fault.iter().find(|(k, _)| *k == FaultKind::Stuck).unwrap().1;
    assert!(stuck > 0.95);
    let robust = e.detectors.iter().find(|d| d.detector == "robust_z").unwrap();
    assert!(main.roc_auc > robust.roc_auc);
    assert_eq!(e, anomaly_experiment(1000, 2000, 0.1, 1).unwrap());
}
