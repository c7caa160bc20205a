//! Camera intrinsics: Zhang's closed form, the full calibration, the renderer and the detector.

use ferrobot_calib::nalgebra::{Isometry3, Point2, UnitQuaternion, Vector3};
use ferrobot_calib::{
    BoardRenderer, CalibError, Checkerboard, DetectorSettings, Distortion, GrayImage, RenderSettings, SyntheticRig,
    calibrate_camera, closed_form_intrinsics, detect_corners,
};
use ferrobot_core::{seeded_rng, seeded_stream};

fn rig(views: usize, seed: u64) -> SyntheticRig {
    SyntheticRig::new(views, &mut seeded_rng(seed)).expect("the rig finds poses")
}

fn relative(estimate: f64, truth: f64) -> f64 {
    ((estimate - truth) / truth).abs()
}

/// Normalized DLT homographies of exact corners, as the calibration computes them.
fn homographies(rig: &SyntheticRig) -> Vec<ferrobot_calib::nalgebra::Matrix3<f64>> {
    // The homography of a view is K·[r1 r2 t] (Zhang's eq. 2): build it from the truth.
    rig.stations
        .iter()
        .map(|s| {
            let r = s.camera_from_board.rotation.to_rotation_matrix().into_inner();
            let t = s.camera_from_board.translation.vector;
            let rt = ferrobot_calib::nalgebra::Matrix3::from_columns(&[r.column(0).into(), r.column(1).into(), t]);
            rig.intrinsics.matrix() * rt
        })
        .collect()
}

#[test]
fn zhang_closed_form_recovers_known_intrinsics() {
    let rig = rig(10, 3);
    let found = closed_form_intrinsics(&homographies(&rig)).unwrap();
    let truth = rig.intrinsics;
    assert!(relative(found.fx, truth.fx) < 1e-9, "fx {}", found.fx);
    assert!(relative(found.fy, truth.fy) < 1e-9, "fy {}", found.fy);
    assert!(relative(found.cx, truth.cx) < 1e-9, "cx {}", found.cx);
    assert!(relative(found.cy, truth.cy) < 1e-9, "cy {}", found.cy);
    assert!(found.skew.abs() < 1e-6, "skew {}", found.skew);
}

#[test]
fn calibration_recovers_intrinsics_and_distortion_from_noiseless_corners() {
    let rig = rig(12, 4);
    let found = calibrate_camera(&rig.board, &rig.projected_corners(), 640, 480).unwrap();
    let (estimate, truth) = (found.intrinsics, rig.intrinsics);
    for (name, e, t) in [
        ("fx", estimate.fx, truth.fx),
        ("fy", estimate.fy, truth.fy),
        ("cx", estimate.cx, truth.cx),
        ("cy", estimate.cy, truth.cy),
    ] {
        assert!(relative(e, t) < 1e-6, "{name}: {e} vs {t}");
    }
    for (e, t) in estimate.distortion.to_array().iter().zip(truth.distortion.to_array()) {
        assert!((e - t).abs() < 1e-5, "distortion {:?} vs {:?}", estimate.distortion, truth.distortion);
    }
    assert!(found.rms_px < 1e-6, "rms {}", found.rms_px);
    for (pose, station) in found.camera_from_board.iter().zip(&rig.stations) {
        let error = (pose.translation.vector - station.camera_from_board.translation.vector).norm();
        assert!(error < 1e-7, "extrinsics off by {error} m");
    }
}

#[test]
fn calibration_without_distortion_in_the_lens_finds_none() {
    let mut rig = rig(8, 5);
    rig.intrinsics.distortion = Distortion::default();
    let found = calibrate_camera(&rig.board, &rig.projected_corners(), 640, 480).unwrap();
    assert!(found.intrinsics.distortion.to_array().iter().all(|k| k.abs() < 1e-7), "{:?}", found.intrinsics.distortion);
    assert!(relative(found.closed_form.fx, rig.intrinsics.fx) < 1e-6);
}

#[test]
fn rendered_images_and_detected_corners_meet_the_aims() {
    let rig = rig(15, 7);
    let renderer = BoardRenderer::new(rig.intrinsics, rig.board, RenderSettings::default()).unwrap();
    let mut noise = seeded_stream(7, 1);
    let truth = rig.projected_corners();
    let mut views = Vec::new();
    for (view, station) in rig.stations.iter().enumerate() {
        let image = renderer.render(&station.camera_from_board, &mut noise);
        let corners = detect_corners(view, &image, &rig.board, &DetectorSettings::default()).unwrap();
        // Ordered like the object points (the 180° ambiguity resolved), each near its truth.
        for (found, expected) in corners.iter().zip(&truth[view]) {
            assert!((found - expected).norm() < 0.5, "view {view}: {found} vs {expected}");
        }
        views.push(corners);
    }
    let found = calibrate_camera(&rig.board, &views, 640, 480).unwrap();
    assert!(found.rms_px <= 0.3, "rms {} px", found.rms_px);
    assert!(relative(found.intrinsics.fx, rig.intrinsics.fx) < 0.005, "fx {}", found.intrinsics.fx);
    assert!(relative(found.intrinsics.fy, rig.intrinsics.fy) < 0.005, "fy {}", found.intrinsics.fy);
}

#[test]
fn detector_tells_a_board_turned_half_round_from_one_the_right_way_up() {
    let rig = rig(15, 9);
    let renderer = BoardRenderer::new(rig.intrinsics, rig.board, RenderSettings::default()).unwrap();
    let half_turn = Isometry3::from_parts(
        Default::default(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI),
    );
    let mut checked = 0;
    for station in &rig.stations {
        let camera_from_board = half_turn * station.camera_from_board;
        let truth = renderer.project_corners(&camera_from_board);
        if !truth.iter().all(|p| rig.intrinsics.contains(p, 40.0)) {
            continue;
        }
        let image = renderer.render(&camera_from_board, &mut seeded_rng(1));
        let corners = detect_corners(0, &image, &rig.board, &DetectorSettings::default()).unwrap();
        assert!((corners[0] - truth[0]).norm() < 0.5, "corner 0 at {} instead of {}", corners[0], truth[0]);
        checked += 1;
    }
    assert!(checked >= 3, "only {checked} half-turned views fit in the image");
}

#[test]
fn a_blank_image_has_no_board() {
    let image = GrayImage { width: 640, height: 480, pixels: vec![128; 640 * 480] };
    let error = detect_corners(3, &image, &Checkerboard::default(), &DetectorSettings::default()).unwrap_err();
    assert_eq!(error.to_string(), "view 3: checkerboard not found: found 0 X-corners, a 9×6 board has 54");
}

#[test]
fn a_board_partly_out_of_view_is_not_found() {
    let rig = rig(1, 2);
    let renderer = BoardRenderer::new(rig.intrinsics, rig.board, RenderSettings::default()).unwrap();
    // Slide the board 25 cm sideways: part of it leaves the image.
    let shifted = Isometry3::translation(0.25, 0.0, 0.0) * rig.stations[0].camera_from_board;
    let image = renderer.render(&shifted, &mut seeded_rng(1));
    let error = detect_corners(0, &image, &rig.board, &DetectorSettings::default()).unwrap_err();
    assert!(matches!(error, CalibError::BoardNotFound { view: 0, .. }), "{error}");
}

#[test]
fn too_few_views_is_an_error() {
    let rig = rig(2, 1);
    let error = calibrate_camera(&rig.board, &rig.projected_corners(), 640, 480).unwrap_err();
    assert_eq!(error.to_string(), "camera calibration: needs at least 3 views, got 2");
}

#[test]
fn parallel_board_poses_are_degenerate() {
    let mut rig = rig(1, 1);
    // (Distortion alone would pin the intrinsics down a little: a distortion-free lens.)
    rig.intrinsics.distortion = Distortion::default();
    let base = rig.stations[0].camera_from_board;
    // The same orientation three times, only moved: no constraint beyond the first view's.
    let views: Vec<Vec<Point2<f64>>> = [0.0, 0.01, -0.01]
        .iter()
        .map(|dx| {
            let pose = Isometry3::translation(*dx, -*dx, 2.0 * dx) * base;
            rig.board.object_points().iter().map(|p| rig.intrinsics.project(&(pose * p)).unwrap()).collect()
        })
        .collect();
    let error = calibrate_camera(&rig.board, &views, 640, 480).unwrap_err();
    assert!(matches!(error, CalibError::Degenerate { what: "camera calibration", .. }), "{error}");
}

#[test]
fn a_view_with_the_wrong_corner_count_is_named() {
    let rig = rig(3, 1);
    let mut views = rig.projected_corners();
    views[1].pop();
    let error = calibrate_camera(&rig.board, &views, 640, 480).unwrap_err();
    assert_eq!(error.to_string(), "view 1: has 53 corners, the 9×6 board has 54");
}

#[test]
fn rendering_is_deterministic_and_noise_follows_the_seed() {
    let rig = rig(1, 1);
    let renderer = BoardRenderer::new(rig.intrinsics, rig.board, RenderSettings::default()).unwrap();
    let pose = rig.stations[0].camera_from_board;
    let a = renderer.render(&pose, &mut seeded_rng(5));
    assert_eq!(a, renderer.render(&pose, &mut seeded_rng(5)));
    assert_ne!(a, renderer.render(&pose, &mut seeded_rng(6)));
    let error = BoardRenderer::new(
        rig.intrinsics,
        rig.board,
        RenderSettings { noise_sigma: -1.0, ..RenderSettings::default() },
    )
    .unwrap_err();
    assert_eq!(error.to_string(), "noise_px: must be a finite standard deviation ≥ 0 (grey levels), got -1");
}

#[test]
fn a_board_without_corners_is_refused_not_a_panic() {
    let board = Checkerboard { cols: 0, rows: 6, ..Checkerboard::default() };
    let image = GrayImage { width: 64, height: 64, pixels: vec![0; 64 * 64] };
    let error = detect_corners(0, &image, &board, &DetectorSettings::default()).unwrap_err();
    assert_eq!(error.to_string(), "board: needs at least 2 × 2 inner corners, got 0 × 6");
    let board = Checkerboard { square_m: 0.0, ..Checkerboard::default() };
    let error = calibrate_camera(&board, &[], 640, 480).unwrap_err();
    assert_eq!(error.to_string(), "board.square_m: must be a finite length > 0 m, got 0");
}
