//! CART trees, random forests, k-NN, classification metrics and the terrain experiment.

use ferrobot_perception::*;
use rand::Rng;

/// Two informative features on a checkerboard (XOR of their signs) plus one pure-noise feature.
fn xor_data(n: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<usize>) {
    let mut rng = ferrobot_core::seeded_rng(seed);
    let (mut rows, mut labels) = (Vec::new(), Vec::new());
    for _ in 0..n {
        let (a, b, noise): (f64, f64, f64) =
            (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        labels.push(usize::from((a > 0.0) != (b > 0.0)));
        rows.push(vec![a, b, noise]);
    }
    (rows, labels)
}

#[test]
fn tree_splits_a_threshold_at_the_midpoint() {
    let rows: Vec<Vec<f64>> = (0..10).map(|x| vec![f64::from(x)]).collect();
    let labels: Vec<usize> = (0..10).map(|x| usize::from(x >= 5)).collect();
    let tree = DecisionTree::fit(&rows, &labels, TreeParams::default(), 0).unwrap();
    assert_eq!((tree.node_count(), tree.depth()), (3, 1));
    assert_eq!(tree.predict(&[4.49]).unwrap(), 0);
    assert_eq!(tree.predict(&[4.51]).unwrap(), 1);
    assert_eq!(tree.predict_proba(&[100.0]).unwrap(), vec![0.0, 1.0]);
    assert_eq!(tree.feature_importances(), vec![1.0]);
}

#[test]
fn full_tree_fits_its_training_data_and_limits_are_kept() {
    let (rows, labels) = xor_data(300, 1);
    let tree = DecisionTree::fit(&rows, &labels, TreeParams::default(), 0).unwrap();
    for (r, l) in rows.iter().zip(&labels) {
        assert_eq!(tree.predict(r).unwrap(), *l);
    }
    let stump = DecisionTree::fit(&rows, &labels, TreeParams { max_depth: 2, ..TreeParams::default() }, 0).unwrap();
    assert!(stump.depth() <= 2);
    let leafy =
        DecisionTree::fit(&rows, &labels, TreeParams { min_samples_leaf: 50, ..TreeParams::default() }, 0).unwrap();
    assert!(leafy.node_count() < tree.node_count());
    // Pure data is one leaf.
    let one = DecisionTree::fit(&rows, &vec![1; rows.len()], TreeParams::default(), 0).unwrap();
    assert_eq!((one.node_count(), one.feature_importances()), (1, vec![0.0; 3]));
}

#[test]
fn forest_learns_xor_ignores_noise_and_is_deterministic() {
    let (rows, labels) = xor_data(600, 2);
    let (test_rows, test_labels) = xor_data(400, 3);
    let params = ForestParams { trees: 40, ..ForestParams::default() };
    let forest = RandomForest::fit(&rows, &labels, params, 7).unwrap();
    let predicted = forest.predict_all(&test_rows).unwrap();
    let report = classification_report(&test_labels, &predicted, &["same", "different"]).unwrap();
    assert!(report.accuracy > 0.95, "{report:?}");
    let imp = forest.feature_importances();
    assert!((imp.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert!(imp[2] < 0.5 * imp[0].min(imp[1]), "noise feature importance {imp:?}");
    assert_eq!(forest.trees().len(), 40);
    let p = forest.predict_proba(&[0.5, 0.5, 0.0]).unwrap();
    assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12 && p[0] > 0.5);
    // Same seed: same forest, whatever the number of threads.
    let single = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let again = single.install(|| RandomForest::fit(&rows, &labels, params, 7).unwrap());
    assert_eq!(again, forest);
    assert_ne!(RandomForest::fit(&rows, &labels, params, 8).unwrap(), forest);
}

#[test]
fn models_reject_bad_input() {
    let rows = vec![vec![1.0, 2.0], vec![3.0, 4.0]];
    let p = TreeParams::default();
    assert!(matches!(DecisionTree::fit(&[], &[], p, 0), Err(PerceptionError::TooFewPoints { .. })));
    assert!(matches!(DecisionTree::fit(&rows, &[0], p, 0), Err(PerceptionError::Degenerate { .. })));
    assert!(DecisionTree::fit(&[vec![1.0], vec![f64::NAN]], &[0, 1], p, 0).is_err());
    assert!(DecisionTree::fit(&[vec![1.0], vec![1.0, 2.0]], &[0, 1], p, 0).is_err());
    let bad = ForestParams { trees: 0, ..ForestParams::default() };
    assert!(matches!(
        RandomForest::fit(&rows, &[0, 1], bad, 0),
        Err(PerceptionError::InvalidParameter { field: "trees", .. })
    ));
    let forest = RandomForest::fit(&rows, &[0, 1], ForestParams::default(), 0).unwrap();
    assert!(forest.predict(&[1.0]).is_err());
    assert!(forest.predict(&[1.0, f64::INFINITY]).is_err());
    assert!(matches!(KNearest::fit(&rows, &[0, 1], 0), Err(PerceptionError::InvalidParameter { field: "k", .. })));
    assert!(KNearest::fit(&rows, &[0, 1], 1).unwrap().predict(&[1.0, 2.0, 3.0]).is_err());
}

#[test]
fn knn_votes_on_scaled_features() {
    // Feature 1 spans thousands, feature 0 units: without scaling feature 1 would decide alone.
    let rows = vec![vec![0.0, 1000.0], vec![0.1, 3000.0], vec![1.0, 1000.0], vec![1.1, 3000.0]];
    let labels = vec![0, 0, 1, 1];
    let knn = KNearest::fit(&rows, &labels, 1).unwrap();
    assert_eq!(knn.predict(&[0.05, 2900.0]).unwrap(), 0);
    assert_eq!(knn.predict(&[1.05, 1100.0]).unwrap(), 1);
    // k larger than the data: majority of all, ties to the class nearest the query.
    let all = KNearest::fit(&rows, &labels, 10).unwrap();
    assert_eq!(all.predict(&[0.9, 2000.0]).unwrap(), 1);
}

#[test]
fn classification_report_and_auc_by_hand() {
    let truth = [0, 0, 0, 1, 1, 2];
    let predicted = [0, 0, 1, 1, 2, 2];
    let r = classification_report(&truth, &predicted, &["a", "b", "c"]).unwrap();
    assert_eq!(r.confusion, vec![vec![2, 1, 0], vec![0, 1, 1], vec![0, 0, 1]]);
    assert!((r.accuracy - 4.0 / 6.0).abs() < 1e-12);
    assert_eq!((r.per_class[0].precision, r.per_class[0].recall), (1.0, 2.0 / 3.0));
    assert_eq!((r.per_class[1].precision, r.per_class[1].recall, r.per_class[1].support), (0.5, 0.5, 2));
    assert_eq!((r.per_class[2].precision, r.per_class[2].recall), (0.5, 1.0));
    assert!(classification_report(&[0], &[3], &["a"]).is_err());
    assert!(classification_report(&[], &[], &["a"]).is_err());

    assert_eq!(roc_auc(&[0.1, 0.2, 0.8, 0.9], &[false, false, true, true]).unwrap(), 1.0);
    assert_eq!(roc_auc(&[0.9, 0.8, 0.2, 0.1], &[false, false, true, true]).unwrap(), 0.0);
    assert_eq!(roc_auc(&[0.5; 4], &[false, true, false, true]).unwrap(), 0.5);
    // One of four positive–negative pairs misordered.
    assert_eq!(roc_auc(&[0.1, 0.6, 0.5, 0.9], &[false, false, true, true]).unwrap(), 0.75);
    assert!(roc_auc(&[0.1, 0.2], &[true, true]).is_err());
    assert!(roc_auc(&[f64::NAN, 0.2], &[true, false]).is_err());
}

#[test]
fn stratified_split_keeps_class_shares() {
    let labels: Vec<usize> = (0..100).map(|i| usize::from(i % 4 == 0)).collect(); // 75 / 25
    let (train, test) = stratified_split(&labels, 0.2, 5).unwrap();
    assert_eq!((train.len(), test.len()), (80, 20));
    assert_eq!(test.iter().filter(|&&i| labels[i] == 1).count(), 5);
    let mut all: Vec<usize> = train.iter().chain(&test).copied().collect();
    all.sort_unstable();
    assert_eq!(all, (0..100).collect::<Vec<_>>());
    assert_eq!(stratified_split(&labels, 0.2, 5).unwrap(), (train, test));
    assert!(stratified_split(&labels, 1.0, 5).is_err());
}

#[test]
fn terrain_forest_beats_95_percent_and_the_single_tree() {
    let data = terrain_windows(2000, 1).unwrap();
    assert_eq!(data, terrain_windows(2000, 1).unwrap());
    assert_eq!(data.rows[0].len(), TERRAIN_FEATURES.len());
    let e = terrain_experiment(&data, 0.3, 1).unwrap();
    assert_eq!((e.train, e.test), (1400, 600));
    assert!(e.forest.accuracy >= 0.95, "{:?}", e.forest);
    assert!(e.forest.accuracy > e.single_tree.accuracy);
    assert!(e.knn.accuracy > 0.9);
    let total: usize = e.forest.confusion.iter().flatten().sum();
    assert_eq!(total, 600);
    assert_eq!(e, terrain_experiment(&data, 0.3, 1).unwrap());

    let tutorial = tutorial_terrain(500, 42).unwrap();
    let t = terrain_experiment(&tutorial, 0.3, 42).unwrap();
    assert!(t.forest.accuracy >= 0.95, "{:?}", t.forest);
    assert!(matches!(terrain_windows(3, 0), Err(PerceptionError::InvalidParameter { field: "samples", .. })));
}
