//! Arc-length queries on a path of poses (headings ignored).
use ferrobot_core::Pose2;

/// Total length (m).
pub(crate) fn length(path: &[Pose2]) -> f64 {
    path.windows(2).map(|w| w[0].distance(&w[1])).sum()
}

/// Arc length of the point of `path` closest to `(x, y)`, and the distance to it (m).
/// Needs a non-empty path.
pub(crate) fn project(path: &[Pose2], x: f64, y: f64) -> (f64, f64) {
    let mut best = (0.0, (path[0].x - x).hypot(path[0].y - y));
    let mut start_s = 0.0;
    for w in path.windows(2) {
        let (ax, ay, bx, by) = (w[0].x, w[0].y, w[1].x, w[1].y);
        let (dx, dy) = (bx - ax, by - ay);
        let len2 = dx * dx + dy * dy;
        let len = len2.sqrt();
        let u = if len2 > 0.0 { (((x - ax) * dx + (y - ay) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
        let d = (ax + u * dx - x).hypot(ay + u * dy - y);
        if d < best.1 {
            best = (start_s + u * len, d);
        }
        start_s += len;
    }
    best
}

/// The point at arc length `s` (clamped to the path's ends). Needs a non-empty path.
pub(crate) fn point_at(path: &[Pose2], s: f64) -> (f64, f64) {
    let mut remaining = s.max(0.0);
    for w in path.windows(2) {
        let len = w[0].distance(&w[1]);
        if remaining <= len && len > 0.0 {
            let u = remaining / len;
            return (w[0].x + u * (w[1].x - w[0].x), w[0].y + u * (w[1].y - w[0].y));
        }
        remaining -= len;
    }
    let last = path[path.len() - 1];
    (last.x, last.y)
}
