//! D* Lite (Koenig & Likhachev, AAAI 2002, optimized version of Fig. 4): searches backwards
//! from the goal so that when cells change near the robot only the affected part of the search
//! is repaired, instead of planning again from scratch.

use super::{Connectivity, GridPath, GridPlanner, SQRT_2, SearchGrid, SearchLimits, octile};
use crate::PlanError;
use ferrobot_core::Cell;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::Instant;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Key(f64, f64);

impl Key {
    fn less(self, other: Key) -> bool {
        self.0 < other.0 || (self.0 == other.0 && self.1 < other.1)
    }
}

/// Whether the search must go on past a queue top with first key `top`, the start's being
/// `start`. Exactly, D* Lite stops once the top key reaches the start's; but keys stored before
/// the robot moved are lower bounds only in exact arithmetic, so rounding can leave one a few
/// ulps above a key that should precede it. Processing every vertex whose first key is within
/// rounding of the start's costs a handful of extra expansions and keeps the result exact.
fn must_continue(top: f64, start: f64) -> bool {
    top < start || (top.is_finite() && start.is_finite() && top - start <= 1e-9 * top.abs().max(start.abs()).max(1.0))
}

#[derive(Clone, Copy, Debug)]
struct QueueEntry {
    key: Key,
    id: u32,
}

impl PartialEq for QueueEntry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for QueueEntry {}
impl PartialOrd for QueueEntry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for QueueEntry {
    fn cmp(&self, other: &Self) -> Ordering {
        // Reversed: BinaryHeap pops the smallest key first.
        other.key.0.total_cmp(&self.key.0).then_with(|| other.key.1.total_cmp(&self.key.1))
    }
}

/// Incremental shortest paths on a changing grid.
///
/// ```
/// use ferrobot_core::{Cell, GridMap};
/// use ferrobot_plan::grid::{Connectivity, DStarLite, SearchGrid, SearchLimits};
/// let map = GridMap::from_ascii(".....\n.....\n.....")?;
/// let mut planner = DStarLite::new(SearchGrid::new(&map, Connectivity::Eight));
/// let first = planner.replan((0, 1), (4, 1), &SearchLimits::NONE)?;
/// assert_eq!(first.length, 4.0);
/// planner.update_cells(&[((2, 1), Cell::Lethal)]); // an obstacle appears on the path
/// let second = planner.replan((0, 1), (4, 1), &SearchLimits::NONE)?;
/// assert!((second.length - (2.0 + 2.0 * std::f64::consts::SQRT_2)).abs() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct DStarLite {
    grid: SearchGrid,
    g: Vec<f64>,
    rhs: Vec<f64>,
    key: Vec<Key>,
    queued: Vec<bool>,
    heap: BinaryHeap<QueueEntry>,
    start: usize,
    goal: usize,
    last: usize,
    km: f64,
    heuristic_scale: f64,
    initialized: bool,
    expansions: usize,
}

impl DStarLite {
    /// A planner that owns (and will update) `grid`.
    pub fn new(grid: SearchGrid) -> Self {
        let len = grid.len();
        let min_cost =
            (0..len).filter(|&i| grid.class_at(i) != 0).map(|i| grid.cost_at(i)).fold(1.0f64, f64::min).max(0.0);
        Self {
            grid,
            g: vec![f64::INFINITY; len],
            rhs: vec![f64::INFINITY; len],
            key: vec![Key(0.0, 0.0); len],
            queued: vec![false; len],
            heap: BinaryHeap::new(),
            start: 0,
            goal: 0,
            last: 0,
            km: 0.0,
            heuristic_scale: min_cost,
            initialized: false,
            expansions: 0,
        }
    }

    /// The grid as the planner currently knows it.
    pub fn grid(&self) -> &SearchGrid {
        &self.grid
    }

    fn heuristic(&self, a: usize, b: usize) -> f64 {
        let (ax, ay) = self.grid.xy(a);
        let (bx, by) = self.grid.xy(b);
        let (dx, dy) = (ax.abs_diff(bx), ay.abs_diff(by));
        self.heuristic_scale
            * match self.grid.connectivity() {
                Connectivity::Eight => octile(dx, dy),
                Connectivity::Four => (dx + dy) as f64,
            }
    }

    fn calculate_key(&self, s: usize) -> Key {
        let m = self.g[s].min(self.rhs[s]);
        Key(m + self.heuristic(self.start, s) + self.km, m)
    }

    /// Legal moves out of (or, by symmetry, into) cell `u`, as `(neighbour, step length)`.
    fn neighbours(&self, u: usize) -> ([(usize, f64); 8], usize) {
        let grid = &self.grid;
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

    /// Cost of the move `u → v` (entering `v`), `v` a legal neighbour of `u` at `step`.
    #[inline]
    fn cost(&self, v: usize, step: f64) -> f64 {
        step * self.grid.cost_at(v)
    }

    fn best_rhs(&self, u: usize) -> f64 {
        let (moves, n) = self.neighbours(u);
        moves[..n].iter().map(|&(v, step)| self.cost(v, step) + self.g[v]).fold(f64::INFINITY, f64::min)
    }

    fn update_vertex(&mut self, u: usize) {
        if self.g[u] != self.rhs[u] {
            let key = self.calculate_key(u);
            self.key[u] = key;
            self.queued[u] = true;
            self.heap.push(QueueEntry { key, id: u as u32 });
        } else {
            self.queued[u] = false; // lazily dropped from the heap when it surfaces
        }
    }

    /// Drops stale heap entries and returns the live top.
    fn top(&mut self) -> Option<QueueEntry> {
        while let Some(&entry) = self.heap.peek() {
            let u = entry.id as usize;
            if self.queued[u] && self.key[u] == entry.key {
                return Some(entry);
            }
            self.heap.pop();
        }
        None
    }

    /// Starts over for a new goal.
    fn initialize(&mut self, start: usize, goal: usize) {
        self.g.iter_mut().for_each(|v| *v = f64::INFINITY);
        self.rhs.iter_mut().for_each(|v| *v = f64::INFINITY);
        self.queued.iter_mut().for_each(|q| *q = false);
        self.heap.clear();
        self.start = start;
        self.last = start;
        self.goal = goal;
        self.km = 0.0;
        self.rhs[goal] = 0.0;
        let key = Key(self.heuristic(start, goal), 0.0);
        self.key[goal] = key;
        self.queued[goal] = true;
        self.heap.push(QueueEntry { key, id: goal as u32 });
        self.initialized = true;
    }

    fn compute_shortest_path(&mut self, limits: &SearchLimits, began: Instant) -> Result<(), PlanError> {
        let mut expansions = 0usize;
        loop {
            let start_key = self.calculate_key(self.start);
            let Some(top) = self.top() else { break };
            if !(must_continue(top.key.0, start_key.0) || self.rhs[self.start] > self.g[self.start]) {
                break;
            }
            if limits.exceeded(expansions) {
                self.expansions += expansions;
                return Err(PlanError::LimitReached { expansions: self.expansions, elapsed: began.elapsed() });
            }
            expansions += 1;
            let u = top.id as usize;
            let new_key = self.calculate_key(u);
            if top.key.less(new_key) {
                self.key[u] = new_key;
                self.heap.pop();
                self.heap.push(QueueEntry { key: new_key, id: u as u32 });
            } else if self.g[u] > self.rhs[u] {
                self.g[u] = self.rhs[u];
                self.queued[u] = false;
                self.heap.pop();
                let (moves, n) = self.neighbours(u);
                for &(s, step) in &moves[..n] {
                    if s != self.goal {
                        // s → u enters u.
                        let through = self.cost(u, step) + self.g[u];
                        if through < self.rhs[s] {
                            self.rhs[s] = through;
                        }
                        self.update_vertex(s);
                    }
                }
            } else {
                self.g[u] = f64::INFINITY;
                let (moves, n) = self.neighbours(u);
                for &(s, _) in moves[..n].iter().chain(std::iter::once(&(u, 0.0))) {
                    if s != self.goal {
                        self.rhs[s] = self.best_rhs(s);
                    }
                    self.update_vertex(s);
                }
            }
        }
        self.expansions += expansions;
        Ok(())
    }

    /// Moves the robot to `start` (for the key modifier `km` of the paper).
    fn move_start(&mut self, start: usize) {
        if start != self.start {
            self.km += self.heuristic(self.last, start);
            self.last = start;
            self.start = start;
        }
    }

    /// Changes cells (e.g. newly seen obstacles) and repairs the affected vertices; the next
    /// [`replan`](Self::replan) finishes the repair.
    pub fn update_cells(&mut self, changes: &[((usize, usize), Cell)]) {
        for &((x, y), cell) in changes {
            if x >= self.grid.width() || y >= self.grid.height() {
                continue;
            }
            let id = self.grid.id(x, y);
            let class = if cell.is_traversable() { cell.class() } else { 0 };
            self.grid.set_cell(id, class, cell.cost());
            if self.initialized {
                // Every edge whose cost or legality depends on this cell starts in its 3×3
                // neighbourhood (diagonals passing its corners included), so re-deriving rhs
                // there is enough.
                let stride = self.grid.stride();
                for row in [id - stride, id, id + stride] {
                    for u in [row - 1, row, row + 1] {
                        if u != self.goal {
                            self.rhs[u] = self.best_rhs(u);
                        }
                        self.update_vertex(u);
                    }
                }
            }
        }
    }

    /// Plans (or repairs the previous plan) from `start` to `goal`. A new goal starts a fresh
    /// search; a new start only shifts the keys.
    pub fn replan(
        &mut self,
        start: (usize, usize),
        goal: (usize, usize),
        limits: &SearchLimits,
    ) -> Result<GridPath, PlanError> {
        let began = Instant::now();
        let start_id = self.grid.check_endpoint("start", start)?;
        let goal_id = self.grid.check_endpoint("goal", goal)?;
        if !self.initialized || goal_id != self.goal {
            self.initialize(start_id, goal_id);
        } else {
            self.move_start(start_id);
        }
        let before = self.expansions;
        self.compute_shortest_path(limits, began)?;
        let expansions = self.expansions - before;
        if !self.g[start_id].is_finite() && !self.rhs[start_id].is_finite() {
            return Err(PlanError::NoPath { start, goal, expansions });
        }
        // Greedy descent along g from the start recovers the path.
        let mut cells = vec![start];
        let mut at = start_id;
        let mut length = 0.0;
        let limit = self.grid.len();
        while at != goal_id {
            let (moves, n) = self.neighbours(at);
            let mut best = (f64::INFINITY, usize::MAX, 0.0);
            for &(v, step) in &moves[..n] {
                let c = self.cost(v, step);
                let total = c + self.g[v];
                if total < best.0 {
                    best = (total, v, c);
                }
            }
            if best.1 == usize::MAX || cells.len() > limit {
                return Err(PlanError::NoPath { start, goal, expansions });
            }
            at = best.1;
            length += best.2;
            cells.push(self.grid.xy(at));
        }
        Ok(GridPath { cells, length, expansions, elapsed: began.elapsed() })
    }
}

impl GridPlanner for DStarLite {
    fn name(&self) -> &'static str {
        "dstar-lite"
    }

    fn plan(
        &mut self,
        start: (usize, usize),
        goal: (usize, usize),
        limits: &SearchLimits,
    ) -> Result<GridPath, PlanError> {
        self.replan(start, goal, limits)
    }
}

/// D* Lite used as a one-shot planner: every query starts a fresh search (for benchmarks
/// against the other planners on static maps).
#[derive(Debug)]
pub(crate) struct FromScratch(DStarLite);

impl FromScratch {
    pub fn new(grid: SearchGrid) -> Self {
        Self(DStarLite::new(grid))
    }
}

impl GridPlanner for FromScratch {
    fn name(&self) -> &'static str {
        "dstar-lite"
    }

    fn plan(
        &mut self,
        start: (usize, usize),
        goal: (usize, usize),
        limits: &SearchLimits,
    ) -> Result<GridPath, PlanError> {
        self.0.initialized = false;
        self.0.replan(start, goal, limits)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ferrobot_core::GridMap;

    #[test]
    fn a_wall_across_the_path_is_routed_around_after_the_robot_moves() {
        let map = GridMap::from_ascii("..........\n..........\n..........\n..........\n..........").unwrap();
        let mut d = DStarLite::new(SearchGrid::new(&map, Connectivity::Eight));
        let p = d.replan((0, 2), (9, 2), &SearchLimits::NONE).unwrap();
        assert_eq!(p.length, 9.0);
        d.update_cells(&[((4, 2), Cell::Lethal), ((5, 2), Cell::Lethal)]);
        let p = d.replan((2, 2), (9, 2), &SearchLimits::NONE).unwrap();
        assert!((p.length - (5.0 + 2.0 * SQRT_2)).abs() < 1e-9, "{}", p.length);
        assert!(p.cells.iter().all(|&c| c != (4, 2) && c != (5, 2)));
    }

    #[test]
    fn keys_within_rounding_keep_the_search_going_but_infinity_does_not() {
        assert!(must_continue(69.11269837220806, 69.11269837220804));
        assert!(!must_continue(69.2, 69.1));
        assert!(must_continue(9.0, f64::INFINITY));
        assert!(!must_continue(f64::INFINITY, f64::INFINITY));
    }
}
