//! Reading a map file of any format: [`GridMap::load`] picks the reader from the file name
//! (MovingAI, ROS map_server, PNG, ferrobot's ASCII) and [`GridMap::from_ascii`] parses the ASCII
//! form. It sits above `grid` and the format readers, so `grid` never imports a reader (each
//! reader builds a `GridMap` through `grid`, and this module calls the readers).

use std::path::Path;

use crate::error::{CoreError, Result};
use crate::grid::{Cell, GridMap, MapFormat};

impl GridMap {
    /// Loads a map, choosing the reader from the file name: `.map` MovingAI, `.yaml`/`.yml`
    /// ROS map_server, `.png` picture, `.txt`/`.ascii` ASCII.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let name = path.to_string_lossy().to_ascii_lowercase();
        if name.ends_with(".map") {
            crate::movingai::read_map(path)
        } else if name.ends_with(".yaml") || name.ends_with(".yml") {
            crate::ros_map::read_ros_map(path)
        } else if name.ends_with(".png") {
            crate::raster::read_png(path)
        } else if name.ends_with(".txt") || name.ends_with(".ascii") {
            let text = crate::read_text(path)?;
            let mut map = Self::parse_ascii(&text, path)?;
            map.set_format(MapFormat::Ascii);
            Ok(map)
        } else {
            Err(CoreError::Invalid {
                path: path.to_path_buf(),
                line: 0,
                message: "unknown map format: expected a .map, .yaml, .png or .txt file".into(),
            })
        }
    }

    /// Parses ferrobot's ASCII grid: one line per row; MovingAI letters (`.` `G` `S` free,
    /// `@` `O` `T` blocked, `W` water), `#` wall, `?` unknown, digits `1`–`9` traversal cost.
    ///
    /// ```
    /// let map = ferrobot_core::GridMap::from_ascii("..#\n.3.")?;
    /// assert_eq!((map.width(), map.height(), map.traversable_count()), (3, 2, 5));
    /// # Ok::<(), ferrobot_core::CoreError>(())
    /// ```
    pub fn from_ascii(text: &str) -> Result<Self> {
        Self::parse_ascii(text, Path::new("<string>"))
    }

    pub(crate) fn parse_ascii(text: &str, path: &Path) -> Result<Self> {
        let rows: Vec<&str> = text.lines().map(|l| l.trim_end_matches('\r')).filter(|l| !l.is_empty()).collect();
        let Some(first) = rows.first() else {
            return Err(CoreError::Syntax {
                path: path.to_path_buf(),
                line: 1,
                expected: "at least one row of cells".into(),
                found: String::new(),
            });
        };
        let width = first.chars().count();
        crate::grid::check_cells(width, rows.len(), path, 1, "the grid")?;
        let mut cells = Vec::with_capacity(width * rows.len());
        let mut letters = Vec::with_capacity(width * rows.len());
        for (row, line) in rows.iter().enumerate() {
            if line.chars().count() != width {
                return Err(CoreError::Syntax {
                    path: path.to_path_buf(),
                    line: row + 1,
                    expected: format!("a row of {width} cells like the first"),
                    found: crate::error::shorten(line),
                });
            }
            for (column, ch) in line.chars().enumerate() {
                let cell = match ch {
                    '1'..='9' => Cell::Cost(f32::from(ch as u8 - b'0')),
                    '#' => Cell::Lethal,
                    '?' => Cell::Unknown,
                    other => crate::movingai::cell_for_letter(other).ok_or(CoreError::Terrain {
                        path: path.to_path_buf(),
                        line: row + 1,
                        column: column + 1,
                        ch: other,
                        allowed: "ASCII grids use . G S @ O T W # ? and digits 1-9",
                    })?,
                };
                cells.push(cell);
                letters.push(if ch.is_ascii() { ch as u8 } else { b'?' });
            }
        }
        let mut map = Self::from_cells(width, rows.len(), cells)?;
        map.set_letters(letters, MapFormat::Ascii);
        Ok(map)
    }
}
