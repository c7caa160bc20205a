//! Detection in a robot's forward (first-person) camera: colour segmentation as in the top-down
//! detector, silhouette features that separate the simulator's shape-true profiles (a ball's
//! round outline, a dumbbell's two bells on a thin bar, a book's low wide slab, a cube's flat
//! top), a random forest over those features trained on rendered views, and projection of each
//! detection into the world from the pinhole model: bearing from the image column, range from
//! the row where the object meets the floor (the camera's height is known) or from a LiDAR beam.

use crate::binary::{Component, Labels, connected_components, open_reconstruct, segment_hsv};
use crate::color::rgb_to_hsv;
use crate::detect::DetectorConfig;
use crate::error::{PerceptionError, Result, check_positive};
use crate::eval::BoundingBox;
use crate::forest::{ForestParams, MaxFeatures, RandomForest, TreeParams};
use crate::shape::{ObjectClass, shape_features};
use ferrobot_core::Pose2;
use image::RgbImage;
use serde::Serialize;

/// A level pinhole camera at a known height: what first-person projection needs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PinholeCamera {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Horizontal field of view (rad); pixels are square.
    pub fov_rad: f64,
    /// Height of the optical centre above the floor (m).
    pub height_m: f64,
}

impl PinholeCamera {
    /// Checks the parameters.
    pub fn new(width: u32, height: u32, fov_rad: f64, height_m: f64) -> Result<Self> {
        check_positive("width", f64::from(width))?;
        check_positive("height", f64::from(height))?;
        check_positive("height_m", height_m)?;
        if !(fov_rad > 0.0 && fov_rad < std::f64::consts::PI) {
            return Err(PerceptionError::InvalidParameter {
                field: "fov_rad",
                value: fov_rad,
                reason: "must be in (0, π)",
            });
        }
        Ok(Self { width, height, fov_rad, height_m })
    }

    /// Focal length (px).
    pub fn focal_px(&self) -> f64 {
        f64::from(self.width) / 2.0 / (self.fov_rad / 2.0).tan()
    }

    /// Bearing (rad, left of the optical axis positive) of continuous image column `column`.
    pub fn bearing(&self, column: f64) -> f64 {
        ((f64::from(self.width) / 2.0 - column) / self.focal_px()).atan()
    }

    /// Depth along the optical axis (m) of the floor point seen at continuous row `row`;
    /// `None` at or above the horizon.
    pub fn floor_depth(&self, row: f64) -> Option<f64> {
        let below = (row - f64::from(self.height) / 2.0) / self.focal_px();
        (below > 1e-9).then(|| self.height_m / below)
    }

    /// Continuous row at which a point at height `z` (m) and depth `depth` (m) appears.
    pub fn row_of(&self, z: f64, depth: f64) -> f64 {
        f64::from(self.height) / 2.0 - self.focal_px() * (z - self.height_m) / depth
    }
}

/// Silhouette features of one first-person component (see [`SilhouetteFeatures::vector`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SilhouetteFeatures {
    /// Pixel count.
    pub area: f64,
    /// Box width over box height.
    pub aspect: f64,
    /// Area over box area.
    pub fill: f64,
    /// `4π·area / perimeter²`.
    pub circularity: f64,
    /// RDP polygon vertices of the outline.
    pub vertices: usize,
    /// Oriented-box fill (1 for rectangles, π/4 for discs).
    pub oriented_fill: f64,
    /// Lowest column height in the middle 40 % of the width over the tallest column: a
    /// dumbbell's bar dips, a ball's middle does not.
    pub middle_dip: f64,
    /// Column heights at a quarter and three quarters of the width over the tallest (√¾ ≈ 0.87
    /// for a disc).
    pub quarter_height: f64,
    /// Mean drop of the top edge below its highest row over the middle 60 % of the width, over
    /// the box height: 0 for a flat top, larger for a dome.
    pub top_dome: f64,
    /// The same for the bottom edge (how far it rises above its lowest row).
    pub bottom_dome: f64,
    /// Visible width (m) at the floor-contact depth.
    pub width_m: f64,
    /// Visible height (m) at the floor-contact depth.
    pub height_m: f64,
    /// Estimated height of the top edge above the floor (m), at the contact depth.
    pub top_m: f64,
    /// Whether the box touches the image border (the object is cut).
    pub cut: bool,
}

impl SilhouetteFeatures {
    /// Names of [`SilhouetteFeatures::vector`]'s entries.
    pub const NAMES: [&'static str; 12] = [
        "aspect",
        "fill",
        "circularity",
        "vertices",
        "oriented_fill",
        "middle_dip",
        "quarter_height",
        "top_dome",
        "bottom_dome",
        "width_m",
        "height_m",
        "top_m",
    ];

    /// The features a classifier sees, in [`SilhouetteFeatures::NAMES`] order.
    pub fn vector(&self) -> Vec<f64> {
        vec![
            self.aspect,
            self.fill,
            self.circularity,
            self.vertices as f64,
            self.oriented_fill,
            self.middle_dip,
            self.quarter_height,
            self.top_dome,
            self.bottom_dome,
            self.width_m,
            self.height_m,
            self.top_m,
        ]
    }
}

/// The classes a first-person classifier tells apart, in label order.
pub const FIRST_PERSON_CLASSES: [ObjectClass; 4] =
    [ObjectClass::Ball, ObjectClass::Cube, ObjectClass::Book, ObjectClass::Dumbbell];

/// A random forest over [`SilhouetteFeatures`], trained on labelled silhouettes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SilhouetteClassifier {
    forest: RandomForest,
    /// Training silhouettes.
    pub samples: usize,
}

impl SilhouetteClassifier {
    /// Trains on `(features, class)` pairs with a seeded forest of 60 trees.
    pub fn train(samples: &[(SilhouetteFeatures, ObjectClass)], seed: u64) -> Result<Self> {
        let rows: Vec<Vec<f64>> = samples.iter().map(|(f, _)| f.vector()).collect();
        let labels: Vec<usize> =
            samples.iter().map(|(_, c)| FIRST_PERSON_CLASSES.iter().position(|k| k == c).unwrap_or(0)).collect();
        let params = ForestParams {
            trees: 60,
            tree: TreeParams { min_samples_leaf: 2, max_features: MaxFeatures::Sqrt, ..TreeParams::default() },
            bootstrap: true,
        };
        Ok(Self { forest: RandomForest::fit(&rows, &labels, params, seed)?, samples: samples.len() })
    }

    /// The most probable class and its probability.
    pub fn classify(&self, features: &SilhouetteFeatures) -> Result<(ObjectClass, f64)> {
        let p = self.forest.predict_proba(&features.vector())?;
        let (best, prob) = p.iter().enumerate().fold((0, f64::MIN), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
        Ok((FIRST_PERSON_CLASSES.get(best).copied().unwrap_or(ObjectClass::Ball), prob))
    }

    /// Mean decrease in impurity per feature, in [`SilhouetteFeatures::NAMES`] order.
    pub fn feature_importances(&self) -> Vec<f64> {
        self.forest.feature_importances()
    }
}

/// One object found in a first-person image.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FirstPersonDetection {
    /// Class (the classifier's, or [`ObjectClass::Ball`] before classification).
    pub class: ObjectClass,
    /// Name of the colour range it was segmented with.
    pub color: String,
    /// Class probability.
    pub confidence: f64,
    /// Bounding box (px).
    pub bbox: BoundingBox,
    /// Centroid (column, row), continuous pixel coordinates.
    pub centroid: [f64; 2],
    /// Column (continuous) where the silhouette reaches lowest: its nearest floor contact.
    pub contact_column: f64,
    /// Row (continuous) of that contact: the lower edge of the lowest pixel.
    pub contact_row: f64,
    /// Bearing (rad, left positive) of the centroid column from the optical axis.
    pub bearing_rad: f64,
    /// Depth (m) of the floor contact along the optical axis.
    pub contact_depth_m: f64,
    /// Estimated centre of the object in the world (m).
    pub position: [f64; 2],
    /// The features the class came from.
    pub features: SilhouetteFeatures,
}

/// Segments `image` by colour and measures every component's silhouette. Classes are left to
/// [`classify_detections`]; positions assume the class is a ball until then.
pub fn segment_first_person(
    image: &RgbImage,
    camera: &PinholeCamera,
    eye: Pose2,
    config: &DetectorConfig,
) -> Result<Vec<FirstPersonDetection>> {
    check_positive("rdp_fraction", config.rdp_fraction)?;
    let (w, h) = (image.width() as usize, image.height() as usize);
    if (image.width(), image.height()) != (camera.width, camera.height) {
        return Err(PerceptionError::InvalidParameter {
            field: "image width",
            value: f64::from(image.width()),
            reason: "the image size differs from the camera's",
        });
    }
    let hsv: Vec<_> = image.pixels().map(|p| rgb_to_hsv(p.0)).collect();
    let mut out = Vec::new();
    for range in &config.colors {
        let raw = segment_hsv(&hsv, w, h, range);
        if raw.data.iter().filter(|&&b| b).take(config.min_area.max(1)).count() < config.min_area.max(1) {
            continue;
        }
        let labels = connected_components(&open_reconstruct(&raw, config.open_radius));
        for c in &labels.components {
            if c.area < config.min_area.max(1) {
                continue;
            }
            let features = silhouette(&labels, c, camera, config.rdp_fraction)?;
            let (contact_column, contact_row) = contact(&labels, c);
            let depth = camera.floor_depth(contact_row).unwrap_or(f64::INFINITY).min(50.0);
            let mut d = FirstPersonDetection {
                class: ObjectClass::Ball,
                color: range.name.clone(),
                confidence: 0.5,
                bbox: BoundingBox::from_pixels(c.bbox),
                centroid: [c.centroid[0] + 0.5, c.centroid[1] + 0.5],
                contact_column,
                contact_row,
                bearing_rad: camera.bearing(c.centroid[0] + 0.5),
                contact_depth_m: depth,
                position: [0.0, 0.0],
                features,
            };
            d.position = locate(&d, camera, eye, None);
            out.push(d);
        }
    }
    Ok(out)
}

/// Classifies every detection with `classifier` and re-estimates its position for the class.
pub fn classify_detections(
    detections: &mut [FirstPersonDetection],
    classifier: &SilhouetteClassifier,
    camera: &PinholeCamera,
    eye: Pose2,
) -> Result<()> {
    for d in detections.iter_mut() {
        let (class, p) = classifier.classify(&d.features)?;
        d.class = class;
        d.confidence = p;
        d.position = locate(d, camera, eye, None);
    }
    Ok(())
}

/// A planar LiDAR scan in the robot frame, to range detections with.
#[derive(Clone, Copy, Debug)]
pub struct ScanRef<'a> {
    /// The sensor's pose in the world.
    pub sensor: Pose2,
    /// Bearing of beam 0 in the sensor frame (rad).
    pub angle_min_rad: f64,
    /// Angle between beams (rad).
    pub angle_increment_rad: f64,
    /// Ranges (m), `inf` where nothing was hit.
    pub ranges: &'a [f64],
}

/// The world position (m) of detection `d` seen by `camera` at `eye` (the camera pose, heading
/// along the optical axis): on the centroid column's ray, at the depth of the near surface plus
/// the object's estimated half depth. The near surface lies on the contact column's ray at the
/// floor contact depth — or, with `scan`, at the LiDAR range where the beam towards that point agrees
/// with it to 0.15 m (so a nearer occluder's beam is not taken). Round profiles (balls,
/// dumbbells) touch the floor under their centre line, so their silhouette's lowest point is
/// already the centre's depth; flat-faced ones (cubes, books) are centred half their visible
/// width behind the near face (exact for a square at any yaw). A LiDAR beam meets the near
/// surface of every shape, so ranged balls are centred half their width behind it too, and
/// dumbbells a bell radius.
pub fn locate(d: &FirstPersonDetection, camera: &PinholeCamera, eye: Pose2, scan: Option<ScanRef<'_>>) -> [f64; 2] {
    let bearing = camera.bearing(d.contact_column);
    let along = d.contact_depth_m / bearing.cos().max(1e-6);
    let heading = eye.theta + bearing;
    let mut near = [eye.x + along * heading.cos(), eye.y + along * heading.sin()];
    let mut ranged = false;
    if let Some(s) = scan
        && s.angle_increment_rad > 0.0
        && !s.ranges.is_empty()
    {
        let (dx, dy) = (near[0] - s.sensor.x, near[1] - s.sensor.y);
        let expected = dx.hypot(dy);
        let beam_angle = dy.atan2(dx) - s.sensor.theta - s.angle_min_rad;
        let n = s.ranges.len();
        let k = (beam_angle.rem_euclid(std::f64::consts::TAU) / s.angle_increment_rad).round() as usize % n;
        // The angle increment tiles the full turn for a 360° scanner; a narrower one may miss.
        let angle = s.sensor.theta + s.angle_min_rad + s.angle_increment_rad * k as f64;
        let range = s.ranges[k];
        if range.is_finite() && (range - expected).abs() <= 0.15 {
            ranged = true;
            // Along the camera ray, to where the beam's range circle crosses it.
            let ray = [heading.cos(), heading.sin()];
            let m = [eye.x - s.sensor.x, eye.y - s.sensor.y];
            let b = m[0] * ray[0] + m[1] * ray[1];
            let disc = b * b - (m[0] * m[0] + m[1] * m[1] - range * range);
            near = if disc >= 0.0 {
                let t = -b + disc.sqrt();
                [eye.x + t * ray[0], eye.y + t * ray[1]]
            } else {
                [s.sensor.x + range * angle.cos(), s.sensor.y + range * angle.sin()]
            };
        }
    }
    let half_width = d.features.width_m / 2.0;
    let behind = match (d.class, ranged) {
        (ObjectClass::Ball | ObjectClass::Dumbbell, false) => 0.0,
        (ObjectClass::Cube | ObjectClass::Book, _) | (ObjectClass::Ball, true) => half_width,
        // A beam meets a bell's curved side: the centre line is a bell radius behind.
        (ObjectClass::Dumbbell, true) => half_width.min(d.features.height_m / 2.0),
    };
    // The contact may be off to one side (a dumbbell's nearer bell, a cube's corner): keep its
    // depth along the optical axis and put the centre on the centroid's ray.
    let depth = (near[0] - eye.x) * eye.theta.cos() + (near[1] - eye.y) * eye.theta.sin() + behind;
    let centre_heading = eye.theta + d.bearing_rad;
    let t = depth / d.bearing_rad.cos().max(1e-6);
    [eye.x + t * centre_heading.cos(), eye.y + t * centre_heading.sin()]
}

/// (column, row) of the silhouette's lowest point: the centre of the run of columns that reach
/// the lowest row, and that row's lower edge.
fn contact(labels: &Labels, c: &Component) -> (f64, f64) {
    let b = c.bbox;
    let w = labels.width;
    let mut lowest = 0u32;
    let (mut sum, mut n) = (0.0, 0.0);
    for x in b.x_min..=b.x_max {
        let Some(bottom) = (b.y_min..=b.y_max).rev().find(|&y| labels.labels[y as usize * w + x as usize] == c.label)
        else {
            continue;
        };
        if bottom > lowest {
            (lowest, sum, n) = (bottom, 0.0, 0.0);
        }
        if bottom == lowest {
            sum += f64::from(x) + 0.5;
            n += 1.0;
        }
    }
    (if n > 0.0 { sum / n } else { c.centroid[0] + 0.5 }, f64::from(lowest) + 1.0)
}

fn silhouette(labels: &Labels, c: &Component, camera: &PinholeCamera, rdp_fraction: f64) -> Result<SilhouetteFeatures> {
    let shape = shape_features(labels, c, rdp_fraction)?;
    let b = c.bbox;
    let w = labels.width;
    let (bw, bh) = (f64::from(b.x_max - b.x_min + 1), f64::from(b.y_max - b.y_min + 1));
    // Per column: (count, top, bottom) of the component's pixels.
    let cols: Vec<(f64, f64, f64)> = (b.x_min..=b.x_max)
        .map(|x| {
            let mut rows = (b.y_min..=b.y_max).filter(|&y| labels.labels[y as usize * w + x as usize] == c.label);
            let first = rows.next();
            let (mut count, mut last) = (usize::from(first.is_some()), first);
            for y in rows {
                count += 1;
                last = Some(y);
            }
            (count as f64, first.map_or(f64::NAN, f64::from), last.map_or(f64::NAN, f64::from))
        })
        .collect();
    let n = cols.len();
    let tallest = cols.iter().map(|c| c.0).fold(0.0, f64::max).max(1.0);
    let span = |a: f64, z: f64| (((n as f64) * a) as usize).min(n - 1)..=(((n as f64) * z) as usize).min(n - 1);
    let middle_dip = cols[span(0.3, 0.7)].iter().map(|c| c.0).fold(f64::MAX, f64::min) / tallest;
    let quarter_height = 0.5 * (cols[(n / 4).min(n - 1)].0 + cols[(3 * n / 4).min(n - 1)].0) / tallest;
    let mid = &cols[span(0.2, 0.8)];
    let top_min = f64::from(b.y_min);
    let bottom_max = f64::from(b.y_max);
    let mean = |v: &mut dyn Iterator<Item = f64>| {
        let (s, k) = v.fold((0.0, 0.0), |(s, k), x| if x.is_nan() { (s, k) } else { (s + x, k + 1.0) });
        if k > 0.0 { s / k } else { 0.0 }
    };
    let top_dome = mean(&mut mid.iter().map(|c| c.1 - top_min)) / bh;
    let bottom_dome = mean(&mut mid.iter().map(|c| bottom_max - c.2)) / bh;
    let depth = camera.floor_depth(bottom_max + 1.0).unwrap_or(50.0).min(50.0);
    let focal = camera.focal_px();
    let cut = b.x_min == 0 || b.y_min == 0 || b.x_max + 1 >= camera.width || b.y_max + 1 >= camera.height;
    Ok(SilhouetteFeatures {
        area: c.area as f64,
        aspect: bw / bh,
        fill: c.area as f64 / (bw * bh),
        circularity: shape.circularity,
        vertices: shape.vertices,
        oriented_fill: shape.fill,
        middle_dip,
        quarter_height,
        top_dome,
        bottom_dome,
        width_m: bw * depth / focal,
        height_m: bh * depth / focal,
        top_m: camera.height_m - (f64::from(camera.height) / 2.0 - top_min) * depth / focal,
        cut,
    })
}
