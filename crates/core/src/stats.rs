//! Order statistics of measured samples — benchmark rounds, planning times, feature columns —
//! one definition each, so that every crate's "median" means the same thing.
//!
//! ```
//! use ferrobot_core::stats::{median, quantile, quantile_nearest};
//!
//! let rounds_ms = [4.0, 1.0, 3.0, 2.0];
//! assert_eq!(median(&rounds_ms), Some(2.5)); // the mean of the middle two
//! assert_eq!(quantile(&rounds_ms, 0.25), Some(1.75)); // linear between 1 and 2
//! assert_eq!(quantile_nearest(&rounds_ms, 0.5), Some(3.0)); // a value that was measured
//! assert_eq!(median(&[]), None);
//! ```

/// The values sorted ascending; NaNs sort last (IEEE total order, so no comparison panics).
fn sorted(values: &[f64]) -> Vec<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v
}

/// The median: the middle value, or the mean of the middle two for an even count. `None` for
/// no values.
pub fn median(values: &[f64]) -> Option<f64> {
    let v = sorted(values);
    let n = v.len();
    (n > 0).then(|| if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 })
}

/// The `q`-quantile (`q` clamped to 0–1) interpolated linearly between the two nearest sorted
/// values — NumPy's default `linear` method. `None` for no values.
pub fn quantile(values: &[f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let s = sorted(values);
    let pos = q.clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    Some(s[lo] + (s[hi] - s[lo]) * (pos - lo as f64))
}

/// The `q`-quantile (`q` clamped to 0–1) as a measured value: the sorted value at index
/// round((n − 1)·q), halves rounded up. For `q` = 0.5 that is the middle value, or the upper of
/// the middle two. `None` for no values.
pub fn quantile_nearest(values: &[f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let s = sorted(values);
    let index = ((s.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    Some(s[index])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_averages_the_middle_two_and_ignores_order() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[1.0, 10.0]), Some(5.5));
        assert_eq!(median(&[7.0]), Some(7.0));
        assert_eq!(median(&[]), None);
        // NaN sorts last instead of panicking.
        assert_eq!(median(&[f64::NAN, 1.0, 2.0]), Some(2.0));
    }

    #[test]
    fn quantiles_interpolate_or_pick_a_sample() {
        let v = [10.0, 0.0, 30.0, 20.0];
        assert_eq!(quantile(&v, 0.0), Some(0.0));
        assert_eq!(quantile(&v, 1.0), Some(30.0));
        assert_eq!(quantile(&v, 0.5), Some(15.0));
        assert_eq!(quantile(&v, 2.0), Some(30.0));
        assert_eq!(quantile_nearest(&v, 0.5), Some(20.0));
        assert_eq!(quantile_nearest(&v, 0.95), Some(30.0));
        assert_eq!(quantile_nearest(&[1.0, 2.0], 0.5), Some(2.0));
        assert_eq!(quantile(&[], 0.5), None);
        assert_eq!(quantile_nearest(&[], 0.5), None);
    }
}
