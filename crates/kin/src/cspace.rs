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

/// The smallest side of the map in [`CSpaceMap::to_plot`] (px): small grids are scaled up so
/// the axis labels stay readable next to them.
const PLOT_MIN_SIDE: u32 = 360;
/// Glyph pixels are drawn as `FONT_SCALE`² blocks.
const FONT_SCALE: u32 = 2;
/// Margins around the map in the plot (px): room for the tick labels and the axis titles.
const PLOT_LEFT: u32 = 64;
const PLOT_BOTTOM: u32 = 56;
const PLOT_TOP: u32 = 12;
const PLOT_RIGHT: u32 = 18;
const INK: image::Rgb<u8> = image::Rgb([30, 30, 30]);

/// 5 × 7 glyphs for the characters the plot's labels use, one row per entry, bit 4 leftmost.
fn glyph(ch: char) -> [u8; 7] {
    match ch {
        'θ' => [0b01110, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b01110],
        'π' => [0, 0, 0b11111, 0b01010, 0b01010, 0b01010, 0b01010],
        '0' => [0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110],
        '1' => [0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110],
        '2' => [0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111],
        '(' => [0b00010, 0b00100, 0b01000, 0b01000, 0b01000, 0b00100, 0b00010],
        ')' => [0b01000, 0b00100, 0b00010, 0b00010, 0b00010, 0b00100, 0b01000],
        'r' => [0, 0, 0b10110, 0b11001, 0b10000, 0b10000, 0b10000],
        'a' => [0, 0, 0b01110, 0b00001, 0b01111, 0b10001, 0b01111],
        'd' => [0b00001, 0b00001, 0b01101, 0b10011, 0b10001, 0b10001, 0b01111],
        '-' | '−' => [0, 0, 0, 0b11111, 0, 0, 0],
        _ => [0; 7],
    }
}

/// Width of `text` in the plot's font (px): 6 columns per character at [`FONT_SCALE`].
fn text_width(text: &str) -> u32 {
    6 * FONT_SCALE * text.chars().count() as u32
}

/// Draws `text` left to right with its top-left corner at (x, y), or, with `upward`, rotated a
/// quarter turn to read bottom to top with its bottom-left corner at (x, y).
fn draw_text(image: &mut image::RgbImage, x: u32, y: u32, text: &str, upward: bool) {
    for (i, ch) in text.chars().enumerate() {
        for (row, bits) in glyph(ch).iter().enumerate() {
            for col in 0..5u32 {
                if bits & (0b10000 >> col) == 0 {
                    continue;
                }
                for (dx, dy) in (0..FONT_SCALE).flat_map(|dx| (0..FONT_SCALE).map(move |dy| (dx, dy))) {
                    // Along the text and down the glyph, in unrotated pixels.
                    let along = FONT_SCALE * (6 * i as u32 + col) + dx;
                    let down = FONT_SCALE * row as u32 + dy;
                    let (px, py) = if upward { (x + down, y.checked_sub(along)) } else { (x + along, Some(y + down)) };
                    if let Some(py) = py
                        && px < image.width()
                        && py < image.height()
                    {
                        image.put_pixel(px, py, INK);
                    }
                }
            }
        }
    }
}

impl CSpaceMap {
    /// The map as a plot a reader can take in alone: [`CSpaceMap::to_image`] scaled to at least
    /// 360 px, framed, with ticks at −π, 0 and π on both axes and the axis titles "θ1 (rad)"
    /// (horizontal) and "θ2 (rad)" (vertical).
    pub fn to_plot(&self) -> image::RgbImage {
        let cells = self.cells_per_axis as u32;
        let scale = PLOT_MIN_SIDE.div_ceil(cells).max(1);
        let side = cells * scale;
        let (width, height) = (PLOT_LEFT + side + PLOT_RIGHT, PLOT_TOP + side + PLOT_BOTTOM);
        let mut plot = image::RgbImage::from_pixel(width, height, image::Rgb([255, 255, 255]));
        let map = self.to_image();
        for (x, y, pixel) in plot.enumerate_pixels_mut() {
            if (PLOT_LEFT..PLOT_LEFT + side).contains(&x) && (PLOT_TOP..PLOT_TOP + side).contains(&y) {
                *pixel = *map.get_pixel((x - PLOT_LEFT) / scale, (y - PLOT_TOP) / scale);
            }
        }
        // The frame, one pixel outside the map.
        let (left, right, top, bottom) = (PLOT_LEFT - 1, PLOT_LEFT + side, PLOT_TOP - 1, PLOT_TOP + side);
        for x in left..=right {
            plot.put_pixel(x, top, INK);
            plot.put_pixel(x, bottom, INK);
        }
        for y in top..=bottom {
            plot.put_pixel(left, y, INK);
            plot.put_pixel(right, y, INK);
        }
        let glyph_height = 7 * FONT_SCALE;
        for (k, label) in ["-π", "0", "π"].into_iter().enumerate() {
            // Ticks at −π, 0, π: the map's edges and its middle.
            let offset = side * k as u32 / 2;
            let (tick_x, tick_y) = (PLOT_LEFT + offset.min(side - 1), PLOT_TOP + side - 1 - offset.min(side - 1));
            for d in 1..=5 {
                plot.put_pixel(tick_x, bottom + d, INK);
                plot.put_pixel(left - d, tick_y, INK);
            }
            let w = text_width(label);
            draw_text(&mut plot, (tick_x + FONT_SCALE).saturating_sub(w / 2), bottom + 8, label, false);
            let label_y = (tick_y + 1).saturating_sub(glyph_height / 2).min(height - glyph_height);
            draw_text(&mut plot, left - 8 - w, label_y, label, false);
        }
        let title = "θ1 (rad)";
        draw_text(&mut plot, PLOT_LEFT + side / 2 - text_width(title) / 2, bottom + 12 + glyph_height, title, false);
        let title = "θ2 (rad)";
        draw_text(&mut plot, 6, PLOT_TOP + side / 2 + text_width(title) / 2, title, true);
        plot
    }

    /// Writes [`CSpaceMap::to_plot`] as PNG.
    pub fn save_plot_png(&self, path: impl AsRef<Path>) -> Result<(), KinError> {
        let path = path.as_ref();
        self.to_plot()
            .save_with_format(path, image::ImageFormat::Png)
            .map_err(|error| KinError::Image { path: path.display().to_string(), message: error.to_string() })
    }
}

#[cfg(test)]
mod plot_tests {
    use super::*;

    fn map(cells: usize) -> CSpaceMap {
        let arm = TwoLinkArm::new(1.0, 0.8).unwrap();
        CSpaceMap::compute(&arm, &[Rect::new(1.2, -0.3, 1.6, 0.3).unwrap()], cells).unwrap()
    }

    fn ink_in(plot: &image::RgbImage, xs: std::ops::Range<u32>, ys: std::ops::Range<u32>) -> usize {
        ys.flat_map(|y| xs.clone().map(move |x| (x, y))).filter(|&(x, y)| *plot.get_pixel(x, y) == INK).count()
    }

    #[test]
    fn the_plot_holds_the_map_scaled_inside_margins_with_both_axis_titles() {
        let map = map(90);
        let plot = map.to_plot();
        // 90 cells scale by 4 to 360 px.
        assert_eq!(plot.dimensions(), (PLOT_LEFT + 360 + PLOT_RIGHT, PLOT_TOP + 360 + PLOT_BOTTOM));
        let image = map.to_image();
        for (cx, cy) in [(0, 0), (45, 12), (89, 89), (30, 70)] {
            let pixel = plot.get_pixel(PLOT_LEFT + 4 * cx + 2, PLOT_TOP + 4 * cy + 1);
            assert_eq!(pixel, image.get_pixel(cx, cy), "cell ({cx}, {cy})");
        }
        // The θ1 title under the middle of the map, the θ2 title left of it: ink in both boxes.
        let (side, h) = (360, 7 * FONT_SCALE);
        let below = PLOT_TOP + side + 12 + h;
        assert!(ink_in(&plot, PLOT_LEFT + 120..PLOT_LEFT + 240, below..below + h) > 40);
        assert!(ink_in(&plot, 6..6 + h, PLOT_TOP + 120..PLOT_TOP + 240) > 40);
        // Nothing is drawn in the margins' far corners.
        assert_eq!(ink_in(&plot, 0..6, 0..PLOT_TOP), 0);
        assert_eq!(ink_in(&plot, PLOT_LEFT + side + 6..plot.width(), plot.height() - 6..plot.height()), 0);
    }

    #[test]
    fn the_vertical_title_reads_bottom_to_top() {
        // "θ2": drawn upward, the θ (first character) lies below the 2.
        let mut image = image::RgbImage::from_pixel(40, 60, image::Rgb([255, 255, 255]));
        draw_text(&mut image, 2, 50, "θ2", true);
        let rows_with_ink: Vec<u32> = (0..60).filter(|&y| (0..40).any(|x| *image.get_pixel(x, y) == INK)).collect();
        let (first, last) = (rows_with_ink[0], *rows_with_ink.last().unwrap());
        assert_eq!(last, 50, "the text starts at its bottom-left corner");
        assert_eq!(first, 50 + 1 - 11 * FONT_SCALE, "two characters upward");
        // θ is symmetric top to bottom; "2" has a full bottom row: rotated, that is the column
        // nearest the top of the run at x = 2 + 6 * FONT_SCALE.
        let x = 2 + 6 * FONT_SCALE;
        assert!((first..first + 5 * FONT_SCALE).all(|y| *image.get_pixel(x, y) == INK));
    }

    #[test]
    fn small_maps_are_scaled_up_and_big_ones_kept() {
        assert_eq!(map(10).to_plot().width(), PLOT_LEFT + 360 + PLOT_RIGHT);
        assert_eq!(map(400).to_plot().width(), PLOT_LEFT + 400 + PLOT_RIGHT);
    }
}
