//! Scores of classifiers and detectors: confusion matrices, per-class precision/recall, ROC-AUC,
//! and a stratified train/test split.

use crate::error::{PerceptionError, Result};
use rand::seq::SliceRandom;
use serde::Serialize;

/// Precision, recall and F1 of one class.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClassScore {
    /// The class's name.
    pub class: String,
    /// Correct predictions of the class / all predictions of it (0 when it was never predicted).
    pub precision: f64,
    /// Correct predictions of the class / its true samples (0 when it has none).
    pub recall: f64,
    /// Harmonic mean of precision and recall (0 when both are 0).
    pub f1: f64,
    /// Number of true samples of the class.
    pub support: usize,
}

/// Accuracy, per-class scores and the confusion matrix of a classifier on labelled data.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClassificationReport {
    /// Share of correct predictions.
    pub accuracy: f64,
    /// Unweighted mean F1 over classes.
    pub macro_f1: f64,
    /// One entry per class, in class order.
    pub per_class: Vec<ClassScore>,
    /// `confusion[true][predicted]` counts.
    pub confusion: Vec<Vec<usize>>,
}

/// F1 from precision and recall (0 when both are 0).
pub fn f1_score(precision: f64, recall: f64) -> f64 {
    if precision + recall > 0.0 { 2.0 * precision * recall / (precision + recall) } else { 0.0 }
}

/// Scores `predicted` against `truth` (class indices into `class_names`).
pub fn classification_report(
    truth: &[usize],
    predicted: &[usize],
    class_names: &[&str],
) -> Result<ClassificationReport> {
    if truth.len() != predicted.len() || truth.is_empty() {
        return Err(PerceptionError::Degenerate {
            what: "classification report",
            reason: "truth and predictions must be non-empty and of one length",
        });
    }
    let k = class_names.len();
    if truth.iter().chain(predicted).any(|&c| c >= k) {
        return Err(PerceptionError::Degenerate {
            what: "classification report",
            reason: "class index beyond the class names",
        });
    }
    let mut confusion = vec![vec![0usize; k]; k];
    for (&t, &p) in truth.iter().zip(predicted) {
        confusion[t][p] += 1;
    }
    let correct: usize = (0..k).map(|c| confusion[c][c]).sum();
    let per_class: Vec<ClassScore> = (0..k)
        .map(|c| {
            let tp = confusion[c][c] as f64;
            let predicted_c: usize = (0..k).map(|t| confusion[t][c]).sum();
            let support: usize = confusion[c].iter().sum();
            let precision = if predicted_c > 0 { tp / predicted_c as f64 } else { 0.0 };
            let recall = if support > 0 { tp / support as f64 } else { 0.0 };
            ClassScore {
                class: class_names[c].to_string(),
                precision,
                recall,
                f1: f1_score(precision, recall),
                support,
            }
        })
        .collect();
    let macro_f1 = per_class.iter().map(|s| s.f1).sum::<f64>() / k as f64;
    Ok(ClassificationReport { accuracy: correct as f64 / truth.len() as f64, macro_f1, per_class, confusion })
}

/// Area under the ROC curve of `scores` (higher = more anomalous / positive) for binary `truth`:
/// the probability that a random positive outscores a random negative, ties counting one half
/// (the Mann–Whitney statistic). Needs at least one positive and one negative.
pub fn roc_auc(scores: &[f64], truth: &[bool]) -> Result<f64> {
    if scores.len() != truth.len() || scores.iter().any(|s| !s.is_finite()) {
        return Err(PerceptionError::Degenerate { what: "ROC-AUC", reason: "one finite score per label is needed" });
    }
    let pos = truth.iter().filter(|t| **t).count();
    let neg = truth.len() - pos;
    if pos == 0 || neg == 0 {
        return Err(PerceptionError::Degenerate { what: "ROC-AUC", reason: "needs both positives and negatives" });
    }
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&a, &b| scores[a].total_cmp(&scores[b]));
    // Mid-ranks (1-based) over runs of equal scores.
    let mut rank_sum_pos = 0.0;
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && scores[order[j + 1]] == scores[order[i]] {
            j += 1;
        }
        let mid = (i + j) as f64 / 2.0 + 1.0;
        rank_sum_pos += mid * order[i..=j].iter().filter(|&&o| truth[o]).count() as f64;
        i = j + 1;
    }
    let (p, n) = (pos as f64, neg as f64);
    Ok((rank_sum_pos - p * (p + 1.0) / 2.0) / (p * n))
}

/// Splits the indices `0..labels.len()` into (train, test), putting `round(test_fraction · n_c)`
/// samples of every class `c` into the test part; deterministic for `seed`. Both parts come back
/// sorted.
pub fn stratified_split(labels: &[usize], test_fraction: f64, seed: u64) -> Result<(Vec<usize>, Vec<usize>)> {
    if !(test_fraction.is_finite() && test_fraction > 0.0 && test_fraction < 1.0) {
        return Err(PerceptionError::InvalidParameter {
            field: "test_fraction",
            value: test_fraction,
            reason: "must be in (0, 1)",
        });
    }
    let k = labels.iter().max().map_or(0, |m| m + 1);
    let mut rng = ferrobot_core::seeded_rng(seed);
    let (mut train, mut test) = (Vec::new(), Vec::new());
    for c in 0..k {
        let mut members: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] == c).collect();
        members.shuffle(&mut rng);
        let t = (test_fraction * members.len() as f64).round() as usize;
        test.extend_from_slice(&members[..t]);
        train.extend_from_slice(&members[t..]);
    }
    train.sort_unstable();
    test.sort_unstable();
    Ok((train, test))
}
