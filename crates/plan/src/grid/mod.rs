//! Shortest paths on 4- and 8-connected grids.
//!
//! The rules are MovingAI's: a straight step costs 1, a diagonal √2, and a diagonal may not cut
//! a corner (both orthogonal neighbours must be passable). Per-cell costs multiply the length of
//! the step that enters the cell. Cells connect only within their class (ground vs MovingAI
//! water), so a search never leaves the start's class.

mod astar;
mod dstar_lite;
mod jps;
mod theta_star;

pub use astar::{AStar, AStarBuffers};
pub use dstar_lite::DStarLite;
pub use jps::JumpPointSearch;
pub use theta_star::ThetaStar;

use crate::PlanError;
use ferrobot_core::GridMap;
use serde::Serialize;
use std::time::{Duration, Instant};

/// √2, the cost of a diagonal step.
pub const SQRT_2: f64 = std::f64::consts::SQRT_2;

/// Which moves a grid allows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub enum Connectivity {
    /// Up, down, left, right.
    Four,
    /// Also the diagonals, without cutting corners.
    #[default]
    Eight,
}

/// Budgets a caller can put on a search.
#[derive(Clone, Copy, Debug, Default)]
pub struct SearchLimits {
    /// Stop after this many node expansions.
    pub max_expansions: Option<usize>,
    /// Stop at this instant.
    pub deadline: Option<Instant>,
}

impl SearchLimits {
    /// No limits.
    pub const NONE: SearchLimits = SearchLimits { max_expansions: None, deadline: None };

    /// Checked every so often inside the search; the clock is read only every 256 expansions.
    #[inline]
    pub(crate) fn exceeded(&self, expansions: usize) -> bool {
        if let Some(max) = self.max_expansions
            && expansions >= max
        {
            return true;
        }
        if let Some(deadline) = self.deadline
            && expansions % 256 == 0
            && Instant::now() >= deadline
        {
            return true;
        }
        false
    }
}

/// A path on a grid with the figures of the search that found it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GridPath {
    /// Cells from start to goal inclusive (column, row). For any-angle planners these are the
    /// turning points; consecutive cells are in line of sight.
    pub cells: Vec<(usize, usize)>,
    /// Path cost: length in cells, times terrain cost where the map has costs.
    pub length: f64,
    /// Nodes expanded by the search.
    pub expansions: usize,
    /// Wall-clock time of the search.
    pub elapsed: Duration,
}

/// One interface over every grid planner; planners keep their buffers between queries, so
/// reuse one planner for many queries on the same map.
pub trait GridPlanner {
    /// A short name (`astar`, `jps`, …).
    fn name(&self) -> &'static str;
    /// Plans from `start` to `goal` (column, row).
    fn plan(
        &mut self,
        start: (usize, usize),
        goal: (usize, usize),
        limits: &SearchLimits,
    ) -> Result<GridPath, PlanError>;
}

/// A map prepared for search: a one-cell border of blocked cells around it, so neighbour
/// lookups never need bounds checks, and flat arrays of connectivity class and cost.
#[derive(Clone, Debug)]
pub struct SearchGrid {
    width: usize,
    height: usize,
    /// Padded width (width + 2).
    stride: usize,
    class: Vec<u8>,
    cost: Vec<f64>,
    uniform: bool,
    /// Smallest traversal cost of any traversable cell (≤ 1), for admissible heuristics.
    min_cost: f64,
    connectivity: Connectivity,
}

impl SearchGrid {
    /// Prepares `map` for search with the given moves.
    pub fn new(map: &GridMap, connectivity: Connectivity) -> Self {
        let (width, height) = (map.width(), map.height());
        let stride = width + 2;
        let mut class = vec![0u8; stride * (height + 2)];
        let mut cost = vec![f64::INFINITY; stride * (height + 2)];
        for y in 0..height {
            for x in 0..width {
                let cell = map.cell(map.index(x, y));
                let i = (y + 1) * stride + x + 1;
                class[i] = if cell.is_traversable() { cell.class() } else { 0 };
                cost[i] = cell.cost();
            }
        }
        let min_cost = (0..class.len()).filter(|&i| class[i] != 0).map(|i| cost[i]).fold(1.0f64, f64::min).max(0.0);
        Self { width, height, stride, class, cost, uniform: !map.has_varied_costs(), min_cost, connectivity }
    }

    /// Map width in cells.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Map height in cells.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Smallest cost multiplier of any traversable cell, capped at 1.
    pub fn min_cost(&self) -> f64 {
        self.min_cost
    }

    /// Whether every traversable cell costs 1.
    pub fn is_uniform(&self) -> bool {
        self.uniform
    }

    /// The moves this grid allows.
    pub fn connectivity(&self) -> Connectivity {
        self.connectivity
    }

    /// Padded index of a cell.
    #[inline]
    pub(crate) fn id(&self, x: usize, y: usize) -> usize {
        (y + 1) * self.stride + x + 1
    }

    /// Cell of a padded index.
    #[inline]
    pub(crate) fn xy(&self, id: usize) -> (usize, usize) {
        (id % self.stride - 1, id / self.stride - 1)
    }

    #[inline]
    pub(crate) fn class_at(&self, id: usize) -> u8 {
        self.class[id]
    }

    #[inline]
    pub(crate) fn cost_at(&self, id: usize) -> f64 {
        self.cost[id]
    }

    pub(crate) fn stride(&self) -> usize {
        self.stride
    }

    pub(crate) fn len(&self) -> usize {
        self.class.len()
    }

    /// Blocks or frees a cell (for replanning); `cost` is the new multiplier, ∞ to block.
    pub(crate) fn set_cell(&mut self, id: usize, class: u8, cost: f64) {
        self.class[id] = class;
        self.cost[id] = cost;
        if class != 0 && cost != 1.0 {
            self.uniform = false;
            self.min_cost = self.min_cost.min(cost.max(0.0));
        }
    }

    /// Changes one cell, e.g. an obstacle seen by the robot; planners built on this grid
    /// afterwards see the change. Cells outside the map are ignored.
    pub fn update(&mut self, x: usize, y: usize, cell: ferrobot_core::Cell) {
        if x < self.width && y < self.height {
            let id = self.id(x, y);
            let class = if cell.is_traversable() { cell.class() } else { 0 };
            self.set_cell(id, class, cell.cost());
        }
    }

    /// Legal moves out of (or, the rule being symmetric, into) padded cell `u`, as
    /// `(neighbour, step length)`: same class, and no diagonal past a blocked corner.
    #[inline]
    pub(crate) fn legal_moves(&self, u: usize) -> ([(usize, f64); 8], usize) {
        let grid = self;
        let stride = grid.stride();
        let class = grid.class_at(u);
        let mut out = [(0, 0.0); 8];
        let mut n = 0;
        if class == 0 {
            return (out, 0);
        }
        let open = |v: usize| grid.class_at(v) == class;
        let (north, south, west, east) = (u - stride, u + stride, u - 1, u + 1);
        let (on, os, ow, oe) = (open(north), open(south), open(west), open(east));
        for (v, legal) in [(north, on), (south, os), (west, ow), (east, oe)] {
            if legal {
                out[n] = (v, 1.0);
                n += 1;
            }
        }
        if grid.connectivity() == Connectivity::Eight {
            for (v, legal) in [
                (north - 1, on && ow && open(north - 1)),
                (north + 1, on && oe && open(north + 1)),
                (south - 1, os && ow && open(south - 1)),
                (south + 1, os && oe && open(south + 1)),
            ] {
                if legal {
                    out[n] = (v, SQRT_2);
                    n += 1;
                }
            }
        }
        (out, n)
    }

    /// Whether a cell is inside and traversable.
    pub fn is_traversable(&self, x: usize, y: usize) -> bool {
        x < self.width && y < self.height && self.class[self.id(x, y)] != 0
    }

    /// Checks a query's start and goal and returns their padded indices.
    pub(crate) fn check_query(&self, start: (usize, usize), goal: (usize, usize)) -> Result<(usize, usize), PlanError> {
        Ok((self.check_endpoint("start", start)?, self.check_endpoint("goal", goal)?))
    }

    /// Checks that an endpoint is inside and traversable.
    pub(crate) fn check_endpoint(&self, which: &'static str, (x, y): (usize, usize)) -> Result<usize, PlanError> {
        if x >= self.width || y >= self.height {
            return Err(PlanError::InvalidEndpoint {
                which,
                x,
                y,
                reason: format!("is outside the {}×{} map", self.width, self.height),
            });
        }
        let id = self.id(x, y);
        if self.class[id] == 0 {
            return Err(PlanError::InvalidEndpoint { which, x, y, reason: "is not traversable".into() });
        }
        Ok(id)
    }

    /// Checks a path cell by cell: every step a legal move, and returns its cost.
    /// Used by tests and benchmarks to verify results before trusting any figure.
    pub fn verify_path(&self, cells: &[(usize, usize)]) -> Result<f64, String> {
        let mut length = 0.0;
        for pair in cells.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if !self.is_traversable(b.0, b.1) || !self.is_traversable(a.0, a.1) {
                return Err(format!("cell {b:?} is not traversable"));
            }
            let dx = b.0 as i64 - a.0 as i64;
            let dy = b.1 as i64 - a.1 as i64;
            let (ia, ib) = (self.id(a.0, a.1), self.id(b.0, b.1));
            if self.class[ia] != self.class[ib] {
                return Err(format!("step {a:?} → {b:?} changes terrain class"));
            }
            let step = match (dx.abs(), dy.abs()) {
                (1, 0) | (0, 1) => 1.0,
                (1, 1) if self.connectivity == Connectivity::Eight => {
                    let side_x = self.id((a.0 as i64 + dx) as usize, a.1);
                    let side_y = self.id(a.0, (a.1 as i64 + dy) as usize);
                    if self.class[side_x] != self.class[ia] || self.class[side_y] != self.class[ia] {
                        return Err(format!("diagonal step {a:?} → {b:?} cuts a corner"));
                    }
                    SQRT_2
                }
                _ => return Err(format!("step {a:?} → {b:?} is not a single move")),
            };
            length += step * self.cost[ib];
        }
        Ok(length)
    }

    /// Checks an any-angle path: every segment in line of sight; returns its Euclidean length.
    pub fn verify_any_angle_path(&self, cells: &[(usize, usize)]) -> Result<f64, String> {
        let mut length = 0.0;
        for pair in cells.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if !theta_star::line_of_sight(self, self.id(a.0, a.1), self.id(b.0, b.1)) {
                return Err(format!("segment {a:?} → {b:?} is not in line of sight"));
            }
            length += ((a.0 as f64 - b.0 as f64).powi(2) + (a.1 as f64 - b.1 as f64).powi(2)).sqrt();
        }
        Ok(length)
    }
}

/// The octile distance: the 8-connected length on an empty grid, an admissible and consistent
/// heuristic for uniform-cost 8-connected search.
#[inline]
pub fn octile(dx: usize, dy: usize) -> f64 {
    let (small, large) = if dx < dy { (dx, dy) } else { (dy, dx) };
    large as f64 + (SQRT_2 - 1.0) * small as f64
}

/// Which grid algorithm to run (for batch queries and the CLI).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Algorithm {
    /// Dijkstra's algorithm (A* with a zero heuristic).
    Dijkstra,
    /// A* with the octile (or Manhattan) heuristic.
    AStar,
    /// Weighted A*: heuristic times the weight; paths within `weight ×` optimal.
    WeightedAStar(f64),
    /// Jump Point Search (uniform costs).
    Jps,
    /// Theta*, any-angle (uniform costs).
    ThetaStar,
    /// D* Lite (incremental; here planned from scratch).
    DStarLite,
}

impl Algorithm {
    /// Parses the CLI's names: `dijkstra`, `astar`, `wastar:W`, `jps`, `theta-star`, `dstar-lite`.
    pub fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "dijkstra" => Algorithm::Dijkstra,
            "astar" | "a-star" => Algorithm::AStar,
            "jps" => Algorithm::Jps,
            "theta-star" | "thetastar" => Algorithm::ThetaStar,
            "dstar-lite" | "dstarlite" => Algorithm::DStarLite,
            other => {
                let weight: f64 = other.strip_prefix("wastar:")?.parse().ok()?;
                if !(weight.is_finite() && weight >= 1.0) {
                    return None;
                }
                Algorithm::WeightedAStar(weight)
            }
        })
    }

    /// A planner for this algorithm on `grid`.
    pub fn planner<'g>(&self, grid: &'g SearchGrid) -> Result<Box<dyn GridPlanner + Send + 'g>, PlanError> {
        Ok(match *self {
            Algorithm::Dijkstra => Box::new(AStar::dijkstra(grid)),
            Algorithm::AStar => Box::new(AStar::new(grid)),
            Algorithm::WeightedAStar(w) => Box::new(AStar::weighted(grid, w)),
            Algorithm::Jps => Box::new(JumpPointSearch::new(grid)?),
            Algorithm::ThetaStar => Box::new(ThetaStar::new(grid)?),
            Algorithm::DStarLite => Box::new(dstar_lite::FromScratch::new(grid.clone())),
        })
    }
}

/// A start/goal pair of cells (column, row).
pub type Query = ((usize, usize), (usize, usize));

/// The answer to one query.
pub type PlanResult = Result<GridPath, PlanError>;

/// Plans many queries in parallel with `rayon`, one planner (and its buffers) per worker thread.
/// Results come back in query order.
pub fn plan_batch(
    grid: &SearchGrid,
    algorithm: Algorithm,
    queries: &[Query],
    limits: &SearchLimits,
) -> Result<Vec<PlanResult>, PlanError> {
    use rayon::prelude::*;
    algorithm.planner(grid)?; // reject unsupported maps once, before spawning work
    Ok(queries
        .par_iter()
        .map_init(
            || algorithm.planner(grid),
            |planner, &(start, goal)| match planner {
                Ok(planner) => planner.plan(start, goal, limits),
                Err(e) => Err(e.clone()),
            },
        )
        .collect())
}
