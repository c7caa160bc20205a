//! F/T sensor bias and payload compensation.

use ferrobot_calib::nalgebra::{UnitQuaternion, Vector3};
use ferrobot_calib::{FtReading, STANDARD_GRAVITY, calibrate_ft, ft_readings, truth_ft};
use ferrobot_core::seeded_rng;

fn gravity() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -STANDARD_GRAVITY)
}

#[test]
fn recovers_bias_mass_and_centre_of_mass_exactly_without_noise() {
    let truth = truth_ft();
    let readings = ft_readings(&truth, &gravity(), 6, 0.0, 0.0, &mut seeded_rng(1)).unwrap();
    let found = calibrate_ft(&readings, &gravity()).unwrap();
    for (a, b) in found.force_bias_n.iter().zip(truth.force_bias_n) {
        assert!((a - b).abs() < 1e-10);
    }
    for (a, b) in found.torque_bias_nm.iter().zip(truth.torque_bias_nm) {
        assert!((a - b).abs() < 1e-10);
    }
    for (a, b) in found.payload_com_m.iter().zip(truth.payload_com_m) {
        assert!((a - b).abs() < 1e-10);
    }
    assert!((found.payload_mass_kg - truth.payload_mass_kg).abs() < 1e-10);
}

#[test]
fn meets_the_bias_aim_with_noise() {
    let truth = truth_ft();
    let readings = ft_readings(&truth, &gravity(), 24, 0.05, 0.003, &mut seeded_rng(2)).unwrap();
    let found = calibrate_ft(&readings, &gravity()).unwrap();
    let error = Vector3::from(found.force_bias_n).metric_distance(&Vector3::from(truth.force_bias_n));
    assert!(error <= 0.05, "force bias off by {error} N");
    assert!(error > 1e-6, "the noise must show");
    assert!((found.payload_mass_kg - truth.payload_mass_kg).abs() < 0.01);
    let com = Vector3::from(found.payload_com_m).metric_distance(&Vector3::from(truth.payload_com_m));
    assert!(com < 2e-3, "centre of mass off by {com} m");
}

#[test]
fn compensation_leaves_only_the_external_wrench() {
    let truth = truth_ft();
    let rotation = UnitQuaternion::from_euler_angles(0.3, -0.5, 1.0);
    let (force, torque) = truth.predict(&rotation, &gravity());
    let push = Vector3::new(0.0, 0.0, 5.0);
    let reading = FtReading { base_from_sensor: rotation, force_n: force + push, torque_nm: torque };
    let (external_force, external_torque) = truth.compensate(&reading, &gravity());
    assert!((external_force - push).norm() < 1e-12);
    assert!(external_torque.norm() < 1e-12);
}

#[test]
fn too_few_readings_is_an_error() {
    let readings = ft_readings(&truth_ft(), &gravity(), 2, 0.0, 0.0, &mut seeded_rng(1)).unwrap();
    let error = calibrate_ft(&readings, &gravity()).unwrap_err();
    assert_eq!(error.to_string(), "F/T calibration: needs at least 3 readings, got 2");
}

#[test]
fn one_orientation_cannot_separate_bias_from_weight() {
    let readings = ft_readings(&truth_ft(), &gravity(), 1, 0.0, 0.0, &mut seeded_rng(1)).unwrap();
    let same = vec![readings[0]; 5];
    let error = calibrate_ft(&same, &gravity()).unwrap_err();
    assert_eq!(
        error.to_string(),
        "F/T calibration: degenerate input: gravity has the same direction in every reading: bias and mass are inseparable"
    );
}

#[test]
fn two_orientations_leave_the_centre_of_mass_unobservable() {
    let readings = ft_readings(&truth_ft(), &gravity(), 2, 0.0, 0.0, &mut seeded_rng(1)).unwrap();
    let two = vec![readings[0], readings[1], readings[0], readings[1]];
    let error = calibrate_ft(&two, &gravity()).unwrap_err();
    assert!(error.to_string().contains("fewer than three directions"), "{error}");
}

#[test]
fn a_rotation_about_gravity_changes_nothing_and_is_degenerate() {
    // Turning the wrist about the vertical keeps gravity fixed in the sensor frame.
    let truth = truth_ft();
    let readings: Vec<FtReading> = [0.0, 1.0, 2.0, 3.0]
        .iter()
        .map(|yaw| {
            let rotation = UnitQuaternion::from_euler_angles(0.0, 0.0, *yaw);
            let (force_n, torque_nm) = truth.predict(&rotation, &gravity());
            FtReading { base_from_sensor: rotation, force_n, torque_nm }
        })
        .collect();
    assert!(calibrate_ft(&readings, &gravity()).is_err());
}
