//! The pinhole camera with Brown–Conrady distortion, in OpenCV's convention.

use nalgebra::{Matrix2, Matrix3, Point2, Point3, Vector2};
use serde::{Deserialize, Serialize};

/// Brown–Conrady lens distortion: radial k1, k2, k3 and tangential p1, p2 (OpenCV's order and
/// model), applied to normalized image coordinates (x = X/Z, y = Y/Z).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Distortion {
    /// First radial coefficient (of r²).
    pub k1: f64,
    /// Second radial coefficient (of r⁴).
    pub k2: f64,
    /// First tangential coefficient.
    pub p1: f64,
    /// Second tangential coefficient.
    pub p2: f64,
    /// Third radial coefficient (of r⁶).
    pub k3: f64,
}

impl Distortion {
    /// The coefficients in OpenCV's order (k1, k2, p1, p2, k3).
    pub fn to_array(&self) -> [f64; 5] {
        [self.k1, self.k2, self.p1, self.p2, self.k3]
    }

    /// From coefficients in OpenCV's order (k1, k2, p1, p2, k3).
    pub fn from_array(c: [f64; 5]) -> Distortion {
        Distortion { k1: c[0], k2: c[1], p1: c[2], p2: c[3], k3: c[4] }
    }

    /// Distorts normalized coordinates: x_d = x·(1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2x²),
    /// y_d likewise (Brown 1966; OpenCV's `projectPoints`).
    pub fn apply(&self, p: Vector2<f64>) -> Vector2<f64> {
        let (x, y) = (p.x, p.y);
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        Vector2::new(
            x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x),
            y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y,
        )
    }

    /// The Jacobian of [`apply`](Self::apply) at `p`.
    fn jacobian(&self, p: Vector2<f64>) -> Matrix2<f64> {
        let (x, y) = (p.x, p.y);
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        // d(radial)/d(r²)
        let dradial = self.k1 + r2 * (2.0 * self.k2 + 3.0 * r2 * self.k3);
        Matrix2::new(
            radial + 2.0 * x * x * dradial + 2.0 * self.p1 * y + 6.0 * self.p2 * x,
            2.0 * x * y * dradial + 2.0 * self.p1 * x + 2.0 * self.p2 * y,
            2.0 * x * y * dradial + 2.0 * self.p1 * x + 2.0 * self.p2 * y,
            radial + 2.0 * y * y * dradial + 6.0 * self.p1 * y + 2.0 * self.p2 * x,
        )
    }

    /// Inverts [`apply`](Self::apply) by Newton's method from the distorted point (the inverse
    /// has no closed form). Converges to ~1e-12 for the distortions real lenses have.
    pub fn remove(&self, distorted: Vector2<f64>) -> Vector2<f64> {
        let mut p = distorted;
        for _ in 0..20 {
            let error = self.apply(p) - distorted;
            if error.norm_squared() < 1e-26 {
                break;
            }
            match self.jacobian(p).try_inverse() {
                Some(inverse) => p -= inverse * error,
                None => break,
            }
        }
        p
    }
}

/// Camera intrinsics: image size, focal lengths and principal point (px), and distortion.
/// Pixel centres are at integer coordinates (OpenCV's convention).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Intrinsics {
    /// Image width (px).
    pub width_px: u32,
    /// Image height (px).
    pub height_px: u32,
    /// Focal length along x (px).
    pub fx: f64,
    /// Focal length along y (px).
    pub fy: f64,
    /// Principal point x (px).
    pub cx: f64,
    /// Principal point y (px).
    pub cy: f64,
    /// Lens distortion.
    pub distortion: Distortion,
}

impl Intrinsics {
    /// The camera matrix K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]].
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    /// Projects a point in the camera frame (m, z forward) to pixels; `None` behind the camera.
    pub fn project(&self, p: &Point3<f64>) -> Option<Point2<f64>> {
        if p.z <= 1e-9 {
            return None;
        }
        let d = self.distortion.apply(Vector2::new(p.x / p.z, p.y / p.z));
        Some(Point2::new(self.fx * d.x + self.cx, self.fy * d.y + self.cy))
    }

    /// The undistorted normalized coordinates (x/z, y/z) of the ray through pixel (u, v).
    pub fn unproject(&self, pixel: Point2<f64>) -> Vector2<f64> {
        let distorted = Vector2::new((pixel.x - self.cx) / self.fx, (pixel.y - self.cy) / self.fy);
        self.distortion.remove(distorted)
    }

    /// Whether a pixel lies inside the image with `margin_px` to spare on every side.
    pub fn contains(&self, pixel: &Point2<f64>, margin_px: f64) -> bool {
        pixel.x >= margin_px
            && pixel.y >= margin_px
            && pixel.x <= f64::from(self.width_px) - 1.0 - margin_px
            && pixel.y <= f64::from(self.height_px) - 1.0 - margin_px
    }
}
