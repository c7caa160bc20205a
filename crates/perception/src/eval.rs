//! Detection metrics: IoU, precision/recall and mAP@0.5 (all-point interpolated AP per class).

use crate::binary::PixelBox;
use crate::shape::ObjectClass;
use serde::Serialize;
use std::collections::BTreeMap;

/// A box in continuous pixel coordinates, `[x_min, x_max) × [y_min, y_max)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BoundingBox {
    /// Left edge.
    pub x_min: f64,
    /// Top edge.
    pub y_min: f64,
    /// Right edge.
    pub x_max: f64,
    /// Bottom edge.
    pub y_max: f64,
}

impl BoundingBox {
    /// The box covering the pixels of an inclusive pixel box.
    pub fn from_pixels(b: PixelBox) -> Self {
        Self {
            x_min: f64::from(b.x_min),
            y_min: f64::from(b.y_min),
            x_max: f64::from(b.x_max) + 1.0,
            y_max: f64::from(b.y_max) + 1.0,
        }
    }

    /// Area (0 for an empty or inverted box).
    pub fn area(&self) -> f64 {
        (self.x_max - self.x_min).max(0.0) * (self.y_max - self.y_min).max(0.0)
    }

    /// Intersection over union, in `[0, 1]`.
    pub fn iou(&self, other: &Self) -> f64 {
        let inter = Self {
            x_min: self.x_min.max(other.x_min),
            y_min: self.y_min.max(other.y_min),
            x_max: self.x_max.min(other.x_max),
            y_max: self.y_max.min(other.y_max),
        }
        .area();
        let union = self.area() + other.area() - inter;
        if union <= 0.0 { 0.0 } else { inter / union }
    }
}

/// A labelled box: ground truth (score ignored) or a prediction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LabeledBox {
    /// Class.
    pub class: ObjectClass,
    /// Box.
    pub bbox: BoundingBox,
    /// Confidence (predictions only).
    pub score: f64,
}

/// Detection metrics over a set of images.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvalReport {
    /// Ground-truth objects.
    pub objects: usize,
    /// Predictions.
    pub predictions: usize,
    /// Predictions matched to a ground truth of their class at IoU ≥ the threshold.
    pub true_positives: usize,
    /// `true_positives / predictions` (1 when there are none).
    pub precision: f64,
    /// `true_positives / objects` (1 when there are none).
    pub recall: f64,
    /// Mean over classes present in the ground truth of the all-point interpolated AP.
    pub map: f64,
    /// AP per class name.
    pub ap_per_class: BTreeMap<&'static str, f64>,
    /// Of the ground truths that some prediction overlaps at IoU ≥ threshold (any class), the
    /// fraction whose best-overlapping prediction (ties: the higher score) has the right class.
    pub class_accuracy: f64,
}

/// Evaluates `predictions[i]` against `truths[i]` for every image `i` (missing images count as
/// empty) at IoU threshold `iou_threshold` (0.5 for mAP@0.5). Matching is greedy by score, as in
/// PASCAL VOC: each ground truth matches at most one prediction; later ones are false positives.
pub fn evaluate(predictions: &[Vec<LabeledBox>], truths: &[Vec<LabeledBox>], iou_threshold: f64) -> EvalReport {
    let images = predictions.len().max(truths.len());
    let empty = Vec::new();
    let get = |v: &'_ [Vec<LabeledBox>], i: usize| -> Vec<LabeledBox> { v.get(i).unwrap_or(&empty).clone() };
    let mut classes: Vec<ObjectClass> = truths.iter().flatten().map(|t| t.class).collect();
    classes.sort();
    classes.dedup();
    let mut tp_total = 0;
    let mut ap_per_class = BTreeMap::new();
    let (mut class_hits, mut class_seen) = (0usize, 0usize);
    // Class-agnostic: does the best-overlapping prediction of each ground truth have its class?
    for i in 0..images {
        let (p, t) = (get(predictions, i), get(truths, i));
        for g in &t {
            let best = p
                .iter()
                .max_by(|a, b| a.bbox.iou(&g.bbox).total_cmp(&b.bbox.iou(&g.bbox)).then(a.score.total_cmp(&b.score)));
            if let Some(b) = best.filter(|b| b.bbox.iou(&g.bbox) >= iou_threshold) {
                class_seen += 1;
                class_hits += usize::from(b.class == g.class);
            }
        }
    }
    let mut all_classes = classes.clone();
    all_classes.extend(predictions.iter().flatten().map(|p| p.class));
    all_classes.sort();
    all_classes.dedup();
    for &class in &all_classes {
        // (score, is_true_positive) for every prediction of this class, over all images.
        let mut scored: Vec<(f64, bool)> = Vec::new();
        let mut n_truth = 0;
        for i in 0..images {
            let t: Vec<LabeledBox> = get(truths, i).into_iter().filter(|b| b.class == class).collect();
            let mut p: Vec<LabeledBox> = get(predictions, i).into_iter().filter(|b| b.class == class).collect();
            p.sort_by(|a, b| b.score.total_cmp(&a.score));
            n_truth += t.len();
            let mut used = vec![false; t.len()];
            for pred in &p {
                let best = (0..t.len())
                    .filter(|&j| !used[j])
                    .map(|j| (j, pred.bbox.iou(&t[j].bbox)))
                    .max_by(|a, b| a.1.total_cmp(&b.1));
                let hit = matches!(best, Some((_, iou)) if iou >= iou_threshold);
                if let (true, Some((j, _))) = (hit, best) {
                    used[j] = true;
                }
                scored.push((pred.score, hit));
            }
        }
        tp_total += scored.iter().filter(|s| s.1).count();
        if n_truth == 0 {
            continue;
        }
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        let (mut tp, mut fp) = (0.0, 0.0);
        let mut curve: Vec<(f64, f64)> = Vec::new(); // (recall, precision)
        for &(_, hit) in &scored {
            if hit {
                tp += 1.0
            } else {
                fp += 1.0
            }
            curve.push((tp / n_truth as f64, tp / (tp + fp)));
        }
        // All-point interpolation: precision made monotone from the right, integrated over recall.
        let mut ap = 0.0;
        let mut prev_recall = 0.0;
        for k in 0..curve.len() {
            let p_interp = curve[k..].iter().map(|c| c.1).fold(0.0, f64::max);
            ap += (curve[k].0 - prev_recall) * p_interp;
            prev_recall = curve[k].0;
        }
        ap_per_class.insert(class.name(), ap);
    }
    let n_pred: usize = predictions.iter().map(Vec::len).sum();
    let n_truth: usize = truths.iter().map(Vec::len).sum();
    let ratio = |a: usize, b: usize| if b == 0 { 1.0 } else { a as f64 / b as f64 };
    EvalReport {
        objects: n_truth,
        predictions: n_pred,
        true_positives: tp_total,
        precision: ratio(tp_total, n_pred),
        recall: ratio(tp_total, n_truth),
        map: if ap_per_class.is_empty() {
            if n_pred == 0 { 1.0 } else { 0.0 }
        } else {
            ap_per_class.values().sum::<f64>() / ap_per_class.len() as f64
        },
        ap_per_class,
        class_accuracy: ratio(class_hits, class_seen),
    }
}
