//! Configuration-space obstacle maps for a 2-DOF planar arm among workspace rectangles.

use std::f64::consts::{PI, TAU};
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::KinError;
use crate::pose::wrap_angle;

/// An axis-aligned rectangle in the arm's plane (m), base at the origin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rect {
    /// Left edge (m).
    pub x_min: f64,
    /// Bottom edge (m).
    pub y_min: f64,
    /// Right edge (m).
    pub x_max: f64,
    /// Top edge (m).
    pub y_max: f64,
}

impl Rect {
    /// A rectangle; its edges must be finite with `x_min < x_max` and `y_min < y_max`.
    pub fn new(x_min: f64, y_min: f64, x_max: f64, y_max: f64) -> Result<Rect, KinError> {
        let rect = Rect { x_min, y_min, x_max, y_max };
        rect.validate("<input>", 0)?;
        Ok(rect)
    }

    fn validate(&self, path: &str, index: usize) -> Result<(), KinError> {
        let edges = [self.x_min, self.y_min, self.x_max, self.y_max];
        let reason = if !edges.iter().all(|e| e.is_finite()) {
            Some(format!("edges {edges:?} must be finite numbers (m)"))
        } else if self.x_min >= self.x_max {
            Some(format!("x_min = {} must be below x_max = {}", self.x_min, self.x_max))
        } else if self.y_min >= self.y_max {
            Some(format!("y_min = {} must be below y_max = {}", self.y_min, self.y_max))
        } else {
            None
        };
        match reason {
            Some(reason) => Err(KinError::InvalidObstacle { path: path.to_string(), index, reason }),
            None => Ok(()),
        }
    }

    fn distance_to_point(&self, p: [f64; 2]) -> f64 {
        let dx = (self.x_min - p[0]).max(0.0).max(p[0] - self.x_max);
        let dy = (self.y_min - p[1]).max(0.0).max(p[1] - self.y_max);
        dx.hypot(dy)
    }

    /// Whether segment `a`–`b` meets the rectangle (Liang–Barsky clipping; touching counts).
    fn intersects_segment(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        let d = [b[0] - a[0], b[1] - a[1]];
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        let checks = [
            (-d[0], a[0] - self.x_min),
            (d[0], self.x_max - a[0]),
            (-d[1], a[1] - self.y_min),
            (d[1], self.y_max - a[1]),
        ];
        for (p, q) in checks {
            if p == 0.0 {
                if q < 0.0 {
                    return false;
                }
            } else {
                let t = q / p;
                if p < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
                if t0 > t1 {
                    return false;
                }
            }
        }
        true
    }

    /// Distance (m) from segment `a`–`b` to the rectangle; 0 when they meet.
    fn distance_to_segment(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        if self.intersects_segment(a, b) {
            return 0.0;
        }
        // Two disjoint convex shapes are closest at a vertex of one of them.
        let corners =
            [[self.x_min, self.y_min], [self.x_max, self.y_min], [self.x_max, self.y_max], [self.x_min, self.y_max]];
        corners
            .iter()
            .map(|&c| point_segment_distance(c, a, b))
            .fold(self.distance_to_point(a).min(self.distance_to_point(b)), f64::min)
    }
}

fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let length_sq = d[0] * d[0] + d[1] * d[1];
    let t = if length_sq == 0.0 {
        0.0
    } else {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / length_sq).clamp(0.0, 1.0)
    };
    (p[0] - a[0] - t * d[0]).hypot(p[1] - a[1] - t * d[1])
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObstacleFile {
    obstacles: Vec<Rect>,
}

/// Reads workspace rectangles from JSON: `{"obstacles": [{"x_min": …, "y_min": …, "x_max": …,
/// "y_max": …}, …]}` (m).
pub fn load_obstacles(path: impl AsRef<Path>) -> Result<Vec<Rect>, KinError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path)
        .map_err(|error| KinError::Io { path: path.display().to_string(), message: error.to_string() })?;
    parse_obstacles(&text, &path.display().to_string())
}

/// Like [`load_obstacles`], from text; `source_name` names it in errors.
pub fn parse_obstacles(text: &str, source_name: &str) -> Result<Vec<Rect>, KinError> {
    let file: ObstacleFile = serde_json::from_str(text).map_err(|error| KinError::ObstacleFile {
        path: source_name.to_string(),
        line: error.line(),
        column: error.column(),
        message: error.to_string(),
    })?;
    for (index, rect) in file.obstacles.iter().enumerate() {
        rect.validate(source_name, index)?;
    }
    Ok(file.obstacles)
}

/// A two-link planar arm with revolute joints at the base (origin) and elbow.
///
/// Joint angles are measured counter-clockwise: q1 from the +x axis, q2 from link 1's direction.
/// Links are segments, or capsules of radius `link_radius_m` when that is positive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TwoLinkArm {
    /// Lengths of link 1 and link 2 (m).
    pub link_lengths_m: [f64; 2],
    /// Half-thickness of each link (m); 0 for zero-thickness segments.
    pub link_radius_m: f64,
}

impl TwoLinkArm {
    /// An arm with links of length `l1`, `l2` (m, finite and > 0) and zero thickness.
    pub fn new(l1: f64, l2: f64) -> Result<TwoLinkArm, KinError> {
        for (index, length) in [l1, l2].into_iter().enumerate() {
            if !(length.is_finite() && length > 0.0) {
                return Err(KinError::InvalidParameter {
                    name: format!("link {} length (m)", index + 1),
                    value: length,
                    reason: "must be a finite number > 0",
                });
            }
        }
        Ok(TwoLinkArm { link_lengths_m: [l1, l2], link_radius_m: 0.0 })
    }

    /// The same arm with links thickened to capsules of radius `radius_m` (m, ≥ 0).
    pub fn with_link_radius(self, radius_m: f64) -> Result<TwoLinkArm, KinError> {
        if !(radius_m.is_finite() && radius_m >= 0.0) {
            return Err(KinError::InvalidParameter {
                name: "link radius (m)".into(),
                value: radius_m,
                reason: "must be a finite number >= 0",
            });
        }
        Ok(TwoLinkArm { link_radius_m: radius_m, ..self })
    }

    /// Base, elbow and tip positions (m) at joint angles `q` (rad).
    pub fn points(&self, q: [f64; 2]) -> [[f64; 2]; 3] {
        let [l1, l2] = self.link_lengths_m;
        let elbow = [l1 * q[0].cos(), l1 * q[0].sin()];
        let tip = [elbow[0] + l2 * (q[0] + q[1]).cos(), elbow[1] + l2 * (q[0] + q[1]).sin()];
        [[0.0, 0.0], elbow, tip]
    }

    /// Whether either link touches an obstacle at `q`.
    pub fn in_collision(&self, q: [f64; 2], obstacles: &[Rect]) -> bool {
        let [base, elbow, tip] = self.points(q);
        obstacles.iter().any(|rect| {
            if self.link_radius_m == 0.0 {
                rect.intersects_segment(base, elbow) || rect.intersects_segment(elbow, tip)
            } else {
                rect.distance_to_segment(base, elbow) <= self.link_radius_m
                    || rect.distance_to_segment(elbow, tip) <= self.link_radius_m
            }
        })
    }

    /// Whether the straight C-space motion from `from` to `to` is collision-free, checked at
    /// configurations at most `resolution_rad` apart on each joint (both ends included).
    ///
    /// Both joints are revolute without limits, so each moves the short way round the circle
    /// (C-space is a torus); the arm's exact geometry is checked at every sample.
    pub fn motion_is_free(
        &self,
        obstacles: &[Rect],
        from: [f64; 2],
        to: [f64; 2],
        resolution_rad: f64,
    ) -> Result<bool, KinError> {
        let samples = segment_samples(from, to, resolution_rad)?;
        Ok(samples.into_iter().all(|q| !self.in_collision(q, obstacles)))
    }
}

/// Configurations along the torus geodesic from `from` to `to`, at most `resolution_rad` apart.
fn segment_samples(from: [f64; 2], to: [f64; 2], resolution_rad: f64) -> Result<Vec<[f64; 2]>, KinError> {
    if !(resolution_rad.is_finite() && resolution_rad > 0.0) {
        return Err(KinError::InvalidParameter {
            name: "resolution (rad)".into(),
            value: resolution_rad,
            reason: "must be a finite number > 0",
        });
    }
    for (name, value) in [("from", from), ("to", to)] {
        if let Some(&bad) = value.iter().find(|v| !v.is_finite()) {
            return Err(KinError::InvalidParameter {
                name: format!("{name} configuration (rad)"),
                value: bad,
                reason: "must be finite",
            });
        }
    }
    let delta = [wrap_angle(to[0] - from[0]), wrap_angle(to[1] - from[1])];
    let longest = delta[0].abs().max(delta[1].abs());
    let steps = ((longest / resolution_rad).ceil() as usize).max(1);
    Ok((0..=steps)
        .map(|k| {
            let t = k as f64 / steps as f64;
            [from[0] + t * delta[0], from[1] + t * delta[1]]
        })
        .collect())
}

/// Occupancy of the arm's C-space, a square grid over (q1, q2) ∈ [−π, π)², wrapping at ±π.
///
/// Cell `(i1, i2)` covers q1 ∈ [−π + i1·Δ, −π + (i1+1)·Δ) and likewise q2, with Δ = 2π / cells;
/// it is occupied when the arm at the cell's centre touches an obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct CSpaceMap {
    cells_per_axis: usize,
    /// Row-major by q2: index = i2 · cells + i1.
    occupied: Vec<bool>,
}

impl CSpaceMap {
    /// Maps `obstacles` into C-space for `arm` on a `cells_per_axis`² grid.
    pub fn compute(arm: &TwoLinkArm, obstacles: &[Rect], cells_per_axis: usize) -> Result<CSpaceMap, KinError> {
        if cells_per_axis == 0 || cells_per_axis > 8192 {
            return Err(KinError::InvalidParameter {
                name: "cells per axis".into(),
                value: cells_per_axis as f64,
                reason: "must be between 1 and 8192",
            });
        }
        let mut map = CSpaceMap { cells_per_axis, occupied: vec![false; cells_per_axis * cells_per_axis] };
        for i2 in 0..cells_per_axis {
            for i1 in 0..cells_per_axis {
                let q = map.cell_center(i1, i2);
                map.occupied[i2 * cells_per_axis + i1] = arm.in_collision(q, obstacles);
            }
        }
        Ok(map)
    }

    /// Cells along each axis.
    pub fn cells_per_axis(&self) -> usize {
        self.cells_per_axis
    }

    /// Width of a cell (rad).
    pub fn cell_size_rad(&self) -> f64 {
        TAU / self.cells_per_axis as f64
    }

    /// The configuration at the centre of cell `(i1, i2)` (rad).
    pub fn cell_center(&self, i1: usize, i2: usize) -> [f64; 2] {
        let size = self.cell_size_rad();
        [-PI + (i1 as f64 + 0.5) * size, -PI + (i2 as f64 + 0.5) * size]
    }

    /// The cell holding configuration `q` (any angles; they wrap).
    pub fn cell_of(&self, q: [f64; 2]) -> (usize, usize) {
        let index = |angle: f64| {
            let offset = (angle + PI).rem_euclid(TAU);
            ((offset / self.cell_size_rad()) as usize).min(self.cells_per_axis - 1)
        };
        (index(q[0]), index(q[1]))
    }

    /// Whether cell `(i1, i2)` is occupied (indices wrap).
    pub fn is_occupied_cell(&self, i1: usize, i2: usize) -> bool {
        let n = self.cells_per_axis;
        self.occupied[(i2 % n) * n + i1 % n]
    }

    /// Whether the cell holding `q` is occupied.
    pub fn is_occupied(&self, q: [f64; 2]) -> bool {
        let (i1, i2) = self.cell_of(q);
        self.is_occupied_cell(i1, i2)
    }

    /// Number of occupied cells.
    pub fn occupied_count(&self) -> usize {
        self.occupied.iter().filter(|&&o| o).count()
    }

    /// Fraction of C-space that is occupied.
    pub fn occupied_fraction(&self) -> f64 {
        self.occupied_count() as f64 / self.occupied.len() as f64
    }

    /// Whether the straight C-space segment from `from` to `to` (short way round on each joint)
    /// crosses only free cells, sampled at most `resolution_rad` apart (both ends included).
    ///
    /// This reads the grid; [`TwoLinkArm::motion_is_free`] checks the exact geometry instead.
    pub fn segment_is_free(&self, from: [f64; 2], to: [f64; 2], resolution_rad: f64) -> Result<bool, KinError> {
        let samples = segment_samples(from, to, resolution_rad)?;
        Ok(samples.into_iter().all(|q| !self.is_occupied(q)))
    }

    /// The map as an image: q1 from −π (left) to π (right), q2 from −π (bottom) to π (top);
    /// occupied cells dark, free cells white, the axes q1 = 0 and q2 = 0 in light grey.
    pub fn to_image(&self) -> image::RgbImage {
        let n = self.cells_per_axis as u32;
        let middle = n / 2;
        image::RgbImage::from_fn(n, n, |x, y| {
            let i2 = (n - 1 - y) as usize;
            if self.is_occupied_cell(x as usize, i2) {
                image::Rgb([40, 40, 60])
            } else if x == middle || (n - 1 - y) == middle {
                image::Rgb([200, 200, 200])
            } else {
                image::Rgb([255, 255, 255])
            }
        })
    }

    /// Writes [`CSpaceMap::to_image`] as PNG.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), KinError> {
        let path = path.as_ref();
        self.to_image()
            .save_with_format(path, image::ImageFormat::Png)
            .map_err(|error| KinError::Image { path: path.display().to_string(), message: error.to_string() })
    }
}
