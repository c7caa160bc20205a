//! `ferrobot ml terrain|anomaly|grasp`, `ferrobot perceive plane` and the first-person perception bench.

use super::{assert_one_error_line, ferrobot, json};

/// The figure a command reports under `key` (a path of object keys).
fn figure(v: &serde_json::Value, path: &[&str]) -> f64 {
    let mut x = v;
    for key in path {
        x = &x[*key];
    }
    x.as_f64().unwrap_or_else(|| panic!("{path:?} missing: {v}"))
}

#[test]
fn ml_terrain_reports_accuracy_per_class_scores_and_confusion() {
    let v = json(&ferrobot(&["ml", "terrain", "--samples", "400", "--seed", "3", "--json"]));
    // 400 samples: 0.917–0.983 over seeds 1–6 (0.942 for seed 3).
    assert!(figure(&v, &["accuracy"]) >= 0.9, "{v}");
    assert_eq!(v["per_class"].as_array().unwrap().len(), 4);
    let confusion = v["confusion"].as_array().unwrap();
    let total: u64 = confusion.iter().flat_map(|r| r.as_array().unwrap()).map(|c| c.as_u64().unwrap()).sum();
    assert_eq!(total, v["test"].as_u64().unwrap());
    assert!(v["baselines"]["single_tree"]["accuracy"].as_f64().is_some());
    assert!(v["baselines"]["knn5"]["accuracy"].as_f64().is_some());
    assert_eq!(v["feature_importances"].as_array().unwrap().len(), 7);
    assert_one_error_line(&ferrobot(&["ml", "terrain", "--samples", "3", "--json"]), "--samples");
}

/// The README's row (`ml terrain --seed 1`: forest 0.957, single tree 0.932) and the same
/// setting on other seeds (0.953–0.968 for seeds 2–4): the forest stays above 0.94 and above
/// its single tree; a 20-sample run (0.875) shows the bar is one a weak model misses.
#[test]
fn ml_terrain_holds_the_readme_accuracy_across_seeds() {
    for seed in ["1", "2", "3"] {
        let v = json(&ferrobot(&["ml", "terrain", "--seed", seed, "--json"]));
        let (forest, tree) = (figure(&v, &["accuracy"]), figure(&v, &["baselines", "single_tree", "accuracy"]));
        assert!(forest >= 0.94, "seed {seed}: forest {forest}");
        assert!(forest > tree, "seed {seed}: forest {forest} vs single tree {tree}");
    }
    let weak = json(&ferrobot(&["ml", "terrain", "--samples", "20", "--seed", "1", "--json"]));
    assert!(figure(&weak, &["accuracy"]) < 0.94, "{weak}");
}

#[test]
fn ml_anomaly_reports_detection_figures() {
    let v = json(&ferrobot(&["ml", "anomaly", "--train", "300", "--test", "400", "--seed", "2", "--json"]));
    for key in ["precision", "recall", "f1", "roc_auc"] {
        let x = v[key].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&x), "{key} = {x}");
    }
    // 300/400: ROC-AUC 0.956–0.996 and F1 0.71–0.90 over seeds 1–6 (0.974 and 0.71 for seed 2).
    assert!(figure(&v, &["roc_auc"]) >= 0.93, "{v}");
    assert!(figure(&v, &["f1"]) >= 0.65, "{v}");
    assert_eq!(v["model"], "cluster_mahalanobis");
    assert_eq!(v["detectors"].as_array().unwrap().len(), 4);
    assert_eq!(v["modes"]["all_modes_found"], true);
    assert_one_error_line(&ferrobot(&["ml", "anomaly", "--fault-fraction", "0", "--json"]), "--fault-fraction");
}

/// The README's row (`ml anomaly --seed 1`: precision 0.948, recall 0.800, ROC-AUC 0.970) and
/// seeds 2–4 (AUC 0.968–0.986, precision ≥ 0.81, recall ≥ 0.80); training on 30 samples
/// (AUC 0.856, precision 0.33) falls below the bars.
#[test]
fn ml_anomaly_holds_the_readme_figures_across_seeds() {
    for seed in ["1", "2", "3", "4"] {
        let v = json(&ferrobot(&["ml", "anomaly", "--seed", seed, "--json"]));
        assert!(figure(&v, &["roc_auc"]) >= 0.95, "seed {seed}: {v}");
        assert!(figure(&v, &["precision"]) >= 0.75, "seed {seed}: {v}");
        assert!(figure(&v, &["recall"]) >= 0.75, "seed {seed}: {v}");
    }
    let weak = json(&ferrobot(&["ml", "anomaly", "--train", "30", "--seed", "1", "--json"]));
    assert!(figure(&weak, &["roc_auc"]) < 0.95 && figure(&weak, &["precision"]) < 0.75, "{weak}");
}

#[test]
fn perceive_plane_reports_normal_error_and_inlier_recall() {
    let v = json(&ferrobot(&["perceive", "plane", "--clouds", "5", "--seed", "4", "--json"]));
    assert!(v["max_normal_error_deg"].as_f64().unwrap() < 0.5, "{v}");
    assert!(v["min_inlier_recall"].as_f64().unwrap() > 0.95, "{v}");
    assert_one_error_line(&ferrobot(&["perceive", "plane", "--outliers", "1.5", "--json"]), "outlier_fraction");
}

/// 640 samples and 3 epochs (the README's 20,000 take minutes): held-out AUC 0.934–0.941 and
/// accuracy 0.84–0.93 over seeds 1–3; the top-ranked candidate grasps more often than a random
/// pick. A model that has barely moved from its initial weights (learning rate 1e-6, AUC 0.50)
/// misses the bars.
#[test]
fn ml_grasp_ranks_candidates_better_than_chance() {
    let v = json(&ferrobot(&["ml", "grasp", "--samples", "640", "--epochs", "3", "--seed", "3", "--json"]));
    assert!(figure(&v, &["auc"]) >= 0.9, "{v}");
    assert!(figure(&v, &["accuracy"]) >= 0.8, "{v}");
    let (top1, random, oracle) =
        (figure(&v, &["top1_success"]), figure(&v, &["random_success"]), figure(&v, &["oracle_success"]));
    assert!(top1 > random && top1 <= oracle, "{v}");
    assert_eq!(v["parameters"], 66913);
    assert_one_error_line(&ferrobot(&["ml", "grasp", "--samples", "10", "--json"]), "--samples");
    let args = ["ml", "grasp", "--samples", "640", "--epochs", "1", "--learning-rate", "1e-6", "--seed", "3", "--json"];
    let weak = json(&ferrobot(&args));
    assert!(figure(&weak, &["auc"]) < 0.9 && figure(&weak, &["accuracy"]) < 0.8, "{weak}");
}

#[test]
fn bench_perception_through_the_first_person_camera() {
    let args = [
        "bench",
        "perception",
        "--scenes",
        "10",
        "--seed",
        "1",
        "--camera",
        "first-person",
        "--train-scenes",
        "50",
        "--json",
    ];
    let v = json(&ferrobot(&args));
    assert_eq!(v["camera"], "first-person");
    assert_eq!(v["scenes"], 10);
    assert!(v["map50"].as_f64().unwrap() > 0.8, "{v}");
    assert!(v["class_accuracy"].as_f64().unwrap() > 0.8, "{v}");
    assert!(v["position_error_lidar"]["median_m"].as_f64().unwrap() < 0.05, "{v}");
    // Same seed, same figures (timings aside).
    let mut again = json(&ferrobot(&args));
    let mut first = v.clone();
    for value in [&mut first, &mut again] {
        value.as_object_mut().unwrap().remove("ms_per_image");
    }
    assert_eq!(first, again);
}
