//! ROS map_server maps: a YAML file naming an image plus how to read it
//! (wiki.ros.org/map_server, nav2_map_server).

use crate::error::{CoreError, Result};
use crate::geometry::Pose2;
use crate::grid::{Cell, GridMap, MapFormat};
use crate::raster::{read_grey, write_pgm};
use serde::Deserialize;
use std::path::Path;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MapYaml {
    image: String,
    resolution: f64,
    origin: Vec<f64>,
    #[serde(default)]
    negate: i64,
    occupied_thresh: f64,
    free_thresh: f64,
    #[serde(default = "trinary")]
    mode: String,
}

fn trinary() -> String {
    "trinary".into()
}

/// Reads a ROS map_server map: `image`, `resolution` (m/cell), `origin` [x, y, yaw],
/// `negate`, `occupied_thresh`, `free_thresh` and `mode` (`trinary`, `scale` or `raw`).
///
/// In trinary mode a pixel's occupancy p = (255 − v)/255 (or v/255 when negated) is occupied
/// above `occupied_thresh`, free below `free_thresh`, unknown between. In scale mode the band
/// between becomes traversable with a cost growing from 1 to 100. Raw mode reads values as
/// occupancy percentages (0 free, 100 occupied, 255 unknown).
pub fn read_ros_map(path: impl AsRef<Path>) -> Result<GridMap> {
    let path = path.as_ref();
    let text = crate::read_text(path)?;
    let yaml: MapYaml = serde_norway::from_str(&text).map_err(|e| CoreError::Invalid {
        path: path.to_path_buf(),
        line: e.location().map_or(0, |l| l.line()),
        message: e.to_string(),
    })?;
    let invalid = |field: &str, message: String| {
        let line = text.lines().position(|l| l.trim_start().starts_with(field)).map_or(0, |n| n + 1);
        CoreError::Invalid { path: path.to_path_buf(), line, message: format!("`{field}`: {message}") }
    };
    if !(yaml.resolution.is_finite() && yaml.resolution > 0.0) {
        return Err(invalid("resolution", format!("must be a positive number of m/cell, found {}", yaml.resolution)));
    }
    if yaml.origin.len() != 3 || yaml.origin.iter().any(|v| !v.is_finite()) {
        return Err(invalid("origin", "must be [x, y, yaw] in m, m, rad".into()));
    }
    if !(0.0..=1.0).contains(&yaml.free_thresh)
        || !(0.0..=1.0).contains(&yaml.occupied_thresh)
        || yaml.free_thresh > yaml.occupied_thresh
    {
        return Err(invalid(
            "free_thresh",
            format!(
                "thresholds must satisfy 0 ≤ free_thresh ({}) ≤ occupied_thresh ({}) ≤ 1",
                yaml.free_thresh, yaml.occupied_thresh
            ),
        ));
    }
    if yaml.negate != 0 && yaml.negate != 1 {
        return Err(invalid("negate", format!("must be 0 or 1, found {}", yaml.negate)));
    }
    let mode = yaml.mode.as_str();
    if !matches!(mode, "trinary" | "scale" | "raw") {
        return Err(invalid("mode", format!("must be trinary, scale or raw, found `{mode}`")));
    }
    let image_path = path.parent().unwrap_or(Path::new(".")).join(&yaml.image);
    let grey = read_grey(&image_path)?;
    let cells = grey
        .pixels
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if grey.alpha.as_ref().is_some_and(|a| a[i] == 0) && mode != "raw" {
                return Cell::Unknown;
            }
            if mode == "raw" {
                return match v {
                    0 => Cell::Free,
                    100..=254 => Cell::Lethal,
                    255 => Cell::Unknown,
                    c => Cell::Cost(1.0 + f32::from(c)),
                };
            }
            let shade = f64::from(v) / 255.0;
            let p = if yaml.negate == 1 { shade } else { 1.0 - shade };
            if p > yaml.occupied_thresh {
                Cell::Lethal
            } else if p < yaml.free_thresh {
                Cell::Free
            } else if mode == "scale" {
                let band = (yaml.occupied_thresh - yaml.free_thresh).max(f64::EPSILON);
                Cell::Cost((1.0 + 99.0 * (p - yaml.free_thresh) / band) as f32)
            } else {
                Cell::Unknown
            }
        })
        .collect();
    let origin = Pose2::new(yaml.origin[0], yaml.origin[1], yaml.origin[2]);
    let mut map = GridMap::from_cells(grey.width, grey.height, cells)?.with_frame(yaml.resolution, origin);
    map.set_format(MapFormat::RosMapServer);
    Ok(map)
}

/// Writes a map as map_saver does: `<stem>.pgm` (free 254, occupied 0, unknown 205) and
/// `<stem>.yaml` in trinary mode with thresholds 0.65 / 0.196.
pub fn write_ros_map(map: &GridMap, yaml_path: impl AsRef<Path>) -> Result<()> {
    let yaml_path = yaml_path.as_ref();
    let image_path = yaml_path.with_extension("pgm");
    let pixels: Vec<u8> = map
        .cells()
        .iter()
        .map(|c| match c {
            Cell::Free | Cell::Water => 254,
            // Costly terrain is still free to map_server; trinary can't carry a cost.
            Cell::Cost(_) => 254,
            Cell::Lethal => 0,
            Cell::Unknown => 205,
        })
        .collect();
    write_pgm(&image_path, map.width(), map.height(), &pixels)?;
    let image_name = image_path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let o = map.origin();
    let yaml = format!(
        "image: {image_name}\nmode: trinary\nresolution: {}\norigin: [{}, {}, {}]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        map.resolution(),
        o.x,
        o.y,
        o.theta
    );
    std::fs::write(yaml_path, yaml).map_err(|source| CoreError::Io { path: yaml_path.to_path_buf(), reason: source })
}
