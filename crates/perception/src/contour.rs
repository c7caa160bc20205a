//! Contour tracing of labelled components and Ramer–Douglas–Peucker polygon approximation.

use crate::binary::Labels;
use crate::error::{Result, check_positive};

/// The 8 neighbour steps, clockwise on screen (y grows downwards), starting east.
const DIRS: [(i64, i64); 8] = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)];

fn dir_index(dx: i64, dy: i64) -> usize {
    DIRS.iter().position(|&d| d == (dx, dy)).unwrap_or(0)
}

/// The outer boundary of component `label` as a closed chain of pixel positions (column, row),
/// clockwise on screen, starting at its first pixel in raster order, found by Moore-neighbour
/// tracing. Empty when the label has no pixels.
pub fn trace_contour(labels: &Labels, label: u32) -> Vec<[i64; 2]> {
    let (w, h) = (labels.width as i64, labels.height as i64);
    let inside = |x: i64, y: i64| x >= 0 && y >= 0 && x < w && y < h && labels.labels[(y * w + x) as usize] == label;
    let Some(first) = labels.labels.iter().position(|&l| l == label) else {
        return Vec::new();
    };
    let start = [first as i64 % w, first as i64 / w];
    let mut contour = vec![start];
    let mut cur = start;
    // The first pixel in raster order has background to its west: backtrack from there.
    let mut back = 4usize;
    let mut first_step: Option<([i64; 2], usize)> = None;
    // A boundary visits each pixel at most 4 times; the cap only guards against a bug looping.
    let cap = 4 * labels.labels.len() + 8;
    for _ in 0..cap {
        let mut next = None;
        for k in 1..=8 {
            let d = (back + k) % 8;
            let (nx, ny) = (cur[0] + DIRS[d].0, cur[1] + DIRS[d].1);
            if inside(nx, ny) {
                // The last background pixel examined becomes the new backtrack, seen from `next`.
                let pd = (back + k - 1) % 8;
                let (bx, by) = (cur[0] + DIRS[pd].0, cur[1] + DIRS[pd].1);
                next = Some(([nx, ny], dir_index(bx - nx, by - ny)));
                break;
            }
        }
        let Some((n, b)) = next else {
            return contour; // an isolated pixel
        };
        // Jacob's stopping criterion: back at the start, about to leave it the way we first did.
        if cur == start {
            match first_step {
                None => first_step = Some((n, b)),
                Some(step) if step == (n, b) => break,
                Some(_) => {}
            }
        }
        cur = n;
        back = b;
        contour.push(cur);
    }
    // The last push is the return to the start, which closes the chain implicitly.
    if contour.len() > 1 && contour.last() == Some(&start) {
        contour.pop();
    }
    contour
}

/// Length of a closed chain (steps of 1 or √2 px).
pub fn chain_length(contour: &[[i64; 2]]) -> f64 {
    if contour.len() < 2 {
        return 0.0;
    }
    (0..contour.len())
        .map(|i| {
            let (a, b) = (contour[i], contour[(i + 1) % contour.len()]);
            (((a[0] - b[0]).pow(2) + (a[1] - b[1]).pow(2)) as f64).sqrt()
        })
        .sum()
}

fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    if len2 <= 0.0 {
        return ((p[0] - a[0]).powi(2) + (p[1] - a[1]).powi(2)).sqrt();
    }
    let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0);
    ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
}

/// Ramer–Douglas–Peucker simplification of an open polyline: keeps both ends and every point
/// farther than `epsilon` from the simplified line. `epsilon` must be finite and > 0.
pub fn rdp(points: &[[f64; 2]], epsilon: f64) -> Result<Vec<[f64; 2]>> {
    check_positive("epsilon", epsilon)?;
    if points.len() < 3 {
        return Ok(points.to_vec());
    }
    let mut keep = vec![false; points.len()];
    keep[0] = true;
    keep[points.len() - 1] = true;
    // An explicit stack instead of recursion: long contours cannot overflow it.
    let mut stack = vec![(0usize, points.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        let (mut best, mut best_d) = (0, 0.0);
        for i in a + 1..b {
            let d = segment_distance(points[i], points[a], points[b]);
            if d > best_d {
                (best, best_d) = (i, d);
            }
        }
        if best_d > epsilon {
            keep[best] = true;
            stack.push((a, best));
            stack.push((best, b));
        }
    }
    Ok(points.iter().zip(&keep).filter(|(_, k)| **k).map(|(p, _)| *p).collect())
}

/// RDP for a closed polygon: splits it at the vertex farthest from the first, simplifies both
/// halves and joins them. Returns the vertices without repeating the first.
pub fn rdp_closed(points: &[[f64; 2]], epsilon: f64) -> Result<Vec<[f64; 2]>> {
    check_positive("epsilon", epsilon)?;
    if points.len() < 4 {
        return Ok(points.to_vec());
    }
    let p0 = points[0];
    let far = (1..points.len())
        .max_by(|&i, &j| {
            let di = (points[i][0] - p0[0]).powi(2) + (points[i][1] - p0[1]).powi(2);
            let dj = (points[j][0] - p0[0]).powi(2) + (points[j][1] - p0[1]).powi(2);
            di.total_cmp(&dj)
        })
        .unwrap_or(1);
    let first = rdp(&points[..=far], epsilon)?;
    let mut second_half: Vec<[f64; 2]> = points[far..].to_vec();
    second_half.push(p0);
    let second = rdp(&second_half, epsilon)?;
    let mut out = first;
    out.extend_from_slice(&second[1..second.len() - 1]);
    Ok(out)
}
