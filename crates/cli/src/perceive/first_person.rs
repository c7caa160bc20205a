//! `bench perception --camera first-person`: a robot looks at random objects through its forward
//! camera (the simulator's shape-true first-person renderer); silhouettes are classified by a
//! random forest trained on other rendered scenes; detections are projected into the world and
//! scored against ground truth boxes (the pixels each object owns in the render) and poses.

use crate::output::{MachineInfo, emit};
use anyhow::Context;
use ferrobot_core::Pose2;
use ferrobot_perception::{
    BoundingBox, DetectorConfig, FirstPersonDetection, LabeledBox, ObjectClass, PinholeCamera, ScanRef,
    SilhouetteClassifier, SilhouetteFeatures, classify_detections, evaluate, from_color_image, locate,
    scale_brightness, segment_first_person,
};
use ferrobot_sim::{
    CAMERA_HEIGHT_M, CameraKind, CameraSpec, Owner, RobotSpec, Scenario, Shape, Vec2, World, capture_camera,
    first_person_owners,
};
use rand::Rng;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

/// Image size and field of view of the bench camera (62.2°: the pick-and-sort robot's camera).
const WIDTH: u32 = 320;
const HEIGHT: u32 = 240;
const FOV_DEG: f64 = 62.2;
const SCENE_COLOURS: [&str; 8] = ["red", "orange", "yellow", "green", "cyan", "blue", "purple", "magenta"];
/// Training scenes come from indices far above any evaluation scene's.
const TRAIN_OFFSET: u64 = 1 << 40;

/// One object's ground truth in a scene.
struct Truth {
    class: ObjectClass,
    colour: String,
    bbox: BoundingBox,
    position: [f64; 2],
    occluded: bool,
    cut: bool,
}

/// A rendered first-person scene.
struct Scene {
    image: image::RgbImage,
    truth: Vec<Truth>,
    eye: Pose2,
    sensor: Pose2,
    angle_min: f64,
    increment: f64,
    scan: Vec<f64>,
}

fn camera() -> anyhow::Result<PinholeCamera> {
    Ok(PinholeCamera::new(WIDTH, HEIGHT, FOV_DEG.to_radians(), CAMERA_HEIGHT_M)?)
}

/// Scene `index` of `seed`: a TurtleBot3 with a forward camera and its LiDAR at the centre of a
/// walled 4 m room at a random heading; 2–6 objects (ball, kettlebell, cube, book, dumbbell) of
/// random size, yaw and colour 0.4–1.2 m ahead, centred anywhere across the field of view (so
/// some are cut by its edges); with probability `occlusion` an object is put behind an earlier one on nearly the
/// same bearing (nearer objects always hide what is behind them); a brightness scale in
/// [0.8, 1.1]. Footprints never overlap.
fn scene(seed: u64, index: u64, occlusion: f64) -> anyhow::Result<Scene> {
    let mut rng = ferrobot_core::seeded_rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(index ^ 0xF1));
    let mut scenario = Scenario::empty(Vec2::new(-2.0, -2.0), Vec2::new(2.0, 2.0));
    let theta = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
    let pose = Pose2::new(0.0, 0.0, theta);
    let mut robot = RobotSpec::turtlebot3_burger("camera", pose);
    let fov = FOV_DEG.to_radians();
    robot.camera =
        Some(CameraSpec { kind: CameraKind::FirstPerson, width: WIDTH, height: HEIGHT, fov_rad: fov, view_m: 2.0 });
    let radius = robot.radius_m;
    scenario.robots.push(robot);
    let eye = Vec2::new(0.0, 0.0) + Vec2::from_angle(theta) * radius;
    let n = rng.random_range(2..=6);
    // (centre, bounding radius, bearing from the eye, range from the eye) of what is placed.
    let mut placed: Vec<(Vec2, f64, f64, f64)> = Vec::new();
    let mut classes = Vec::new();
    for i in 0..n {
        let class =
            [ObjectClass::Ball, ObjectClass::Cube, ObjectClass::Book, ObjectClass::Dumbbell][rng.random_range(0..4)];
        let (kind, shape) = match class {
            ObjectClass::Ball if rng.random_bool(0.5) => {
                ("kettlebell", Shape::Circle { radius: rng.random_range(0.04..0.065) })
            }
            ObjectClass::Ball => ("ball", Shape::Circle { radius: rng.random_range(0.03..0.06) }),
            ObjectClass::Cube => {
                let s = rng.random_range(0.06..0.12);
                ("cube", Shape::Box { width: s, height: s })
            }
            ObjectClass::Book => {
                let s = rng.random_range(0.07..0.1);
                ("book", Shape::Box { width: s * rng.random_range(1.45..1.75), height: s })
            }
            ObjectClass::Dumbbell => {
                let s = rng.random_range(0.035..0.05);
                ("dumbbell", Shape::Box { width: s * rng.random_range(2.5..3.2), height: s })
            }
        };
        let reach = shape.bounding_radius();
        let behind = !placed.is_empty() && rng.random_bool(occlusion);
        let spot = (0..200).find_map(|_| {
            let (bearing, range) = if behind {
                let (_, r, b, d) = placed[rng.random_range(0..placed.len())];
                (b + rng.random_range(-0.8..0.8) * (r / d), d + rng.random_range(0.12..0.35))
            } else {
                (rng.random_range(-0.5..0.5) * fov, rng.random_range(0.4..1.2))
            };
            let p = eye + Vec2::from_angle(theta + bearing) * range;
            let free = p.length() > radius + reach + 0.02
                && placed.iter().all(|(q, r, ..)| p.distance(*q) > r + reach + 0.015);
            free.then_some((p, bearing, range))
        });
        let Some((p, bearing, range)) = spot else { continue };
        placed.push((p, reach, bearing, range));
        let colour = SCENE_COLOURS[rng.random_range(0..SCENE_COLOURS.len())];
        scenario.objects.push(super::scene_object(i, kind, colour, shape, p.x, p.y, &mut rng)?);
        classes.push((class, colour.to_string()));
    }
    let world = World::new(scenario, seed).context("building the bench scene")?;
    let frame = capture_camera(&world, 0).context("the bench robot has a camera")?;
    let image = scale_brightness(&from_color_image(&frame)?, rng.random_range(0.8..1.1))?;
    // Ground truth: the pixels each object owns in the render, against its unoccluded
    // silhouette; objects less than 40 % visible, or under 12 px, are left out.
    let owners = first_person_owners(&world, 0, None).context("first-person owners")?;
    let mut truth = Vec::new();
    for (i, (class, colour)) in classes.into_iter().enumerate() {
        let me = Some(Owner::new(Owner::OBJECT, i));
        let alone = first_person_owners(&world, 0, Some(i)).context("first-person owners")?;
        let whole = alone.iter().filter(|&&o| o == me).count();
        let (mut count, mut b) = (0usize, (u32::MAX, u32::MAX, 0u32, 0u32));
        for (k, _) in owners.iter().enumerate().filter(|(_, o)| **o == me) {
            let (x, y) = ((k % WIDTH as usize) as u32, (k / WIDTH as usize) as u32);
            count += 1;
            b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
        }
        if count < 12 || (count as f64) < 0.4 * whole as f64 {
            continue;
        }
        let cut = alone.iter().enumerate().any(|(k, &o)| {
            let (x, y) = (k % WIDTH as usize, k / WIDTH as usize);
            o == me && (x == 0 || y == 0 || x + 1 == WIDTH as usize || y + 1 == HEIGHT as usize)
        });
        let o = &world.objects[i];
        truth.push(Truth {
            class,
            colour,
            bbox: BoundingBox {
                x_min: f64::from(b.0),
                y_min: f64::from(b.1),
                x_max: f64::from(b.2) + 1.0,
                y_max: f64::from(b.3) + 1.0,
            },
            position: [o.pose.x, o.pose.y],
            occluded: (count as f64) < 0.95 * whole as f64,
            cut,
        });
    }
    let r = &world.robots[0];
    let lidar = r.spec.lidar.context("the bench robot has a LiDAR")?;
    let offset = lidar.offset.rotated(theta);
    Ok(Scene {
        image,
        truth,
        eye: Pose2::new(eye.x, eye.y, theta),
        sensor: Pose2::new(offset.x, offset.y, theta),
        angle_min: lidar.angle_min_rad(),
        increment: lidar.angle_increment_rad(),
        scan: r.scan.clone(),
    })
}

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
