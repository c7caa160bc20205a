//! Occupancy and cost grids.

use crate::error::{CoreError, Result};
use crate::geometry::Pose2;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What one grid cell is, as far as motion is concerned.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Cell {
    /// Open ground, traversal cost 1 per metre of travel.
    Free,
    /// Open ground with a traversal cost multiplier ≥ 1 (terrain: grass 3, sand 5, …).
    Cost(f32),
    /// Never traversable (walls, trees, out of bounds).
    Lethal,
    /// Not observed; planners treat it as blocked unless told otherwise.
    Unknown,
    /// MovingAI `W`: traversable, but connected only to other water cells.
    Water,
}

impl Cell {
    /// Connectivity class: two cells connect only when they share a non-zero class.
    /// 0 = blocked, 1 = ground, 2 = water, 3 = unknown (connects to nothing by default).
    pub fn class(self) -> u8 {
        match self {
            Cell::Free | Cell::Cost(_) => 1,
            Cell::Water => 2,
            Cell::Lethal => 0,
            Cell::Unknown => 3,
        }
    }

    /// Traversal cost multiplier (1 for free ground and water, ∞ for lethal and unknown).
    pub fn cost(self) -> f64 {
        match self {
            Cell::Free | Cell::Water => 1.0,
            Cell::Cost(c) => f64::from(c),
            Cell::Lethal | Cell::Unknown => f64::INFINITY,
        }
    }

    /// Whether a robot may stand on this cell.
    pub fn is_traversable(self) -> bool {
        matches!(self.class(), 1 | 2)
    }
}

/// `width · height`, or an error naming `what` (e.g. "the header's") when it overflows or is
/// more than [`GridMap::MAX_CELLS`]; readers call this before allocating.
pub(crate) fn check_cells(width: usize, height: usize, path: &Path, line: usize, what: &str) -> Result<usize> {
    width.checked_mul(height).filter(|&cells| cells <= GridMap::MAX_CELLS).ok_or_else(|| CoreError::Invalid {
        path: path.to_path_buf(),
        line,
        message: format!("{what} {width}×{height} cells is more than the limit of {} cells", GridMap::MAX_CELLS),
    })
}

/// The file format a map was read from (reported by `ferrobot map info`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MapFormat {
    /// MovingAI `.map` (`type octile`).
    MovingAi,
    /// ROS map_server YAML + PGM/PNG.
    RosMapServer,
    /// A PNG picture: dark pixels are walls.
    Png,
    /// ferrobot's ASCII grid (MovingAI letters plus `#`, `?` and cost digits).
    Ascii,
    /// Built in memory.
    Memory,
}

impl MapFormat {
    /// The short name used in JSON output.
    pub fn name(self) -> &'static str {
        match self {
            MapFormat::MovingAi => "movingai",
            MapFormat::RosMapServer => "ros_map_server",
            MapFormat::Png => "png",
            MapFormat::Ascii => "ascii",
            MapFormat::Memory => "memory",
        }
    }
}

/// A 2-D grid of cells with a metric frame.
///
/// Cell `(x, y)` is column `x`, row `y`, with row 0 the top row as drawn (MovingAI's and image
/// convention). The world frame follows REP-103 with y up, so `origin` is the pose of the
/// lower-left corner of the grid (as in ROS map_server) and row `y`'s centre lies at
/// `origin.y + (height − y − 0.5) · resolution`.
#[derive(Clone, Debug, PartialEq)]
pub struct GridMap {
    width: usize,
    height: usize,
    resolution_m: f64,
    origin: Pose2,
    cells: Vec<Cell>,
    /// Source letters (MovingAI / ASCII) so a map written back keeps `T` vs `@`, `G` vs `.`.
    letters: Option<Vec<u8>>,
    format: MapFormat,
}

impl GridMap {
    /// The most cells a map read from a file may have (8192 × 8192, 512 MiB of cells): every
    /// reader checks the size a header declares against it, and against the data present,
    /// before it allocates.
    pub const MAX_CELLS: usize = 1 << 26;

    /// An all-free map of `width × height` cells, 1 m per cell, origin at (0, 0).
    pub fn new(width: usize, height: usize) -> Self {
        Self::filled(width, height, Cell::Free)
    }

    /// A map of `width × height` cells all set to `cell`.
    pub fn filled(width: usize, height: usize, cell: Cell) -> Self {
        Self {
            width,
            height,
            resolution_m: 1.0,
            origin: Pose2::default(),
            cells: vec![cell; width * height],
            letters: None,
            format: MapFormat::Memory,
        }
    }

    /// Builds a map from row-major cells (`cells.len()` must equal `width · height`).
    pub fn from_cells(width: usize, height: usize, cells: Vec<Cell>) -> Result<Self> {
        if cells.len() != width * height {
            return Err(CoreError::Invalid {
                path: PathBuf::from("<memory>"),
                line: 0,
                message: format!(
                    "{} cells given for a {width}×{height} map ({} expected)",
                    cells.len(),
                    width * height
                ),
            });
        }
        Ok(Self { cells, ..Self::new(width, height) })
    }

    /// Width in cells.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in cells.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Cell edge length (m/cell).
    pub fn resolution(&self) -> f64 {
        self.resolution_m
    }

    /// Pose of the grid's lower-left corner in the world frame (m, rad).
    pub fn origin(&self) -> Pose2 {
        self.origin
    }

    /// The format the map was read from.
    pub fn format(&self) -> MapFormat {
        self.format
    }

    /// Sets the metric frame: cell size (m) and lower-left corner pose.
    pub fn with_frame(mut self, resolution_m: f64, origin: Pose2) -> Self {
        self.resolution_m = resolution_m;
        self.origin = origin;
        self
    }

    pub(crate) fn set_letters(&mut self, letters: Vec<u8>, format: MapFormat) {
        debug_assert_eq!(letters.len(), self.cells.len());
        self.letters = Some(letters);
        self.format = format;
    }

    pub(crate) fn set_format(&mut self, format: MapFormat) {
        self.format = format;
    }

    /// Row-major index of `(x, y)`; callers guarantee the cell is inside.
    #[inline]
    pub fn index(&self, x: usize, y: usize) -> usize {
        y * self.width + x
    }

    /// `(x, y)` of a row-major index.
    #[inline]
    pub fn coords(&self, index: usize) -> (usize, usize) {
        (index % self.width, index / self.width)
    }

    /// Whether `(x, y)` lies inside the grid (signed, so neighbours of edge cells can be asked).
    #[inline]
    pub fn contains(&self, x: i64, y: i64) -> bool {
        x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height
    }

    /// The cell at `(x, y)`, or `None` outside the grid.
    pub fn get(&self, x: usize, y: usize) -> Option<Cell> {
        (x < self.width && y < self.height).then(|| self.cells[self.index(x, y)])
    }

    /// The cell at a row-major index.
    #[inline]
    pub fn cell(&self, index: usize) -> Cell {
        self.cells[index]
    }

    /// All cells, row-major.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// Changes one cell; fails outside the grid.
    pub fn set(&mut self, x: usize, y: usize, cell: Cell) -> Result<()> {
        if x >= self.width || y >= self.height {
            return Err(self.out_of_bounds(x as i64, y as i64));
        }
        let index = self.index(x, y);
        self.cells[index] = cell;
        if let Some(letters) = &mut self.letters {
            letters[index] = letter_for(cell);
        }
        Ok(())
    }

    /// Whether a robot may stand on `(x, y)` (false outside the grid).
    pub fn is_traversable(&self, x: usize, y: usize) -> bool {
        self.get(x, y).is_some_and(Cell::is_traversable)
    }

    /// Number of traversable cells.
    pub fn traversable_count(&self) -> usize {
        self.cells.iter().filter(|c| c.is_traversable()).count()
    }

    /// Whether any cell has a cost other than 1 (planners that need uniform costs check this).
    pub fn has_varied_costs(&self) -> bool {
        self.cells.iter().any(|c| matches!(c, Cell::Cost(v) if *v != 1.0))
    }

    /// The error for a cell outside this map.
    pub fn out_of_bounds(&self, x: i64, y: i64) -> CoreError {
        CoreError::OutOfBounds { x, y, width: self.width, height: self.height }
    }

    /// The MovingAI/ASCII letter of a cell (the source letter when the map was read from one).
    pub fn letter(&self, index: usize) -> u8 {
        match &self.letters {
            Some(letters) => letters[index],
            None => letter_for(self.cells[index]),
        }
    }

    /// World position (m) of the centre of cell `(x, y)`.
    pub fn cell_to_world(&self, x: usize, y: usize) -> (f64, f64) {
        let local_x = (x as f64 + 0.5) * self.resolution_m;
        let local_y = (self.height as f64 - y as f64 - 0.5) * self.resolution_m;
        self.origin.transform_point(local_x, local_y)
    }

    /// The cell containing world position `(wx, wy)` (m), or `None` outside the grid.
    pub fn world_to_cell(&self, wx: f64, wy: f64) -> Option<(usize, usize)> {
        let local = self.origin.inverse().transform_point(wx, wy);
        let column = (local.0 / self.resolution_m).floor();
        let row_from_bottom = (local.1 / self.resolution_m).floor();
        if !column.is_finite() || !row_from_bottom.is_finite() {
            return None;
        }
        let x = column as i64;
        let y = self.height as i64 - 1 - row_from_bottom as i64;
        self.contains(x, y).then_some((x as usize, y as usize))
    }

    /// Writes the ASCII form (one line per row, newline-terminated).
    pub fn to_ascii(&self) -> String {
        let mut out = String::with_capacity((self.width + 1) * self.height);
        for y in 0..self.height {
            for x in 0..self.width {
                out.push(self.letter(self.index(x, y)) as char);
            }
            out.push('\n');
        }
        out
    }
}

/// The letter used when writing a cell that has no source letter.
pub(crate) fn letter_for(cell: Cell) -> u8 {
    match cell {
        Cell::Free => b'.',
        Cell::Cost(c) if c <= 1.0 => b'.',
        // ASCII digits keep costs 2–9; larger costs saturate (the ASCII format is for humans).
        Cell::Cost(c) => b'0' + (c.round().clamp(2.0, 9.0) as u8),
        Cell::Lethal => b'@',
        Cell::Unknown => b'?',
        Cell::Water => b'W',
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn world_and_cell_coordinates_round_trip() {
        let map = GridMap::new(10, 5).with_frame(0.5, Pose2::new(-1.0, 2.0, 0.0));
        let (wx, wy) = map.cell_to_world(3, 1);
        assert_eq!((wx, wy), (-1.0 + 1.75, 2.0 + 1.75));
        assert_eq!(map.world_to_cell(wx, wy), Some((3, 1)));
        assert_eq!(map.world_to_cell(-1.1, 2.1), None);
    }

    #[test]
    fn ascii_rows_of_unequal_length_name_the_line() {
        let err = GridMap::from_ascii("...\n..\n").unwrap_err().to_string();
        assert_eq!(err, "<string>:2: expected a row of 3 cells like the first, found `..`");
    }

    #[test]
    fn ascii_round_trips() {
        let text = ".@T\nW3?\n";
        assert_eq!(GridMap::from_ascii(text).unwrap().to_ascii(), text);
    }
}
