//! Learning curves: a CSV of episode returns and a PNG plot drawn without any font library.

use crate::error::LearnError;
use std::io::Write;
use std::path::Path;

/// The returns of training episodes against the environment step at which each ended.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LearningCurve {
    /// `(step, episode_return)`, in training order.
    pub points: Vec<(usize, f64)>,
}

impl LearningCurve {
    /// Adds an episode that ended at `step` with `episode_return`.
    pub fn push(&mut self, step: usize, episode_return: f64) {
        self.points.push((step, episode_return));
    }

    /// The mean return of the last `window` episodes (NaN when there are none).
    pub fn recent_mean(&self, window: usize) -> f64 {
        let tail = &self.points[self.points.len().saturating_sub(window)..];
        tail.iter().map(|p| p.1).sum::<f64>() / tail.len() as f64
    }

    /// Moving average over the previous `window` episodes, one value per episode.
    pub fn moving_average(&self, window: usize) -> Vec<f64> {
        let window = window.max(1);
        let mut sum = 0.0;
        self.points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                sum += p.1;
                if i >= window {
                    sum -= self.points[i - window].1;
                }
                sum / (i + 1).min(window) as f64
            })
            .collect()
    }

    /// The curve as CSV: `episode,step,return,return_mean_100`.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("episode,step,return,return_mean_100\n");
        for (i, ((step, value), mean)) in self.points.iter().zip(self.moving_average(100)).enumerate() {
            out.push_str(&format!("{},{step},{value},{mean}\n", i + 1));
        }
        out
    }

    /// Writes [`to_csv`](Self::to_csv) to `path`.
    pub fn write_csv(&self, path: &Path) -> Result<(), LearnError> {
        std::fs::write(path, self.to_csv()).map_err(|source| LearnError::Io { path: path.to_path_buf(), source })
    }

    /// Draws the curve as an RGB PNG: episode returns in light blue, their 100-episode moving
    /// average in dark blue, against environment steps. The axes are titled ("environment steps",
    /// "episode return"), a legend names both series, the y axis is labelled with its minimum and
    /// maximum and the x axis with 0 and the last step.
    pub fn write_png(&self, path: &Path, width: u32, height: u32) -> Result<(), LearnError> {
        let image = self.render(width.max(120), height.max(80));
        let io = |source| LearnError::Io { path: path.to_path_buf(), source };
        let file = std::fs::File::create(path).map_err(io)?;
        let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), image.width, image.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let encoding = |e: png::EncodingError| io(std::io::Error::other(e));
        let mut writer = encoder.write_header().map_err(encoding)?;
        writer.write_image_data(&image.pixels).map_err(encoding)?;
        writer.finish().map_err(encoding)?;
        Ok(())
    }

    fn render(&self, width: u32, height: u32) -> Canvas {
        let mut canvas = Canvas::new(width, height);
        // Margins hold the tick labels (1×), the axis titles and the legend (2×).
        let (left, right, top, bottom) = (64i64, 12i64, 30i64, 44i64);
        let plot_w = width as i64 - left - right;
        let plot_h = height as i64 - top - bottom;
        let axis = [40, 40, 40];
        let (episode_colour, mean_colour) = ([160, 200, 240], [20, 60, 160]);
        canvas.line(left, top, left, top + plot_h, axis);
        canvas.line(left, top + plot_h, left + plot_w, top + plot_h, axis);
        let x_title = "environment steps";
        canvas.text(left + (plot_w - Canvas::text_width(x_title, 2)) / 2, top + plot_h + 20, x_title, axis, 2);
        canvas.text(2, 6, "episode return", axis, 2);
        // Legend, top right: a stroke of each series' colour before its name.
        let mut x = width as i64 - right;
        for (name, colour) in [("mean of 100", mean_colour), ("episode", episode_colour)] {
            x -= Canvas::text_width(name, 2);
            canvas.text(x, 6, name, axis, 2);
            for dy in 0..2 {
                canvas.line(x - 22, 10 + dy, x - 6, 10 + dy, colour);
            }
            x -= 36;
        }
        if self.points.is_empty() {
            return canvas;
        }
        let max_step = self.points.iter().map(|p| p.0).max().unwrap_or(1).max(1) as f64;
        let (mut low, mut high) =
            self.points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.1), hi.max(p.1)));
        if high.partial_cmp(&low) != Some(std::cmp::Ordering::Greater) {
            low -= 1.0;
            high += 1.0;
        }
        let to_px = |step: usize, value: f64| {
            let x = left + (step as f64 / max_step * plot_w as f64).round() as i64;
            let y = top + plot_h - ((value - low) / (high - low) * plot_h as f64).round() as i64;
            (x, y)
        };
        let average = self.moving_average(100);
        for (series, colour) in
            [(self.points.iter().map(|p| p.1).collect::<Vec<_>>(), episode_colour), (average, mean_colour)]
        {
            let mut previous = None;
            for (point, value) in self.points.iter().zip(series) {
                let here = to_px(point.0, value);
                if let Some((x0, y0)) = previous {
                    canvas.line(x0, y0, here.0, here.1, colour);
                }
                previous = Some(here);
            }
        }
        canvas.text(2, top, &format_number(high), axis, 1);
        canvas.text(2, top + plot_h - 5, &format_number(low), axis, 1);
        let last = format_number(max_step);
        canvas.text(left + plot_w - Canvas::text_width(&last, 1), top + plot_h + 8, &last, axis, 1);
        canvas.text(left, top + plot_h + 8, "0", axis, 1);
        canvas
    }
}

fn format_number(value: f64) -> String {
    if value.fract() == 0.0 && value.abs() < 1e9 { format!("{value:.0}") } else { format!("{value:.1}") }
}

struct Canvas {
    width: u32,
    height: u32,
    pixels: Vec<u8>,
}

/// 3×5 glyphs for the characters labels need (letters in one case), one row per 3-bit pattern.
fn glyph(ch: char) -> [u8; 5] {
    match ch.to_ascii_uppercase() {
        'A' => [2, 5, 7, 5, 5],
        'B' => [6, 5, 6, 5, 6],
        'C' => [3, 4, 4, 4, 3],
        'D' => [6, 5, 5, 5, 6],
        'E' => [7, 4, 6, 4, 7],
        'F' => [7, 4, 6, 4, 4],
        'G' => [3, 4, 5, 5, 3],
        'H' => [5, 5, 7, 5, 5],
        'I' => [7, 2, 2, 2, 7],
        'J' => [1, 1, 1, 5, 2],
        'K' => [5, 5, 6, 5, 5],
        'L' => [4, 4, 4, 4, 7],
        'M' => [5, 7, 7, 5, 5],
        'N' => [6, 5, 5, 5, 5],
        'O' => [2, 5, 5, 5, 2],
        'P' => [6, 5, 6, 4, 4],
        'Q' => [2, 5, 5, 6, 3],
        'R' => [6, 5, 6, 5, 5],
        'S' => [3, 4, 2, 1, 6],
        'T' => [7, 2, 2, 2, 2],
        'U' => [5, 5, 5, 5, 7],
        'V' => [5, 5, 5, 5, 2],
        'W' => [5, 5, 7, 7, 5],
        'X' => [5, 5, 2, 5, 5],
        'Y' => [5, 5, 2, 2, 2],
        'Z' => [7, 1, 2, 4, 7],
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '-' => [0, 0, 7, 0, 0],
        '.' => [0, 0, 0, 0, 2],
        _ => [0; 5],
    }
}

impl Canvas {
    fn new(width: u32, height: u32) -> Self {
        Self { width, height, pixels: vec![255; (width * height * 3) as usize] }
    }

    fn put(&mut self, x: i64, y: i64, colour: [u8; 3]) {
        if x >= 0 && y >= 0 && x < self.width as i64 && y < self.height as i64 {
            let i = ((y as u32 * self.width + x as u32) * 3) as usize;
            self.pixels[i..i + 3].copy_from_slice(&colour);
        }
    }

    /// Bresenham's line.
    fn line(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, colour: [u8; 3]) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut error) = (x0, y0, dx + dy);
        loop {
            self.put(x, y, colour);
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * error;
            if e2 >= dy {
                error += dy;
                x += sx;
            }
            if e2 <= dx {
                error += dx;
                y += sy;
            }
        }
    }

    /// Width in pixels of `text` drawn at `scale` (4 × scale per character).
    fn text_width(text: &str, scale: i64) -> i64 {
        4 * scale * text.chars().count() as i64
    }

    /// Draws `text` with its top-left corner at (x, y), each glyph pixel a `scale`² block.
    fn text(&mut self, x: i64, y: i64, text: &str, colour: [u8; 3], scale: i64) {
        for (i, ch) in text.chars().enumerate() {
            for (row, bits) in glyph(ch).iter().enumerate() {
                for col in 0..3 {
                    if bits & (4 >> col) != 0 {
                        for (dx, dy) in (0..scale).flat_map(|dx| (0..scale).map(move |dy| (dx, dy))) {
                            let px = x + scale * (4 * i as i64 + col) + dx;
                            self.put(px, y + scale * row as i64 + dy, colour);
                        }
                    }
                }
            }
        }
    }
}

/// Writes `bytes` to `path`, naming the path in the error.
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), LearnError> {
    let mut file = std::fs::File::create(path).map_err(|source| LearnError::Io { path: path.to_path_buf(), source })?;
    file.write_all(bytes).map_err(|source| LearnError::Io { path: path.to_path_buf(), source })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 17: the plot had no axis titles and no legend. Ink of both series' colours must
    /// appear in the legend (above y = 12, where the old plot area began, right half) and
    /// axis-coloured ink in the title rows.
    #[test]
    fn issue_17_curve_plot_has_axis_titles_and_a_legend() {
        let mut curve = LearningCurve::default();
        for i in 0..50 {
            curve.push(100 * (i + 1), f64::from(i as u32 % 7));
        }
        let canvas = curve.render(640, 360);
        let pixel = |x: u32, y: u32| {
            let i = ((y * canvas.width + x) * 3) as usize;
            [canvas.pixels[i], canvas.pixels[i + 1], canvas.pixels[i + 2]]
        };
        let any = |xs: std::ops::Range<u32>, ys: std::ops::Range<u32>, colour: [u8; 3]| {
            xs.clone().any(|x| ys.clone().any(|y| pixel(x, y) == colour))
        };
        assert!(any(320..640, 0..12, [20, 60, 160]), "legend stroke of the moving average");
        assert!(any(320..640, 0..12, [160, 200, 240]), "legend stroke of the episodes");
        assert!(any(320..640, 0..12, [40, 40, 40]), "legend names");
        assert!(any(0..320, 0..12, [40, 40, 40]), "y axis title");
        assert!(any(100..540, 336..360, [40, 40, 40]), "x axis title below the tick labels");
        assert_eq!(Canvas::text_width("environment steps", 2), 136);
    }
}
