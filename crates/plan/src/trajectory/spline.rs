use super::PlanError;
use super::profile::{State1, finite};

/// A C² cubic spline `y(t)` through waypoints `(tᵢ, yᵢ)`, natural (zero second derivative at both
/// ends) or clamped (given end velocities). Stored as second derivatives at the knots.
#[derive(Clone, Debug, PartialEq)]
pub struct CubicSpline {
    times: Vec<f64>,
    values: Vec<f64>,
    second_derivatives: Vec<f64>,
}

impl CubicSpline {
    /// Natural cubic spline: `y'' = 0` at both ends.
    pub fn natural(times: &[f64], values: &[f64]) -> Result<Self, PlanError> {
        Self::build(times, values, None)
    }

    /// Clamped cubic spline: `y'(t₀) = start_velocity`, `y'(tₙ) = end_velocity`.
    pub fn clamped(times: &[f64], values: &[f64], start_velocity: f64, end_velocity: f64) -> Result<Self, PlanError> {
        finite("start_velocity", start_velocity)?;
        finite("end_velocity", end_velocity)?;
        Self::build(times, values, Some((start_velocity, end_velocity)))
    }

    fn build(times: &[f64], values: &[f64], clamp: Option<(f64, f64)>) -> Result<Self, PlanError> {
        if times.len() != values.len() || times.len() < 2 {
            return Err(PlanError::BadShape {
                reason: format!(
                    "a spline needs ≥ 2 points and as many times as values ({} vs {})",
                    times.len(),
                    values.len()
                ),
            });
        }
        for (i, (&t, &y)) in times.iter().zip(values).enumerate() {
            finite("time", t)?;
            finite("value", y)?;
            if i > 0 && t <= times[i - 1] {
                return Err(PlanError::BadShape { reason: format!("times must increase strictly (index {i}: {t})") });
            }
        }
        let n = times.len();
        let h: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        let slope: Vec<f64> = (0..n - 1).map(|i| (values[i + 1] - values[i]) / h[i]).collect();
        // Tridiagonal system for the knot second derivatives M (moment form, e.g. Burden & Faires §3.5).
        let (mut lower, mut diag, mut upper, mut rhs) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        match clamp {
            None => {
                diag[0] = 1.0;
                diag[n - 1] = 1.0;
            }
            Some((v0, vn)) => {
                diag[0] = 2.0 * h[0];
                upper[0] = h[0];
                rhs[0] = 6.0 * (slope[0] - v0);
                lower[n - 1] = h[n - 2];
                diag[n - 1] = 2.0 * h[n - 2];
                rhs[n - 1] = 6.0 * (vn - slope[n - 2]);
            }
        }
        for i in 1..n - 1 {
            lower[i] = h[i - 1];
            diag[i] = 2.0 * (h[i - 1] + h[i]);
            upper[i] = h[i];
            rhs[i] = 6.0 * (slope[i] - slope[i - 1]);
        }
        // Thomas algorithm: the system is strictly diagonally dominant, so no pivoting is needed.
        for i in 1..n {
            let m = lower[i] / diag[i - 1];
            diag[i] -= m * upper[i - 1];
            rhs[i] -= m * rhs[i - 1];
        }
        let mut second = vec![0.0; n];
        second[n - 1] = rhs[n - 1] / diag[n - 1];
        for i in (0..n - 1).rev() {
            second[i] = (rhs[i] - upper[i] * second[i + 1]) / diag[i];
        }
        Ok(Self { times: times.to_vec(), values: values.to_vec(), second_derivatives: second })
    }

    /// Duration from the first to the last knot (s).
    pub fn duration(&self) -> f64 {
        self.times[self.times.len() - 1] - self.times[0]
    }

    /// Value, first and second derivative at `t_s` (clamped to the knot range).
    pub fn sample(&self, t_s: f64) -> State1 {
        let n = self.times.len();
        let t = t_s.clamp(self.times[0], self.times[n - 1]);
        let i = self.times.partition_point(|&k| k <= t).saturating_sub(1).min(n - 2);
        let (t0, t1) = (self.times[i], self.times[i + 1]);
        let (y0, y1) = (self.values[i], self.values[i + 1]);
        let (m0, m1) = (self.second_derivatives[i], self.second_derivatives[i + 1]);
        let h = t1 - t0;
        let (a, b) = (t1 - t, t - t0);
        let c0 = y0 / h - m0 * h / 6.0;
        let c1 = y1 / h - m1 * h / 6.0;
        State1 {
            position: m0 * a * a * a / (6.0 * h) + m1 * b * b * b / (6.0 * h) + c0 * a + c1 * b,
            velocity: -m0 * a * a / (2.0 * h) + m1 * b * b / (2.0 * h) - c0 + c1,
            acceleration: (m0 * a + m1 * b) / h,
        }
    }
}

/// A quintic polynomial from one state to another in a given time: position, velocity and
/// acceleration match at both ends (minimum-jerk when the boundary velocities and accelerations
/// are zero).
#[derive(Clone, Debug, PartialEq)]
pub struct QuinticPolynomial {
    coefficients: [f64; 6],
    duration: f64,
    end: State1,
}

impl QuinticPolynomial {
    /// The quintic from `start` to `end` over `duration_s` seconds.
    pub fn new(start: State1, end: State1, duration_s: f64) -> Result<Self, PlanError> {
        for (field, v) in [
            ("start.position", start.position),
            ("start.velocity", start.velocity),
            ("start.acceleration", start.acceleration),
            ("end.position", end.position),
            ("end.velocity", end.velocity),
            ("end.acceleration", end.acceleration),
        ] {
            finite(field, v)?;
        }
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(PlanError::InvalidValue {
                field: "duration_s",
                reason: "must be finite and positive",
                value: duration_s,
            });
        }
        let (p0, v0, a0) = (start.position, start.velocity, start.acceleration);
        let (p1, v1, a1) = (end.position, end.velocity, end.acceleration);
        let (t, h) = (duration_s, p1 - p0);
        // Closed-form solution of the 3×3 boundary system for c3, c4, c5.
        let c3 = (20.0 * h - (8.0 * v1 + 12.0 * v0) * t - (3.0 * a0 - a1) * t * t) / (2.0 * t.powi(3));
        let c4 = (-30.0 * h + (14.0 * v1 + 16.0 * v0) * t + (3.0 * a0 - 2.0 * a1) * t * t) / (2.0 * t.powi(4));
        let c5 = (12.0 * h - 6.0 * (v1 + v0) * t + (a1 - a0) * t * t) / (2.0 * t.powi(5));
        Ok(Self { coefficients: [p0, v0, a0 / 2.0, c3, c4, c5], duration: t, end })
    }

    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// State at `t_s`, clamped to `[0, duration]`; exactly the end state from `duration` on.
    pub fn sample(&self, t_s: f64) -> State1 {
        if t_s.is_nan() || t_s >= self.duration {
            return self.end;
        }
        let t = t_s.max(0.0);
        let c = &self.coefficients;
        State1 {
            position: c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5])))),
            velocity: c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5]))),
            acceleration: 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5])),
        }
    }
}
