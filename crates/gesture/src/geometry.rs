//! The few vector operations the features need, on `[f64; 3]`.

pub(crate) type V3 = [f64; 3];

pub(crate) fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub(crate) fn scale(a: V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}

pub(crate) fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

pub(crate) fn distance(a: V3, b: V3) -> f64 {
    norm(sub(a, b))
}

/// The angle between two vectors (rad, 0..π); 0 for a zero vector (no direction to bend from).
pub(crate) fn angle(a: V3, b: V3) -> f64 {
    let n = norm(a) * norm(b);
    if n <= f64::MIN_POSITIVE {
        return 0.0;
    }
    (dot(a, b) / n).clamp(-1.0, 1.0).acos()
}

/// 0 at `zero`, 1 at `one`, linear between, clamped; `zero` may lie above `one`.
pub(crate) fn ramp(x: f64, zero: f64, one: f64) -> f64 {
    ((x - zero) / (one - zero)).clamp(0.0, 1.0)
}
