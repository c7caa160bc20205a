//! `ferrobot perceive …`: detect coloured objects in images; measure the detector on scenes
//! rendered by the simulator's top-down camera against their ground truth; measure RANSAC plane
//! fitting on synthetic clouds with known planes.

use crate::output::{MachineInfo, emit};
use anyhow::Context;
use clap::Subcommand;
use ferrobot_core::Pose2;
use ferrobot_perception::{
    BoundingBox, Detection, DetectorConfig, LabeledBox, ObjectClass, detect, evaluate, from_color_image,
    nearest_to_center, palette_for, scale_brightness, top_down_to_world,
};
use ferrobot_sim::{
    CameraKind, CameraSpec, Object, RobotSpec, Scenario, Shape, Vec2, World, capture_camera, colour_by_name,
};
use rand::Rng;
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
                let scene = random_scene(seed, k as u64, occlusion)?;
                size = [scene.image.width(), scene.image.height()];
                let t = Instant::now();
                let detections = detect(&scene.image, &config)?;
                detect_s += t.elapsed().as_secs_f64();
                for (_, colour, bbox) in &scene.truth {
                    if let Some(d) = detections
                        .iter()
                        .filter(|d| d.bbox.iou(bbox) >= 0.5)
                        .max_by(|a, b| a.bbox.iou(bbox).total_cmp(&b.bbox.iou(bbox)))
                    {
                        colour_seen += 1;
                        colour_hits += usize::from(&d.color == colour);
                    }
                }
                preds.push(
                    detections
                        .iter()
                        .map(|d| LabeledBox { class: d.class, bbox: d.bbox, score: d.confidence })
                        .collect(),
                );
                truths.push(
                    scene
                        .truth
                        .iter()
                        .map(|(class, _, bbox)| LabeledBox { class: *class, bbox: *bbox, score: 1.0 })
                        .collect(),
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

/// A rendered scene and its ground truth: (class, colour name, pixel box) per object.
struct Scene {
    image: image::RgbImage,
    truth: Vec<(ObjectClass, String, BoundingBox)>,
}

const VIEW_M: f64 = 1.2;
const PIXELS: u32 = 240;
const SCENE_COLOURS: [&str; 8] = ["red", "orange", "yellow", "green", "cyan", "blue", "purple", "magenta"];

/// A graspable 0.2 kg bench object at (x, y) with a random heading, in a named scene colour.
fn scene_object(
    index: usize,
    kind: &str,
    colour: &str,
    shape: Shape,
    x: f64,
    y: f64,
    rng: &mut impl Rng,
) -> anyhow::Result<Object> {
    Ok(Object {
        name: format!("object{index}"),
        kind: kind.to_string(),
        colour: colour_by_name(colour).context("scene colour")?,
        colour_name: Some(colour.to_string()),
        shape,
        pose: Pose2::new(x, y, rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)),
        mass_kg: 0.2,
        graspable: true,
        held_by: None,
    })
}

/// Scene `index` of the bench with `seed`: a robot with a top-down camera at a random heading,
/// 2–6 objects of random type, size, pose and colour in view, and a random brightness scale in
/// [0.8, 1.1] (lighting). With probability `occlusion` an object may overlap earlier ones (which
/// the simulator draws on top) or stick out of the view; otherwise objects never touch.
fn random_scene(seed: u64, index: u64, occlusion: f64) -> anyhow::Result<Scene> {
    let mut rng = ferrobot_core::seeded_rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(index));
    let mut scenario = Scenario::empty(Vec2::new(-2.0, -2.0), Vec2::new(2.0, 2.0));
    let theta = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
    let pose = Pose2::new(0.0, 0.0, theta);
    let mut robot = RobotSpec::turtlebot3_burger("camera", pose);
    robot.lidar = None;
    robot.camera =
        Some(CameraSpec { kind: CameraKind::TopDown, width: PIXELS, height: PIXELS, fov_rad: 1.0, view_m: VIEW_M });
    let robot_radius = robot.radius_m;
    scenario.robots.push(robot);
    let n = rng.random_range(2..=6);
    // Bounding circles already placed (centre, radius), the robot first: objects never overlap.
    let mut placed: Vec<(Vec2, f64)> = vec![(Vec2::new(0.0, 0.0), robot_radius)];
    let mut kinds = Vec::new();
    for i in 0..n {
        let class =
            [ObjectClass::Ball, ObjectClass::Cube, ObjectClass::Book, ObjectClass::Dumbbell][rng.random_range(0..4)];
        let shape = match class {
            ObjectClass::Ball => Shape::Circle { radius: rng.random_range(0.03..0.06) },
            ObjectClass::Cube => {
                let s = rng.random_range(0.06..0.12);
                Shape::Box { width: s, height: s }
            }
            ObjectClass::Book => {
                let s = rng.random_range(0.07..0.1);
                Shape::Box { width: s * rng.random_range(1.45..1.75), height: s }
            }
            ObjectClass::Dumbbell => {
                let s = rng.random_range(0.035..0.05);
                Shape::Box { width: s * rng.random_range(2.5..3.2), height: s }
            }
        };
        let reach = match shape {
            Shape::Circle { radius } => radius,
            Shape::Box { width, height } => 0.5 * width.hypot(height),
            _ => 0.1,
        };
        // Rejection sampling inside the view's inscribed disc (any heading keeps it in view).
        let occluded = rng.random_bool(occlusion);
        let spot = (0..200).find_map(|_| {
            let p = Vec2::new(rng.random_range(-0.6..0.6), rng.random_range(-0.6..0.6));
            let fits = if occluded {
                // Overlapping others or the frame edge is allowed, the robot (drawn on top) is not.
                p.distance(placed[0].0) > placed[0].1 + reach + 0.015 && p.x.hypot(p.y) < VIEW_M / 2.0 + 0.3 * reach
            } else {
                p.x.hypot(p.y) + reach < VIEW_M / 2.0 - 0.01
                    && placed.iter().all(|(q, r)| p.distance(*q) > r + reach + 0.015)
            };
            fits.then_some(p)
        });
        let Some(p) = spot else { continue };
        placed.push((p, reach));
        let colour = SCENE_COLOURS[rng.random_range(0..SCENE_COLOURS.len())];
        scenario.objects.push(scene_object(i, class.name(), colour, shape, p.x, p.y, &mut rng)?);
        kinds.push((class, colour.to_string()));
    }
    let world = World::new(scenario, seed).context("building the bench scene")?;
    let frame = capture_camera(&world, 0).context("the bench robot has a camera")?;
    let lighting = rng.random_range(0.8..1.1);
    let image = scale_brightness(&from_color_image(&frame)?, lighting)?;
    // Ground truth: the pixels each object owns through the camera model — the first object
    // containing a pixel's centre is drawn there, as in the simulator. Objects that are less than
    // 40 % visible (of their in-view area ignoring occlusion) are left out.
    let n = world.objects.len();
    let mut boxes = vec![(f64::MAX, f64::MAX, f64::MIN, f64::MIN); n];
    let (mut visible, mut unoccluded) = (vec![0usize; n], vec![0usize; n]);
    for row in 0..PIXELS {
        for col in 0..PIXELS {
            let (cx, cy) = (f64::from(col) + 0.5, f64::from(row) + 0.5);
            let w = top_down_to_world([cx, cy], pose, VIEW_M, PIXELS, PIXELS);
            let q = Vec2::new(w[0], w[1]);
            let mut owner = None;
            for (i, o) in world.objects.iter().enumerate() {
                if o.shape.contains(&o.pose, q) {
                    unoccluded[i] += 1;
                    owner = owner.or(Some(i));
                }
            }
            if let Some(i) = owner {
                visible[i] += 1;
                let b = &mut boxes[i];
                b.0 = b.0.min(f64::from(col));
                b.1 = b.1.min(f64::from(row));
                b.2 = b.2.max(f64::from(col) + 1.0);
                b.3 = b.3.max(f64::from(row) + 1.0);
            }
        }
    }
    let mut truth = Vec::new();
    for (i, (class, colour)) in kinds.into_iter().enumerate() {
        if visible[i] > 0 && visible[i] as f64 >= 0.4 * unoccluded[i] as f64 {
            let (x0, y0, x1, y1) = boxes[i];
            truth.push((class, colour, BoundingBox { x_min: x0, y_min: y0, x_max: x1, y_max: y1 }));
        }
    }
    Ok(Scene { image, truth })
}
