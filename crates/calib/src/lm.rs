//! Levenberg–Marquardt for small dense least-squares problems, with a central-difference
//! Jacobian and Marquardt's scaling by diag(JᵀJ) (so focal lengths in hundreds of pixels and
//! distortion coefficients near 0.1 share one damping), and Nielsen's damping update
//! (Madsen, Nielsen & Tingleff, "Methods for non-linear least squares problems", 2004, §3.2).

use nalgebra::{DMatrix, DVector};

/// Stopping rules.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LmSettings {
    pub max_iterations: usize,
    /// Relative step size at which the solver stops.
    pub step_tolerance: f64,
}

impl Default for LmSettings {
    fn default() -> LmSettings {
        LmSettings { max_iterations: 100, step_tolerance: 1e-12 }
    }
}

/// Result of a solve.
#[derive(Clone, Debug)]
pub(crate) struct LmOutcome {
    pub x: DVector<f64>,
    pub residuals: DVector<f64>,
    pub iterations: usize,
}

fn jacobian(f: &impl Fn(&DVector<f64>) -> DVector<f64>, x: &DVector<f64>, m: usize) -> DMatrix<f64> {
    let mut j = DMatrix::zeros(m, x.len());
    let mut probe = x.clone();
    for c in 0..x.len() {
        let step = 1e-6 * (1.0 + x[c].abs());
        probe[c] = x[c] + step;
        let plus = f(&probe);
        probe[c] = x[c] - step;
        let minus = f(&probe);
        probe[c] = x[c];
        j.set_column(c, &((plus - minus) / (2.0 * step)));
    }
    j
}

/// Minimizes ½‖f(x)‖² from `x0`.
pub(crate) fn minimize(f: impl Fn(&DVector<f64>) -> DVector<f64>, x0: DVector<f64>, settings: LmSettings) -> LmOutcome {
    let mut x = x0;
    let mut r = f(&x);
    let m = r.len();
    let mut cost = r.norm_squared();
    let mut j = jacobian(&f, &x, m);
    let mut a = j.transpose() * &j;
    let mut g = j.transpose() * &r;
    let mut mu = 1e-3;
    let mut nu = 2.0;
    let mut iterations = 0;
    while iterations < settings.max_iterations {
        iterations += 1;
        let diag: DVector<f64> = a.diagonal().map(|d| d.max(1e-12));
        let mut damped = a.clone();
        for k in 0..x.len() {
            damped[(k, k)] += mu * diag[k];
        }
        let Some(cholesky) = damped.cholesky() else {
            mu *= nu;
            nu *= 2.0;
            continue;
        };
        let delta = cholesky.solve(&(-&g));
        if delta.norm() <= settings.step_tolerance * (x.norm() + settings.step_tolerance) {
            break;
        }
        let x_new = &x + &delta;
        let r_new = f(&x_new);
        let cost_new = r_new.norm_squared();
        // Gain ratio: actual over predicted decrease of the cost.
        let predicted = delta.dot(&(diag.component_mul(&delta) * mu - &g));
        let rho = if predicted > 0.0 { (cost - cost_new) / predicted } else { -1.0 };
        if rho > 0.0 && cost_new.is_finite() {
            x = x_new;
            r = r_new;
            let improvement = cost - cost_new;
            cost = cost_new;
            mu *= (1.0_f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
            nu = 2.0;
            if improvement <= 1e-30 + 1e-20 * cost {
                break;
            }
            j = jacobian(&f, &x, m);
            a = j.transpose() * &j;
            g = j.transpose() * &r;
        } else {
            mu *= nu;
            nu *= 2.0;
            if mu > 1e30 {
                break;
            }
        }
    }
    LmOutcome { x, residuals: r, iterations }
}
