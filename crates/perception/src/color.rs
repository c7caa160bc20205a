//! HSV conversion and per-colour ranges.

use crate::error::{PerceptionError, Result, check_positive};
use image::RgbImage;
use serde::Serialize;

/// A colour in HSV: hue in degrees `[0, 360)`, saturation and value in `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Hsv {
    /// Hue (degrees).
    pub h: f32,
    /// Saturation.
    pub s: f32,
    /// Value (brightness).
    pub v: f32,
}

/// Converts an RGB pixel to HSV (the hexcone model).
pub fn rgb_to_hsv(rgb: [u8; 3]) -> Hsv {
    let [r, g, b] = rgb.map(|c| f32::from(c) / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let d = max - min;
    let h = if d <= 0.0 {
        0.0
    } else if max == r {
        60.0 * ((g - b) / d).rem_euclid(6.0)
    } else if max == g {
        60.0 * ((b - r) / d + 2.0)
    } else {
        60.0 * ((r - g) / d + 4.0)
    };
    let s = if max <= 0.0 { 0.0 } else { d / max };
    Hsv { h: h.rem_euclid(360.0), s, v: max }
}

/// A named HSV box. The hue interval wraps through 0° when `hue_min > hue_max` (red).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ColorRange {
    /// The colour's name, copied into detections.
    pub name: String,
    /// Lowest hue (degrees).
    pub hue_min: f32,
    /// Highest hue (degrees); below `hue_min` means the interval wraps through 0°.
    pub hue_max: f32,
    /// Lowest saturation.
    pub sat_min: f32,
    /// Lowest value.
    pub val_min: f32,
    /// Highest value (keeps brown apart from orange).
    pub val_max: f32,
}

impl ColorRange {
    /// A checked range: hues in `[0, 360]`, saturation and value bounds in `[0, 1]`, `val_min ≤ val_max`.
    pub fn new(name: &str, hue_min: f32, hue_max: f32, sat_min: f32, val_min: f32, val_max: f32) -> Result<Self> {
        let bad =
            |field, value: f32, reason| PerceptionError::InvalidParameter { field, value: f64::from(value), reason };
        for (field, v) in [("hue_min", hue_min), ("hue_max", hue_max)] {
            if !(0.0..=360.0).contains(&v) {
                return Err(bad(field, v, "hue must be in [0, 360]"));
            }
        }
        for (field, v) in [("sat_min", sat_min), ("val_min", val_min), ("val_max", val_max)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(bad(field, v, "must be in [0, 1]"));
            }
        }
        if val_min > val_max {
            return Err(bad("val_min", val_min, "must not exceed val_max"));
        }
        Ok(Self { name: name.to_string(), hue_min, hue_max, sat_min, val_min, val_max })
    }

    /// Whether `hsv` lies in this range.
    pub fn contains(&self, hsv: Hsv) -> bool {
        let hue_ok = if self.hue_min <= self.hue_max {
            hsv.h >= self.hue_min && hsv.h <= self.hue_max
        } else {
            hsv.h >= self.hue_min || hsv.h <= self.hue_max
        };
        hue_ok && hsv.s >= self.sat_min && hsv.v >= self.val_min && hsv.v <= self.val_max
    }
}

/// Ranges for the simulator's saturated colours (red green blue yellow orange purple cyan magenta
/// brown). Achromatic colours (black, white, grey) are left out on purpose: floors, walls and
/// robots are drawn in them, so they are background.
pub fn default_palette() -> Vec<ColorRange> {
    // (name, hue_min, hue_max, sat_min, val_min, val_max): each hue window is centred on the
    // simulator's colour with margins of ≥ 15° to its neighbours, so lighting shifts survive.
    let table: [(&str, f32, f32, f32, f32, f32); 9] = [
        ("red", 345.0, 12.0, 0.45, 0.30, 1.0),
        ("orange", 18.0, 40.0, 0.50, 0.72, 1.0),
        ("brown", 18.0, 40.0, 0.40, 0.25, 0.70),
        ("yellow", 42.0, 70.0, 0.50, 0.50, 1.0),
        ("green", 90.0, 160.0, 0.35, 0.25, 1.0),
        ("cyan", 170.0, 200.0, 0.45, 0.30, 1.0),
        ("blue", 205.0, 250.0, 0.45, 0.30, 1.0),
        ("purple", 260.0, 300.0, 0.40, 0.30, 1.0),
        ("magenta", 305.0, 340.0, 0.45, 0.30, 1.0),
    ];
    table
        .iter()
        .map(|&(n, a, b, s, v0, v1)| ColorRange {
            name: n.to_string(),
            hue_min: a,
            hue_max: b,
            sat_min: s,
            val_min: v0,
            val_max: v1,
        })
        .collect()
}

/// The default ranges for the named colours, in the order given; unknown names are errors.
pub fn palette_for(names: &[&str]) -> Result<Vec<ColorRange>> {
    let all = default_palette();
    names
        .iter()
        .map(|name| {
            all.iter().find(|r| r.name.eq_ignore_ascii_case(name.trim())).cloned().ok_or_else(|| {
                PerceptionError::UnknownColor {
                    name: (*name).to_string(),
                    known: all.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(", "),
                }
            })
        })
        .collect()
}

/// Scales every pixel's brightness by `factor` (a lighting change), saturating at 255.
pub fn scale_brightness(image: &RgbImage, factor: f64) -> Result<RgbImage> {
    check_positive("factor", factor)?;
    let mut out = image.clone();
    for p in out.pixels_mut() {
        for c in &mut p.0 {
            *c = (f64::from(*c) * factor).round().clamp(0.0, 255.0) as u8;
        }
    }
    Ok(out)
}

/// Converts the simulator's (and hardware's) colour image into an [`RgbImage`].
pub fn from_color_image(image: &ferrobot_core::hardware::ColorImage) -> Result<RgbImage> {
    let err = PerceptionError::ImageSize { width: image.width, height: image.height, len: image.rgb.len() };
    if image.rgb.len() as u64 != u64::from(image.width) * u64::from(image.height) * 3 {
        return Err(err);
    }
    RgbImage::from_raw(image.width, image.height, image.rgb.clone()).ok_or(err)
}
