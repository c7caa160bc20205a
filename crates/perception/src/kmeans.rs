//! k-means with feature scaling, for operating modes and anomaly scores of telemetry.

use crate::error::{PerceptionError, Result};
use rand::Rng;
use serde::Serialize;

/// Per-feature standardization (zero mean, unit variance) learned from data.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Scaler {
    /// Feature means.
    pub mean: Vec<f64>,
    /// Feature standard deviations (1 where a feature is constant, so it passes through).
    pub std: Vec<f64>,
}

impl Scaler {
    /// Learns the scaling of `rows` (all of one width, at least one row).
    pub fn fit(rows: &[Vec<f64>]) -> Result<Self> {
        let dim = check_rows(rows, 1)?;
        let n = rows.len() as f64;
        let mean: Vec<f64> = (0..dim).map(|j| rows.iter().map(|r| r[j]).sum::<f64>() / n).collect();
        let std = (0..dim)
            .map(|j| {
                let v = rows.iter().map(|r| (r[j] - mean[j]).powi(2)).sum::<f64>() / n;
                if v > 0.0 { v.sqrt() } else { 1.0 }
            })
            .collect();
        Ok(Self { mean, std })
    }

    /// The scaled copy of `row`.
    pub fn transform(&self, row: &[f64]) -> Vec<f64> {
        row.iter().zip(self.mean.iter().zip(&self.std)).map(|(x, (m, s))| (x - m) / s).collect()
    }
}

fn check_rows(rows: &[Vec<f64>], needed: usize) -> Result<usize> {
    if rows.len() < needed {
        return Err(PerceptionError::TooFewPoints { what: "k-means", needed, got: rows.len() });
    }
    let dim = rows[0].len();
    if dim == 0 || rows.iter().any(|r| r.len() != dim || r.iter().any(|x| !x.is_finite())) {
        return Err(PerceptionError::Degenerate {
            what: "k-means",
            reason: "rows must be non-empty, of one width, finite",
        });
    }
    Ok(dim)
}

fn d2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum()
}

/// A k-means model on standardized features.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KMeans {
    /// The scaling applied before clustering.
    pub scaler: Scaler,
    /// Cluster centres in scaled units.
    pub centers: Vec<Vec<f64>>,
    /// Cluster of every training row.
    pub assignments: Vec<usize>,
    /// Sum of squared scaled distances to the assigned centres.
    pub inertia: f64,
}

impl KMeans {
    /// Lloyd's algorithm from a k-means++ start, on standardized rows, until assignments stop
    /// changing or `max_iter` passes. Deterministic for a given `seed`.
    pub fn fit(rows: &[Vec<f64>], k: usize, max_iter: usize, seed: u64) -> Result<Self> {
        if k == 0 {
            return Err(PerceptionError::InvalidParameter { field: "k", value: 0.0, reason: "must be ≥ 1" });
        }
        check_rows(rows, k)?;
        let scaler = Scaler::fit(rows)?;
        let x: Vec<Vec<f64>> = rows.iter().map(|r| scaler.transform(r)).collect();
        let mut rng = ferrobot_core::seeded_rng(seed);
        // k-means++: each next centre drawn with probability ∝ squared distance to the nearest.
        let mut centers = vec![x[rng.random_range(0..x.len())].clone()];
        while centers.len() < k {
            let w: Vec<f64> = x.iter().map(|p| centers.iter().map(|c| d2(p, c)).fold(f64::MAX, f64::min)).collect();
            let total: f64 = w.iter().sum();
            let pick = if total <= 0.0 {
                rng.random_range(0..x.len())
            } else {
                let mut t = rng.random_range(0.0..total);
                w.iter()
                    .position(|&wi| {
                        t -= wi;
                        t < 0.0
                    })
                    .unwrap_or(x.len() - 1)
            };
            centers.push(x[pick].clone());
        }
        let nearest = |p: &[f64], centers: &[Vec<f64>]| -> usize {
            (0..centers.len()).min_by(|&a, &b| d2(p, &centers[a]).total_cmp(&d2(p, &centers[b]))).unwrap_or(0)
        };
        let mut assignments: Vec<usize> = x.iter().map(|p| nearest(p, &centers)).collect();
        for _ in 0..max_iter {
            for (c, centre) in centers.iter_mut().enumerate() {
                let members: Vec<&Vec<f64>> =
                    x.iter().zip(&assignments).filter(|(_, a)| **a == c).map(|(p, _)| p).collect();
                // An emptied cluster keeps its centre rather than becoming NaN.
                if !members.is_empty() {
                    for (j, v) in centre.iter_mut().enumerate() {
                        *v = members.iter().map(|m| m[j]).sum::<f64>() / members.len() as f64;
                    }
                }
            }
            let next: Vec<usize> = x.iter().map(|p| nearest(p, &centers)).collect();
            if next == assignments {
                break;
            }
            assignments = next;
        }
        let inertia = x.iter().zip(&assignments).map(|(p, &a)| d2(p, &centers[a])).sum();
        Ok(Self { scaler, centers, assignments, inertia })
    }

    /// The best of `restarts` runs of [`KMeans::fit`] (lowest inertia; the earliest on ties),
    /// run `r` seeded from stream `r` of `seed` — scikit-learn's `n_init`, which guards against
    /// a k-means++ start that merges two modes.
    pub fn fit_restarts(rows: &[Vec<f64>], k: usize, max_iter: usize, restarts: usize, seed: u64) -> Result<Self> {
        let mut best = Self::fit(rows, k, max_iter, seed)?;
        for r in 1..restarts {
            let run_seed = ferrobot_core::seeded_stream(seed, r as u64).random::<u64>();
            let model = Self::fit(rows, k, max_iter, run_seed)?;
            if model.inertia < best.inertia {
                best = model;
            }
        }
        Ok(best)
    }

    /// The nearest cluster of `row` (raw units) and its distance to that centre in scaled units:
    /// the anomaly score.
    pub fn predict(&self, row: &[f64]) -> (usize, f64) {
        let p = self.scaler.transform(row);
        self.centers
            .iter()
            .enumerate()
            .map(|(i, c)| (i, d2(&p, c).sqrt()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, f64::INFINITY))
    }
}
