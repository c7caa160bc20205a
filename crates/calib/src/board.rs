//! The checkerboard target.

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

use crate::error::{CalibError, Result};

/// A checkerboard with `cols × rows` inner corners and square side `square_m`, surrounded by a
/// white margin. Board frame: origin at inner corner (0, 0), x along the columns, y along the
/// rows, z into the board (away from a camera that sees its front). The square diagonally
/// outside inner corner (0, 0) is black and the one outside corner (cols−1, rows−1) is white
/// (true when `cols` is odd and `rows` even, or the reverse), which fixes the board's 180°
/// ambiguity for the detector.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checkerboard {
    /// Inner corners along x.
    pub cols: usize,
    /// Inner corners along y.
    pub rows: usize,
    /// Side of one square (m).
    pub square_m: f64,
    /// Width of the white margin around the squares (m).
    pub margin_m: f64,
}

impl Default for Checkerboard {
    /// 9 × 6 inner corners, 25 mm squares, a 20 mm margin: OpenCV's sample board.
    fn default() -> Checkerboard {
        Checkerboard { cols: 9, rows: 6, square_m: 0.025, margin_m: 0.02 }
    }
}

impl Checkerboard {
    /// Refuses a board no solver can use: fewer than 2 × 2 inner corners, a square that is not
    /// a positive finite length, a negative margin.
    pub fn validate(&self) -> Result<()> {
        let invalid = |field: &str, reason: String| Err(CalibError::InvalidParameter { field: field.into(), reason });
        if self.cols < 2 || self.rows < 2 {
            return invalid("board", format!("needs at least 2 × 2 inner corners, got {} × {}", self.cols, self.rows));
        }
        if !(self.square_m.is_finite() && self.square_m > 0.0) {
            return invalid("board.square_m", format!("must be a finite length > 0 m, got {}", self.square_m));
        }
        if !(self.margin_m.is_finite() && self.margin_m >= 0.0) {
            return invalid("board.margin_m", format!("must be a finite length ≥ 0 m, got {}", self.margin_m));
        }
        Ok(())
    }

    /// The inner corners in the board frame (m), row by row: index `row * cols + col`.
    pub fn object_points(&self) -> Vec<Point3<f64>> {
        let mut points = Vec::with_capacity(self.cols * self.rows);
        for row in 0..self.rows {
            for col in 0..self.cols {
                points.push(Point3::new(col as f64 * self.square_m, row as f64 * self.square_m, 0.0));
            }
        }
        points
    }

    /// Reflectance at board-frame point (x, y) (m): `Some(false)` black, `Some(true)` white,
    /// `None` off the board.
    pub fn is_white(&self, x: f64, y: f64) -> Option<bool> {
        let s = self.square_m;
        let (x_min, y_min) = (-s - self.margin_m, -s - self.margin_m);
        let x_max = self.cols as f64 * s + self.margin_m;
        let y_max = self.rows as f64 * s + self.margin_m;
        if x < x_min || y < y_min || x > x_max || y > y_max {
            return None;
        }
        if x < -s || y < -s || x > self.cols as f64 * s || y > self.rows as f64 * s {
            return Some(true);
        }
        // Square (a, b) with a, b from 0: square (0, 0) is black.
        let a = (x / s).floor() as i64 + 1;
        let b = (y / s).floor() as i64 + 1;
        Some((a + b) % 2 != 0)
    }
}
