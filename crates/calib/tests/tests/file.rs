//! The calibration file: round trips and clear errors.

use ferrobot_calib::nalgebra::{Isometry3, Vector3};
use ferrobot_calib::{CalibrationFile, RigidTransform, truth_ft, truth_intrinsics};

fn sample() -> CalibrationFile {
    CalibrationFile {
        camera: truth_intrinsics(),
        hand_eye: RigidTransform::from(&Isometry3::new(Vector3::new(0.01, -0.07, 0.045), Vector3::new(0.1, -0.1, 1.5))),
        ft: truth_ft(),
    }
}

fn temp_path(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("ferrobot-calib-{}-{name}", std::process::id()))
}

#[test]
fn save_then_load_gives_the_same_values() {
    let path = temp_path("round-trip.json");
    let file = sample();
    file.save(&path).unwrap();
    let loaded = CalibrationFile::load(&path).unwrap();
    std::fs::remove_file(&path).ok();
    assert_eq!(loaded, file);
    // And the transform survives as a transform.
    let pose = loaded.hand_eye.to_isometry();
    assert!((pose.translation.vector - Vector3::new(0.01, -0.07, 0.045)).norm() < 1e-15);
}

#[test]
fn an_unknown_field_names_itself_and_its_line() {
    let text = sample().to_json().replacen("\"fx\"", "\"fxx\"", 1);
    let error = CalibrationFile::from_json(&text, "cal.json").unwrap_err();
    assert_eq!(
        error.to_string(),
        "cal.json: line 5, column 9: unknown field `fxx`, expected one of `width_px`, `height_px`, `fx`, `fy`, `cx`, `cy`, `distortion`"
    );
}

#[test]
fn a_missing_field_is_named() {
    let text = sample().to_json().replace("\"payload_mass_kg\"", "\"_\"");
    let error = CalibrationFile::from_json(&text, "cal.json").unwrap_err();
    assert!(error.to_string().starts_with("cal.json: line "), "{error}");
    assert!(error.to_string().contains("unknown field `_`"), "{error}");
    let mut value: serde_json::Value = serde_json::from_str(&sample().to_json()).unwrap();
    value["ft"].as_object_mut().unwrap().remove("payload_mass_kg");
    let error = CalibrationFile::from_json(&value.to_string(), "cal.json").unwrap_err();
    assert!(error.to_string().ends_with("missing field `payload_mass_kg`"), "{error}");
}

#[test]
fn impossible_values_name_their_field() {
    let mut file = sample();
    file.camera.fx = -600.0;
    let error = CalibrationFile::from_json(&file.to_json(), "cal.json").unwrap_err();
    assert_eq!(error.to_string(), "cal.json: field `camera.fx`: a focal length must be finite and > 0 px, got -600");

    let mut file = sample();
    file.hand_eye.rotation_xyzw = [0.0, 0.0, 0.0, 2.0];
    let error = CalibrationFile::from_json(&file.to_json(), "cal.json").unwrap_err();
    assert_eq!(
        error.to_string(),
        "cal.json: field `hand_eye.rotation_xyzw`: must be a unit quaternion (x, y, z, w), its norm is 2"
    );

    let mut file = sample();
    file.ft.payload_mass_kg = -1.0;
    let error = CalibrationFile::from_json(&file.to_json(), "cal.json").unwrap_err();
    assert_eq!(error.to_string(), "cal.json: field `ft.payload_mass_kg`: must be finite and ≥ 0 kg, got -1");
}

#[test]
fn a_wrong_type_and_bad_json_are_located() {
    let text = sample().to_json().replacen("\"width_px\": 640", "\"width_px\": \"wide\"", 1);
    let error = CalibrationFile::from_json(&text, "cal.json").unwrap_err();
    assert_eq!(error.to_string(), "cal.json: line 3, column 22: invalid type: string \"wide\", expected u32");
    let error = CalibrationFile::from_json("{\"camera\": ", "cal.json").unwrap_err();
    assert!(error.to_string().starts_with("cal.json: line 1, column 11: EOF"), "{error}");
}

#[test]
fn a_missing_file_is_named() {
    let path = temp_path("absent.json");
    let error = CalibrationFile::load(&path).unwrap_err();
    assert!(error.to_string().starts_with(&format!("{}: ", path.display())), "{error}");
}
