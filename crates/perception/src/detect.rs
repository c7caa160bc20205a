//! The colour-and-shape detector: segment each colour, clean, label, classify.

use crate::binary::{connected_components, open_reconstruct, segment_hsv};
use crate::color::{ColorRange, default_palette, rgb_to_hsv};
use crate::error::{Result, check_positive};
use crate::eval::BoundingBox;
use crate::shape::{ObjectClass, ShapeFeatures, classify, shape_features};
use ferrobot_core::Pose2;
use image::{Rgb, RgbImage};
use serde::Serialize;

/// Detector settings.
#[derive(Clone, Debug, PartialEq)]
pub struct DetectorConfig {
    /// Colours to look for.
    pub colors: Vec<ColorRange>,
    /// Components smaller than this (px) are noise.
    pub min_area: usize,
    /// Radius of the opening (with reconstruction) that removes specks; 0 turns it off.
    pub open_radius: usize,
    /// RDP tolerance as a fraction of the perimeter.
    pub rdp_fraction: f64,
}

impl Default for DetectorConfig {
    fn default() -> Self {
        Self { colors: default_palette(), min_area: 12, open_radius: 1, rdp_fraction: 0.03 }
    }
}

/// One detected object.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Detection {
    /// Shape class.
    pub class: ObjectClass,
    /// Name of the colour range it was segmented with.
    pub color: String,
    /// Confidence in `[0.5, 1]`.
    pub confidence: f64,
    /// Bounding box in pixels.
    pub bbox: BoundingBox,
    /// Centroid (column, row) in pixels, continuous coordinates (pixel centres at +0.5).
    pub centroid: [f64; 2],
    /// The features the class came from.
    pub features: ShapeFeatures,
}

/// Detects objects of every configured colour in `image`, in colour order, then raster order.
pub fn detect(image: &RgbImage, config: &DetectorConfig) -> Result<Vec<Detection>> {
    check_positive("rdp_fraction", config.rdp_fraction)?;
    let mut out = Vec::new();
    let hsv: Vec<_> = image.pixels().map(|p| rgb_to_hsv(p.0)).collect();
    let (w, h) = (image.width() as usize, image.height() as usize);
    for range in &config.colors {
        let raw = segment_hsv(&hsv, w, h, range);
        // Most colours are absent from a given image: skip their morphology.
        if raw.data.iter().filter(|&&b| b).take(config.min_area.max(1)).count() < config.min_area.max(1) {
            continue;
        }
        let mask = open_reconstruct(&raw, config.open_radius);
        let labels = connected_components(&mask);
        for c in &labels.components {
            if c.area < config.min_area.max(1) {
                continue;
            }
            let features = shape_features(&labels, c, config.rdp_fraction)?;
            let (class, confidence) = classify(&features);
            out.push(Detection {
                class,
                color: range.name.clone(),
                confidence,
                bbox: BoundingBox::from_pixels(c.bbox),
                centroid: [c.centroid[0] + 0.5, c.centroid[1] + 0.5],
                features,
            });
        }
    }
    Ok(out)
}

/// The detection whose centroid is nearest the centre of a `width × height` image (the seed's
/// "the object in front of me"); ties go to the earlier detection.
pub fn nearest_to_center(detections: &[Detection], width: u32, height: u32) -> Option<&Detection> {
    let (cx, cy) = (f64::from(width) / 2.0, f64::from(height) / 2.0);
    let d2 = |d: &Detection| (d.centroid[0] - cx).powi(2) + (d.centroid[1] - cy).powi(2);
    detections.iter().reduce(|best, d| if d2(d) < d2(best) { d } else { best })
}

/// World position (m) of image point `(column, row)` (continuous pixel coordinates) in a
/// top-down camera centred on `pose`, heading up, covering `view_m` metres along its longer
/// side — the simulator's top-down camera model.
pub fn top_down_to_world(point: [f64; 2], pose: Pose2, view_m: f64, width: u32, height: u32) -> [f64; 2] {
    let scale = view_m / f64::from(width.max(height));
    let right = (point[0] - f64::from(width) / 2.0) * scale;
    let forward = (f64::from(height) / 2.0 - point[1]) * scale;
    let (c, s) = (pose.theta.cos(), pose.theta.sin());
    // Robot frame (forward, left = -right) rotated into the world.
    [pose.x + forward * c + right * s, pose.y + forward * s - right * c]
}

/// A copy of `image` with each detection's box drawn in its colour's complement (1 px outline).
pub fn annotate(image: &RgbImage, detections: &[Detection]) -> RgbImage {
    let mut out = image.clone();
    let (w, h) = (out.width(), out.height());
    for d in detections {
        let x0 = d.bbox.x_min.max(0.0) as u32;
        let y0 = d.bbox.y_min.max(0.0) as u32;
        let x1 = ((d.bbox.x_max - 1.0).max(0.0) as u32).min(w.saturating_sub(1));
        let y1 = ((d.bbox.y_max - 1.0).max(0.0) as u32).min(h.saturating_sub(1));
        let centre = image.get_pixel(
            (d.centroid[0] as u32).min(w.saturating_sub(1)),
            (d.centroid[1] as u32).min(h.saturating_sub(1)),
        );
        let colour = Rgb(centre.0.map(|c| 255 - c));
        // Outline one pixel outside the box where possible, so the object itself stays visible.
        let (x0, y0) = (x0.saturating_sub(1), y0.saturating_sub(1));
        let (x1, y1) = ((x1 + 1).min(w.saturating_sub(1)), (y1 + 1).min(h.saturating_sub(1)));
        for x in x0..=x1 {
            out.put_pixel(x, y0, colour);
            out.put_pixel(x, y1, colour);
        }
        for y in y0..=y1 {
            out.put_pixel(x0, y, colour);
            out.put_pixel(x1, y, colour);
        }
    }
    out
}
