//! Colour segmentation, morphology, components, contours, RDP and the shape classifier.

use crate::common::*;
use ferrobot_perception::*;

#[test]
fn hsv_of_primaries() {
    assert_eq!(rgb_to_hsv([255, 0, 0]), Hsv { h: 0.0, s: 1.0, v: 1.0 });
    assert_eq!(rgb_to_hsv([0, 255, 0]).h, 120.0);
    assert_eq!(rgb_to_hsv([0, 0, 255]).h, 240.0);
    assert_eq!(rgb_to_hsv([128, 128, 128]).s, 0.0);
    // Red wraps through 0°: a slightly blue red has a hue near 360°.
    assert!(rgb_to_hsv([255, 0, 20]).h > 350.0);
}

#[test]
fn palette_segments_simulator_colours_and_not_the_floor() {
    let pal = default_palette();
    for (name, rgb) in [
        ("red", RED),
        ("blue", BLUE),
        ("green", GREEN),
        ("yellow", [240, 200, 0]),
        ("orange", [240, 130, 20]),
        ("purple", [150, 60, 190]),
        ("cyan", [20, 190, 200]),
        ("magenta", [220, 50, 170]),
        ("brown", [140, 90, 40]),
    ] {
        let hits: Vec<&str> = pal.iter().filter(|r| r.contains(rgb_to_hsv(rgb))).map(|r| r.name.as_str()).collect();
        assert_eq!(hits, vec![name], "{rgb:?}");
    }
    for bg in [FLOOR, [60, 60, 70], [40, 40, 40], [128, 128, 128], [250, 250, 250]] {
        assert!(pal.iter().all(|r| !r.contains(rgb_to_hsv(bg))), "{bg:?}");
    }
}

#[test]
fn unknown_colour_and_bad_ranges_are_errors() {
    assert!(
        matches!(palette_for(&["red", "chartreuse"]), Err(PerceptionError::UnknownColor { name, .. }) if name == "chartreuse")
    );
    assert!(matches!(
        ColorRange::new("x", 10.0, 400.0, 0.5, 0.2, 1.0),
        Err(PerceptionError::InvalidParameter { field: "hue_max", .. })
    ));
    assert!(matches!(
        ColorRange::new("x", 10.0, 20.0, 0.5, 0.8, 0.2),
        Err(PerceptionError::InvalidParameter { field: "val_min", .. })
    ));
}

#[test]
fn opening_removes_specks_and_keeps_objects() {
    let mut m = Mask::new(20, 20);
    m.set(2, 2, true); // a speck
    for y in 8..14 {
        for x in 8..15 {
            m.set(x, y, true);
        }
    }
    let o = open(&m, 1);
    assert!(!o.get(2, 2));
    assert_eq!(o.count(), 42);
    let mut holed = o.clone();
    holed.set(10, 10, false);
    assert_eq!(close(&holed, 1), o);
    assert_eq!(open_reconstruct(&m, 1).count(), 42);
}

#[test]
fn components_are_labelled_8_connected_with_exact_stats() {
    let mut m = Mask::new(10, 6);
    for (x, y) in [(0, 0), (1, 1), (2, 2), (7, 1), (8, 1), (7, 2), (8, 2), (5, 5)] {
        m.set(x, y, true);
    }
    let l = connected_components(&m);
    assert_eq!(l.components.len(), 3);
    assert_eq!(l.components[0].area, 3); // the diagonal joins under 8-connectivity
    assert_eq!(l.components[1].bbox, PixelBox { x_min: 7, y_min: 1, x_max: 8, y_max: 2 });
    assert_eq!(l.components[1].centroid, [7.5, 1.5]);
    assert_eq!(l.labels[5 * 10 + 5], 3);
    // A U shape whose arms meet only at the bottom: one component, not two.
    let mut u = Mask::new(5, 5);
    for y in 0..5 {
        u.set(0, y, true);
        u.set(4, y, true);
    }
    for x in 0..5 {
        u.set(x, 4, true);
    }
    assert_eq!(connected_components(&u).components.len(), 1);
}

#[test]
fn contour_of_a_square_is_its_border() {
    let mut m = Mask::new(8, 8);
    for y in 2..6 {
        for x in 2..6 {
            m.set(x, y, true);
        }
    }
    let l = connected_components(&m);
    let c = trace_contour(&l, 1);
    assert_eq!(c.len(), 12); // the 4×4 square's boundary pixels, each once
    assert_eq!(c[0], [2, 2]);
    assert_eq!(chain_length(&c), 12.0);
    let pts: Vec<[f64; 2]> = c.iter().map(|p| [p[0] as f64, p[1] as f64]).collect();
    let poly = rdp_closed(&pts, 0.5).unwrap();
    assert_eq!(poly, vec![[2.0, 2.0], [5.0, 2.0], [5.0, 5.0], [2.0, 5.0]]);
}

#[test]
fn rdp_keeps_the_corners_of_a_known_polyline() {
    // An L with points every 0.1 along its legs and a little sub-epsilon wobble.
    let mut pts = Vec::new();
    for i in 0..=10 {
        pts.push([i as f64 * 0.1, if i % 2 == 0 { 0.0 } else { 0.01 }]);
    }
    for i in 1..=10 {
        pts.push([1.0, i as f64 * 0.1]);
    }
    assert_eq!(rdp(&pts, 0.05).unwrap(), vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]);
    // An epsilon below the wobble keeps all 11 points of the first leg, and of the straight
    // second leg only its end.
    let fine = rdp(&pts, 0.001).unwrap();
    assert_eq!(fine.len(), 12);
    assert_eq!(fine[11], [1.0, 1.0]);
}

#[test]
fn rdp_rejects_non_positive_epsilon() {
    let pts = [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]];
    for eps in [0.0, -1.0, f64::NAN] {
        assert!(matches!(rdp(&pts, eps), Err(PerceptionError::InvalidParameter { field: "epsilon", .. })));
        assert!(rdp_closed(&pts, eps).is_err());
    }
}

fn check(img: &image::RgbImage, truth: &[(ObjectClass, &str, BoundingBox)]) {
    let found = detect(img, &DetectorConfig::default()).unwrap();
    assert_eq!(found.len(), truth.len(), "{found:#?}");
    for (class, colour, bbox) in truth {
        let d = found
            .iter()
            .find(|d| d.bbox.iou(bbox) > 0.9)
            .unwrap_or_else(|| panic!("no box for {class:?} {bbox:?}: {found:#?}"));
        assert_eq!((d.class, d.color.as_str()), (*class, *colour), "{d:#?}");
        assert!((0.5..=1.0).contains(&d.confidence));
    }
}

#[test]
fn synthetic_shapes_get_the_right_class_colour_and_box() {
    for (k, angle) in [0.0f64, 0.3, 0.6, 0.785, 1.2].into_iter().enumerate() {
        let mut img = floor(160, 120);
        let ball = disc(&mut img, RED, [30.0 + k as f64, 30.0], 9.0);
        let cube = rect(&mut img, BLUE, [90.0, 30.0], 18.0, 18.0, angle);
        let book = rect(&mut img, GREEN, [40.0, 85.0], 30.0, 19.0, angle);
        let bar = rect(&mut img, RED, [115.0, 85.0], 36.0, 12.0, -angle);
        check(
            &img,
            &[
                (ObjectClass::Ball, "red", ball),
                (ObjectClass::Cube, "blue", cube),
                (ObjectClass::Book, "green", book),
                (ObjectClass::Dumbbell, "red", bar),
            ],
        );
    }
}

#[test]
fn detection_survives_specks_and_lighting() {
    let mut img = floor(100, 80);
    let ball = disc(&mut img, BLUE, [30.0, 40.0], 10.0);
    let cube = rect(&mut img, RED, [70.0, 40.0], 20.0, 20.0, 0.1);
    for (x, y) in [(5, 5), (90, 70), (50, 10)] {
        img.put_pixel(x, y, image::Rgb(RED)); // salt noise in an object colour
    }
    check(&img, &[(ObjectClass::Ball, "blue", ball), (ObjectClass::Cube, "red", cube)]);
    for factor in [0.6, 1.1] {
        check(
            &scale_brightness(&img, factor).unwrap(),
            &[(ObjectClass::Ball, "blue", ball), (ObjectClass::Cube, "red", cube)],
        );
    }
}

#[test]
fn the_detection_nearest_the_centre_is_chosen() {
    let mut img = floor(100, 100);
    disc(&mut img, RED, [20.0, 20.0], 8.0);
    let near = rect(&mut img, BLUE, [55.0, 60.0], 14.0, 14.0, 0.0);
    disc(&mut img, GREEN, [85.0, 50.0], 8.0);
    let found = detect(&img, &DetectorConfig::default()).unwrap();
    let best = nearest_to_center(&found, 100, 100).unwrap();
    assert_eq!(best.bbox, near);
    assert!(nearest_to_center(&[], 100, 100).is_none());
}

#[test]
fn colour_filter_and_annotation() {
    let mut img = floor(60, 40);
    disc(&mut img, RED, [15.0, 20.0], 7.0);
    disc(&mut img, BLUE, [45.0, 20.0], 7.0);
    let config = DetectorConfig { colors: palette_for(&["blue"]).unwrap(), ..DetectorConfig::default() };
    let found = detect(&img, &config).unwrap();
    assert_eq!(found.len(), 1);
    assert_eq!(found[0].color, "blue");
    let out = annotate(&img, &found);
    assert_eq!(out.dimensions(), img.dimensions());
    assert_ne!(out, img);
    // The outline sits just outside the box, the object's pixels are untouched.
    assert_eq!(out.get_pixel(45, 20), img.get_pixel(45, 20));
}

#[test]
fn top_down_pixels_map_to_world() {
    let pose = ferrobot_core::Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
    // Image centre is the robot; image up is its heading (+y in the world here).
    let c = top_down_to_world([50.0, 50.0], pose, 2.0, 100, 100);
    assert!((c[0] - 1.0).abs() < 1e-12 && (c[1] - 2.0).abs() < 1e-12);
    let up = top_down_to_world([50.0, 0.0], pose, 2.0, 100, 100);
    assert!((up[0] - 1.0).abs() < 1e-12 && (up[1] - 3.0).abs() < 1e-12);
    let right = top_down_to_world([100.0, 50.0], pose, 2.0, 100, 100);
    assert!((right[0] - 2.0).abs() < 1e-12 && (right[1] - 2.0).abs() < 1e-12);
}
