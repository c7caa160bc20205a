//! Jump Point Search (Harabor & Grastien, AAAI 2011) with block-based jumps (Harabor &
//! Grastien, ICAPS 2014 "Improving Jump Point Search"): straight jumps read 64 cells at a time
//! from row bitmaps, so long open runs cost a few word operations instead of a loop per cell.
//!
//! Pruning rules are those for grids where diagonals may not cut corners: a diagonal move needs
//! both orthogonal neighbours free, so diagonal steps have no forced neighbours; a straight step
//! from `p` into `n` has a forced neighbour on side `s` when the cell beside `n` is free but the
//! cell beside `p` is blocked, and then both the side step and the diagonal towards it are
//! successors. Vertical jumps use a transposed copy of the bitmap.

use super::astar::{OpenEntry, SearchBuffers};
use super::{Connectivity, GridPath, GridPlanner, SearchGrid, SearchLimits, octile};
use crate::PlanError;
use std::time::Instant;

/// Rows of passability bits, 64 blocked cells of padding on the left and at least one word on
/// the right, one blocked row above and below.
#[derive(Clone, Debug)]
struct BitRows {
    words_per_row: usize,
    bits: Vec<u64>,
}

const PAD: usize = 64;

impl BitRows {
    /// `free(x, y)` for `x < width`, `y < height`.
    fn new(width: usize, height: usize, free: impl Fn(usize, usize) -> bool) -> Self {
        let words_per_row = (width + 2 * PAD).div_ceil(64) + 1;
        let mut bits = vec![0u64; words_per_row * (height + 2)];
        for y in 0..height {
            for x in 0..width {
                if free(x, y) {
                    let pos = x + PAD;
                    bits[(y + 1) * words_per_row + pos / 64] |= 1 << (pos % 64);
                }
            }
        }
        Self { words_per_row, bits }
    }

    /// 64 bits of row `y` (−1 ..= height allowed via `row = y + 1`) starting at padded position
    /// `pos`; bit `i` is the cell at `pos + i`.
    #[inline]
    fn read(&self, row: usize, pos: usize) -> u64 {
        let base = row * self.words_per_row + pos / 64;
        let off = pos % 64;
        let lo = self.bits[base] >> off;
        if off == 0 { lo } else { lo | (self.bits[base + 1] << (64 - off)) }
    }

    /// Whether `(x, y)` is free; one cell outside the map on any side reads as blocked.
    #[inline]
    fn is_free(&self, x: i64, y: i64) -> bool {
        let pos = (x + PAD as i64) as usize;
        self.bits[(y + 1) as usize * self.words_per_row + pos / 64] >> (pos % 64) & 1 == 1
    }

    /// Jumps from `(x, y)` towards +x (`forward`) or −x along row `y`. Returns the first jump
    /// point (a cell with a forced neighbour, or the goal column `goal_x` when the goal lies on
    /// this row), or `None` when the run ends at a wall first.
    #[inline]
    fn jump(&self, x: usize, y: usize, forward: bool, goal_x: Option<usize>) -> Option<usize> {
        let row = y + 1;
        let mut at = x;
        loop {
            // Bit i of each word is the cell i steps ahead of `at` in the direction of travel.
            let (here, above, below) = if forward {
                let pos = at + PAD;
                (self.read(row, pos), self.read(row - 1, pos), self.read(row + 1, pos))
            } else {
                let pos = at + PAD - 63;
                (
                    self.read(row, pos).reverse_bits(),
                    self.read(row - 1, pos).reverse_bits(),
                    self.read(row + 1, pos).reverse_bits(),
                )
            };
            // A side cell forces a turn when it is free and the side cell one step back is not.
            let forced = (above & !(above << 1)) | (below & !(below << 1));
            let stops = (!here | forced) & !1;
            let reach = if stops == 0 { 63 } else { stops.trailing_zeros() as usize };
            if let Some(gx) = goal_x {
                let ahead = if forward { gx.checked_sub(at) } else { at.checked_sub(gx) };
                if let Some(d) = ahead
                    && d > 0
                    && d <= reach
                {
                    // The goal lies before the stop (or on it, when that cell is free).
                    if d < reach || here >> d & 1 == 1 {
                        return Some(gx);
                    }
                }
            }
            if stops == 0 {
                at = if forward { at + 63 } else { at - 63 };
                continue;
            }
            if here >> reach & 1 == 0 {
                return None; // a wall ends the run before anything forced a turn
            }
            return Some(if forward { at + reach } else { at - reach });
        }
    }
}

/// Bitmaps of one connectivity class: rows and their transpose for vertical jumps.
#[derive(Clone, Debug)]
struct ClassBits {
    class: u8,
    rows: BitRows,
    columns: BitRows,
}

/// Jump Point Search on uniform-cost, 8-connected grids; optimal, with far fewer expansions
/// than A* on open maps.
#[derive(Debug)]
pub struct JumpPointSearch<'g> {
    grid: &'g SearchGrid,
    classes: Vec<ClassBits>,
    buffers: SearchBuffers,
}

impl<'g> JumpPointSearch<'g> {
    /// Prepares JPS for `grid`; fails on maps with terrain costs or 4-connectivity, where jump
    /// points don't preserve optimality.
    pub fn new(grid: &'g SearchGrid) -> Result<Self, PlanError> {
        if !grid.is_uniform() {
            return Err(PlanError::Unsupported {
                planner: "jps",
                reason: "jump point search needs uniform cell costs; use astar on maps with terrain costs".into(),
            });
        }
        if grid.connectivity() != Connectivity::Eight {
            return Err(PlanError::Unsupported {
                planner: "jps",
                reason: "jump point search is for 8-connected grids; use astar on 4-connected ones".into(),
            });
        }
        Ok(Self { grid, classes: Vec::new(), buffers: SearchBuffers::new(grid.len()) })
    }

    fn bits_for(&mut self, class: u8) -> usize {
        if let Some(i) = self.classes.iter().position(|c| c.class == class) {
            return i;
        }
        let grid = self.grid;
        let free = |x: usize, y: usize| grid.class_at(grid.id(x, y)) == class;
        let rows = BitRows::new(grid.width(), grid.height(), free);
        let columns = BitRows::new(grid.height(), grid.width(), |x, y| free(y, x));
        self.classes.push(ClassBits { class, rows, columns });
        self.classes.len() - 1
    }
}

/// Jump from `(x, y)` one direction; returns the jump point found.
#[inline]
fn jump(bits: &ClassBits, x: usize, y: usize, dx: i64, dy: i64, goal: (usize, usize)) -> Option<(usize, usize)> {
    match (dx, dy) {
        (_, 0) => {
            if !bits.rows.is_free(x as i64 + dx, y as i64) {
                return None;
            }
            let goal_x = (goal.1 == y).then_some(goal.0);
            bits.rows.jump(x, y, dx > 0, goal_x).map(|jx| (jx, y))
        }
        (0, _) => {
            if !bits.rows.is_free(x as i64, y as i64 + dy) {
                return None;
            }
            let goal_y = (goal.0 == x).then_some(goal.1);
            bits.columns.jump(y, x, dy > 0, goal_y).map(|jy| (x, jy))
        }
        _ => {
            let (mut cx, mut cy) = (x, y);
            loop {
                let (nx, ny) = (cx as i64 + dx, cy as i64 + dy);
                let (ix, iy) = (cx as i64, cy as i64);
                if !(bits.rows.is_free(nx, iy) && bits.rows.is_free(ix, ny) && bits.rows.is_free(nx, ny)) {
                    return None;
                }
                (cx, cy) = (nx as usize, ny as usize);
                if (cx, cy) == goal {
                    return Some(goal);
                }
                if jump(bits, cx, cy, dx, 0, goal).is_some() || jump(bits, cx, cy, 0, dy, goal).is_some() {
                    return Some((cx, cy));
                }
            }
        }
    }
}

impl GridPlanner for JumpPointSearch<'_> {
    fn name(&self) -> &'static str {
        "jps"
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
        let class_index = self.bits_for(grid.class_at(start_id));
        let bits = &self.classes[class_index];
        let buffers = &mut self.buffers;
        let heuristic = |(x, y): (usize, usize)| octile(x.abs_diff(goal.0), y.abs_diff(goal.1));
        buffers.begin();
        buffers.set(start_id, 0.0, start_id as u32);
        buffers.heap.push(OpenEntry { f: heuristic(start), g: 0.0, id: start_id as u32 });
        let mut expansions = 0usize;
        let mut found = false;
        while let Some(OpenEntry { g, id, .. }) = buffers.heap.pop() {
            let id = id as usize;
            if buffers.is_closed(id) || g > buffers.g[id] {
                continue;
            }
            buffers.close(id);
            if id == goal_id {
                found = true;
                break;
            }
            if limits.exceeded(expansions) {
                return Err(PlanError::LimitReached { expansions, elapsed: began.elapsed() });
            }
            expansions += 1;
            let (x, y) = grid.xy(id);
            let (px, py) = grid.xy(buffers.parent[id] as usize);
            let (dx, dy) = ((x as i64 - px as i64).signum(), (y as i64 - py as i64).signum());
            let mut directions = [(0i64, 0i64); 8];
            let mut count = 0;
            let mut add = |d: (i64, i64)| {
                directions[count] = d;
                count += 1;
            };
            let free = |ox: i64, oy: i64| bits.rows.is_free(x as i64 + ox, y as i64 + oy);
            match (dx, dy) {
                (0, 0) => {
                    for d in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
                        add(d);
                    }
                }
                (_, 0) => {
                    add((dx, 0));
                    for side in [-1, 1] {
                        if free(0, side) && !free(-dx, side) {
                            add((0, side));
                            add((dx, side));
                        }
                    }
                }
                (0, _) => {
                    add((0, dy));
                    for side in [-1, 1] {
                        if free(side, 0) && !free(side, -dy) {
                            add((side, 0));
                            add((side, dy));
                        }
                    }
                }
                _ => {
                    add((dx, 0));
                    add((0, dy));
                    add((dx, dy));
                }
            }
            for &(ddx, ddy) in &directions[..count] {
                let Some(point) = jump(bits, x, y, ddx, ddy, goal) else { continue };
                let next = grid.id(point.0, point.1);
                if buffers.is_closed(next) {
                    continue;
                }
                let ng = g + octile(point.0.abs_diff(x), point.1.abs_diff(y));
                if ng < buffers.g_of(next) {
                    buffers.set(next, ng, id as u32);
                    buffers.heap.push(OpenEntry { f: ng + heuristic(point), g: ng, id: next as u32 });
                }
            }
        }
        if !found {
            return Err(PlanError::NoPath { start, goal, expansions });
        }
        // Expand the jump points into every cell between them (straight or diagonal runs).
        let jump_points = buffers.trace(grid, start_id, goal_id);
        let mut cells = vec![start];
        for pair in jump_points.windows(2) {
            let (mut cx, mut cy) = pair[0];
            let (tx, ty) = pair[1];
            let sx = (tx as i64 - cx as i64).signum();
            let sy = (ty as i64 - cy as i64).signum();
            while (cx, cy) != (tx, ty) {
                cx = (cx as i64 + sx) as usize;
                cy = (cy as i64 + sy) as usize;
                cells.push((cx, cy));
            }
        }
        Ok(GridPath { cells, length: buffers.g[goal_id], expansions, elapsed: began.elapsed() })
    }
}
