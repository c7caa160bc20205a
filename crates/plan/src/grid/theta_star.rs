//! Theta* (Nash, Daniel, Koenig & Felner, AAAI 2007): A* whose nodes may take their
//! grandparent as parent when the two see each other, giving any-angle paths.

use super::astar::{OpenEntry, SearchBuffers};
use super::{Connectivity, GridPath, GridPlanner, SearchGrid, SearchLimits};
use crate::PlanError;
use std::time::Instant;

/// Whether the straight segment between the centres of cells `a` and `b` stays inside cells of
/// `a`'s class. Exact integer traversal (Amanatides–Woo on doubled coordinates): the segment
/// leaves a cell through the boundary it reaches first; when it passes exactly through a corner
/// the two cells beside that corner must be free too, matching the no-corner-cutting rule.
pub(crate) fn line_of_sight(grid: &SearchGrid, a: usize, b: usize) -> bool {
    let class = grid.class_at(a);
    let (x0, y0) = grid.xy(a);
    let (x1, y1) = grid.xy(b);
    let (dx, dy) = (x1.abs_diff(x0) as i64, y1.abs_diff(y0) as i64);
    let sx: i64 = if x1 >= x0 { 1 } else { -1 };
    let sy: i64 = if y1 >= y0 { 1 } else { -1 };
    let (mut x, mut y) = (x0 as i64, y0 as i64);
    let (mut i, mut j) = (0i64, 0i64);
    let free = |x: i64, y: i64| grid.class_at(grid.id(x as usize, y as usize)) == class;
    while i < dx || j < dy {
        // Next vertical boundary at t = (2i+1)/(2dx), next horizontal one at (2j+1)/(2dy).
        let tx = (2 * i + 1) * dy;
        let ty = (2 * j + 1) * dx;
        if i < dx && (j >= dy || tx < ty) {
            x += sx;
            i += 1;
        } else if j < dy && (i >= dx || ty < tx) {
            y += sy;
            j += 1;
        } else {
            if !free(x + sx, y) || !free(x, y + sy) {
                return false;
            }
            x += sx;
            y += sy;
            i += 1;
            j += 1;
        }
        if !free(x, y) {
            return false;
        }
    }
    true
}

/// Theta* on uniform-cost 8-connected grids. Its paths are never longer than the 8-connected
/// optimum and usually shorter; they are not guaranteed to be the true any-angle optimum.
#[derive(Debug)]
pub struct ThetaStar<'g> {
    grid: &'g SearchGrid,
    buffers: SearchBuffers,
}

impl<'g> ThetaStar<'g> {
    /// Prepares Theta* for `grid` (uniform costs, 8-connected).
    pub fn new(grid: &'g SearchGrid) -> Result<Self, PlanError> {
        if !grid.is_uniform() || grid.connectivity() != Connectivity::Eight {
            return Err(PlanError::Unsupported {
                planner: "theta-star",
                reason: "Theta* measures Euclidean length, so it needs an 8-connected map with uniform costs".into(),
            });
        }
        Ok(Self { grid, buffers: SearchBuffers::new(grid.len()) })
    }
}

impl GridPlanner for ThetaStar<'_> {
    fn name(&self) -> &'static str {
        "theta-star"
    }

    fn plan(
        &mut self,
        start: (usize, usize),
        goal: (usize, usize),
        limits: &SearchLimits,
    ) -> Result<GridPath, PlanError> {
        let began = Instant::now();
        let grid = self.grid;
        let (start_id, goal_id) = grid.check_query(start, goal)?;
        let euclid = |a: (usize, usize), b: (usize, usize)| {
            let (dx, dy) = (a.0.abs_diff(b.0) as f64, a.1.abs_diff(b.1) as f64);
            (dx * dx + dy * dy).sqrt()
        };
        let buffers = &mut self.buffers;
        buffers.begin();
        buffers.set(start_id, 0.0, start_id as u32);
        buffers.heap.push(OpenEntry { f: euclid(start, goal), g: 0.0, id: start_id as u32 });
        let mut expansions = 0;
        while let Some(OpenEntry { g, id, .. }) = buffers.heap.pop() {
            let id = id as usize;
            if buffers.is_closed(id) || g > buffers.g[id] {
                continue;
            }
            buffers.close(id);
            if id == goal_id {
                let cells = buffers.trace(grid, start_id, goal_id);
                return Ok(GridPath { cells, length: buffers.g[goal_id], expansions, elapsed: began.elapsed() });
            }
            if limits.exceeded(expansions) {
                return Err(PlanError::LimitReached { expansions, elapsed: began.elapsed() });
            }
            expansions += 1;
            let parent = buffers.parent[id] as usize;
            let parent_xy = grid.xy(parent);
            let parent_g = buffers.g[parent];
            let (moves, count) = grid.legal_moves(id);
            for &(next, step) in &moves[..count] {
                if buffers.is_closed(next) {
                    continue;
                }
                let next_xy = grid.xy(next);
                // Path 2 of Theta*: straight from the parent when it can see the neighbour.
                let (candidate, via) = if parent != id && line_of_sight(grid, parent, next) {
                    (parent_g + euclid(parent_xy, next_xy), parent)
                } else {
                    (g + step, id)
                };
                if candidate < buffers.g_of(next) {
                    buffers.set(next, candidate, via as u32);
                    buffers.heap.push(OpenEntry {
                        f: candidate + euclid(next_xy, goal),
                        g: candidate,
                        id: next as u32,
                    });
                }
            }
        }
        Err(PlanError::NoPath { start, goal, expansions })
    }
}
