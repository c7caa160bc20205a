//! The rendered frame: RGB, depth in metres, object ids; PNG output and back-projection.

use nalgebra::Point3;

use crate::{Camera, RenderError};

/// Depth of a pixel where nothing was hit (REP 118's 16UC1 "no return" is 0 too; the float
/// images use 0 rather than NaN so that images compare and hash as plain numbers).
pub const NO_RETURN: f32 = 0.0;

/// One RGB-D frame with its per-pixel object ids, row-major from the top-left pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbdImage {
    /// The camera that took it (intrinsics and pose, for back-projection).
    pub camera: Camera,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `3 · width · height` bytes, RGB8 (ROS `rgb8`).
    pub rgb: Vec<u8>,
    /// Metres along the optical axis (ROS `32FC1`, z of the camera frame, not the ray length);
    /// [`NO_RETURN`] (0) where nothing was hit nearer than the far clip.
    pub depth_m: Vec<f32>,
    /// The object id of the item seen at each pixel, 0 for the background (ground-truth segmentation).
    pub object_id: Vec<u32>,
}

impl RgbdImage {
    /// An image of the camera's size with nothing in it.
    pub fn blank(camera: Camera) -> Result<Self, RenderError> {
        camera.validate()?;
        let mut image =
            Self { camera, width: 0, height: 0, rgb: Vec::new(), depth_m: Vec::new(), object_id: Vec::new() };
        let camera = image.camera.clone();
        image.reset(camera, [0; 3]);
        Ok(image)
    }

    /// Resizes to the camera's image and clears: background colour, depth 0, id 0.
    pub(crate) fn reset(&mut self, camera: Camera, background: [u8; 3]) {
        let (w, h) = (camera.intrinsics.width, camera.intrinsics.height);
        let n = w as usize * h as usize;
        self.camera = camera;
        self.width = w;
        self.height = h;
        self.rgb.clear();
        self.rgb.extend(background.iter().cycle().take(3 * n));
        self.depth_m.clear();
        self.depth_m.resize(n, 0.0);
        self.object_id.clear();
        self.object_id.resize(n, 0);
    }

    fn index(&self, u: u32, v: u32) -> Option<usize> {
        (u < self.width && v < self.height).then(|| v as usize * self.width as usize + u as usize)
    }

    /// Depth at pixel `(u, v)` (column, row), metres; `None` outside the image, `Some(0.0)` for no return.
    pub fn depth(&self, u: u32, v: u32) -> Option<f32> {
        self.index(u, v).map(|i| self.depth_m[i])
    }

    /// Object id at pixel `(u, v)`; `None` outside the image.
    pub fn id(&self, u: u32, v: u32) -> Option<u32> {
        self.index(u, v).map(|i| self.object_id[i])
    }

    /// Colour at pixel `(u, v)`; `None` outside the image.
    pub fn colour(&self, u: u32, v: u32) -> Option<[u8; 3]> {
        self.index(u, v).map(|i| [self.rgb[3 * i], self.rgb[3 * i + 1], self.rgb[3 * i + 2]])
    }

    /// The camera-frame point seen at pixel `(u, v)` (its centre), `None` outside the image or where nothing was hit.
    pub fn back_project(&self, u: u32, v: u32) -> Option<Point3<f64>> {
        let d = self.depth(u, v)?;
        (d > 0.0).then(|| self.camera.intrinsics.unproject(f64::from(u), f64::from(v), f64::from(d)))
    }

    /// Every hit pixel as a camera-frame point, row by row (an organized cloud's valid points).
    pub fn point_cloud(&self) -> Vec<Point3<f32>> {
        self.points().map(|p| p.cast()).collect()
    }

    /// Every hit pixel as a world-frame point, with its object id.
    pub fn point_cloud_world(&self) -> Vec<(Point3<f64>, u32)> {
        let mut out = Vec::new();
        for v in 0..self.height {
            for u in 0..self.width {
                if let Some(p) = self.back_project(u, v) {
                    out.push((self.camera.world_from_camera * p, self.object_id[(v * self.width + u) as usize]));
                }
            }
        }
        out
    }

    fn points(&self) -> impl Iterator<Item = Point3<f64>> + '_ {
        (0..self.height).flat_map(move |v| (0..self.width).filter_map(move |u| self.back_project(u, v)))
    }

    /// Pixels where something was hit.
    pub fn hit_count(&self) -> usize {
        self.object_id.iter().filter(|&&id| id != 0).count()
    }

    /// The colour image as an 8-bit RGB PNG.
    pub fn rgb_png(&self) -> Result<Vec<u8>, RenderError> {
        encode_png(self.width, self.height, png::ColorType::Rgb, png::BitDepth::Eight, &self.rgb)
    }

    /// The depth image as a 16-bit greyscale PNG of whole millimetres (as ROS `16UC1`):
    /// 0 for no return, and for depths beyond 65.535 m (which 16 bits cannot hold).
    pub fn depth_png_mm16(&self) -> Result<Vec<u8>, RenderError> {
        let data: Vec<u8> = self.depth_mm16().iter().flat_map(|mm| mm.to_be_bytes()).collect();
        encode_png(self.width, self.height, png::ColorType::Grayscale, png::BitDepth::Sixteen, &data)
    }

    /// Depth in whole millimetres, 0 for no return or beyond 65.535 m.
    pub fn depth_mm16(&self) -> Vec<u16> {
        self.depth_m
            .iter()
            .map(|&d| {
                let mm = (f64::from(d) * 1000.0).round();
                if d > 0.0 && mm <= f64::from(u16::MAX) { mm as u16 } else { 0 }
            })
            .collect()
    }

    /// The object ids as a 16-bit greyscale PNG (ids above 65535 saturate).
    pub fn id_png16(&self) -> Result<Vec<u8>, RenderError> {
        let data: Vec<u8> =
            self.object_id.iter().flat_map(|&id| (id.min(u32::from(u16::MAX)) as u16).to_be_bytes()).collect();
        encode_png(self.width, self.height, png::ColorType::Grayscale, png::BitDepth::Sixteen, &data)
    }

    /// FNV-1a over colour, depth bits and ids: equal frames give equal hashes (for determinism checks).
    pub fn content_hash(&self) -> u64 {
        let mut h = Fnv::new();
        h.write(&self.width.to_le_bytes());
        h.write(&self.height.to_le_bytes());
        h.write(&self.rgb);
        for d in &self.depth_m {
            h.write(&d.to_bits().to_le_bytes());
        }
        for id in &self.object_id {
            h.write(&id.to_le_bytes());
        }
        h.0
    }
}

/// 64-bit FNV-1a.
pub(crate) struct Fnv(pub(crate) u64);

impl Fnv {
    pub(crate) fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    pub(crate) fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
}

fn encode_png(
    width: u32,
    height: u32,
    colour: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
) -> Result<Vec<u8>, RenderError> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, width, height);
        encoder.set_color(colour);
        encoder.set_depth(depth);
        let mut writer = encoder.write_header().map_err(|e| RenderError::Png(e.to_string()))?;
        writer.write_image_data(data).map_err(|e| RenderError::Png(e.to_string()))?;
        writer.finish().map_err(|e| RenderError::Png(e.to_string()))?;
    }
    Ok(out)
}
