//! Labelled terrain data for the terrain classifier: windows of simulated wheel-odometry, IMU and
//! motor-current signals of a small wheeled robot driving over concrete, gravel, grass and sand,
//! reduced to features; and the tutorial's Gaussian generator for comparison.
//!
//! The window generator (documented here, seeded, no files): each sample is a 2 s window at
//! 100 Hz of a 20 kg robot (wheel radius 0.1 m, drivetrain torque constant 0.5 N·m/A, 0.5 A
//! idle current) at a commanded speed `v ~ U(0.3, 1.2)` m/s on a slope `θ ~ N(0, 2°)`:
//! - vertical acceleration (g): an AR(1) process with the terrain's correlation `a` and
//!   stationary spread `σ_z · (0.4 + 0.6 v)`, plus 0.02 g sensor noise;
//! - pitch (deg): `θ` + the terrain's sinkage + AR(1) rocking of the terrain's amplitude, plus
//!   0.1° noise;
//! - slip `1 − v_ground / v_wheel`: the terrain's mean slip (with a per-window spread of 25 %),
//!   rising by 0.01 per degree uphill on loose ground, plus encoder noise;
//! - motor current (A): `0.5 + m g (c_rr cos θ + sin θ) r / k_t`, `c_rr` the terrain's rolling
//!   resistance with a per-window spread of 20 %, plus 0.15 A noise.
//!
//! | terrain  | σ_z (g) | a    | rocking (deg) | sinkage (deg) | slip | c_rr  |
//! |----------|---------|------|---------------|---------------|------|-------|
//! | concrete | 0.05    | 0.50 | 0.3           | 0.0           | 0.02 | 0.015 |
//! | gravel   | 0.30    | 0.30 | 1.5           | 0.3           | 0.06 | 0.040 |
//! | grass    | 0.15    | 0.85 | 1.0           | 0.8           | 0.09 | 0.060 |
//! | sand     | 0.20    | 0.90 | 1.2           | 1.5           | 0.15 | 0.120 |
//!
//! Features per window: vibration RMS (g), vibration zero-crossing rate (Hz), mean and standard
//! deviation of pitch (deg), mean slip, mean current (A), and speed (m/s, known from odometry).

use crate::error::{PerceptionError, Result};
use crate::forest::{DecisionTree, ForestParams, KNearest, RandomForest, TreeParams};
use crate::metrics::{ClassificationReport, classification_report, stratified_split};
use rand::Rng;
use rand_distr::{Distribution, Normal, StandardNormal};
use serde::Serialize;

/// The terrain classes, in label order.
pub const TERRAIN_CLASSES: [&str; 4] = ["concrete", "gravel", "grass", "sand"];

/// Names of the window generator's features, in column order.
pub const TERRAIN_FEATURES: [&str; 7] =
    ["vibration_rms", "vibration_zcr", "pitch_mean", "pitch_std", "slip_ratio", "current_mean", "speed"];

/// Names of the tutorial generator's features, in column order.
pub const TUTORIAL_TERRAIN_FEATURES: [&str; 4] = ["vibration_rms", "pitch_angle", "slip_ratio", "current_draw"];

/// Labelled feature rows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TerrainData {
    /// One feature row per sample.
    pub rows: Vec<Vec<f64>>,
    /// Class index (into [`TERRAIN_CLASSES`]) per sample.
    pub labels: Vec<usize>,
    /// Column names.
    pub feature_names: Vec<&'static str>,
}

struct TerrainModel {
    roughness: f64,
    correlation: f64,
    rocking: f64,
    sinkage: f64,
    slip: f64,
    rolling: f64,
}

const MODELS: [TerrainModel; 4] = [
    TerrainModel { roughness: 0.05, correlation: 0.50, rocking: 0.3, sinkage: 0.0, slip: 0.02, rolling: 0.015 },
    TerrainModel { roughness: 0.30, correlation: 0.30, rocking: 1.5, sinkage: 0.3, slip: 0.06, rolling: 0.040 },
    TerrainModel { roughness: 0.15, correlation: 0.85, rocking: 1.0, sinkage: 0.8, slip: 0.09, rolling: 0.060 },
    TerrainModel { roughness: 0.20, correlation: 0.90, rocking: 1.2, sinkage: 1.5, slip: 0.15, rolling: 0.120 },
];

const RATE_HZ: f64 = 100.0;
const WINDOW: usize = 200;

fn gauss(rng: &mut impl Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// An AR(1) series `x_k = a x_{k−1} + √(1−a²) σ ε_k` started from its stationary law.
fn ar1(rng: &mut impl Rng, a: f64, sigma: f64, n: usize) -> Vec<f64> {
    let innovation = (1.0 - a * a).sqrt() * sigma;
    let mut x = sigma * gauss(rng);
    (0..n)
        .map(|_| {
            x = a * x + innovation * gauss(rng);
            x
        })
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn std_dev(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
}

/// One window's features on terrain `t`.
fn window(rng: &mut impl Rng, t: usize) -> Vec<f64> {
    let m = &MODELS[t];
    let speed = rng.random_range(0.3..1.2);
    let slope_deg = 2.0 * gauss(rng);
    let slope = slope_deg.to_radians();
    let accel: Vec<f64> = ar1(rng, m.correlation, m.roughness * (0.4 + 0.6 * speed), WINDOW)
        .into_iter()
        .map(|z| z + 0.02 * gauss(rng))
        .collect();
    let centred: Vec<f64> = {
        let mu = mean(&accel);
        accel.iter().map(|z| z - mu).collect()
    };
    let rms = (centred.iter().map(|z| z * z).sum::<f64>() / WINDOW as f64).sqrt();
    let crossings = centred.windows(2).filter(|w| (w[0] < 0.0) != (w[1] < 0.0)).count();
    let zcr = crossings as f64 / (WINDOW as f64 / RATE_HZ);
    let rocking = ar1(rng, 0.95, m.rocking, WINDOW);
    let pitch: Vec<f64> = rocking.iter().map(|r| slope_deg + m.sinkage + r + 0.1 * gauss(rng)).collect();
    let loose = if t == 0 { 0.0 } else { 0.01 };
    let slip_mean = (m.slip * (1.0 + 0.25 * gauss(rng)) + loose * slope_deg.max(0.0)).clamp(0.0, 0.9);
    let slip: Vec<f64> = (0..WINDOW).map(|_| slip_mean + 0.01 * gauss(rng)).collect();
    let c_rr = (m.rolling * (1.0 + 0.2 * gauss(rng))).max(0.0);
    let force = 20.0 * 9.81 * (c_rr * slope.cos() + slope.sin());
    let current_mean_true = 0.5 + force * 0.1 / 0.5;
    let current: Vec<f64> = (0..WINDOW).map(|_| current_mean_true + 0.15 * gauss(rng)).collect();
    vec![rms, zcr, mean(&pitch), std_dev(&pitch), mean(&slip), mean(&current), speed]
}

fn check_samples(samples: usize) -> Result<()> {
    if samples < TERRAIN_CLASSES.len() {
        return Err(PerceptionError::InvalidParameter {
            field: "samples",
            value: samples as f64,
            reason: "needs at least one sample per terrain class (4)",
        });
    }
    Ok(())
}

/// `samples` labelled windows from the window generator (sample `i` is class `i mod 4`);
/// the same seed gives the same data.
pub fn terrain_windows(samples: usize, seed: u64) -> Result<TerrainData> {
    check_samples(samples)?;
    let mut rng = ferrobot_core::seeded_rng(seed);
    let (mut rows, mut labels) = (Vec::with_capacity(samples), Vec::with_capacity(samples));
    for i in 0..samples {
        let t = i % TERRAIN_CLASSES.len();
        rows.push(window(&mut rng, t));
        labels.push(t);
    }
    Ok(TerrainData { rows, labels, feature_names: TERRAIN_FEATURES.to_vec() })
}

/// The tutorial's generator: per class, `[vibration_rms, pitch_angle, slip_ratio, current_draw]`
/// drawn from `N(base + offset_class, noise)` with base `[0.1, 2.0, 0.02, 1.5]`, noise
/// `[0.05, 1.0, 0.01, 0.3]` and offsets concrete 0, gravel `[0.3, 5, 0.05, 0.8]`, grass
/// `[0.15, 3, 0.08, 0.5]`, sand `[0.5, 8, 0.12, 1.2]`.
pub fn tutorial_terrain(samples: usize, seed: u64) -> Result<TerrainData> {
    check_samples(samples)?;
    const BASE: [f64; 4] = [0.1, 2.0, 0.02, 1.5];
    const NOISE: [f64; 4] = [0.05, 1.0, 0.01, 0.3];
    const OFFSETS: [[f64; 4]; 4] =
        [[0.0, 0.0, 0.0, 0.0], [0.3, 5.0, 0.05, 0.8], [0.15, 3.0, 0.08, 0.5], [0.5, 8.0, 0.12, 1.2]];
    let mut rng = ferrobot_core::seeded_rng(seed);
    let normals: Vec<Normal<f64>> = NOISE
        .iter()
        .map(|&s| Normal::new(0.0, s).map_err(|_| PerceptionError::Degenerate { what: "terrain", reason: "bad noise" }))
        .collect::<Result<_>>()?;
    let (mut rows, mut labels) = (Vec::with_capacity(samples), Vec::with_capacity(samples));
    for i in 0..samples {
        let t = i % 4;
        rows.push((0..4).map(|j| BASE[j] + OFFSETS[t][j] + normals[j].sample(&mut rng)).collect());
        labels.push(t);
    }
    Ok(TerrainData { rows, labels, feature_names: TUTORIAL_TERRAIN_FEATURES.to_vec() })
}

/// The classifiers of one terrain run, scored on the same held-out rows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TerrainExperiment {
    /// Training rows.
    pub train: usize,
    /// Held-out rows.
    pub test: usize,
    /// The random forest (100 trees, √d features per split, bootstrap).
    pub forest: ClassificationReport,
    /// The forest's mean-decrease-in-impurity importance per feature, in column order.
    pub feature_importances: Vec<(String, f64)>,
    /// Baseline: one fully grown CART tree on all features.
    pub single_tree: ClassificationReport,
    /// Baseline: 5-nearest-neighbours on standardized features.
    pub knn: ClassificationReport,
}

/// Splits `data` (stratified, `test_fraction` held out), fits a random forest and the two
/// baselines on the training part and scores all three on the held-out part. Deterministic for
/// `seed` (which drives the split and the forest).
pub fn terrain_experiment(data: &TerrainData, test_fraction: f64, seed: u64) -> Result<TerrainExperiment> {
    let (train, test) = stratified_split(&data.labels, test_fraction, seed)?;
    let pick = |idx: &[usize]| -> (Vec<Vec<f64>>, Vec<usize>) {
        (idx.iter().map(|&i| data.rows[i].clone()).collect(), idx.iter().map(|&i| data.labels[i]).collect())
    };
    let (xtr, ytr) = pick(&train);
    let (xte, yte) = pick(&test);
    let forest = RandomForest::fit(&xtr, &ytr, ForestParams::default(), seed)?;
    let tree = DecisionTree::fit(&xtr, &ytr, TreeParams::default(), seed)?;
    let knn = KNearest::fit(&xtr, &ytr, 5)?;
    let tree_pred = xte.iter().map(|r| tree.predict(r)).collect::<Result<Vec<_>>>()?;
    Ok(TerrainExperiment {
        train: train.len(),
        test: test.len(),
        forest: classification_report(&yte, &forest.predict_all(&xte)?, &TERRAIN_CLASSES)?,
        feature_importances: data
            .feature_names
            .iter()
            .map(|n| n.to_string())
            .zip(forest.feature_importances())
            .collect(),
        single_tree: classification_report(&yte, &tree_pred, &TERRAIN_CLASSES)?,
        knn: classification_report(&yte, &knn.predict_all(&xte)?, &TERRAIN_CLASSES)?,
    })
}
