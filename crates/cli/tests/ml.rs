//! `ferrobot ml terrain|anomaly|grasp`, `ferrobot perceive plane` and the first-person perception bench.

use super::{assert_one_error_line, ferrobot, json};

#[test]
fn ml_terrain_reports_accuracy_per_class_scores_and_confusion() {
    let v = json(&ferrobot(&["ml", "terrain", "--samples", "400", "--seed", "3", "--json"]));
    let accuracy = v["accuracy"].as_f64().unwrap();
    assert!(accuracy > 0.9, "{v}");
    assert_eq!(v["per_class"].as_array().unwrap().len(), 4);
    let confusion = v["confusion"].as_array().unwrap();
    let total: u64 = confusion.iter().flat_map(|r| r.as_array().unwrap()).map(|c| c.as_u64().unwrap()).sum();
    assert_eq!(total, v["test"].as_u64().unwrap());
    assert!(v["baselines"]["single_tree"]["accuracy"].as_f64().is_some());
    assert!(v["baselines"]["knn5"]["accuracy"].as_f64().is_some());
    assert_eq!(v["feature_importances"].as_array().unwrap().len(), 7);
    assert_one_error_line(&ferrobot(&["ml", "terrain", "--samples", "3", "--json"]), "--samples");
}

#[test]
fn ml_anomaly_reports_detection_figures() {
    let v = json(&ferrobot(&["ml", "anomaly", "--train", "300", "--test", "400", "--seed", "2", "--json"]));
    for key in ["precision", "recall", "f1", "roc_auc"] {
        let x = v[key].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&x), "{key} = {x}");
    }
    assert_eq!(v["model"], "cluster_mahalanobis");
    assert_eq!(v["detectors"].as_array().unwrap().len(), 4);
    assert_eq!(v["modes"]["all_modes_found"], true);
    assert_one_error_line(&ferrobot(&["ml", "anomaly", "--fault-fraction", "0", "--json"]), "--fault-fraction");
}

#[test]
fn perceive_plane_reports_normal_error_and_inlier_recall() {
    let v = json(&ferrobot(&["perceive", "plane", "--clouds", "5", "--seed", "4", "--json"]));
    assert!(v["max_normal_error_deg"].as_f64().unwrap() < 0.5, "{v}");
    assert!(v["min_inlier_recall"].as_f64().unwrap() > 0.95, "{v}");
    assert_one_error_line(&ferrobot(&["perceive", "plane", "--outliers", "1.5", "--json"]), "outlier_fraction");
}

#[test]
fn ml_grasp_ranks_candidates_better_than_chance() {
    let v = json(&ferrobot(&["ml", "grasp", "--samples", "640", "--epochs", "3", "--seed", "3", "--json"]));
    assert!(v["auc"].as_f64().unwrap() > 0.7, "{v}");
    let (top1, random, oracle) = (
        v["top1_success"].as_f64().unwrap(),
        v["random_success"].as_f64().unwrap(),
        v["oracle_success"].as_f64().unwrap(),
    );
    assert!(top1 > random && top1 <= oracle, "{v}");
    assert_eq!(v["parameters"], 66913);
    assert_one_error_line(&ferrobot(&["ml", "grasp", "--samples", "10", "--json"]), "--samples");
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
