//! The whole synthetic run: renderer, detector, Zhang, hand-eye, F/T.

use ferrobot_calib::{SyntheticRig, SyntheticSettings, aims, run_synthetic};
use ferrobot_core::seeded_stream;

fn run(seed: u64) -> ferrobot_calib::SyntheticRun {
    let rig = SyntheticRig::new(15, &mut seeded_stream(seed, 0)).unwrap();
    run_synthetic(&rig, &SyntheticSettings::default(), &mut seeded_stream(seed, 1)).unwrap()
}

#[test]
fn a_fixed_seed_meets_every_aim() {
    let report = run(7).report;
    assert!(report.camera.rms_px <= aims::REPROJECTION_RMS_PX, "{}", report.camera.rms_px);
    assert!(report.camera.fx_error_relative.abs() < 0.005);
    assert!(report.camera.fy_error_relative.abs() < 0.005);
    assert!(report.hand_eye.translation_error_mm <= aims::HAND_EYE_TRANSLATION_MM);
    assert!(report.hand_eye.rotation_error_deg <= aims::HAND_EYE_ROTATION_DEG);
    assert!(report.ft.force_bias_error_n <= aims::FT_FORCE_BIAS_N);
    assert!(report.all_aims_met);
}

#[test]
fn the_same_seed_gives_the_same_bytes_and_another_seed_does_not() {
    let (a, b, c) = (run(3).file.to_json(), run(3).file.to_json(), run(4).file.to_json());
    assert_eq!(a, b);
    assert_ne!(a, c);
}
