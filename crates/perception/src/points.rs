//! Point sets (LiDAR scans): DBSCAN clustering, RANSAC lines, circle fits, PCA orientation.

use crate::error::{PerceptionError, Result, check_positive};
use rand::Rng;
use serde::Serialize;

/// Points of a planar scan: beam `i` at angle `angle_min + i·increment` (rad). Beams that are not
/// finite or outside `[range_min, range_max)` (no return) are skipped.
pub fn scan_to_points(ranges: &[f64], angle_min: f64, increment: f64, range_min: f64, range_max: f64) -> Vec<[f64; 2]> {
    ranges
        .iter()
        .enumerate()
        .filter(|(_, r)| r.is_finite() && **r >= range_min && **r < range_max)
        .map(|(i, &r)| {
            let a = angle_min + i as f64 * increment;
            [r * a.cos(), r * a.sin()]
        })
        .collect()
}

fn dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

/// DBSCAN: the cluster index of every point, `None` for noise. A point with at least `min_points`
/// neighbours within `eps` (itself included) is a core point; clusters are numbered in the order
/// of their first point. O(n²), fine for scans of a few thousand beams.
pub fn dbscan(points: &[[f64; 2]], eps: f64, min_points: usize) -> Result<Vec<Option<usize>>> {
    check_positive("eps", eps)?;
    if min_points == 0 {
        return Err(PerceptionError::InvalidParameter { field: "min_points", value: 0.0, reason: "must be ≥ 1" });
    }
    let n = points.len();
    let e2 = eps * eps;
    let neighbours = |i: usize| -> Vec<usize> { (0..n).filter(|&j| dist2(points[i], points[j]) <= e2).collect() };
    let mut label: Vec<Option<usize>> = vec![None; n];
    let mut visited = vec![false; n];
    let mut clusters = 0;
    for i in 0..n {
        if visited[i] {
            continue;
        }
        visited[i] = true;
        let nb = neighbours(i);
        if nb.len() < min_points {
            continue; // noise unless a later core point reaches it
        }
        let c = clusters;
        clusters += 1;
        label[i] = Some(c);
        let mut queue = nb;
        while let Some(j) = queue.pop() {
            if label[j].is_none() {
                label[j] = Some(c);
            }
            if visited[j] {
                continue;
            }
            visited[j] = true;
            let nj = neighbours(j);
            if nj.len() >= min_points {
                queue.extend(nj);
            }
        }
    }
    Ok(label)
}

/// A line `point + t·direction` with its inliers.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LineFit {
    /// A point on the line (the inliers' mean).
    pub point: [f64; 2],
    /// Unit direction.
    pub direction: [f64; 2],
    /// Indices of the inliers.
    pub inliers: Vec<usize>,
}

impl LineFit {
    /// Perpendicular distance of `p` from the line.
    pub fn distance(&self, p: [f64; 2]) -> f64 {
        let (dx, dy) = (p[0] - self.point[0], p[1] - self.point[1]);
        (dx * self.direction[1] - dy * self.direction[0]).abs()
    }
}

/// Principal axes of a point set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Pca {
    /// Mean.
    pub mean: [f64; 2],
    /// Angle of the major axis (rad), in `(-π/2, π/2]`.
    pub angle: f64,
    /// Standard deviation along the major axis.
    pub major_std: f64,
    /// Standard deviation along the minor axis.
    pub minor_std: f64,
}

/// PCA of a 2-D point set: mean, major-axis angle and spreads (closed form for 2 × 2).
pub fn pca(points: &[[f64; 2]]) -> Result<Pca> {
    if points.len() < 2 {
        return Err(PerceptionError::TooFewPoints { what: "PCA", needed: 2, got: points.len() });
    }
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p[0]).sum::<f64>() / n;
    let my = points.iter().map(|p| p[1]).sum::<f64>() / n;
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    let (sxx, syy, sxy) = (sxx / n, syy / n, sxy / n);
    let mut angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    if angle <= -std::f64::consts::FRAC_PI_2 {
        angle += std::f64::consts::PI;
    }
    let mid = (sxx + syy) / 2.0;
    let rad = (((sxx - syy) / 2.0).powi(2) + sxy * sxy).sqrt();
    Ok(Pca { mean: [mx, my], angle, major_std: (mid + rad).max(0.0).sqrt(), minor_std: (mid - rad).max(0.0).sqrt() })
}

/// RANSAC line: `iterations` random pairs, the one with most points within `threshold` wins, then
/// a total-least-squares (PCA) refit on its inliers. Deterministic for a given `seed`.
pub fn ransac_line(points: &[[f64; 2]], threshold: f64, iterations: usize, seed: u64) -> Result<LineFit> {
    check_positive("threshold", threshold)?;
    if points.len() < 2 {
        return Err(PerceptionError::TooFewPoints { what: "RANSAC line", needed: 2, got: points.len() });
    }
    let mut rng = ferrobot_core::seeded_rng(seed);
    let mut best: Option<LineFit> = None;
    for _ in 0..iterations.max(1) {
        let i = rng.random_range(0..points.len());
        let j = rng.random_range(0..points.len());
        let (dx, dy) = (points[j][0] - points[i][0], points[j][1] - points[i][1]);
        let len = (dx * dx + dy * dy).sqrt();
        if i == j || len <= 0.0 {
            continue;
        }
        let candidate = LineFit { point: points[i], direction: [dx / len, dy / len], inliers: Vec::new() };
        let inliers: Vec<usize> = (0..points.len()).filter(|&k| candidate.distance(points[k]) <= threshold).collect();
        if best.as_ref().is_none_or(|b| inliers.len() > b.inliers.len()) {
            best = Some(LineFit { inliers, ..candidate });
        }
    }
    let best = best.ok_or(PerceptionError::Degenerate { what: "RANSAC line", reason: "all points coincide" })?;
    let inlier_points: Vec<[f64; 2]> = best.inliers.iter().map(|&k| points[k]).collect();
    let fit = pca(&inlier_points)?;
    let refit = LineFit { point: fit.mean, direction: [fit.angle.cos(), fit.angle.sin()], inliers: Vec::new() };
    let inliers = (0..points.len()).filter(|&k| refit.distance(points[k]) <= threshold).collect();
    Ok(LineFit { inliers, ..refit })
}

/// A fitted circle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CircleFit {
    /// Centre.
    pub center: [f64; 2],
    /// Radius.
    pub radius: f64,
    /// Root-mean-square geometric residual `|‖p − c‖ − r|`.
    pub rms: f64,
}

#[allow(clippy::needless_range_loop)] // index loops mirror the textbook elimination
/// Solves a 3 × 3 system by Gaussian elimination with partial pivoting; `None` if singular.
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for col in 0..3 {
        let piv = (col..3).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..3 {
            let f = a[row][col] / a[col][col];
            for k in col..3 {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..3).rev() {
        let s: f64 = (row + 1..3).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    Some(x)
}

/// Circle fit: Kåsa's algebraic least squares (`x² + y² + Dx + Ey + F = 0`, centred on the mean
/// for conditioning) as the start, then Gauss–Newton on the geometric residuals. Exact on
/// noiseless points; at least 3 non-collinear points are needed.
pub fn fit_circle(points: &[[f64; 2]]) -> Result<CircleFit> {
    if points.len() < 3 {
        return Err(PerceptionError::TooFewPoints { what: "circle fit", needed: 3, got: points.len() });
    }
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p[0]).sum::<f64>() / n;
    let my = points.iter().map(|p| p[1]).sum::<f64>() / n;
    let (mut ata, mut atb) = ([[0.0; 3]; 3], [0.0; 3]);
    for p in points {
        let (x, y) = (p[0] - mx, p[1] - my);
        let row = [x, y, 1.0];
        let rhs = -(x * x + y * y);
        for i in 0..3 {
            for j in 0..3 {
                ata[i][j] += row[i] * row[j];
            }
            atb[i] += row[i] * rhs;
        }
    }
    let degenerate = PerceptionError::Degenerate { what: "circle fit", reason: "points are collinear or coincident" };
    let [d, e, f] = solve3(ata, atb).ok_or(degenerate.clone())?;
    let (mut cx, mut cy) = (-d / 2.0, -e / 2.0);
    let r2 = cx * cx + cy * cy - f;
    if r2.is_nan() || r2 <= 0.0 || r2.is_infinite() {
        return Err(degenerate);
    }
    let mut r = r2.sqrt();
    // Gauss–Newton on r_i = ‖p_i − c‖ − r: the algebraic fit is biased under noise.
    for _ in 0..50 {
        let (mut jtj, mut jtr) = ([[0.0; 3]; 3], [0.0; 3]);
        for p in points {
            let (dx, dy) = (p[0] - mx - cx, p[1] - my - cy);
            let dist = (dx * dx + dy * dy).sqrt().max(1e-12);
            let res = dist - r;
            let jac = [-dx / dist, -dy / dist, -1.0];
            for i in 0..3 {
                for j in 0..3 {
                    jtj[i][j] += jac[i] * jac[j];
                }
                jtr[i] -= jac[i] * res;
            }
        }
        let Some(step) = solve3(jtj, jtr) else { break };
        cx += step[0];
        cy += step[1];
        r += step[2];
        if step.iter().map(|s| s.abs()).fold(0.0, f64::max) < 1e-13 * r.abs().max(1.0) {
            break;
        }
    }
    let rms = (points
        .iter()
        .map(|p| (((p[0] - mx - cx).powi(2) + (p[1] - my - cy).powi(2)).sqrt() - r).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    Ok(CircleFit { center: [cx + mx, cy + my], radius: r.abs(), rms })
}

/// Euclidean segmentation of an ordered scan: consecutive points closer than `max_gap` (m) join
/// the same segment, and a segment wrapping from the last beam to the first is merged when
/// `wrap` is set (a 360° scan). Segments of fewer than `min_points` points are dropped. Returns
/// index lists in scan order.
pub fn segment_scan(points: &[[f64; 2]], max_gap: f64, min_points: usize, wrap: bool) -> Result<Vec<Vec<usize>>> {
    check_positive("max_gap", max_gap)?;
    let g2 = max_gap * max_gap;
    let mut segments: Vec<Vec<usize>> = Vec::new();
    for i in 0..points.len() {
        match segments.last_mut() {
            Some(seg) if dist2(points[i - 1], points[i]) <= g2 => seg.push(i),
            _ => segments.push(vec![i]),
        }
    }
    if wrap && segments.len() > 1 && dist2(points[points.len() - 1], points[0]) <= g2 {
        let last = segments.pop().unwrap_or_default();
        let mut merged = last;
        merged.extend(segments[0].iter().copied());
        segments[0] = merged;
    }
    segments.retain(|s| s.len() >= min_points.max(1));
    Ok(segments)
}

/// Moving-obstacle cue between two scans taken from the same pose: the indices of `current`
/// points with no `previous` point within `threshold` (m) — what appeared or moved.
pub fn changed_points(previous: &[[f64; 2]], current: &[[f64; 2]], threshold: f64) -> Result<Vec<usize>> {
    check_positive("threshold", threshold)?;
    let t2 = threshold * threshold;
    Ok((0..current.len()).filter(|&i| previous.iter().all(|&p| dist2(p, current[i]) > t2)).collect())
}
