//! C-space maps of a two-link arm: known free/occupied configurations, wrap-around, segments.

use std::f64::consts::{FRAC_PI_2, PI};

use ferrobot_kin::{CSpaceMap, KinError, Rect, TwoLinkArm, load_obstacles, parse_obstacles};

use crate::data;

#[test]
fn obstacle_file_loads() {
    let obstacles = load_obstacles(data("three_rects.json")).unwrap();
    assert_eq!(obstacles.len(), 3);
    assert_eq!(obstacles[0], Rect::new(0.9, 0.4, 1.3, 0.8).unwrap());
}

#[test]
fn known_configurations() {
    // A wall at x ∈ [1.5, 2], |y| ≤ 0.25 with l1 = l2 = 1 m: stretched along +x hits it, along
    // −x or folded back does not.
    let arm = TwoLinkArm::new(1.0, 1.0).unwrap();
    let wall = [Rect::new(1.5, -0.25, 2.0, 0.25).unwrap()];
    assert!(arm.in_collision([0.0, 0.0], &wall));
    assert!(!arm.in_collision([PI, 0.0], &wall));
    assert!(!arm.in_collision([0.0, PI], &wall));
    // Capsule links: pointing straight up the arm covers x = 0, y ∈ [0, 2], exactly 1.5 m from
    // the wall's nearest edge x = 1.5.
    let fat = arm.with_link_radius(1.49).unwrap();
    assert!(!fat.in_collision([FRAC_PI_2, 0.0], &wall));
    let fatter = arm.with_link_radius(1.51).unwrap();
    assert!(fatter.in_collision([FRAC_PI_2, 0.0], &wall));
}

#[test]
fn map_agrees_with_the_arm_at_cell_centres_and_wraps() {
    let arm = TwoLinkArm::new(1.0, 0.8).unwrap();
    let obstacles = load_obstacles(data("three_rects.json")).unwrap();
    let map = CSpaceMap::compute(&arm, &obstacles, 90).unwrap();
    assert_eq!(map.cells_per_axis(), 90);
    for i2 in 0..90 {
        for i1 in 0..90 {
            let q = map.cell_center(i1, i2);
            assert_eq!(map.is_occupied_cell(i1, i2), arm.in_collision(q, &obstacles));
            assert_eq!(map.cell_of(q), (i1, i2));
            // One full turn on either joint lands in the same cell.
            assert_eq!(map.is_occupied([q[0] + 2.0 * PI, q[1] - 2.0 * PI]), map.is_occupied(q));
        }
    }
    let fraction = map.occupied_fraction();
    assert!(fraction > 0.05 && fraction < 0.6, "{fraction}");
}

#[test]
fn segments_take_the_short_way_round() {
    // An obstacle only hit when q1 is near 0 (arm along +x). Going from q1 = 3 to q1 = −3 the
    // short way passes through ±π (arm along −x), never near 0.
    let arm = TwoLinkArm::new(1.0, 1.0).unwrap();
    let wall = [Rect::new(1.5, -0.25, 2.0, 0.25).unwrap()];
    assert!(arm.motion_is_free(&wall, [3.0, 0.0], [-3.0, 0.0], 0.01).unwrap());
    assert!(!arm.motion_is_free(&wall, [1.0, 0.0], [-1.0, 0.0], 0.01).unwrap());
    let map = CSpaceMap::compute(&arm, &wall, 360).unwrap();
    assert!(map.segment_is_free([3.0, 0.0], [-3.0, 0.0], 0.01).unwrap());
    assert!(!map.segment_is_free([1.0, 0.0], [-1.0, 0.0], 0.01).unwrap());
    // A coarse resolution can step over a thin obstacle; the check is only as good as it.
    let sliver = [Rect::new(1.99, -0.001, 2.5, 0.001).unwrap()];
    assert!(!arm.motion_is_free(&sliver, [-0.5, 0.0], [0.55, 0.0], 1e-4).unwrap());
    // Four steps of 0.2625 rad: q1 = −0.5, −0.2375, 0.025, … miss the ±0.0005 rad sliver.
    assert!(arm.motion_is_free(&sliver, [-0.5, 0.0], [0.55, 0.0], 0.3).unwrap());
    let error = arm.motion_is_free(&wall, [0.0, 0.0], [1.0, 0.0], 0.0).unwrap_err();
    assert_eq!(error.to_string(), "resolution (rad) = 0: must be a finite number > 0");
}

#[test]
fn png_has_one_pixel_per_cell() {
    let arm = TwoLinkArm::new(1.0, 0.8).unwrap();
    let obstacles = load_obstacles(data("three_rects.json")).unwrap();
    let map = CSpaceMap::compute(&arm, &obstacles, 64).unwrap();
    let dir = std::env::temp_dir().join(format!("ferrobot-kin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cspace.png");
    map.save_png(&path).unwrap();
    let image = image::open(&path).unwrap().to_rgb8();
    assert_eq!(image.dimensions(), (64, 64));
    // Bottom-left pixel is cell (0, 0).
    let dark = image.get_pixel(0, 63)[0] < 128;
    assert_eq!(dark, map.is_occupied_cell(0, 0));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn obstacle_errors_say_where() {
    let error = parse_obstacles("{\"obstacles\": [\n {\"x_min\": 1}\n]}", "o.json").unwrap_err();
    assert!(matches!(error, KinError::ObstacleFile { line: 2, .. }), "{error}");
    assert!(error.to_string().starts_with("o.json:2:"), "{error}");
    let inverted = r#"{"obstacles": [{"x_min": 0, "y_min": 0, "x_max": 1, "y_max": 1},
        {"x_min": 2, "y_min": 0, "x_max": 1, "y_max": 1}]}"#;
    let error = parse_obstacles(inverted, "o.json").unwrap_err();
    assert_eq!(error.to_string(), "o.json: obstacle 1: x_min = 2 must be below x_max = 1");
    let error = CSpaceMap::compute(&TwoLinkArm::new(1.0, 1.0).unwrap(), &[], 0).unwrap_err();
    assert_eq!(error.to_string(), "cells per axis = 0: must be between 1 and 8192");
}

#[test]
fn two_link_arm_matches_the_planar_chain() {
    let arm = TwoLinkArm::new(1.0, 0.8).unwrap();
    let chain = ferrobot_kin::Chain::planar(&[1.0, 0.8]).unwrap();
    for q in [[0.3, -1.2], [2.9, 0.4], [-1.7, 3.0]] {
        let poses = chain.fk_links(&q).unwrap();
        let [_, elbow, tip] = arm.points(q);
        let (e, t) = (poses[2].translation.vector, poses[3].translation.vector);
        assert!((e.x - elbow[0]).abs() < 1e-12 && (e.y - elbow[1]).abs() < 1e-12);
        assert!((t.x - tip[0]).abs() < 1e-12 && (t.y - tip[1]).abs() < 1e-12);
    }
}

#[test]
fn same_input_same_png_bytes() {
    let arm = TwoLinkArm::new(1.0, 0.8).unwrap().with_link_radius(0.05).unwrap();
    let obstacles = load_obstacles(data("three_rects.json")).unwrap();
    let a = CSpaceMap::compute(&arm, &obstacles, 120).unwrap();
    let b = CSpaceMap::compute(&arm, &obstacles, 120).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.to_image().into_raw(), b.to_image().into_raw());
    // Thicker links only add obstacles.
    let thin = CSpaceMap::compute(&TwoLinkArm::new(1.0, 0.8).unwrap(), &obstacles, 120).unwrap();
    assert!(a.occupied_count() > thin.occupied_count());
    for i2 in 0..120 {
        for i1 in 0..120 {
            assert!(!thin.is_occupied_cell(i1, i2) || a.is_occupied_cell(i1, i2));
        }
    }
}
