//! `ferrobot arm calibrate`: one JSON object with every error and its aim; the file it writes
//! loads; the same seed writes the same bytes.

use super::{assert_one_error_line, ferrobot, json};

#[test]
fn calibrate_meets_the_aims_and_writes_a_file_that_loads() {
    let dir = std::env::temp_dir().join(format!("ferrobot-cli-arm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (first, second) = (dir.join("a.json"), dir.join("b.json"));
    let report = json(&ferrobot(&["arm", "calibrate", "--seed", "3", "--out", first.to_str().unwrap(), "--json"]));
    assert_eq!(report["views"], 15);
    assert!(report["camera"]["rms_px"].as_f64().unwrap() <= report["camera"]["aim_rms_px"].as_f64().unwrap());
    assert!(report["hand_eye"]["translation_error_mm"].as_f64().unwrap() <= 2.0);
    assert!(report["hand_eye"]["rotation_error_deg"].as_f64().unwrap() <= 0.2);
    assert!(report["ft"]["force_bias_error_n"].as_f64().unwrap() <= 0.05);
    assert_eq!(report["all_aims_met"], true);
    let loaded = ferrobot_calib::CalibrationFile::load(&first).unwrap();
    assert!((loaded.camera.fx - 600.0).abs() < 3.0);
    json(&ferrobot(&["arm", "calibrate", "--seed", "3", "--out", second.to_str().unwrap(), "--json"]));
    assert_eq!(std::fs::read(&first).unwrap(), std::fs::read(&second).unwrap());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn calibrate_refuses_too_few_views_in_one_line() {
    assert_one_error_line(
        &ferrobot(&["arm", "calibrate", "--views", "2", "--json"]),
        "--views: Zhang's method needs at least 3 views, got 2",
    );
}
