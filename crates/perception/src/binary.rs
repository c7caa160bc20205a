//! Binary masks, morphology and connected components on flat arrays.

use crate::color::{ColorRange, Hsv, rgb_to_hsv};
use image::RgbImage;
use serde::Serialize;

/// A binary image, row-major, `true` = foreground.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mask {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width · height` flags, row-major.
    pub data: Vec<bool>,
}

impl Mask {
    /// An all-background mask.
    pub fn new(width: usize, height: usize) -> Self {
        Self { width, height, data: vec![false; width * height] }
    }

    /// The flag at column `x`, row `y`; outside the image is background.
    pub fn get(&self, x: i64, y: i64) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.width
            && (y as usize) < self.height
            && self.data[y as usize * self.width + x as usize]
    }

    /// Sets the flag at column `x`, row `y` (ignored outside the image).
    pub fn set(&mut self, x: usize, y: usize, value: bool) {
        if x < self.width && y < self.height {
            self.data[y * self.width + x] = value;
        }
    }

    /// Number of foreground pixels.
    pub fn count(&self) -> usize {
        self.data.iter().filter(|&&b| b).count()
    }
}

/// The pixels of `image` whose HSV lies in `range`.
pub fn segment(image: &RgbImage, range: &ColorRange) -> Mask {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let data = image.pixels().map(|p| range.contains(rgb_to_hsv(p.0))).collect();
    Mask { width: w, height: h, data }
}

/// [`segment`] on an image already converted to HSV (row-major, `width · height` pixels), so
/// several colours share one conversion.
pub fn segment_hsv(hsv: &[Hsv], width: usize, height: usize, range: &ColorRange) -> Mask {
    Mask { width, height, data: hsv.iter().take(width * height).map(|&p| range.contains(p)).collect() }
}

/// One pass of a `(2r+1)²` square min (`erode`) or max (dilate) filter, separable: rows then columns.
fn filter(mask: &Mask, radius: usize, erode: bool) -> Mask {
    if radius == 0 {
        return mask.clone();
    }
    let (w, h) = (mask.width, mask.height);
    let r = radius as i64;
    let pass = |src: &[bool], horizontal: bool| -> Vec<bool> {
        let mut out = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                // Only in-image neighbours count, so objects touching the border are not eaten away.
                let mut acc = erode;
                for d in -r..=r {
                    let (nx, ny) = if horizontal { (x as i64 + d, y as i64) } else { (x as i64, y as i64 + d) };
                    if nx < 0 || ny < 0 || nx as usize >= w || ny as usize >= h {
                        continue;
                    }
                    let v = src[ny as usize * w + nx as usize];
                    if erode { acc &= v } else { acc |= v }
                }
                out[y * w + x] = acc;
            }
        }
        out
    };
    let rows = pass(&mask.data, true);
    Mask { width: w, height: h, data: pass(&rows, false) }
}

/// Erosion by a `(2r+1)²` square.
pub fn erode(mask: &Mask, radius: usize) -> Mask {
    filter(mask, radius, true)
}

/// Dilation by a `(2r+1)²` square.
pub fn dilate(mask: &Mask, radius: usize) -> Mask {
    filter(mask, radius, false)
}

/// Opening (erode, then dilate): removes specks narrower than `2r+1`.
pub fn open(mask: &Mask, radius: usize) -> Mask {
    dilate(&erode(mask, radius), radius)
}

/// Closing (dilate, then erode): fills holes and gaps narrower than `2r+1`.
pub fn close(mask: &Mask, radius: usize) -> Mask {
    erode(&dilate(mask, radius), radius)
}

/// Opening followed by geodesic reconstruction inside the original mask for `radius` steps: specks
/// vanish as with [`open`], but the objects that survive get their thin tips (a digital disc's
/// one-pixel poles) back, so bounding boxes stay exact.
pub fn open_reconstruct(mask: &Mask, radius: usize) -> Mask {
    let mut marker = open(mask, radius);
    for _ in 0..radius {
        let grown = dilate(&marker, 1);
        marker.data = grown.data.iter().zip(&mask.data).map(|(&a, &b)| a && b).collect();
    }
    marker
}

/// An axis-aligned pixel box, inclusive of both corners.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct PixelBox {
    /// Leftmost column.
    pub x_min: u32,
    /// Top row.
    pub y_min: u32,
    /// Rightmost column.
    pub x_max: u32,
    /// Bottom row.
    pub y_max: u32,
}

/// Statistics of one connected component.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Component {
    /// Label in [`Labels::labels`] (1-based; 0 is background).
    pub label: u32,
    /// Pixel count.
    pub area: usize,
    /// Bounding box.
    pub bbox: PixelBox,
    /// Centroid (column, row) of the pixel centres.
    pub centroid: [f64; 2],
}

/// A label image and its components.
#[derive(Clone, Debug, PartialEq)]
pub struct Labels {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Row-major labels, 0 = background, `k` = `components[k - 1]`.
    pub labels: Vec<u32>,
    /// Components in raster order of their first pixel.
    pub components: Vec<Component>,
}

fn find(parent: &mut [u32], mut a: u32) -> u32 {
    while parent[a as usize] != a {
        // Path halving keeps the trees flat without recursion.
        parent[a as usize] = parent[parent[a as usize] as usize];
        a = parent[a as usize];
    }
    a
}

/// 8-connected components by the two-pass algorithm with union–find on a flat array.
pub fn connected_components(mask: &Mask) -> Labels {
    let (w, h) = (mask.width, mask.height);
    let mut labels = vec![0u32; w * h];
    let mut parent: Vec<u32> = vec![0];
    for y in 0..h {
        for x in 0..w {
            if !mask.data[y * w + x] {
                continue;
            }
            // Already-visited 8-neighbours: W, NW, N, NE.
            let mut found = 0u32;
            for (dx, dy) in [(-1i64, 0i64), (-1, -1), (0, -1), (1, -1)] {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if nx < 0 || ny < 0 || nx as usize >= w {
                    continue;
                }
                let l = labels[ny as usize * w + nx as usize];
                if l == 0 {
                    continue;
                }
                if found == 0 {
                    found = l;
                } else {
                    let (a, b) = (find(&mut parent, found), find(&mut parent, l));
                    if a != b {
                        parent[a.max(b) as usize] = a.min(b);
                    }
                }
            }
            if found == 0 {
                found = parent.len() as u32;
                parent.push(found);
            }
            labels[y * w + x] = found;
        }
    }
    // Second pass: resolve to roots, renumber densely in raster order, gather statistics.
    let mut dense = vec![0u32; parent.len()];
    let mut components: Vec<Component> = Vec::new();
    let mut sums: Vec<[f64; 2]> = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let l = labels[y * w + x];
            if l == 0 {
                continue;
            }
            let root = find(&mut parent, l) as usize;
            if dense[root] == 0 {
                components.push(Component {
                    label: components.len() as u32 + 1,
                    area: 0,
                    bbox: PixelBox { x_min: x as u32, y_min: y as u32, x_max: x as u32, y_max: y as u32 },
                    centroid: [0.0, 0.0],
                });
                sums.push([0.0, 0.0]);
                dense[root] = components.len() as u32;
            }
            let d = dense[root];
            labels[y * w + x] = d;
            let c = &mut components[d as usize - 1];
            c.area += 1;
            c.bbox.x_min = c.bbox.x_min.min(x as u32);
            c.bbox.x_max = c.bbox.x_max.max(x as u32);
            c.bbox.y_max = c.bbox.y_max.max(y as u32);
            sums[d as usize - 1][0] += x as f64;
            sums[d as usize - 1][1] += y as f64;
        }
    }
    for (c, s) in components.iter_mut().zip(&sums) {
        c.centroid = [s[0] / c.area as f64, s[1] / c.area as f64];
    }
    Labels { width: w, height: h, labels, components }
}
