//! Formation shapes sampled to N target slots (metres, centred on the origin).

use crate::error::{Result, SwarmError};
use ferrobot_core::suggest::edit_distance;
use std::path::Path;

/// A formation shape.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Evenly spaced on a straight line along x.
    Line,
    /// Evenly spaced on a circle.
    Circle,
    /// Evenly spaced along the outline of a square (corners first when N is a multiple of 4).
    Square,
    /// Evenly spaced along the outline of an equilateral triangle.
    Triangle,
    /// Evenly spaced along a regular polygon with this many sides (≥ 3).
    Polygon(usize),
    /// Any point set (a letter, a star outline, pixels of an image): N of them are chosen by
    /// farthest-point sampling and scaled so neighbouring slots are `spacing` apart.
    Points(Vec<(f64, f64)>),
}

impl Shape {
    /// The shape names [`Shape::parse`] knows (besides point-set files).
    pub const NAMES: &'static [&'static str] = &["line", "circle", "square", "triangle", "polygon:K"];

    /// The most sides a `polygon:K` may have.
    pub const MAX_POLYGON_SIDES: usize = 10_000;

    /// Parses `line`, `circle`, `square`, `triangle` or `polygon:K`; anything else must be an
    /// existing point-set file (see [`read_point_set`]). A name that is neither is an "unknown
    /// shape" error listing the shapes (with a did-you-mean), not a file-not-found one.
    pub fn parse(text: &str) -> Result<Shape> {
        let invalid = |message: String| SwarmError::Parameter { name: "shape", message };
        Ok(match text {
            "line" => Shape::Line,
            "circle" => Shape::Circle,
            "square" => Shape::Square,
            "triangle" => Shape::Triangle,
            _ => {
                if let Some(k) = text.strip_prefix("polygon:") {
                    let sides = k.parse::<usize>().ok().filter(|&s| s >= 3).ok_or_else(|| {
                        invalid(format!("`{text}`: polygon needs an integer side count ≥ 3, as in polygon:5"))
                    })?;
                    if sides > Self::MAX_POLYGON_SIDES {
                        return Err(invalid(format!(
                            "`{text}`: {sides} sides is more than the {} supported",
                            Self::MAX_POLYGON_SIDES
                        )));
                    }
                    Shape::Polygon(sides)
                } else if Path::new(text).exists() {
                    Shape::Points(read_point_set(Path::new(text))?)
                } else if text.contains(['/', '\\', '.']) {
                    return Err(invalid(format!(
                        "`{text}`: no such point-set file (shapes: {}, or an existing .png or `x y` text file)",
                        Self::NAMES.join(", ")
                    )));
                } else {
                    let mut message = format!(
                        "unknown shape `{text}`; known: {}, or a point-set file (.png or `x y` text)",
                        Self::NAMES.join(", ")
                    );
                    if let Some(close) = suggestion(text) {
                        message.push_str(&format!("; did you mean `{close}`?"));
                    }
                    return Err(invalid(message));
                }
            }
        })
    }

    /// `n` slots with neighbouring slots `spacing` metres apart along the shape, centred on the
    /// origin (the centroid of the vertices for outlines, of the points for point sets).
    pub fn slots(&self, n: usize, spacing: f64) -> Vec<(f64, f64)> {
        if n == 0 {
            return Vec::new();
        }
        match self {
            Shape::Line => (0..n).map(|i| ((i as f64 - 0.5 * (n - 1) as f64) * spacing, 0.0)).collect(),
            Shape::Circle => {
                let r = (spacing / (2.0 * (std::f64::consts::PI / n as f64).sin())).max(spacing);
                (0..n)
                    .map(|i| {
                        let a = std::f64::consts::TAU * i as f64 / n as f64;
                        (r * a.cos(), r * a.sin())
                    })
                    .collect()
            }
            Shape::Square => outline(&regular_vertices(4, std::f64::consts::FRAC_PI_4), n, spacing),
            Shape::Triangle => outline(&regular_vertices(3, std::f64::consts::FRAC_PI_2), n, spacing),
            Shape::Polygon(k) => outline(&regular_vertices(*k, std::f64::consts::FRAC_PI_2), n, spacing),
            Shape::Points(points) => sample_points(points, n, spacing),
        }
    }
}

/// A shape name close to `text`: `polygon:6` for "hexagon" and its kin, else the nearest
/// built-in name within a third of its letters.
fn suggestion(text: &str) -> Option<String> {
    let text = text.to_lowercase();
    let named = [("pentagon", 5), ("hexagon", 6), ("heptagon", 7), ("octagon", 8), ("nonagon", 9), ("decagon", 10)];
    if let Some((_, sides)) = named.iter().find(|(name, _)| *name == text) {
        return Some(format!("polygon:{sides}"));
    }
    ["line", "circle", "square", "triangle"]
        .iter()
        .map(|name| (edit_distance(&text, name), *name))
        .filter(|(d, name)| *d > 0 && *d <= name.len().div_ceil(3))
        .min_by_key(|(d, _)| *d)
        .map(|(_, name)| name.to_string())
}

/// Vertices of a regular polygon on the unit circle, counter-clockwise from `start` (rad).
fn regular_vertices(k: usize, start: f64) -> Vec<(f64, f64)> {
    (0..k)
        .map(|i| {
            let a = start + std::f64::consts::TAU * i as f64 / k as f64;
            (a.cos(), a.sin())
        })
        .collect()
}

/// `n` points evenly spaced by arc length along the closed polygon, scaled so the spacing
/// along the outline is `spacing` (its perimeter is `n · spacing`).
fn outline(vertices: &[(f64, f64)], n: usize, spacing: f64) -> Vec<(f64, f64)> {
    let k = vertices.len();
    let lengths: Vec<f64> = (0..k)
        .map(|i| {
            let (a, b) = (vertices[i], vertices[(i + 1) % k]);
            ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt()
        })
        .collect();
    let perimeter: f64 = lengths.iter().sum();
    // Small formations would be cramped at the nominal perimeter: keep at least 3 spacings per side.
    let scale = (n as f64 * spacing).max(3.0 * spacing * k as f64) / perimeter;
    let step = perimeter / n as f64;
    let mut out = Vec::with_capacity(n);
    let (mut edge, mut along) = (0, 0.0);
    for i in 0..n {
        let target = i as f64 * step;
        while edge < k - 1 && along + lengths[edge] <= target {
            along += lengths[edge];
            edge += 1;
        }
        let s = ((target - along) / lengths[edge]).clamp(0.0, 1.0);
        let (a, b) = (vertices[edge], vertices[(edge + 1) % k]);
        out.push(((a.0 + s * (b.0 - a.0)) * scale, (a.1 + s * (b.1 - a.1)) * scale));
    }
    out
}

/// Farthest-point sampling of `n` points (starting from the first point, so it is
/// deterministic), then centred and scaled so the closest pair is `spacing` apart.
fn sample_points(points: &[(f64, f64)], n: usize, spacing: f64) -> Vec<(f64, f64)> {
    if points.is_empty() {
        return Vec::new();
    }
    let n = n.min(points.len());
    let mut chosen = vec![0usize];
    let mut dist: Vec<f64> = points.iter().map(|p| (p.0 - points[0].0).powi(2) + (p.1 - points[0].1).powi(2)).collect();
    while chosen.len() < n {
        let (next, _) = dist
            .iter()
            .enumerate()
            .fold((0, f64::NEG_INFINITY), |best, (i, &d)| if d > best.1 { (i, d) } else { best });
        chosen.push(next);
        for (i, p) in points.iter().enumerate() {
            let d = (p.0 - points[next].0).powi(2) + (p.1 - points[next].1).powi(2);
            if d < dist[i] {
                dist[i] = d;
            }
        }
    }
    let picked: Vec<(f64, f64)> = chosen.iter().map(|&i| points[i]).collect();
    let cx = picked.iter().map(|p| p.0).sum::<f64>() / picked.len() as f64;
    let cy = picked.iter().map(|p| p.1).sum::<f64>() / picked.len() as f64;
    let mut closest = f64::INFINITY;
    for i in 0..picked.len() {
        for j in i + 1..picked.len() {
            closest = closest.min(((picked[i].0 - picked[j].0).powi(2) + (picked[i].1 - picked[j].1).powi(2)).sqrt());
        }
    }
    let scale = if closest.is_finite() && closest > 0.0 { spacing / closest } else { 1.0 };
    picked.iter().map(|p| ((p.0 - cx) * scale, (p.1 - cy) * scale)).collect()
}

/// The most pixels a point-set image may have (4096 × 4096).
const MAX_IMAGE_PIXELS: u64 = 1 << 24;

/// Reads a point set: a PNG image (every dark pixel, luma < 128, is a point; y points up) or a
/// text file of `x y` pairs, one per line (`#` starts a comment; commas also separate).
pub fn read_point_set(path: &Path) -> Result<Vec<(f64, f64)>> {
    let is_png = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if is_png {
        let bad = |e: &dyn std::fmt::Display| SwarmError::Parameter {
            name: "shape",
            message: format!("{}: {e}", path.display()),
        };
        let reader = || image::ImageReader::open(path).and_then(|r| r.with_guessed_format()).map_err(|e| bad(&e));
        // The header's size is checked before the pixels are decoded.
        let (width, height) = reader()?.into_dimensions().map_err(|e| bad(&e))?;
        if u64::from(width) * u64::from(height) > MAX_IMAGE_PIXELS {
            return Err(bad(&format!(
                "{width}×{height} pixels is more than the {MAX_IMAGE_PIXELS} a point-set image may have"
            )));
        }
        let image = reader()?.decode().map_err(|e| bad(&e))?.to_luma8();
        let h = image.height() as f64;
        let points: Vec<(f64, f64)> = image
            .enumerate_pixels()
            .filter(|(_, _, p)| p.0[0] < 128)
            .map(|(x, y, _)| (x as f64, h - y as f64))
            .collect();
        if points.is_empty() {
            return Err(SwarmError::Parameter {
                name: "shape",
                message: format!("{}: no dark pixels (luma < 128) to take slots from", path.display()),
            });
        }
        return Ok(points);
    }
    let text = std::fs::read_to_string(path).map_err(|error| SwarmError::Io { path: path.to_path_buf(), error })?;
    let mut points = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(|c: char| c == ',' || c.is_whitespace()).filter(|f| !f.is_empty()).collect();
        let parsed: Vec<f64> = fields.iter().filter_map(|f| f.parse::<f64>().ok()).filter(|v| v.is_finite()).collect();
        if fields.len() != 2 || parsed.len() != 2 {
            return Err(SwarmError::Syntax {
                path: path.to_path_buf(),
                line: n + 1,
                expected: "two numbers `x y` (m)".into(),
                found: line.chars().take(60).collect(),
            });
        }
        points.push((parsed[0], parsed[1]));
    }
    if points.is_empty() {
        return Err(SwarmError::Syntax {
            path: path.to_path_buf(),
            line: 0,
            expected: "at least one `x y` line".into(),
            found: "no points".into(),
        });
    }
    Ok(points)
}
