//! A small CPU renderer of the checkerboard: exact ray casting through the distorted lens,
//! supersampled where a pixel straddles an edge, with optional Gaussian pixel noise.

use nalgebra::{Isometry3, Point2, Point3, Vector2, Vector3};
use rand::Rng;
use rand_distr::{Distribution, Normal};

use crate::board::Checkerboard;
use crate::camera::Intrinsics;
use crate::error::{CalibError, Result};

/// An 8-bit grayscale image, row-major.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GrayImage {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// `width × height` grey levels, row by row.
    pub pixels: Vec<u8>,
}

impl GrayImage {
    /// The grey level at (x, y).
    pub fn get(&self, x: usize, y: usize) -> u8 {
        self.pixels[y * self.width + x]
    }

    /// The image as a binary PGM (P5) file, for looking at it.
    pub fn to_pgm(&self) -> Vec<u8> {
        let mut out = format!("P5\n{} {}\n255\n", self.width, self.height).into_bytes();
        out.extend_from_slice(&self.pixels);
        out
    }
}

/// How the board is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Samples per pixel along each axis where a pixel straddles an edge (anti-aliasing).
    pub supersampling: usize,
    /// Grey level of black squares.
    pub black: f64,
    /// Grey level of white squares and the margin.
    pub white: f64,
    /// Grey level of everything off the board.
    pub background: f64,
    /// Standard deviation of the Gaussian noise added to every pixel (grey levels, 0–255).
    pub noise_sigma: f64,
}

impl Default for RenderSettings {
    fn default() -> RenderSettings {
        RenderSettings { supersampling: 4, black: 30.0, white: 220.0, background: 100.0, noise_sigma: 2.0 }
    }
}

/// Renders one board in one camera. The undistorted rays through the pixel corners depend only
/// on the intrinsics, so they are computed once and shared by every view.
#[derive(Clone, Debug)]
pub struct BoardRenderer {
    intrinsics: Intrinsics,
    board: Checkerboard,
    settings: RenderSettings,
    /// Normalized undistorted coordinates of pixel corners (x − ½, y − ½), (width+1) × (height+1).
    corner_rays: Vec<Vector2<f64>>,
}

impl BoardRenderer {
    /// Prepares a renderer; refuses settings that cannot draw an image.
    pub fn new(intrinsics: Intrinsics, board: Checkerboard, settings: RenderSettings) -> Result<BoardRenderer> {
        board.validate()?;
        if settings.supersampling == 0 || settings.supersampling > 16 {
            return Err(CalibError::InvalidParameter {
                field: "supersampling".into(),
                reason: format!("must be 1 to 16 samples per axis, got {}", settings.supersampling),
            });
        }
        if !(settings.noise_sigma.is_finite() && settings.noise_sigma >= 0.0) {
            return Err(CalibError::InvalidParameter {
                field: "noise_px".into(),
                reason: format!("must be a finite standard deviation ≥ 0 (grey levels), got {}", settings.noise_sigma),
            });
        }
        if intrinsics.width_px == 0 || intrinsics.height_px == 0 {
            return Err(CalibError::InvalidParameter {
                field: "camera.width_px/height_px".into(),
                reason: "the image must have at least one pixel".into(),
            });
        }
        let (w, h) = (intrinsics.width_px as usize, intrinsics.height_px as usize);
        let mut corner_rays = Vec::with_capacity((w + 1) * (h + 1));
        for y in 0..=h {
            for x in 0..=w {
                corner_rays.push(intrinsics.unproject(Point2::new(x as f64 - 0.5, y as f64 - 0.5)));
            }
        }
        Ok(BoardRenderer { intrinsics, board, settings, corner_rays })
    }

    /// Grey level seen along the undistorted normalized ray `ray` (camera frame).
    fn shade(&self, board_from_camera: &Isometry3<f64>, ray: Vector2<f64>) -> f64 {
        let origin = board_from_camera.translation.vector;
        let direction = board_from_camera.rotation * Vector3::new(ray.x, ray.y, 1.0);
        if direction.z.abs() < 1e-12 {
            return self.settings.background;
        }
        let lambda = -origin.z / direction.z;
        if lambda <= 0.0 {
            return self.settings.background;
        }
        let hit = origin + lambda * direction;
        match self.board.is_white(hit.x, hit.y) {
            Some(true) => self.settings.white,
            Some(false) => self.settings.black,
            None => self.settings.background,
        }
    }

    /// Renders the board seen from `camera_from_board` (board frame → camera frame), adding
    /// noise from `rng` when the settings ask for it.
    pub fn render(&self, camera_from_board: &Isometry3<f64>, rng: &mut impl Rng) -> GrayImage {
        let (w, h) = (self.intrinsics.width_px as usize, self.intrinsics.height_px as usize);
        let board_from_camera = camera_from_board.inverse();
        // Shade every pixel corner once; a pixel whose four corners agree is uniform (squares
        // are many pixels wide), the others are supersampled through the lens.
        let corner_shades: Vec<f64> = self.corner_rays.iter().map(|&ray| self.shade(&board_from_camera, ray)).collect();
        let n = self.settings.supersampling;
        let noise = Normal::new(0.0, self.settings.noise_sigma.max(1e-300)).ok();
        let mut pixels = Vec::with_capacity(w * h);
        for y in 0..h {
            for x in 0..w {
                let c = [
                    corner_shades[y * (w + 1) + x],
                    corner_shades[y * (w + 1) + x + 1],
                    corner_shades[(y + 1) * (w + 1) + x],
                    corner_shades[(y + 1) * (w + 1) + x + 1],
                ];
                let mut value = if c.iter().all(|&v| v == c[0]) {
                    c[0]
                } else {
                    let mut sum = 0.0;
                    for sy in 0..n {
                        for sx in 0..n {
                            let pixel = Point2::new(
                                x as f64 - 0.5 + (sx as f64 + 0.5) / n as f64,
                                y as f64 - 0.5 + (sy as f64 + 0.5) / n as f64,
                            );
                            sum += self.shade(&board_from_camera, self.intrinsics.unproject(pixel));
                        }
                    }
                    sum / (n * n) as f64
                };
                if self.settings.noise_sigma > 0.0
                    && let Some(noise) = &noise
                {
                    value += noise.sample(rng);
                }
                pixels.push(value.round().clamp(0.0, 255.0) as u8);
            }
        }
        GrayImage { width: w, height: h, pixels }
    }

    /// The exact image positions of the board's inner corners (projection of the truth), for
    /// tests of the solvers apart from the detector.
    pub fn project_corners(&self, camera_from_board: &Isometry3<f64>) -> Vec<Point2<f64>> {
        self.board
            .object_points()
            .iter()
            .filter_map(|p: &Point3<f64>| self.intrinsics.project(&(camera_from_board * p)))
            .collect()
    }
}
