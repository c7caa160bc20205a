//! DBSCAN, RANSAC, circle fits and PCA on point sets with known answers.

use ferrobot_perception::*;
use rand::Rng;

#[test]
fn dbscan_separates_blobs_and_marks_noise() {
    let mut rng = ferrobot_core::seeded_rng(7);
    let centres = [[0.0, 0.0], [3.0, 0.0], [0.0, 3.0]];
    let mut pts = Vec::new();
    for c in centres {
        for _ in 0..40 {
            pts.push([c[0] + rng.random_range(-0.3..0.3), c[1] + rng.random_range(-0.3..0.3)]);
        }
    }
    pts.push([10.0, 10.0]); // an outlier
    let labels = dbscan(&pts, 0.3, 4).unwrap();
    for (k, chunk) in labels[..120].chunks(40).enumerate() {
        assert!(chunk.iter().all(|&l| l == Some(k)), "blob {k}: {chunk:?}");
    }
    assert_eq!(labels[120], None);
    assert!(matches!(dbscan(&pts, 0.0, 4), Err(PerceptionError::InvalidParameter { field: "eps", .. })));
    assert!(dbscan(&pts, 0.3, 0).is_err());
    assert_eq!(dbscan(&[], 0.3, 3).unwrap(), Vec::<Option<usize>>::new());
}

#[test]
fn ransac_recovers_a_line_under_30_percent_outliers() {
    let mut rng = ferrobot_core::seeded_rng(3);
    // y = 0.5 x + 1 with 70 inliers (±1 cm noise) and 30 outliers spread over the box.
    let mut pts = Vec::new();
    for i in 0..70 {
        let x = i as f64 * 0.1;
        pts.push([x, 0.5 * x + 1.0 + rng.random_range(-0.01..0.01)]);
    }
    for _ in 0..30 {
        pts.push([rng.random_range(0.0..7.0), rng.random_range(-3.0..8.0)]);
    }
    let fit = ransac_line(&pts, 0.05, 200, 11).unwrap();
    let slope = fit.direction[1] / fit.direction[0];
    assert!((slope - 0.5).abs() < 0.01, "{slope}");
    assert!(fit.distance([0.0, 1.0]) < 0.01);
    assert!(fit.inliers.len() >= 70 && fit.inliers.len() < 75, "{}", fit.inliers.len());
    assert!((0..70).all(|i| fit.inliers.contains(&i)));
    // Same seed, same answer.
    assert_eq!(ransac_line(&pts, 0.05, 200, 11).unwrap(), fit);
    assert!(matches!(ransac_line(&pts[..1], 0.05, 10, 0), Err(PerceptionError::TooFewPoints { .. })));
}

#[test]
fn circle_fit_is_exact_on_noiseless_points() {
    // An arc of a third of a circle: the algebraic fit alone is exact here too, the refinement
    // must keep it exact.
    let pts: Vec<[f64; 2]> = (0..12)
        .map(|i| {
            let a = 0.3 + i as f64 * 0.18;
            [2.0 + 0.75 * a.cos(), -1.0 + 0.75 * a.sin()]
        })
        .collect();
    let c = fit_circle(&pts).unwrap();
    assert!((c.center[0] - 2.0).abs() < 1e-9 && (c.center[1] + 1.0).abs() < 1e-9, "{c:?}");
    assert!((c.radius - 0.75).abs() < 1e-9);
    assert!(c.rms < 1e-9);
    let line = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]];
    assert!(matches!(fit_circle(&line), Err(PerceptionError::Degenerate { .. })));
    assert!(matches!(fit_circle(&line[..2]), Err(PerceptionError::TooFewPoints { needed: 3, .. })));
}

#[test]
fn circle_fit_under_noise_is_close() {
    let mut rng = ferrobot_core::seeded_rng(5);
    let pts: Vec<[f64; 2]> = (0..200)
        .map(|i| {
            let a = i as f64 * 0.0314;
            let r = 0.2 + rng.random_range(-0.005..0.005);
            [1.0 + r * a.cos(), 1.0 + r * a.sin()]
        })
        .collect();
    let c = fit_circle(&pts).unwrap();
    assert!((c.radius - 0.2).abs() < 0.002 && (c.center[0] - 1.0).abs() < 0.002, "{c:?}");
}

#[test]
fn pca_finds_the_orientation_of_a_bar() {
    let angle: f64 = 0.6;
    let mut pts = Vec::new();
    for i in -20..=20 {
        for j in -2..=2 {
            let (u, v) = (i as f64 * 0.05, j as f64 * 0.02);
            pts.push([3.0 + u * angle.cos() - v * angle.sin(), 4.0 + u * angle.sin() + v * angle.cos()]);
        }
    }
    let p = pca(&pts).unwrap();
    assert!((p.angle - angle).abs() < 1e-9);
    assert!((p.mean[0] - 3.0).abs() < 1e-9 && (p.mean[1] - 4.0).abs() < 1e-9);
    assert!(p.major_std > 5.0 * p.minor_std);
}

#[test]
fn scans_become_points() {
    let pts = scan_to_points(&[1.0, f64::INFINITY, 2.0, 0.01], 0.0, std::f64::consts::FRAC_PI_2, 0.1, 3.5);
    assert_eq!(pts.len(), 2);
    assert!((pts[0][0] - 1.0).abs() < 1e-12);
    assert!((pts[1][0] + 2.0).abs() < 1e-12 && pts[1][1].abs() < 1e-12);
}

#[test]
fn scan_segmentation_splits_at_gaps_and_wraps() {
    // A 360-beam scan of a room 2 m away with a post at beams 100..110, 1 m away.
    let ranges: Vec<f64> = (0..360).map(|i| if (100..110).contains(&i) { 1.0 } else { 2.0 }).collect();
    let pts = scan_to_points(&ranges, 0.0, std::f64::consts::TAU / 360.0, 0.1, 3.5);
    let segs = segment_scan(&pts, 0.1, 3, true).unwrap();
    assert_eq!(segs.len(), 2);
    let post = segs.iter().find(|s| s.len() == 10).unwrap();
    assert_eq!(post[0], 100);
    // The wall segment wraps: it runs from beam 110 through 359 and on to 99.
    let wall = segs.iter().find(|s| s.len() == 350).unwrap();
    assert_eq!((wall[0], *wall.last().unwrap()), (110, 99));
    assert_eq!(segment_scan(&pts, 0.1, 3, false).unwrap().len(), 3);
    assert!(segment_scan(&pts, -1.0, 3, true).is_err());
    let c = fit_circle(&post.iter().map(|&i| pts[i]).collect::<Vec<_>>()).unwrap();
    assert!((c.radius - 1.0).abs() < 1e-9); // the post's points lie on the 1 m range circle
}

#[test]
fn changed_points_find_what_moved() {
    let before: Vec<[f64; 2]> = (0..20).map(|i| [i as f64 * 0.1, 1.0]).collect();
    let mut after = before.clone();
    after[5] = [0.5, 0.6]; // something stepped in front of the wall
    after[6] = [0.6, 0.6];
    assert_eq!(changed_points(&before, &after, 0.05).unwrap(), vec![5, 6]);
    assert!(changed_points(&before, &before, 0.05).unwrap().is_empty());
}
