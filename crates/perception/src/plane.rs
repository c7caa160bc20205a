//! Planes in 3-D point clouds: total-least-squares fits, RANSAC with least-squares refinement,
//! sequential segmentation into several planes, and seeded synthetic clouds with known planes.

use crate::error::{PerceptionError, Result, check_positive};
use rand::Rng;
use rand::seq::index::sample;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// The sign convention of every returned normal: its largest-magnitude component is positive
/// (the first such component on ties), so equal planes give equal normals.
fn canonical(n: V3) -> V3 {
    let mut k = 0;
    for i in 1..3 {
        if n[i].abs() > n[k].abs() {
            k = i;
        }
    }
    if n[k] < 0.0 { scale(n, -1.0) } else { n }
}

/// A plane `normal · p = offset` with the points assigned to it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlaneFit {
    /// Unit normal (largest-magnitude component positive).
    pub normal: [f64; 3],
    /// Signed distance of the plane from the origin along `normal` (m).
    pub offset: f64,
    /// Mean of the points the plane was fitted to.
    pub centroid: [f64; 3],
    /// Indices of the inliers (points within the threshold; all points for a plain fit).
    pub inliers: Vec<usize>,
    /// Root-mean-square distance of the inliers from the plane (m).
    pub rms: f64,
}

impl PlaneFit {
    /// Signed distance of `p` from the plane, positive on the normal's side.
    pub fn signed_distance(&self, p: [f64; 3]) -> f64 {
        dot(self.normal, p) - self.offset
    }
}

/// Angle between two planes' normals (rad, in `[0, π/2]`: a normal and its negation are the same
/// plane orientation).
pub fn normal_angle(a: [f64; 3], b: [f64; 3]) -> f64 {
    let c = (dot(a, b) / (norm(a) * norm(b))).abs().min(1.0);
    c.acos()
}

/// Eigen-decomposition of a symmetric 3 × 3 matrix by cyclic Jacobi rotations: eigenvalues
/// ascending with their unit eigenvectors.
fn sym3_eigen(mut a: [[f64; 3]; 3]) -> [(f64, V3); 3] {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..50 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        let scale_sq = (0..3).map(|i| a[i][i].powi(2)).sum::<f64>();
        if off <= 1e-30 * scale_sq.max(1e-300) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            // `signum(0.0)` is 1: a zero angle gives the 45° rotation, as it should.
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A ← Jᵀ A J with the rotation J in the (p, q) plane.
            for row in &mut a {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (row_p, row_q) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = c * row_p[k] - s * row_q[k];
                a[q][k] = s * row_p[k] + c * row_q[k];
            }
            for row in &mut v {
                let (vkp, vkq) = (row[p], row[q]);
                row[p] = c * vkp - s * vkq;
                row[q] = s * vkp + c * vkq;
            }
        }
    }
    let mut out: [(f64, V3); 3] = std::array::from_fn(|i| (a[i][i], [v[0][i], v[1][i], v[2][i]]));
    out.sort_by(|x, y| x.0.total_cmp(&y.0));
    out
}

fn check_points(points: &[[f64; 3]], what: &'static str) -> Result<()> {
    if points.len() < 3 {
        return Err(PerceptionError::TooFewPoints { what, needed: 3, got: points.len() });
    }
    if points.iter().flatten().any(|x| !x.is_finite()) {
        return Err(PerceptionError::Degenerate { what, reason: "points must be finite" });
    }
    Ok(())
}

/// Total-least-squares plane of the points `idx` of `points`: through their centroid, normal
/// along the covariance's smallest eigenvector (minimizes the sum of squared perpendicular
/// distances).
fn lsq_plane(points: &[[f64; 3]], idx: &[usize]) -> Result<PlaneFit> {
    let n = idx.len() as f64;
    let mut c = [0.0; 3];
    for &i in idx {
        for k in 0..3 {
            c[k] += points[i][k] / n;
        }
    }
    let mut cov = [[0.0; 3]; 3];
    for &i in idx {
        let d = sub(points[i], c);
        for r in 0..3 {
            for s in 0..3 {
                cov[r][s] += d[r] * d[s] / n;
            }
        }
    }
    let eig = sym3_eigen(cov);
    // Collinear or coincident points leave two eigenvalues at (numerical) zero: no unique plane.
    if eig[1].0 <= 1e-12 * eig[2].0.max(1e-300) || eig[2].0 <= 0.0 {
        return Err(PerceptionError::Degenerate { what: "plane fit", reason: "points are collinear or coincident" });
    }
    let normal = canonical(scale(eig[0].1, 1.0 / norm(eig[0].1)));
    let offset = dot(normal, c);
    let rms = (idx.iter().map(|&i| (dot(normal, points[i]) - offset).powi(2)).sum::<f64>() / n).sqrt();
    Ok(PlaneFit { normal, offset, centroid: c, inliers: idx.to_vec(), rms })
}

/// The total-least-squares plane of all `points` (at least 3, not all collinear).
pub fn fit_plane(points: &[[f64; 3]]) -> Result<PlaneFit> {
    check_points(points, "plane fit")?;
    lsq_plane(points, &(0..points.len()).collect::<Vec<_>>())
}

/// RANSAC plane: planes through random point triples, keeping the one with the most points
/// within `threshold` (m); stops after `iterations` triples or earlier, once 99.9 % confidence
/// of having drawn an all-inlier triple is reached for the best inlier share so far. The winner
/// is refined by total least squares on its inliers, re-collecting inliers, until they stop
/// changing (at most 10 rounds). Deterministic for a given `seed`.
pub fn ransac_plane(points: &[[f64; 3]], threshold: f64, iterations: usize, seed: u64) -> Result<PlaneFit> {
    check_positive("threshold", threshold)?;
    check_points(points, "RANSAC plane")?;
    let n = points.len();
    let mut rng = ferrobot_core::seeded_rng(seed);
    let mut best: Option<(usize, V3, f64)> = None;
    let mut needed = iterations.max(1) as f64;
    let mut drawn = 0usize;
    while (drawn as f64) < needed && drawn < iterations.max(1) {
        drawn += 1;
        let t = sample(&mut rng, n, 3);
        let (a, b, c) = (points[t.index(0)], points[t.index(1)], points[t.index(2)]);
        let (ab, ac) = (sub(b, a), sub(c, a));
        let cr = cross(ab, ac);
        let len = norm(cr);
        if len <= 1e-12 * norm(ab) * norm(ac) || len == 0.0 {
            continue; // collinear triple
        }
        let normal = scale(cr, 1.0 / len);
        let offset = dot(normal, a);
        let count = points.iter().filter(|p| (dot(normal, **p) - offset).abs() <= threshold).count();
        if best.is_none_or(|(b, _, _)| count > b) {
            best = Some((count, normal, offset));
            let w = count as f64 / n as f64;
            let all_in = w.powi(3);
            if all_in >= 1.0 {
                needed = 0.0;
            } else if all_in > 0.0 {
                needed = ((1.0 - 0.999f64).ln() / (1.0 - all_in).ln()).ceil();
            }
        }
    }
    let (_, normal, offset) =
        best.ok_or(PerceptionError::Degenerate { what: "RANSAC plane", reason: "every sampled triple was collinear" })?;
    let within = |normal: V3, offset: f64| -> Vec<usize> {
        (0..n).filter(|&i| (dot(normal, points[i]) - offset).abs() <= threshold).collect()
    };
    let mut inliers = within(normal, offset);
    let mut fit = lsq_plane(points, &inliers)?;
    for _ in 0..10 {
        let next = within(fit.normal, fit.offset);
        if next == inliers || next.len() < 3 {
            break;
        }
        inliers = next;
        fit = lsq_plane(points, &inliers)?;
    }
    Ok(fit)
}

/// Sequential RANSAC: repeatedly takes the best plane out of the remaining points while it has at
/// least `min_inliers` points, up to `max_planes` planes (e.g. the table, then box faces). Inlier
/// indices refer to `points`. Deterministic for a given `seed`.
pub fn segment_planes(
    points: &[[f64; 3]],
    threshold: f64,
    iterations: usize,
    min_inliers: usize,
    max_planes: usize,
    seed: u64,
) -> Result<Vec<PlaneFit>> {
    check_positive("threshold", threshold)?;
    let mut remaining: Vec<usize> = (0..points.len()).collect();
    let mut planes = Vec::new();
    while planes.len() < max_planes && remaining.len() >= min_inliers.max(3) {
        let sub_points: Vec<[f64; 3]> = remaining.iter().map(|&i| points[i]).collect();
        let Ok(mut fit) = ransac_plane(&sub_points, threshold, iterations, seed.wrapping_add(planes.len() as u64))
        else {
            break;
        };
        if fit.inliers.len() < min_inliers.max(3) {
            break;
        }
        fit.inliers = fit.inliers.iter().map(|&k| remaining[k]).collect();
        let taken: std::collections::HashSet<usize> = fit.inliers.iter().copied().collect();
        remaining.retain(|i| !taken.contains(i));
        planes.push(fit);
    }
    Ok(planes)
}

/// A synthetic cloud with a known plane.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlaneCloud {
    /// The points: plane points first, then outliers.
    pub points: Vec<[f64; 3]>,
    /// The true unit normal (canonical sign).
    pub normal: [f64; 3],
    /// The true offset (`normal · p = offset`).
    pub offset: f64,
    /// Number of points on the plane (the first ones).
    pub plane_points: usize,
}

/// A cloud of `n` points, `outlier_fraction` of them uniform in the cube `[−1.5, 1.5]³` m and
/// the rest on a random plane through a point within 0.5 m of the origin, spread over a 2 m × 2 m
/// patch with Gaussian noise of `noise` m along the normal. Deterministic for `seed`.
pub fn synthetic_plane_cloud(n: usize, outlier_fraction: f64, noise: f64, seed: u64) -> Result<PlaneCloud> {
    if !(0.0..1.0).contains(&outlier_fraction) {
        return Err(PerceptionError::InvalidParameter {
            field: "outlier_fraction",
            value: outlier_fraction,
            reason: "must be in [0, 1)",
        });
    }
    if !(noise.is_finite() && noise >= 0.0) {
        return Err(PerceptionError::InvalidParameter {
            field: "noise",
            value: noise,
            reason: "must be finite and ≥ 0",
        });
    }
    let mut rng = ferrobot_core::seeded_rng(seed);
    let mut g = || -> f64 { StandardNormal.sample(&mut rng) };
    // A uniformly random direction: a normalized Gaussian vector.
    let mut normal = [g(), g(), g()];
    while norm(normal) < 1e-6 {
        normal = [g(), g(), g()];
    }
    let normal = canonical(scale(normal, 1.0 / norm(normal)));
    // Two unit vectors spanning the plane.
    let helper = if normal[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let u = cross(normal, helper);
    let u = scale(u, 1.0 / norm(u));
    let v = cross(normal, u);
    let origin: V3 = std::array::from_fn(|_| rng.random_range(-0.5..0.5));
    let plane_points = ((1.0 - outlier_fraction) * n as f64).round() as usize;
    let mut points = Vec::with_capacity(n);
    for _ in 0..plane_points {
        let (s, t): (f64, f64) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        let z: f64 = StandardNormal.sample(&mut rng);
        let e = noise * z;
        points.push(std::array::from_fn(|k| origin[k] + s * u[k] + t * v[k] + e * normal[k]));
    }
    for _ in plane_points..n {
        points.push(std::array::from_fn(|_| rng.random_range(-1.5..1.5)));
    }
    Ok(PlaneCloud { points, normal, offset: dot(normal, origin), plane_points })
}
