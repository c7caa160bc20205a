//! Checkerboard corner detection: X-corner (saddle point) response, a ring test that keeps only
//! true X-junctions, sub-pixel refinement in the manner of OpenCV's `cornerSubPix` (Bouguet),
//! and grid ordering through a homography from the grid's four outer corners.

use nalgebra::{Matrix2, Point2, Vector2};

use crate::board::Checkerboard;
use crate::error::{CalibError, Result};
use crate::homography::{apply, fit_homography};
use crate::render::GrayImage;

/// Detector knobs; the defaults suit boards whose squares are ≥ 10 px wide.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DetectorSettings {
    /// Gaussian blur before the Hessian (px).
    pub blur_sigma_px: f64,
    /// Saddle responses below this fraction of the image's strongest are ignored.
    pub relative_threshold: f64,
    /// Non-maximum suppression radius (px).
    pub nms_radius_px: usize,
    /// Radius of the ring on which an X-junction must show four alternating sectors (px).
    pub ring_radius_px: f64,
    /// Half-size of the `cornerSubPix` window (px).
    pub subpixel_half_window_px: usize,
}

impl Default for DetectorSettings {
    fn default() -> DetectorSettings {
        DetectorSettings {
            blur_sigma_px: 1.5,
            relative_threshold: 0.08,
            nms_radius_px: 4,
            ring_radius_px: 4.0,
            subpixel_half_window_px: 5,
        }
    }
}

/// A float image with bilinear sampling.
struct FloatImage {
    width: usize,
    height: usize,
    data: Vec<f64>,
}

impl FloatImage {
    fn at(&self, x: usize, y: usize) -> f64 {
        self.data[y * self.width + x]
    }

    /// Bilinear sample, clamped at the border.
    fn sample(&self, x: f64, y: f64) -> f64 {
        let x = x.clamp(0.0, (self.width - 1) as f64);
        let y = y.clamp(0.0, (self.height - 1) as f64);
        let (x0, y0) = (x.floor() as usize, y.floor() as usize);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (fx, fy) = (x - x0 as f64, y - y0 as f64);
        let top = self.at(x0, y0) * (1.0 - fx) + self.at(x1, y0) * fx;
        let bottom = self.at(x0, y1) * (1.0 - fx) + self.at(x1, y1) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}

fn gaussian_blur(image: &FloatImage, sigma: f64) -> FloatImage {
    let radius = (3.0 * sigma).ceil() as isize;
    let kernel: Vec<f64> = (-radius..=radius).map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp()).collect();
    let total: f64 = kernel.iter().sum();
    let kernel: Vec<f64> = kernel.iter().map(|k| k / total).collect();
    let (w, h) = (image.width as isize, image.height as isize);
    let mut horizontal = vec![0.0; image.data.len()];
    for y in 0..h {
        for x in 0..w {
            let mut sum = 0.0;
            for (k, weight) in kernel.iter().enumerate() {
                let xx = (x + k as isize - radius).clamp(0, w - 1);
                sum += weight * image.data[(y * w + xx) as usize];
            }
            horizontal[(y * w + x) as usize] = sum;
        }
    }
    let mut out = vec![0.0; image.data.len()];
    for y in 0..h {
        for x in 0..w {
            let mut sum = 0.0;
            for (k, weight) in kernel.iter().enumerate() {
                let yy = (y + k as isize - radius).clamp(0, h - 1);
                sum += weight * horizontal[(yy * w + x) as usize];
            }
            out[(y * w + x) as usize] = sum;
        }
    }
    FloatImage { width: image.width, height: image.height, data: out }
}

/// Finds the board's `cols × rows` inner corners in `image`, in the order of
/// [`Checkerboard::object_points`]. `view` only labels the error.
pub fn detect_corners(
    view: usize,
    image: &GrayImage,
    board: &Checkerboard,
    settings: &DetectorSettings,
) -> Result<Vec<Point2<f64>>> {
    board.validate()?;
    let not_found = |reason: String| CalibError::BoardNotFound { view, reason };
    if image.width < 16 || image.height < 16 || image.pixels.len() != image.width * image.height {
        return Err(not_found(format!(
            "the image is {}×{} px with {} pixels",
            image.width,
            image.height,
            image.pixels.len()
        )));
    }
    let raw = FloatImage {
        width: image.width,
        height: image.height,
        data: image.pixels.iter().map(|&p| f64::from(p)).collect(),
    };
    let blurred = gaussian_blur(&raw, settings.blur_sigma_px);
    let candidates = saddle_candidates(&blurred, settings);
    let needed = board.cols * board.rows;
    // The ring test on the lightly smoothed image: four alternating sectors, point-symmetric.
    let smooth = gaussian_blur(&raw, 0.7);
    let corners: Vec<Point2<f64>> = candidates
        .into_iter()
        .filter(|p| is_x_junction(&smooth, *p, settings.ring_radius_px))
        .filter_map(|p| refine_subpixel(&raw, p, settings.subpixel_half_window_px))
        .collect();
    let corners = deduplicate(corners, 2.0);
    if corners.len() < needed {
        return Err(not_found(format!(
            "found {} X-corners, a {}×{} board has {needed}",
            corners.len(),
            board.cols,
            board.rows
        )));
    }
    order_grid(&corners, board, &blurred).ok_or_else(|| {
        not_found(format!("{} X-corners found but no {}×{} grid among them", corners.len(), board.cols, board.rows))
    })
}

/// Local maxima of the saddle response Ixy² − Ixx·Iyy (positive only at saddle points), each
/// moved to the stationary point of its quadratic (Taylor) model.
fn saddle_candidates(blurred: &FloatImage, settings: &DetectorSettings) -> Vec<Point2<f64>> {
    let (w, h) = (blurred.width, blurred.height);
    let mut response = vec![0.0; w * h];
    let mut strongest = 0.0_f64;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let c = blurred.at(x, y);
            let ixx = blurred.at(x + 1, y) - 2.0 * c + blurred.at(x - 1, y);
            let iyy = blurred.at(x, y + 1) - 2.0 * c + blurred.at(x, y - 1);
            let ixy = (blurred.at(x + 1, y + 1) - blurred.at(x + 1, y - 1) - blurred.at(x - 1, y + 1)
                + blurred.at(x - 1, y - 1))
                / 4.0;
            let s = ixy * ixy - ixx * iyy;
            response[y * w + x] = s;
            strongest = strongest.max(s);
        }
    }
    let threshold = settings.relative_threshold * strongest;
    let r = settings.nms_radius_px.max(1);
    let border = r.max(6);
    let mut out = Vec::new();
    if strongest <= 0.0 || w <= 2 * border || h <= 2 * border {
        return out;
    }
    for y in border..h - border {
        for x in border..w - border {
            let s = response[y * w + x];
            if s <= threshold {
                continue;
            }
            // Strict maximum over earlier neighbours, ≥ over later ones: one winner per plateau.
            let mut is_max = true;
            'scan: for yy in y - r..=y + r {
                for xx in x - r..=x + r {
                    let other = response[yy * w + xx];
                    let earlier = (yy, xx) < (y, x);
                    if (earlier && other >= s) || (!earlier && other > s) {
                        is_max = false;
                        break 'scan;
                    }
                }
            }
            if !is_max {
                continue;
            }
            let gx = (blurred.at(x + 1, y) - blurred.at(x - 1, y)) / 2.0;
            let gy = (blurred.at(x, y + 1) - blurred.at(x, y - 1)) / 2.0;
            let c = blurred.at(x, y);
            let hxx = blurred.at(x + 1, y) - 2.0 * c + blurred.at(x - 1, y);
            let hyy = blurred.at(x, y + 1) - 2.0 * c + blurred.at(x, y - 1);
            let hxy = (blurred.at(x + 1, y + 1) - blurred.at(x + 1, y - 1) - blurred.at(x - 1, y + 1)
                + blurred.at(x - 1, y - 1))
                / 4.0;
            let offset = Matrix2::new(hxx, hxy, hxy, hyy)
                .try_inverse()
                .map(|inverse| -(inverse * Vector2::new(gx, gy)))
                .filter(|o| o.x.abs() <= 1.0 && o.y.abs() <= 1.0)
                .unwrap_or_else(Vector2::zeros);
            out.push(Point2::new(x as f64 + offset.x, y as f64 + offset.y));
        }
    }
    out
}

/// An X-junction shows, on a small ring around it, four sectors alternating dark and bright,
/// and is point-symmetric (opposite samples agree). Edges, L-corners of the board's outline and
/// noise fail one or the other.
fn is_x_junction(image: &FloatImage, p: Point2<f64>, radius: f64) -> bool {
    const SAMPLES: usize = 32;
    let values: Vec<f64> = (0..SAMPLES)
        .map(|k| {
            let angle = std::f64::consts::TAU * k as f64 / SAMPLES as f64;
            image.sample(p.x + radius * angle.cos(), p.y + radius * angle.sin())
        })
        .collect();
    let (min, max) = values.iter().fold((f64::MAX, f64::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    if max - min < 40.0 {
        return false;
    }
    let middle = (max + min) / 2.0;
    let bright: Vec<bool> = values.iter().map(|&v| v > middle).collect();
    let transitions = (0..SAMPLES).filter(|&k| bright[k] != bright[(k + 1) % SAMPLES]).count();
    let symmetric = (0..SAMPLES / 2).filter(|&k| bright[k] == bright[k + SAMPLES / 2]).count();
    transitions == 4 && symmetric * 8 >= (SAMPLES / 2) * 7
}

/// Sub-pixel corner position (Bouguet's method, as OpenCV's `cornerSubPix`): at the true corner
/// q every gradient g at p in the window is orthogonal to p − q, so q solves
/// Σ w·g gᵀ · q = Σ w·g gᵀ · p; iterated with the window re-centred on q.
fn refine_subpixel(image: &FloatImage, start: Point2<f64>, half_window: usize) -> Option<Point2<f64>> {
    let half = half_window as isize;
    let mut q = start.coords;
    let inv_win2 = 1.0 / (half_window * half_window) as f64;
    for _ in 0..40 {
        let mut g_sum = Matrix2::zeros();
        let mut b = Vector2::zeros();
        for dy in -half..=half {
            for dx in -half..=half {
                let p = q + Vector2::new(dx as f64, dy as f64);
                let gx = (image.sample(p.x + 1.0, p.y) - image.sample(p.x - 1.0, p.y)) / 2.0;
                let gy = (image.sample(p.x, p.y + 1.0) - image.sample(p.x, p.y - 1.0)) / 2.0;
                let weight = (-((dx * dx + dy * dy) as f64) * inv_win2).exp();
                let g = Vector2::new(gx, gy);
                let ggt = g * g.transpose() * weight;
                g_sum += ggt;
                b += ggt * p;
            }
        }
        let next = g_sum.try_inverse()? * b;
        let step = (next - q).norm();
        q = next;
        if (q - start.coords).norm() > half_window as f64 {
            return None;
        }
        if step < 1e-4 {
            break;
        }
    }
    let inside = q.x >= 1.0 && q.y >= 1.0 && q.x <= (image.width - 2) as f64 && q.y <= (image.height - 2) as f64;
    inside.then_some(Point2::from(q))
}

/// Drops corners within `radius` px of an earlier one (two maxima on one junction).
fn deduplicate(corners: Vec<Point2<f64>>, radius: f64) -> Vec<Point2<f64>> {
    let mut kept: Vec<Point2<f64>> = Vec::with_capacity(corners.len());
    for c in corners {
        if kept.iter().all(|k| (k - c).norm() > radius) {
            kept.push(c);
        }
    }
    kept
}

/// Convex hull (Andrew's monotone chain), in order around the hull.
fn convex_hull(points: &[Point2<f64>]) -> Vec<Point2<f64>> {
    let mut sorted: Vec<Point2<f64>> = points.to_vec();
    sorted.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>| (a - o).perp(&(b - o));
    let mut hull: Vec<Point2<f64>> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point2<f64>>> =
            if pass == 0 { Box::new(sorted.iter()) } else { Box::new(sorted.iter().rev()) };
        for p in iter {
            while hull.len() >= start + 2 && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0 {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    }
    hull
}

/// The four hull vertices spanning the largest quadrilateral: the grid's outer corners (lens
/// distortion bends the outline's edges but not which points are extreme).
fn outer_corners(hull: &[Point2<f64>]) -> Option<[Point2<f64>; 4]> {
    let n = hull.len();
    if n < 4 {
        return None;
    }
    let area = |q: [Point2<f64>; 4]| ((q[2] - q[0]).perp(&(q[3] - q[1]))).abs() / 2.0;
    let mut best: Option<([Point2<f64>; 4], f64)> = None;
    for a in 0..n {
        for b in a + 1..n {
            for c in b + 1..n {
                for d in c + 1..n {
                    let q = [hull[a], hull[b], hull[c], hull[d]];
                    let s = area(q);
                    if best.is_none_or(|(_, best_area)| s > best_area) {
                        best = Some((q, s));
                    }
                }
            }
        }
    }
    best.map(|(q, _)| q)
}

/// Orders the corners into the board's grid. Of the eight ways to map the outline's corners to
/// grid corners, the board's front side leaves the ones with the right handedness; matching
/// every grid point to a detection leaves the 0° and 180° ones; the black square outside inner
/// corner (0, 0) picks between them.
fn order_grid(corners: &[Point2<f64>], board: &Checkerboard, blurred: &FloatImage) -> Option<Vec<Point2<f64>>> {
    let hull = convex_hull(corners);
    // Bound the brute-force quadrilateral search.
    if hull.len() > 60 {
        return None;
    }
    let quad = outer_corners(&hull)?;
    let (cols, rows) = (board.cols, board.rows);
    let grid_corners = [
        Point2::new(0.0, 0.0),
        Point2::new((cols - 1) as f64, 0.0),
        Point2::new((cols - 1) as f64, (rows - 1) as f64),
        Point2::new(0.0, (rows - 1) as f64),
    ];
    let grid: Vec<Point2<f64>> =
        (0..rows).flat_map(|j| (0..cols).map(move |i| Point2::new(i as f64, j as f64))).collect();
    let mut best: Option<(Vec<Point2<f64>>, f64)> = None;
    for start in 0..4 {
        for reverse in [false, true] {
            let pick = |k: usize| if reverse { quad[(start + 4 - k) % 4] } else { quad[(start + k) % 4] };
            let image_corners = [pick(0), pick(1), pick(2), pick(3)];
            // Board x → image right, board y → image down when seen from the front.
            if (image_corners[1] - image_corners[0]).perp(&(image_corners[3] - image_corners[0])) <= 0.0 {
                continue;
            }
            let Some(mut h) = fit_homography(&grid_corners, &image_corners) else { continue };
            let mut matched = None;
            for _round in 0..3 {
                let Some(found) = match_grid(&h, &grid, corners) else { break };
                let Some(refit) = fit_homography(&grid, &found) else { break };
                h = refit;
                matched = Some(found);
            }
            let Some(found) = matched else { continue };
            // Darkness outside corner (0, 0) minus outside corner (cols−1, rows−1): negative when
            // the assignment is the right way round.
            let outside_first = apply(&h, Point2::new(-0.5, -0.5));
            let outside_last = apply(&h, Point2::new(cols as f64 - 0.5, rows as f64 - 0.5));
            let contrast =
                blurred.sample(outside_first.x, outside_first.y) - blurred.sample(outside_last.x, outside_last.y);
            if best.as_ref().is_none_or(|(_, c)| contrast < *c) {
                best = Some((found, contrast));
            }
        }
    }
    best.filter(|(_, contrast)| *contrast < 0.0).map(|(found, _)| found)
}

/// Matches every grid point, predicted through `h`, to its nearest detection within 0.35 of the
/// local grid spacing; `None` unless all match, each to a different detection.
fn match_grid(h: &nalgebra::Matrix3<f64>, grid: &[Point2<f64>], corners: &[Point2<f64>]) -> Option<Vec<Point2<f64>>> {
    let mut used = vec![false; corners.len()];
    let mut found = Vec::with_capacity(grid.len());
    for g in grid {
        let p = apply(h, *g);
        let spacing = [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)]
            .iter()
            .map(|(dx, dy)| (apply(h, Point2::new(g.x + dx, g.y + dy)) - p).norm())
            .fold(f64::MAX, f64::min);
        let (index, distance) =
            corners.iter().enumerate().map(|(k, c)| (k, (c - p).norm())).min_by(|a, b| a.1.total_cmp(&b.1))?;
        if distance > 0.35 * spacing || used[index] {
            return None;
        }
        used[index] = true;
        found.push(corners[index]);
    }
    Some(found)
}
