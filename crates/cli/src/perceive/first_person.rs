//! `bench perception --camera first-person`: a robot looks at random objects through its forward
//! camera (the simulator's shape-true first-person renderer); silhouettes are classified by a
//! random forest trained on other rendered scenes; detections are projected into the world and
//! scored against ground truth boxes (the pixels each object owns in the render) and poses.
//! The scenes come from `ferrobot_perception::bench::first_person`; this module scores them.

use crate::output::{MachineInfo, emit};
use anyhow::Context;
use ferrobot_perception::bench::first_person::{FOV_DEG, HEIGHT, TRAIN_OFFSET, Truth, WIDTH, camera, scene};
use ferrobot_perception::{
    BoundingBox, DetectorConfig, FirstPersonDetection, LabeledBox, ObjectClass, ScanRef, SilhouetteClassifier,
    SilhouetteFeatures, classify_detections, evaluate, locate, segment_first_person,
};
use ferrobot_sim::CAMERA_HEIGHT_M;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

/// Index of the truth that `bbox` overlaps most at IoU ≥ 0.5.
fn best_truth(truth: &[Truth], bbox: &BoundingBox) -> Option<usize> {
    (0..truth.len())
        .filter(|&j| truth[j].bbox.iou(bbox) >= 0.5)
        .max_by(|&a, &b| truth[a].bbox.iou(bbox).total_cmp(&truth[b].bbox.iou(bbox)))
}

/// Whether two boxes touch or overlap (their pixels are 8-neighbours or shared).
fn touching(a: &BoundingBox, b: &BoundingBox) -> bool {
    a.x_min <= b.x_max && b.x_min <= a.x_max && a.y_min <= b.y_max && b.y_min <= a.y_max
}

#[derive(Serialize)]
struct ErrorStats {
    mean_m: f64,
    median_m: f64,
    p90_m: f64,
    max_m: f64,
}

fn stats(mut v: Vec<f64>) -> ErrorStats {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| if v.is_empty() { 0.0 } else { v[((v.len() - 1) as f64 * q).round() as usize] };
    ErrorStats {
        mean_m: if v.is_empty() { 0.0 } else { v.iter().sum::<f64>() / v.len() as f64 },
        median_m: at(0.5),
        p90_m: at(0.9),
        max_m: at(1.0),
    }
}

#[derive(Serialize)]
struct Output {
    camera: &'static str,
    scenes: usize,
    objects: usize,
    occluded_objects: usize,
    cut_objects: usize,
    predictions: usize,
    precision: f64,
    recall: f64,
    map50: f64,
    ap_per_class: BTreeMap<&'static str, f64>,
    class_accuracy: f64,
    color_accuracy: f64,
    /// Class accuracy over matched objects that are partly hidden or cut by the frame.
    class_accuracy_occluded_or_cut: f64,
    /// Matched objects: true class → predicted class → count.
    confusion: BTreeMap<&'static str, BTreeMap<&'static str, usize>>,
    /// Objects no prediction overlaps at IoU ≥ 0.5, by whether they are cut, occluded or whole.
    missed: BTreeMap<&'static str, usize>,
    /// The same objects by class.
    missed_by_class: BTreeMap<&'static str, usize>,
    position_error_ground: ErrorStats,
    position_error_lidar: ErrorStats,
    ms_per_image: f64,
    image_size: [u32; 2],
    fov_deg: f64,
    camera_height_m: f64,
    train_scenes: usize,
    train_silhouettes: usize,
    feature_importances: BTreeMap<&'static str, f64>,
    seed: u64,
    occlusion: f64,
    machine: MachineInfo,
}

/// Runs the first-person bench.
pub fn run(
    scenes: usize,
    seed: u64,
    occlusion: f64,
    train_scenes: usize,
    save: Option<PathBuf>,
    json: bool,
) -> anyhow::Result<()> {
    anyhow::ensure!(train_scenes > 0, "--train-scenes must be at least 1");
    let cam = camera()?;
    let config = DetectorConfig::default();
    // Training: silhouettes from scenes the evaluation never sees, labelled by the truth box
    // they overlap most (unmatched ones are left out).
    let mut samples: Vec<(SilhouetteFeatures, ObjectClass)> = Vec::new();
    for k in 0..train_scenes as u64 {
        let s = scene(seed, TRAIN_OFFSET + k, occlusion)?;
        for d in segment_first_person(&s.image, &cam, s.eye, &config)? {
            if let Some(j) = best_truth(&s.truth, &d.bbox) {
                samples.push((d.features, s.truth[j].class));
            }
        }
    }
    anyhow::ensure!(!samples.is_empty(), "the training scenes gave no labelled silhouettes");
    let classifier = SilhouetteClassifier::train(&samples, seed)?;
    let (mut preds, mut truths) = (Vec::new(), Vec::new());
    let (mut colour_hits, mut colour_seen, mut hard_hits, mut hard_seen) = (0usize, 0usize, 0usize, 0usize);
    let (mut ground_err, mut lidar_err) = (Vec::new(), Vec::new());
    let (mut occluded, mut cut) = (0, 0);
    let mut detect_s = 0.0;
    let mut confusion: BTreeMap<&'static str, BTreeMap<&'static str, usize>> = BTreeMap::new();
    let mut missed: BTreeMap<&'static str, usize> = BTreeMap::new();
    let mut missed_by_class: BTreeMap<&'static str, usize> = BTreeMap::new();
    if let Some(dir) = &save {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    for k in 0..scenes {
        let s = scene(seed, k as u64, occlusion)?;
        let scan =
            ScanRef { sensor: s.sensor, angle_min_rad: s.angle_min, angle_increment_rad: s.increment, ranges: &s.scan };
        let t = Instant::now();
        let mut detections = segment_first_person(&s.image, &cam, s.eye, &config)?;
        classify_detections(&mut detections, &classifier, &cam, s.eye)?;
        let with_lidar: Vec<[f64; 2]> = detections.iter().map(|d| locate(d, &cam, s.eye, Some(scan))).collect();
        detect_s += t.elapsed().as_secs_f64();
        occluded += s.truth.iter().filter(|t| t.occluded).count();
        cut += s.truth.iter().filter(|t| t.cut).count();
        for t in &s.truth {
            let best = (0..detections.len())
                .filter(|&i| detections[i].bbox.iou(&t.bbox) >= 0.5)
                .max_by(|&a, &b| detections[a].bbox.iou(&t.bbox).total_cmp(&detections[b].bbox.iou(&t.bbox)));
            if best.is_none() {
                // A same-colour neighbour in the image merges with it into one blob.
                let merged =
                    s.truth.iter().any(|u| !std::ptr::eq(u, t) && u.colour == t.colour && touching(&u.bbox, &t.bbox));
                let why = if merged {
                    "merged_same_colour"
                } else if t.cut {
                    "cut"
                } else if t.occluded {
                    "occluded"
                } else {
                    "whole"
                };
                *missed.entry(why).or_insert(0) += 1;
                *missed_by_class.entry(t.class.name()).or_insert(0) += 1;
            }
            if let Some(i) = best {
                let d: &FirstPersonDetection = &detections[i];
                *confusion.entry(t.class.name()).or_default().entry(d.class.name()).or_insert(0) += 1;
                colour_seen += 1;
                colour_hits += usize::from(d.color == t.colour);
                if t.occluded || t.cut {
                    hard_seen += 1;
                    hard_hits += usize::from(d.class == t.class);
                }
                let err = |p: [f64; 2]| (p[0] - t.position[0]).hypot(p[1] - t.position[1]);
                ground_err.push(err(d.position));
                lidar_err.push(err(with_lidar[i]));
            }
        }
        if let Some(dir) = &save
            && k < 20
        {
            let path = dir.join(format!("scene{k:03}.png"));
            s.image.save(&path).with_context(|| format!("writing {}", path.display()))?;
        }
        preds.push(
            detections.iter().map(|d| LabeledBox { class: d.class, bbox: d.bbox, score: d.confidence }).collect(),
        );
        truths.push(s.truth.iter().map(|t| LabeledBox { class: t.class, bbox: t.bbox, score: 1.0 }).collect());
    }
    let r = evaluate(&preds, &truths, 0.5);
    let ratio = |a: usize, b: usize| if b == 0 { 1.0 } else { a as f64 / b as f64 };
    emit(
        json,
        &Output {
            camera: "first-person",
            scenes,
            objects: r.objects,
            occluded_objects: occluded,
            cut_objects: cut,
            predictions: r.predictions,
            precision: r.precision,
            recall: r.recall,
            map50: r.map,
            ap_per_class: r.ap_per_class,
            class_accuracy: r.class_accuracy,
            color_accuracy: ratio(colour_hits, colour_seen),
            class_accuracy_occluded_or_cut: ratio(hard_hits, hard_seen),
            confusion,
            missed,
            missed_by_class,
            position_error_ground: stats(ground_err),
            position_error_lidar: stats(lidar_err),
            ms_per_image: 1e3 * detect_s / scenes as f64,
            image_size: [WIDTH, HEIGHT],
            fov_deg: FOV_DEG,
            camera_height_m: CAMERA_HEIGHT_M,
            train_scenes,
            train_silhouettes: classifier.samples,
            feature_importances: SilhouetteFeatures::NAMES.into_iter().zip(classifier.feature_importances()).collect(),
            seed,
            occlusion,
            machine: MachineInfo::read(),
        },
    )
}
