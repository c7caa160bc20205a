//! Drawing synthetic scenes with known answers.

use ferrobot_perception::BoundingBox;
use image::{Rgb, RgbImage};

pub const FLOOR: [u8; 3] = [230, 230, 225];
pub const RED: [u8; 3] = [220, 40, 40];
pub const BLUE: [u8; 3] = [40, 90, 220];
pub const GREEN: [u8; 3] = [40, 170, 60];

pub fn floor(w: u32, h: u32) -> RgbImage {
    RgbImage::from_pixel(w, h, Rgb(FLOOR))
}

/// Paints the pixels whose centres satisfy `inside`, returns their exact bounding box.
pub fn paint(image: &mut RgbImage, colour: [u8; 3], inside: impl Fn(f64, f64) -> bool) -> BoundingBox {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for y in 0..image.height() {
        for x in 0..image.width() {
            let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            if inside(px, py) {
                image.put_pixel(x, y, Rgb(colour));
                x0 = x0.min(f64::from(x));
                y0 = y0.min(f64::from(y));
                x1 = x1.max(f64::from(x) + 1.0);
                y1 = y1.max(f64::from(y) + 1.0);
            }
        }
    }
    BoundingBox { x_min: x0, y_min: y0, x_max: x1, y_max: y1 }
}

pub fn disc(image: &mut RgbImage, colour: [u8; 3], c: [f64; 2], r: f64) -> BoundingBox {
    paint(image, colour, |x, y| (x - c[0]).powi(2) + (y - c[1]).powi(2) <= r * r)
}

/// A `w × h` rectangle centred on `c`, rotated by `angle` (rad).
pub fn rect(image: &mut RgbImage, colour: [u8; 3], c: [f64; 2], w: f64, h: f64, angle: f64) -> BoundingBox {
    let (co, si) = (angle.cos(), angle.sin());
    paint(image, colour, |x, y| {
        let (dx, dy) = (x - c[0], y - c[1]);
        let (u, v) = (dx * co + dy * si, -dx * si + dy * co);
        u.abs() <= w / 2.0 && v.abs() <= h / 2.0
    })
}
