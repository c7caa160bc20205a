//! RANSAC planes on synthetic clouds with known planes and outliers.

use ferrobot_perception::*;

#[test]
fn least_squares_plane_is_exact_on_exact_points() {
    // z = 0.5 x − 0.25 y + 2, i.e. normal ∝ (−0.5, 0.25, 1).
    let points: Vec<[f64; 3]> = (0..5)
        .flat_map(|i| (0..4).map(move |j| (f64::from(i), f64::from(j))))
        .map(|(x, y)| [x, y, 0.5 * x - 0.25 * y + 2.0])
        .collect();
    let fit = fit_plane(&points).unwrap();
    let truth = [-0.5, 0.25, 1.0];
    assert!(normal_angle(fit.normal, truth) < 1e-9);
    assert!(fit.normal[2] > 0.0, "largest component positive: {:?}", fit.normal);
    assert!(fit.rms < 1e-9 && fit.inliers.len() == 20);
    assert!(fit.signed_distance([0.0, 0.0, 2.0]).abs() < 1e-9);
    assert!((fit.signed_distance([0.0, 0.0, 3.0]) - 1.0 / (1.3125f64).sqrt()).abs() < 1e-9);
}

#[test]
fn ransac_recovers_known_planes_among_outliers() {
    let noise = 0.005;
    for seed in 0..20 {
        let cloud = synthetic_plane_cloud(2000, 0.5, noise, seed).unwrap();
        let fit = ransac_plane(&cloud.points, 3.0 * noise, 1000, seed).unwrap();
        let angle = normal_angle(fit.normal, cloud.normal).to_degrees();
        assert!(angle < 0.2, "seed {seed}: normal off by {angle}°");
        // Same orientation convention, so offsets compare directly.
        assert!((fit.offset - cloud.offset).abs() < 2e-3, "seed {seed}: offset {} vs {}", fit.offset, cloud.offset);
        let found = fit.inliers.iter().filter(|&&i| i < cloud.plane_points).count();
        let recall = found as f64 / cloud.plane_points as f64;
        assert!(recall > 0.98, "seed {seed}: inlier recall {recall}");
        // Outliers in the ±1.5 cm band of the 3 m cube: about 1 % of them.
        let wrong = fit.inliers.len() - found;
        assert!(wrong < 30, "seed {seed}: {wrong} outliers taken");
        assert!(fit.rms < 2.0 * noise);
        assert_eq!(fit, ransac_plane(&cloud.points, 3.0 * noise, 1000, seed).unwrap());
    }
}

#[test]
fn ransac_stays_accurate_under_heavy_noise() {
    // 2 cm noise: the best triple alone is rough; the least-squares refit on its inliers is not.
    let cloud = synthetic_plane_cloud(3000, 0.3, 0.02, 5).unwrap();
    let fit = ransac_plane(&cloud.points, 0.06, 500, 1).unwrap();
    assert!(normal_angle(fit.normal, cloud.normal).to_degrees() < 0.3);
}

#[test]
fn table_and_box_segment_into_planes() {
    // A 1 m × 1 m table top at z = 0.75 and the 0.2 m × 0.2 m top face of a box standing on it.
    let mut points = Vec::new();
    for i in 0..40 {
        for j in 0..40 {
            let (x, y) = (f64::from(i) * 0.025, f64::from(j) * 0.025);
            points.push([x, y, 0.75]);
        }
    }
    for i in 0..15 {
        for j in 0..15 {
            points.push([0.4 + f64::from(i) * 0.013, 0.4 + f64::from(j) * 0.013, 0.95]);
        }
    }
    let planes = segment_planes(&points, 0.005, 300, 50, 5, 3).unwrap();
    assert_eq!(planes.len(), 2);
    assert_eq!(planes[0].inliers.len(), 1600);
    assert!((planes[0].offset - 0.75).abs() < 1e-9 && normal_angle(planes[0].normal, [0.0, 0.0, 1.0]) < 1e-9);
    assert_eq!(planes[1].inliers.len(), 225);
    assert!((planes[1].offset - 0.95).abs() < 1e-9);
}

#[test]
fn plane_fits_reject_bad_input() {
    assert!(matches!(fit_plane(&[[0.0; 3], [1.0, 0.0, 0.0]]), Err(PerceptionError::TooFewPoints { .. })));
    let line: Vec<[f64; 3]> = (0..10).map(|i| [f64::from(i), 2.0 * f64::from(i), 0.0]).collect();
    assert!(matches!(fit_plane(&line), Err(PerceptionError::Degenerate { .. })));
    assert!(matches!(ransac_plane(&line, 0.01, 100, 0), Err(PerceptionError::Degenerate { .. })));
    assert!(matches!(
        ransac_plane(&line, 0.0, 100, 0),
        Err(PerceptionError::InvalidParameter { field: "threshold", .. })
    ));
    assert!(fit_plane(&[[0.0, 0.0, f64::NAN], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).is_err());
    assert!(synthetic_plane_cloud(10, 1.0, 0.0, 0).is_err());
    assert!(synthetic_plane_cloud(10, 0.1, -1.0, 0).is_err());
}
