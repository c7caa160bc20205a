//! Hand-eye calibration, AX = XB.

use ferrobot_calib::nalgebra::{Isometry3, UnitQuaternion, Vector3};
use ferrobot_calib::{CalibError, SyntheticRig, calibrate_hand_eye, park_martin, pose_error};
use ferrobot_core::seeded_rng;
use rand_distr::{Distribution, Normal};

fn poses(rig: &SyntheticRig) -> (Vec<Isometry3<f64>>, Vec<Isometry3<f64>>) {
    rig.stations.iter().map(|s| (s.base_from_flange, s.camera_from_board)).unzip()
}

#[test]
fn recovers_x_exactly_on_noiseless_poses() {
    let rig = SyntheticRig::new(10, &mut seeded_rng(11)).unwrap();
    let (flanges, cameras) = poses(&rig);
    let closed = park_martin(&flanges, &cameras).unwrap();
    let (t, r) = pose_error(&closed, &rig.flange_from_camera);
    assert!(t < 1e-10 && r < 1e-8, "Park–Martin off by {t} m, {r}°");
    let refined = calibrate_hand_eye(&flanges, &cameras, &rig.board.object_points()).unwrap();
    let (t, r) = pose_error(&refined.flange_from_camera, &rig.flange_from_camera);
    assert!(t < 1e-10 && r < 1e-8, "refined off by {t} m, {r}°");
    let (t, _) = pose_error(&refined.base_from_board, &rig.base_from_board);
    assert!(t < 1e-10, "board off by {t} m");
}

#[test]
fn meets_the_aims_with_noisy_camera_poses() {
    let rig = SyntheticRig::new(15, &mut seeded_rng(12)).unwrap();
    let (flanges, mut cameras) = poses(&rig);
    // Extrinsics noise of a camera calibration: 0.5 mm and 0.05° per axis.
    let mut rng = seeded_rng(13);
    let (dt, dr) = (Normal::new(0.0, 5e-4).unwrap(), Normal::new(0.0, 0.05_f64.to_radians()).unwrap());
    for camera in &mut cameras {
        let translation = Vector3::from_fn(|_, _| dt.sample(&mut rng));
        let rotation = UnitQuaternion::from_scaled_axis(Vector3::from_fn(|_, _| dr.sample(&mut rng)));
        *camera = Isometry3::from_parts(translation.into(), rotation) * *camera;
    }
    let refined = calibrate_hand_eye(&flanges, &cameras, &rig.board.object_points()).unwrap();
    let (t, r) = pose_error(&refined.flange_from_camera, &rig.flange_from_camera);
    assert!(t <= 2e-3, "translation off by {} mm", t * 1e3);
    assert!(r <= 0.2, "rotation off by {r}°");
    // The noise is real: the answer is not exact.
    assert!(t > 1e-6);
}

#[test]
fn too_few_stations_is_an_error() {
    let rig = SyntheticRig::new(2, &mut seeded_rng(1)).unwrap();
    let (flanges, cameras) = poses(&rig);
    let error = park_martin(&flanges, &cameras).unwrap_err();
    assert_eq!(error.to_string(), "hand-eye calibration: needs at least 3 stations, got 2");
}

#[test]
fn mismatched_inputs_are_named() {
    let rig = SyntheticRig::new(4, &mut seeded_rng(1)).unwrap();
    let (flanges, cameras) = poses(&rig);
    let error = calibrate_hand_eye(&flanges, &cameras[..3], &rig.board.object_points()).unwrap_err();
    assert_eq!(error.to_string(), "hand-eye calibration: flange poses has 4 items but camera-to-board poses has 3");
}

#[test]
fn rotations_about_one_axis_are_degenerate() {
    let rig = SyntheticRig::new(1, &mut seeded_rng(1)).unwrap();
    // The flange turns about the base's z axis only (a robot spinning its first joint).
    let first = rig.stations[0].base_from_flange;
    let flanges: Vec<Isometry3<f64>> =
        [0.0, 0.2, 0.4, -0.3].iter().map(|angle| Isometry3::rotation(Vector3::z() * *angle) * first).collect();
    let cameras: Vec<Isometry3<f64>> =
        flanges.iter().map(|f| (f * rig.flange_from_camera).inverse() * rig.base_from_board).collect();
    let error = park_martin(&flanges, &cameras).unwrap_err();
    assert!(matches!(error, CalibError::Degenerate { what: "hand-eye calibration", .. }), "{error}");
    assert!(error.to_string().contains("about one axis"), "{error}");
}
