//! `ferrobot perceive …`: detect coloured objects in images; measure the detector on scenes
//! rendered by the simulator's top-down camera against their ground truth; measure RANSAC plane
//! fitting on synthetic clouds with known planes. The scenes themselves come from
//! `ferrobot_perception::bench` (its `bench` feature); this module only scores them.

use crate::output::{MachineInfo, emit};
use anyhow::Context;
use clap::Subcommand;
use ferrobot_perception::bench::top_down;
use ferrobot_perception::{Detection, DetectorConfig, LabeledBox, detect, evaluate, nearest_to_center, palette_for};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

mod first_person;

/// Which camera `perceive bench` looks through.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchCamera {
    /// The top-down window (footprints).
    TopDown,
    /// The robot's forward camera (shape-true silhouettes, projected into the world).
    FirstPerson,
}

/// Perception commands.
#[derive(Subcommand, Debug)]
pub enum PerceiveCommand {
    /// Detect coloured objects (ball, cube, book, dumbbell) in a PNG.
    Image {
        /// The image file (PNG).
        file: PathBuf,
        /// Colours to look for, comma-separated (default: red orange brown yellow green cyan blue purple magenta).
        #[arg(long, value_delimiter = ',')]
        colors: Vec<String>,
        /// Write a copy with the detections' boxes drawn.
        #[arg(long)]
        annotate: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Render N random scenes with the simulator's top-down camera (random objects, poses,
    /// colours and lighting), detect, and score against the simulator's ground truth.
    Bench {
        /// Number of scenes.
        #[arg(long, default_value_t = 100)]
        scenes: usize,
        /// Seed for scene generation.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Probability that an object may overlap others or stick out of the view (partial
        /// occlusion); objects less than 40 % visible leave the ground truth. First person:
        /// the probability that an object is put right behind an earlier one.
        #[arg(long, default_value_t = 0.0)]
        occlusion: f64,
        /// `top-down` or `first-person` (the robot's forward camera; its silhouette classifier
        /// is trained on `--train-scenes` other scenes first).
        #[arg(long, value_enum, default_value_t = BenchCamera::TopDown)]
        camera: BenchCamera,
        /// First person: scenes rendered to train the silhouette classifier (disjoint from the
        /// evaluated ones).
        #[arg(long, default_value_t = 300)]
        train_scenes: usize,
        /// First person: write the first 20 evaluated images as PNGs to this folder.
        #[arg(long)]
        save: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// RANSAC plane fitting (with least-squares refinement) on synthetic 3-D clouds with known
    /// planes and uniform outliers: normal angle error, offset error, inlier recall/precision.
    Plane {
        /// Number of clouds.
        #[arg(long, default_value_t = 100)]
        clouds: usize,
        /// Points per cloud.
        #[arg(long, default_value_t = 2000)]
        points: usize,
        /// Share of outliers (uniform in a 3 m cube).
        #[arg(long, default_value_t = 0.5)]
        outliers: f64,
        /// Noise along the normal of the plane points (m); the inlier threshold is 3× this.
        #[arg(long, default_value_t = 0.005)]
        noise: f64,
        /// Most RANSAC triples per cloud.
        #[arg(long, default_value_t = 1000)]
        iterations: usize,
        /// Seed for the clouds and RANSAC.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Serialize)]
struct PlaneOutput {
    clouds: usize,
    points: usize,
    outliers: f64,
    noise_m: f64,
    threshold_m: f64,
    seed: u64,
    mean_normal_error_deg: f64,
    max_normal_error_deg: f64,
    mean_offset_error_m: f64,
    mean_inlier_recall: f64,
    min_inlier_recall: f64,
    mean_inlier_precision: f64,
    ms_per_cloud: f64,
    machine: MachineInfo,
}

#[derive(Serialize)]
struct ImageOutput<'a> {
    file: String,
    width: u32,
    height: u32,
    detections: &'a [Detection],
    /// Index of the detection nearest the image centre.
    nearest_center: Option<usize>,
}

#[derive(Serialize)]
struct BenchOutput {
    scenes: usize,
    objects: usize,
    predictions: usize,
    precision: f64,
    recall: f64,
    map50: f64,
    ap_per_class: std::collections::BTreeMap<&'static str, f64>,
    class_accuracy: f64,
    color_accuracy: f64,
    ms_per_image: f64,
    image_size: [u32; 2],
    seed: u64,
    occlusion: f64,
    machine: MachineInfo,
}

/// Runs a perception command.
pub fn run(command: PerceiveCommand) -> anyhow::Result<()> {
    match command {
        PerceiveCommand::Image { file, colors, annotate, json } => {
            let image = image::open(&file).with_context(|| format!("reading {}", file.display()))?.to_rgb8();
            let mut config = DetectorConfig::default();
            if !colors.is_empty() {
                let names: Vec<&str> = colors.iter().map(String::as_str).collect();
                config.colors = palette_for(&names).context("--colors")?;
            }
            let detections = detect(&image, &config)?;
            let nearest = nearest_to_center(&detections, image.width(), image.height())
                .and_then(|n| detections.iter().position(|d| std::ptr::eq(d, n)));
            if let Some(path) = &annotate {
                ferrobot_perception::annotate(&image, &detections)
                    .save(path)
                    .with_context(|| format!("writing {}", path.display()))?;
                eprintln!("wrote {}", path.display());
            }
            if json {
                emit(
                    true,
                    &ImageOutput {
                        file: file.display().to_string(),
                        width: image.width(),
                        height: image.height(),
                        detections: &detections,
                        nearest_center: nearest,
                    },
                )
            } else {
                for (i, d) in detections.iter().enumerate() {
                    let b = d.bbox;
                    outln!(
                        "{}{} {} conf {:.2} box [{}, {}, {}, {}]",
                        if Some(i) == nearest { "* " } else { "  " },
                        d.color,
                        d.class.name(),
                        d.confidence,
                        b.x_min,
                        b.y_min,
                        b.x_max,
                        b.y_max
                    );
                }
                Ok(())
            }
        }
        PerceiveCommand::Bench { scenes, seed, occlusion, camera, train_scenes, save, json } => {
            anyhow::ensure!(scenes > 0, "--scenes must be at least 1");
            anyhow::ensure!((0.0..=1.0).contains(&occlusion), "--occlusion must be in [0, 1], got {occlusion}");
            if camera == BenchCamera::FirstPerson {
                return first_person::run(scenes, seed, occlusion, train_scenes, save, json);
            }
            let config = DetectorConfig::default();
            let (mut preds, mut truths) = (Vec::new(), Vec::new());
            let (mut colour_hits, mut colour_seen) = (0usize, 0usize);
            let mut detect_s = 0.0;
            let mut size = [0, 0];
            for k in 0..scenes {
                let scene = top_down::scene(seed, k as u64, occlusion)?;
                size = [scene.image.width(), scene.image.height()];
                let t = Instant::now();
                let detections = detect(&scene.image, &config)?;
                detect_s += t.elapsed().as_secs_f64();
                for truth in &scene.truth {
                    let bbox = &truth.bbox;
                    if let Some(d) = detections
                        .iter()
                        .filter(|d| d.bbox.iou(bbox) >= 0.5)
                        .max_by(|a, b| a.bbox.iou(bbox).total_cmp(&b.bbox.iou(bbox)))
                    {
                        colour_seen += 1;
                        colour_hits += usize::from(d.color == truth.colour);
                    }
                }
                preds.push(
                    detections
                        .iter()
                        .map(|d| LabeledBox { class: d.class, bbox: d.bbox, score: d.confidence })
                        .collect(),
                );
                truths.push(
                    scene.truth.iter().map(|t| LabeledBox { class: t.class, bbox: t.bbox, score: 1.0 }).collect(),
                );
            }
            let r = evaluate(&preds, &truths, 0.5);
            emit(
                json,
                &BenchOutput {
                    scenes,
                    objects: r.objects,
                    predictions: r.predictions,
                    precision: r.precision,
                    recall: r.recall,
                    map50: r.map,
                    ap_per_class: r.ap_per_class,
                    class_accuracy: r.class_accuracy,
                    color_accuracy: if colour_seen == 0 { 1.0 } else { colour_hits as f64 / colour_seen as f64 },
                    ms_per_image: 1e3 * detect_s / scenes as f64,
                    image_size: size,
                    seed,
                    occlusion,
                    machine: MachineInfo::read(),
                },
            )
        }
        PerceiveCommand::Plane { clouds, points, outliers, noise, iterations, seed, json } => {
            anyhow::ensure!(clouds > 0, "--clouds must be at least 1");
            anyhow::ensure!(points >= 10, "--points must be at least 10, got {points}");
            anyhow::ensure!(noise > 0.0 && noise.is_finite(), "--noise must be > 0, got {noise}");
            let threshold = 3.0 * noise;
            let (mut angles, mut offsets, mut recalls, mut precisions) =
                (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            let mut fit_s = 0.0;
            for k in 0..clouds as u64 {
                let cloud = ferrobot_perception::synthetic_plane_cloud(points, outliers, noise, seed.wrapping_add(k))
                    .context("--outliers")?;
                let t = Instant::now();
                let fit =
                    ferrobot_perception::ransac_plane(&cloud.points, threshold, iterations, seed.wrapping_add(k))?;
                fit_s += t.elapsed().as_secs_f64();
                angles.push(ferrobot_perception::normal_angle(fit.normal, cloud.normal).to_degrees());
                offsets.push((fit.offset - cloud.offset).abs());
                let found = fit.inliers.iter().filter(|&&i| i < cloud.plane_points).count() as f64;
                recalls.push(found / cloud.plane_points.max(1) as f64);
                precisions.push(if fit.inliers.is_empty() { 0.0 } else { found / fit.inliers.len() as f64 });
            }
            let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
            emit(
                json,
                &PlaneOutput {
                    clouds,
                    points,
                    outliers,
                    noise_m: noise,
                    threshold_m: threshold,
                    seed,
                    mean_normal_error_deg: mean(&angles),
                    max_normal_error_deg: angles.iter().copied().fold(0.0, f64::max),
                    mean_offset_error_m: mean(&offsets),
                    mean_inlier_recall: mean(&recalls),
                    min_inlier_recall: recalls.iter().copied().fold(1.0, f64::min),
                    mean_inlier_precision: mean(&precisions),
                    ms_per_cloud: 1e3 * fit_s / clouds as f64,
                    machine: MachineInfo::read(),
                },
            )
        }
    }
}
