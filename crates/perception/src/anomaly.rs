//! Anomaly detection on joint telemetry: a seeded generator of telemetry windows in the
//! tutorial's three operating modes with injected sensor faults, window features, and four
//! detectors (isolation forest, k-means distance, Mahalanobis distance to the nearest k-means
//! cluster, robust z-score), scored by precision/recall/F1 at a calibrated threshold and ROC-AUC.
//!
//! The generator (documented here, seeded, no files): a window is 20 readings of
//! `[joint_temp (°C), vibration (g), current (A), cycle_time (s)]` from one operating mode drawn
//! with the tutorial's shares 200 : 70 : 30 — normal `N([45, 0.3, 2.1, 1.5], [3, 0.05, 0.2, 0.1])`,
//! degraded `N([65, 0.8, 2.8, 1.7], [4, 0.1, 0.3, 0.15])`, overloaded
//! `N([55, 0.5, 4.5, 2.3], [3, 0.08, 0.4, 0.2])`. The window's operating point is drawn from its
//! mode's law; its readings add independent noise of 0.3 × the mode's spread. A faulty window has
//! one fault on one random channel, sized in that channel's mode spread `s`:
//! spike (one reading ± U(1.5, 4)·s), stuck (every reading equals the first), drift (a linear
//! ramp to ± U(1, 3)·s), noise burst (reading noise × U(2.5, 4)) or offset (± U(2.5, 4)·s bias).

use crate::error::{PerceptionError, Result};
use crate::kmeans::{KMeans, Scaler};
use crate::metrics::{f1_score, roc_auc};
use ferrobot_core::stats::{median, quantile};
use rand::Rng;
use rand::seq::index::sample;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::Serialize;

/// Telemetry channels, in column order.
pub const TELEMETRY_CHANNELS: [&str; 4] = ["joint_temp", "vibration", "current", "cycle_time"];

/// Operating modes of the tutorial's telemetry, in label order.
pub const OPERATING_MODES: [&str; 3] = ["normal", "degraded", "overloaded"];

const MODE_LOC: [[f64; 4]; 3] = [[45.0, 0.3, 2.1, 1.5], [65.0, 0.8, 2.8, 1.7], [55.0, 0.5, 4.5, 2.3]];
const MODE_SCALE: [[f64; 4]; 3] = [[3.0, 0.05, 0.2, 0.1], [4.0, 0.1, 0.3, 0.15], [3.0, 0.08, 0.4, 0.2]];
const MODE_SHARE: [usize; 3] = [200, 70, 30];
const READINGS: usize = 20;

/// A sensor fault injected into a window.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// One reading jumps.
    Spike,
    /// The channel repeats its first reading.
    Stuck,
    /// The channel ramps away over the window.
    Drift,
    /// The channel's reading noise grows.
    NoiseBurst,
    /// The channel reads with a constant bias.
    Offset,
}

/// Every fault kind, in order.
pub const FAULT_KINDS: [FaultKind; 5] =
    [FaultKind::Spike, FaultKind::Stuck, FaultKind::Drift, FaultKind::NoiseBurst, FaultKind::Offset];

/// One telemetry window with its ground truth.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TelemetryWindow {
    /// The readings, one `[joint_temp, vibration, current, cycle_time]` per row.
    pub readings: Vec<[f64; 4]>,
    /// Operating mode (index into [`OPERATING_MODES`]).
    pub mode: usize,
    /// The injected fault and its channel, if any.
    pub fault: Option<(FaultKind, usize)>,
}

fn gauss(rng: &mut impl Rng) -> f64 {
    StandardNormal.sample(rng)
}

fn sign(rng: &mut impl Rng) -> f64 {
    if rng.random_bool(0.5) { 1.0 } else { -1.0 }
}

fn draw_mode(rng: &mut impl Rng) -> usize {
    let total: usize = MODE_SHARE.iter().sum();
    let mut t = rng.random_range(0..total);
    for (m, share) in MODE_SHARE.iter().enumerate() {
        if t < *share {
            return m;
        }
        t -= share;
    }
    0
}

/// `count` windows, each faulty with probability `fault_fraction` (fault kinds equally likely);
/// the same seed gives the same windows.
pub fn telemetry_windows(count: usize, fault_fraction: f64, seed: u64) -> Result<Vec<TelemetryWindow>> {
    if !(0.0..=1.0).contains(&fault_fraction) {
        return Err(PerceptionError::InvalidParameter {
            field: "fault_fraction",
            value: fault_fraction,
            reason: "must be in [0, 1]",
        });
    }
    let mut rng = ferrobot_core::seeded_rng(seed);
    let mut out = Vec::with_capacity(count);
    for _ in 0..count {
        let mode = draw_mode(&mut rng);
        let (loc, scale) = (MODE_LOC[mode], MODE_SCALE[mode]);
        let point: Vec<f64> = (0..4).map(|c| loc[c] + scale[c] * gauss(&mut rng)).collect();
        let fault = if rng.random_bool(fault_fraction) {
            Some((FAULT_KINDS[rng.random_range(0..FAULT_KINDS.len())], rng.random_range(0..4)))
        } else {
            None
        };
        let mut noise_gain = [1.0; 4];
        if let Some((FaultKind::NoiseBurst, c)) = fault {
            noise_gain[c] = rng.random_range(2.5..4.0);
        }
        let mut readings: Vec<[f64; 4]> = (0..READINGS)
            .map(|_| std::array::from_fn(|c| point[c] + 0.3 * scale[c] * noise_gain[c] * gauss(&mut rng)))
            .collect();
        match fault {
            Some((FaultKind::Spike, c)) => {
                let at = rng.random_range(0..READINGS);
                readings[at][c] += sign(&mut rng) * rng.random_range(1.5..4.0) * scale[c];
            }
            Some((FaultKind::Stuck, c)) => {
                let first = readings[0][c];
                readings.iter_mut().for_each(|r| r[c] = first);
            }
            Some((FaultKind::Drift, c)) => {
                let end = sign(&mut rng) * rng.random_range(1.0..3.0) * scale[c];
                for (k, r) in readings.iter_mut().enumerate() {
                    r[c] += end * k as f64 / (READINGS - 1) as f64;
                }
            }
            Some((FaultKind::Offset, c)) => {
                let bias = sign(&mut rng) * rng.random_range(2.5..4.0) * scale[c];
                readings.iter_mut().for_each(|r| r[c] += bias);
            }
            Some((FaultKind::NoiseBurst, _)) | None => {}
        }
        out.push(TelemetryWindow { readings, mode, fault });
    }
    Ok(out)
}

/// The tutorial's per-reading telemetry: 200 normal, 70 degraded and 30 overloaded readings
/// drawn from the modes' laws, with their mode labels.
pub fn tutorial_telemetry(seed: u64) -> (Vec<Vec<f64>>, Vec<usize>) {
    let mut rng = ferrobot_core::seeded_rng(seed);
    let (mut rows, mut modes) = (Vec::new(), Vec::new());
    for (m, &share) in MODE_SHARE.iter().enumerate() {
        for _ in 0..share {
            rows.push((0..4).map(|c| MODE_LOC[m][c] + MODE_SCALE[m][c] * gauss(&mut rng)).collect());
            modes.push(m);
        }
    }
    (rows, modes)
}

/// Names of [`window_features`]' columns.
pub const WINDOW_FEATURES: [&str; 8] = [
    "joint_temp_mean",
    "vibration_mean",
    "current_mean",
    "cycle_time_mean",
    "joint_temp_std",
    "vibration_std",
    "current_std",
    "cycle_time_std",
];

/// Per-channel mean, then per-channel standard deviation, of a window's readings.
pub fn window_features(readings: &[[f64; 4]]) -> Vec<f64> {
    let n = readings.len().max(1) as f64;
    let mean: Vec<f64> = (0..4).map(|c| readings.iter().map(|r| r[c]).sum::<f64>() / n).collect();
    let std: Vec<f64> =
        (0..4).map(|c| (readings.iter().map(|r| (r[c] - mean[c]).powi(2)).sum::<f64>() / n).sqrt()).collect();
    mean.into_iter().chain(std).collect()
}

fn check_rows(rows: &[Vec<f64>], needed: usize, what: &'static str) -> Result<usize> {
    if rows.len() < needed {
        return Err(PerceptionError::TooFewPoints { what, needed, got: rows.len() });
    }
    let d = rows[0].len();
    if d == 0 || rows.iter().any(|r| r.len() != d || r.iter().any(|x| !x.is_finite())) {
        return Err(PerceptionError::Degenerate { what, reason: "rows must be non-empty, of one width, finite" });
    }
    Ok(d)
}

fn check_query(row: &[f64], d: usize, what: &'static str) -> Result<()> {
    if row.len() != d || row.iter().any(|x| !x.is_finite()) {
        return Err(PerceptionError::Degenerate {
            what,
            reason: "query row must be finite and as wide as the training rows",
        });
    }
    Ok(())
}

/// A model that scores how anomalous a row is (higher = more anomalous).
pub trait AnomalyScorer {
    /// The anomaly score of `row`.
    fn score(&self, row: &[f64]) -> Result<f64>;
}

#[derive(Clone, Debug, PartialEq, Serialize)]
enum INode {
    Leaf { size: usize },
    Split { feature: usize, threshold: f64, left: usize, right: usize },
}

/// Average path length of an unsuccessful binary-search-tree search among `n` points, the
/// isolation forest's normalizer `c(n)`.
fn average_path(n: usize) -> f64 {
    match n {
        0 | 1 => 0.0,
        2 => 1.0,
        _ => {
            let m = (n - 1) as f64;
            2.0 * (m.ln() + 0.577_215_664_901_532_9) - 2.0 * m / n as f64
        }
    }
}

/// An isolation forest (Liu, Ting & Zhou 2008): random axis-aligned splits isolate rare points
/// in few steps; the score `2^(−E[h(x)] / c(ψ))` is near 1 for anomalies and below 0.5 for
/// ordinary points.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IsolationForest {
    trees: Vec<Vec<INode>>,
    subsample: usize,
    n_features: usize,
}

impl IsolationForest {
    /// Grows `trees` trees, each on `subsample` rows drawn without replacement (all rows when
    /// fewer), to depth `⌈log₂ subsample⌉`; tree `t` uses stream `t` of `seed`, so the model is the
    /// same for a seed whatever the scheduling.
    pub fn fit(rows: &[Vec<f64>], trees: usize, subsample: usize, seed: u64) -> Result<Self> {
        let d = check_rows(rows, 2, "isolation forest")?;
        if trees == 0 || subsample < 2 {
            return Err(PerceptionError::InvalidParameter {
                field: if trees == 0 { "trees" } else { "subsample" },
                value: if trees == 0 { 0.0 } else { subsample as f64 },
                reason: "needs trees ≥ 1 and subsample ≥ 2",
            });
        }
        let psi = subsample.min(rows.len());
        let limit = (psi as f64).log2().ceil() as usize;
        let trees = (0..trees)
            .into_par_iter()
            .map(|t| {
                let mut rng = ferrobot_core::seeded_stream(seed, t as u64);
                let idx: Vec<usize> = sample(&mut rng, rows.len(), psi).into_vec();
                let mut nodes = Vec::new();
                grow_isolation(rows, idx, 0, limit, d, &mut rng, &mut nodes);
                nodes
            })
            .collect();
        Ok(Self { trees, subsample: psi, n_features: d })
    }
}

fn grow_isolation(
    rows: &[Vec<f64>],
    idx: Vec<usize>,
    depth: usize,
    limit: usize,
    d: usize,
    rng: &mut impl Rng,
    nodes: &mut Vec<INode>,
) -> usize {
    let me = nodes.len();
    nodes.push(INode::Leaf { size: idx.len() });
    if depth >= limit || idx.len() <= 1 {
        return me;
    }
    // Only features that still vary can split; a node of identical rows stays a leaf.
    let ranges: Vec<(usize, f64, f64)> = (0..d)
        .filter_map(|f| {
            let (lo, hi) = idx
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &i| (lo.min(rows[i][f]), hi.max(rows[i][f])));
            (hi > lo).then_some((f, lo, hi))
        })
        .collect();
    if ranges.is_empty() {
        return me;
    }
    let (feature, lo, hi) = ranges[rng.random_range(0..ranges.len())];
    let threshold = rng.random_range(lo..hi);
    let (l, r): (Vec<usize>, Vec<usize>) = idx.into_iter().partition(|&i| rows[i][feature] < threshold);
    let left = grow_isolation(rows, l, depth + 1, limit, d, rng, nodes);
    let right = grow_isolation(rows, r, depth + 1, limit, d, rng, nodes);
    nodes[me] = INode::Split { feature, threshold, left, right };
    me
}

impl AnomalyScorer for IsolationForest {
    fn score(&self, row: &[f64]) -> Result<f64> {
        check_query(row, self.n_features, "isolation forest")?;
        let total: f64 = self
            .trees
            .iter()
            .map(|nodes| {
                let (mut at, mut depth) = (0, 0.0);
                loop {
                    match &nodes[at] {
                        INode::Leaf { size } => break depth + average_path(*size),
                        INode::Split { feature, threshold, left, right } => {
                            at = if row[*feature] < *threshold { *left } else { *right };
                            depth += 1.0;
                        }
                    }
                }
            })
            .sum();
        let mean = total / self.trees.len() as f64;
        Ok(2f64.powf(-mean / average_path(self.subsample)))
    }
}

impl AnomalyScorer for KMeans {
    /// Distance to the nearest cluster centre in standardized units.
    fn score(&self, row: &[f64]) -> Result<f64> {
        check_query(row, self.scaler.mean.len(), "k-means")?;
        Ok(self.predict(row).1)
    }
}

/// A Gaussian with a Cholesky factor of its (ridge-regularized) covariance.
#[derive(Clone, Debug, PartialEq, Serialize)]
struct Gaussian {
    mean: Vec<f64>,
    /// Lower-triangular `L` with `L Lᵀ = Σ`, row-major.
    chol: Vec<Vec<f64>>,
}

impl Gaussian {
    fn fit(rows: &[&Vec<f64>], d: usize) -> Result<Self> {
        let n = rows.len() as f64;
        let mean: Vec<f64> = (0..d).map(|j| rows.iter().map(|r| r[j]).sum::<f64>() / n).collect();
        let mut cov = vec![vec![0.0; d]; d];
        for r in rows {
            for i in 0..d {
                for j in 0..=i {
                    cov[i][j] += (r[i] - mean[i]) * (r[j] - mean[j]) / (n - 1.0).max(1.0);
                }
            }
        }
        // A ridge of 0.1 % of the mean variance keeps small clusters' covariances invertible.
        let ridge = 1e-3 * (0..d).map(|i| cov[i][i]).sum::<f64>() / d as f64 + 1e-12;
        let mut l = vec![vec![0.0; d]; d];
        for i in 0..d {
            for j in 0..=i {
                let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
                if i == j {
                    let v = cov[i][i] + ridge - s;
                    if v <= 0.0 || !v.is_finite() {
                        return Err(PerceptionError::Degenerate {
                            what: "Mahalanobis",
                            reason: "covariance is not positive definite",
                        });
                    }
                    l[i][i] = v.sqrt();
                } else {
                    l[i][j] = (cov[i][j] - s) / l[j][j];
                }
            }
        }
        Ok(Self { mean, chol: l })
    }

    fn distance(&self, x: &[f64]) -> f64 {
        let d = self.mean.len();
        let mut y = vec![0.0; d];
        for i in 0..d {
            let s: f64 = (0..i).map(|k| self.chol[i][k] * y[k]).sum();
            y[i] = (x[i] - self.mean[i] - s) / self.chol[i][i];
        }
        y.iter().map(|v| v * v).sum::<f64>().sqrt()
    }
}

/// k-means clusters on standardized rows, each with its own mean and covariance; the score is
/// the Mahalanobis distance to the nearest cluster (a hard-assignment Gaussian mixture).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClusterMahalanobis {
    scaler: Scaler,
    clusters: Vec<Gaussian>,
}

impl ClusterMahalanobis {
    /// Clusters `rows` into `k` groups (k-means++, best of 10 seeded restarts) and fits a Gaussian to each group
    /// with at least two members.
    pub fn fit(rows: &[Vec<f64>], k: usize, seed: u64) -> Result<Self> {
        let d = check_rows(rows, 2, "Mahalanobis")?;
        let km = KMeans::fit_restarts(rows, k, 300, 10, seed)?;
        let scaled: Vec<Vec<f64>> = rows.iter().map(|r| km.scaler.transform(r)).collect();
        let mut clusters = Vec::new();
        for c in 0..k {
            let members: Vec<&Vec<f64>> =
                scaled.iter().zip(&km.assignments).filter(|(_, a)| **a == c).map(|(r, _)| r).collect();
            if members.len() >= 2 {
                clusters.push(Gaussian::fit(&members, d)?);
            }
        }
        if clusters.is_empty() {
            return Err(PerceptionError::Degenerate { what: "Mahalanobis", reason: "no cluster has two members" });
        }
        Ok(Self { scaler: km.scaler, clusters })
    }
}

impl AnomalyScorer for ClusterMahalanobis {
    fn score(&self, row: &[f64]) -> Result<f64> {
        check_query(row, self.scaler.mean.len(), "Mahalanobis")?;
        let x = self.scaler.transform(row);
        Ok(self.clusters.iter().map(|g| g.distance(&x)).fold(f64::INFINITY, f64::min))
    }
}

/// Per-feature robust z-scores `|x − median| / (1.4826 · MAD)`; the score is the largest.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobustZ {
    median: Vec<f64>,
    scale: Vec<f64>,
}

impl RobustZ {
    /// Learns per-feature medians and MADs (a zero MAD becomes 1 so the feature passes through).
    pub fn fit(rows: &[Vec<f64>]) -> Result<Self> {
        let d = check_rows(rows, 1, "robust z-score")?;
        let (mut med, mut scale) = (Vec::with_capacity(d), Vec::with_capacity(d));
        for j in 0..d {
            // check_rows asked for at least one row, so neither column is empty.
            let col: Vec<f64> = rows.iter().map(|r| r[j]).collect();
            let m = median(&col).unwrap_or(0.0);
            let dev: Vec<f64> = col.iter().map(|x| (x - m).abs()).collect();
            let mad = 1.4826 * median(&dev).unwrap_or(0.0);
            med.push(m);
            scale.push(if mad > 0.0 { mad } else { 1.0 });
        }
        Ok(Self { median: med, scale })
    }
}

impl AnomalyScorer for RobustZ {
    fn score(&self, row: &[f64]) -> Result<f64> {
        check_query(row, self.median.len(), "robust z-score")?;
        Ok(row.iter().zip(self.median.iter().zip(&self.scale)).map(|(x, (m, s))| (x - m).abs() / s).fold(0.0, f64::max))
    }
}

/// Detection figures of one detector on labelled windows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DetectionScore {
    /// The detector.
    pub detector: String,
    /// The score above which a window is flagged.
    pub threshold: f64,
    /// Flagged faulty / flagged.
    pub precision: f64,
    /// Flagged faulty / faulty.
    pub recall: f64,
    /// Harmonic mean of precision and recall.
    pub f1: f64,
    /// Flagged healthy / healthy.
    pub false_positive_rate: f64,
    /// Area under the ROC curve of the raw scores.
    pub roc_auc: f64,
    /// Recall per fault kind.
    pub recall_per_fault: Vec<(FaultKind, f64)>,
}

/// Scores `detector` on `test`, flagging scores above the `quantile` of its scores on the
/// healthy `calibration` rows (so about `1 − quantile` of healthy windows are flagged).
pub fn score_detector(
    name: &str,
    detector: &dyn AnomalyScorer,
    calibration: &[Vec<f64>],
    quantile_level: f64,
    test: &[Vec<f64>],
    faults: &[Option<FaultKind>],
) -> Result<DetectionScore> {
    if calibration.is_empty() || test.len() != faults.len() {
        return Err(PerceptionError::Degenerate {
            what: "anomaly score",
            reason: "needs calibration rows and one fault label per test row",
        });
    }
    let cal: Vec<f64> = calibration.iter().map(|r| detector.score(r)).collect::<Result<_>>()?;
    // Not empty: `calibration` was checked above.
    let threshold = quantile(&cal, quantile_level).unwrap_or(f64::INFINITY);
    let scores: Vec<f64> = test.iter().map(|r| detector.score(r)).collect::<Result<_>>()?;
    let truth: Vec<bool> = faults.iter().map(Option::is_some).collect();
    let flagged: Vec<bool> = scores.iter().map(|s| *s > threshold).collect();
    let tp = flagged.iter().zip(&truth).filter(|(f, t)| **f && **t).count() as f64;
    let fp = flagged.iter().zip(&truth).filter(|(f, t)| **f && !**t).count() as f64;
    let positives = truth.iter().filter(|t| **t).count() as f64;
    let negatives = truth.len() as f64 - positives;
    let precision = if tp + fp > 0.0 { tp / (tp + fp) } else { 0.0 };
    let recall = if positives > 0.0 { tp / positives } else { 0.0 };
    let recall_per_fault = FAULT_KINDS
        .iter()
        .filter_map(|kind| {
            let of_kind: Vec<bool> =
                faults.iter().zip(&flagged).filter(|(f, _)| **f == Some(*kind)).map(|(_, g)| *g).collect();
            (!of_kind.is_empty()).then(|| (*kind, of_kind.iter().filter(|g| **g).count() as f64 / of_kind.len() as f64))
        })
        .collect();
    Ok(DetectionScore {
        detector: name.to_string(),
        threshold,
        precision,
        recall,
        f1: f1_score(precision, recall),
        false_positive_rate: if negatives > 0.0 { fp / negatives } else { 0.0 },
        roc_auc: roc_auc(&scores, &truth)?,
        recall_per_fault,
    })
}

/// One k-means cluster of the tutorial's telemetry, in raw units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClusterSummary {
    /// Members.
    pub size: usize,
    /// The operating mode most of its members come from.
    pub majority_mode: &'static str,
    /// Per-channel means.
    pub mean: Vec<f64>,
    /// Per-channel standard deviations.
    pub std: Vec<f64>,
}

/// How well k-means (k = 3, standardized features, best of 10 restarts) recovers the three operating modes of the
/// tutorial's telemetry.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModeSeparation {
    /// Readings clustered.
    pub readings: usize,
    /// Share of readings whose cluster's majority mode is their own mode.
    pub purity: f64,
    /// Whether the three clusters have three different majority modes.
    pub all_modes_found: bool,
    /// The clusters.
    pub clusters: Vec<ClusterSummary>,
}

/// Clusters the tutorial's 300 readings (see [`tutorial_telemetry`]) and summarizes the clusters.
pub fn mode_separation(seed: u64) -> Result<ModeSeparation> {
    let (rows, modes) = tutorial_telemetry(seed);
    let km = KMeans::fit_restarts(&rows, 3, 300, 10, seed)?;
    let mut clusters = Vec::new();
    let mut agree = 0;
    let mut majorities = Vec::new();
    for c in 0..3 {
        let members: Vec<usize> = (0..rows.len()).filter(|&i| km.assignments[i] == c).collect();
        let mut votes = [0usize; 3];
        for &i in &members {
            votes[modes[i]] += 1;
        }
        let major = (0..3).max_by_key(|&m| (votes[m], std::cmp::Reverse(m))).unwrap_or(0);
        agree += votes[major];
        majorities.push(major);
        let n = members.len().max(1) as f64;
        let mean: Vec<f64> = (0..4).map(|j| members.iter().map(|&i| rows[i][j]).sum::<f64>() / n).collect();
        let std =
            (0..4).map(|j| (members.iter().map(|&i| (rows[i][j] - mean[j]).powi(2)).sum::<f64>() / n).sqrt()).collect();
        clusters.push(ClusterSummary { size: members.len(), majority_mode: OPERATING_MODES[major], mean, std });
    }
    majorities.sort_unstable();
    majorities.dedup();
    Ok(ModeSeparation {
        readings: rows.len(),
        purity: agree as f64 / rows.len() as f64,
        all_modes_found: majorities.len() == 3,
        clusters,
    })
}

/// The whole anomaly experiment: detectors, their scores, and the mode separation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnomalyExperiment {
    /// Healthy windows the detectors were fitted on.
    pub train_windows: usize,
    /// Healthy windows that set the thresholds.
    pub calibration_windows: usize,
    /// Test windows.
    pub test_windows: usize,
    /// Faulty test windows.
    pub test_faulty: usize,
    /// Quantile of the calibration scores used as threshold.
    pub threshold_quantile: f64,
    /// One entry per detector: Mahalanobis to the nearest cluster (the main model), isolation
    /// forest, k-means distance, robust z-score.
    pub detectors: Vec<DetectionScore>,
    /// k-means on the tutorial's per-reading telemetry.
    pub modes: ModeSeparation,
}

/// Fits every detector on `train` healthy windows, calibrates thresholds at the 0.99 quantile of
/// `train / 4` more healthy windows, and scores `test` windows of which `fault_fraction` are
/// faulty. Deterministic for `seed`.
pub fn anomaly_experiment(train: usize, test: usize, fault_fraction: f64, seed: u64) -> Result<AnomalyExperiment> {
    let features =
        |w: &[TelemetryWindow]| -> Vec<Vec<f64>> { w.iter().map(|w| window_features(&w.readings)).collect() };
    let fit_rows = features(&telemetry_windows(train, 0.0, seed)?);
    let calibration = features(&telemetry_windows((train / 4).max(1), 0.0, seed.wrapping_add(1))?);
    let test_windows = telemetry_windows(test, fault_fraction, seed.wrapping_add(2))?;
    let test_rows = features(&test_windows);
    let faults: Vec<Option<FaultKind>> = test_windows.iter().map(|w| w.fault.map(|f| f.0)).collect();
    let q = 0.99;
    let maha = ClusterMahalanobis::fit(&fit_rows, 3, seed)?;
    let iforest = IsolationForest::fit(&fit_rows, 200, 256, seed)?;
    let kmeans = KMeans::fit_restarts(&fit_rows, 3, 300, 10, seed)?;
    let robust = RobustZ::fit(&fit_rows)?;
    let detectors: [(&str, &dyn AnomalyScorer); 4] = [
        ("cluster_mahalanobis", &maha),
        ("isolation_forest", &iforest),
        ("kmeans_distance", &kmeans),
        ("robust_z", &robust),
    ];
    let detectors = detectors
        .iter()
        .map(|(name, d)| score_detector(name, *d, &calibration, q, &test_rows, &faults))
        .collect::<Result<_>>()?;
    Ok(AnomalyExperiment {
        train_windows: fit_rows.len(),
        calibration_windows: calibration.len(),
        test_windows: test_rows.len(),
        test_faulty: faults.iter().filter(|f| f.is_some()).count(),
        threshold_quantile: q,
        detectors,
        modes: mode_separation(seed)?,
    })
}
