//! Plane-to-image homographies by the normalized DLT (Hartley & Zisserman, Multiple View
//! Geometry, algorithm 4.2): normalizing both point sets first keeps the 9-column system well
//! conditioned, without which pixel-sized coordinates cost several digits.

use nalgebra::{DMatrix, Matrix3, Point2, Vector3};

/// Similarity that moves the centroid to the origin and the mean distance to √2.
fn normalizer(points: &[Point2<f64>]) -> Matrix3<f64> {
    let n = points.len() as f64;
    let centroid = points.iter().fold(nalgebra::Vector2::zeros(), |sum, p| sum + p.coords) / n;
    let mean_distance = points.iter().map(|p| (p.coords - centroid).norm()).sum::<f64>() / n;
    let scale = if mean_distance > 1e-300 { std::f64::consts::SQRT_2 / mean_distance } else { 1.0 };
    Matrix3::new(scale, 0.0, -scale * centroid.x, 0.0, scale, -scale * centroid.y, 0.0, 0.0, 1.0)
}

/// The homography H with dst ~ H·src, from four or more correspondences; `None` when they are
/// degenerate (collinear, coincident) or fewer than four.
pub(crate) fn fit_homography(src: &[Point2<f64>], dst: &[Point2<f64>]) -> Option<Matrix3<f64>> {
    if src.len() < 4 || src.len() != dst.len() {
        return None;
    }
    let (ts, td) = (normalizer(src), normalizer(dst));
    let mut a = DMatrix::<f64>::zeros(2 * src.len(), 9);
    for (k, (s, d)) in src.iter().zip(dst).enumerate() {
        let s = ts * Vector3::new(s.x, s.y, 1.0);
        let d = td * Vector3::new(d.x, d.y, 1.0);
        let (x, y, w) = (s.x, s.y, s.z);
        let (u, v, t) = (d.x, d.y, d.z);
        // u·(h3·s) − t·(h1·s) = 0 and v·(h3·s) − t·(h2·s) = 0.
        let row1 = [-t * x, -t * y, -t * w, 0.0, 0.0, 0.0, u * x, u * y, u * w];
        let row2 = [0.0, 0.0, 0.0, -t * x, -t * y, -t * w, v * x, v * y, v * w];
        for c in 0..9 {
            a[(2 * k, c)] = row1[c];
            a[(2 * k + 1, c)] = row2[c];
        }
    }
    let h = null_vector(a)?;
    let hn = Matrix3::from_row_slice(h.as_slice());
    let td_inv = td.try_inverse()?;
    let mut hm = td_inv * hn * ts;
    let scale = hm[(2, 2)];
    if scale.abs() > 1e-12 {
        hm /= scale;
    }
    hm.iter().all(|v| v.is_finite()).then_some(hm)
}

/// The unit vector x minimizing ‖A·x‖ (the right singular vector of the smallest singular
/// value); `None` when that minimum is not unique (the second-smallest singular value is
/// comparable), which is how degenerate input shows.
pub(crate) fn null_vector(a: DMatrix<f64>) -> Option<nalgebra::DVector<f64>> {
    let n = a.ncols();
    // A thin system (fewer rows than columns) is padded with zero rows so that SVD yields all
    // n right singular vectors.
    let a = if a.nrows() < n { a.resize_vertically(n, 0.0) } else { a };
    let svd = nalgebra::SVD::new(a, false, true);
    let v_t = svd.v_t?;
    let sigma = &svd.singular_values;
    // SVD::new sorts the singular values in descending order.
    let (smallest, second) = (sigma[n - 1], sigma[n - 2]);
    if second <= 1e-9 * sigma[0] || smallest > 0.5 * second {
        return None;
    }
    Some(v_t.row(n - 1).transpose())
}

/// Applies a homography to a point.
pub(crate) fn apply(h: &Matrix3<f64>, p: Point2<f64>) -> Point2<f64> {
    let q = h * Vector3::new(p.x, p.y, 1.0);
    Point2::new(q.x / q.z, q.y / q.z)
}
