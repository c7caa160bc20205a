//! Maps as pictures: PNG in and out, and the PGM images ROS map_server uses.

use crate::error::{CoreError, Result};
use crate::grid::{Cell, GridMap, MapFormat};
use std::path::Path;

/// Reads a PNG as a map: pixels darker than half grey are walls, the rest free space
/// (alpha 0 = unknown). Use a ROS YAML next to the image for thresholds and resolution.
pub fn read_png(path: impl AsRef<Path>) -> Result<GridMap> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| CoreError::Io { path: path.to_path_buf(), reason: source })?;
    let image = decode_checked(&bytes, path)?.to_luma_alpha8();
    let (width, height) = (image.width() as usize, image.height() as usize);
    let cells = image
        .pixels()
        .map(|p| {
            let [luma, alpha] = p.0;
            if alpha == 0 {
                Cell::Unknown
            } else if luma < 128 {
                Cell::Lethal
            } else {
                Cell::Free
            }
        })
        .collect();
    let mut map = GridMap::from_cells(width, height, cells)?;
    map.set_format(MapFormat::Png);
    Ok(map)
}

/// Colour of a cell in pictures: white free, black walls, grey unknown, blue water,
/// and darker tan for costlier terrain.
pub fn cell_colour(cell: Cell) -> [u8; 3] {
    match cell {
        Cell::Free => [255, 255, 255],
        Cell::Cost(c) => {
            // Costs 1..10 fade from white to a dark sand colour.
            let t = ((f64::from(c) - 1.0) / 9.0).clamp(0.0, 1.0);
            let lerp = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
            [lerp(250.0, 150.0), lerp(240.0, 110.0), lerp(220.0, 50.0)]
        }
        Cell::Lethal => [0, 0, 0],
        Cell::Unknown => [160, 160, 160],
        Cell::Water => [70, 130, 220],
    }
}

/// Draws a map as an RGB image, one pixel per cell scaled by `scale`.
pub fn render(map: &GridMap, scale: u32) -> image::RgbImage {
    let scale = scale.max(1);
    image::RgbImage::from_fn(map.width() as u32 * scale, map.height() as u32 * scale, |px, py| {
        let index = map.index((px / scale) as usize, (py / scale) as usize);
        image::Rgb(cell_colour(map.cell(index)))
    })
}

/// Writes the map as a PNG picture, one pixel per cell.
pub fn write_png(map: &GridMap, path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    render(map, 1).save(path).map_err(|e| CoreError::Image { path: path.to_path_buf(), message: e.to_string() })
}

/// The largest map image read: a 16-bit PGM of [`GridMap::MAX_CELLS`] pixels and its header.
const MAX_IMAGE_BYTES: u64 = 2 * GridMap::MAX_CELLS as u64 + (1 << 20);

/// A decoded 8-bit greyscale image (PGM P2/P5 or any format `image` reads).
pub(crate) struct Grey {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<u8>,
    pub alpha: Option<Vec<u8>>,
}

/// Reads a greyscale image for map_server: PGM (P2 text or P5 binary, maxval ≤ 255 or ≤ 65535)
/// by hand so errors can say what is wrong, anything else through `image`.
pub(crate) fn read_grey(path: &Path) -> Result<Grey> {
    // A map YAML names its image, and `image: /dev/zero` would otherwise be read forever.
    let metadata =
        std::fs::metadata(path).map_err(|source| CoreError::Io { path: path.to_path_buf(), reason: source })?;
    let refused = if !metadata.is_file() {
        Some("not a regular file".to_string())
    } else if metadata.len() > MAX_IMAGE_BYTES {
        Some(format!("{} bytes is more than the limit of {MAX_IMAGE_BYTES} bytes for a map image", metadata.len()))
    } else {
        None
    };
    if let Some(message) = refused {
        return Err(CoreError::Image { path: path.to_path_buf(), message });
    }
    let bytes = std::fs::read(path).map_err(|source| CoreError::Io { path: path.to_path_buf(), reason: source })?;
    if bytes.starts_with(b"P5") || bytes.starts_with(b"P2") {
        return parse_pgm(&bytes, path);
    }
    let image = decode_checked(&bytes, path)?;
    let has_alpha = image.color().has_alpha();
    let la = image.to_luma_alpha8();
    Ok(Grey {
        width: la.width() as usize,
        height: la.height() as usize,
        pixels: la.pixels().map(|p| p.0[0]).collect(),
        alpha: has_alpha.then(|| la.pixels().map(|p| p.0[1]).collect()),
    })
}

/// Decodes an image after checking the size its header declares against
/// [`GridMap::MAX_CELLS`], so a 100 000 × 100 000 PNG of a few bytes is refused unread.
fn decode_checked(bytes: &[u8], path: &Path) -> Result<image::DynamicImage> {
    let bad = |e: image::ImageError| CoreError::Image { path: path.to_path_buf(), message: e.to_string() };
    let reader = || {
        image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| CoreError::Io { path: path.to_path_buf(), reason: e })
    };
    let (width, height) = reader()?.into_dimensions().map_err(bad)?;
    crate::grid::check_cells(width as usize, height as usize, path, 0, "the image's")?;
    reader()?.decode().map_err(bad)
}

fn parse_pgm(bytes: &[u8], path: &Path) -> Result<Grey> {
    let bad = |message: String| CoreError::Image { path: path.to_path_buf(), message };
    let binary = bytes[1] == b'5';
    let mut position = 2;
    // Header tokens: width, height, maxval, separated by whitespace and `#` comments.
    let mut token = || -> Option<usize> {
        loop {
            while position < bytes.len() && bytes[position].is_ascii_whitespace() {
                position += 1;
            }
            if position < bytes.len() && bytes[position] == b'#' {
                while position < bytes.len() && bytes[position] != b'\n' {
                    position += 1;
                }
                continue;
            }
            break;
        }
        let begin = position;
        while position < bytes.len() && bytes[position].is_ascii_digit() {
            position += 1;
        }
        std::str::from_utf8(&bytes[begin..position]).ok()?.parse().ok()
    };
    let (Some(width), Some(height), Some(maxval)) = (token(), token(), token()) else {
        return Err(bad("PGM header must hold width, height and maxval".into()));
    };
    if width == 0 || height == 0 || maxval == 0 || maxval > 65535 {
        return Err(bad(format!("PGM header has width {width}, height {height}, maxval {maxval}")));
    }
    let count = crate::grid::check_cells(width, height, path, 0, "the PGM header's")?;
    let scale = |v: usize| ((v * 255 + maxval / 2) / maxval).min(255) as u8;
    let pixels = if binary {
        position += 1; // exactly one whitespace byte ends the header
        let bytes_per = if maxval > 255 { 2 } else { 1 };
        let data = bytes.get(position..).unwrap_or(&[]);
        if data.len() < count * bytes_per {
            return Err(bad(format!(
                "PGM holds {} bytes of pixels, {}×{} needs {}",
                data.len(),
                width,
                height,
                count * bytes_per
            )));
        }
        if bytes_per == 1 {
            data[..count].iter().map(|&v| scale(usize::from(v))).collect()
        } else {
            data[..count * 2].chunks_exact(2).map(|c| scale(usize::from(c[0]) << 8 | usize::from(c[1]))).collect()
        }
    } else {
        let text = std::str::from_utf8(&bytes[position..]).map_err(|_| bad("P2 PGM is not text".into()))?;
        let values: Vec<usize> = text
            .lines()
            .map(|l| l.split('#').next().unwrap_or(""))
            .flat_map(str::split_whitespace)
            .map(|t| t.parse::<usize>().map_err(|_| bad(format!("P2 PGM pixel `{t}` is not a number"))))
            .collect::<Result<_>>()?;
        if values.len() < count {
            return Err(bad(format!("P2 PGM holds {} pixels, {width}×{height} needs {count}", values.len())));
        }
        values[..count].iter().map(|&v| scale(v.min(maxval))).collect()
    };
    Ok(Grey { width, height, pixels, alpha: None })
}

/// Writes an 8-bit binary PGM (P5).
pub(crate) fn write_pgm(path: &Path, width: usize, height: usize, pixels: &[u8]) -> Result<()> {
    let mut out = format!("P5\n# CREATOR: ferrobot\n{width} {height}\n255\n").into_bytes();
    out.extend_from_slice(pixels);
    std::fs::write(path, out).map_err(|source| CoreError::Io { path: path.to_path_buf(), reason: source })
}
