//! D* Lite (Koenig & Likhachev, AAAI 2002, optimized version of Fig. 4): searches backwards
//! from the goal so that when cells change near the robot only the affected part of the search
//! is repaired, instead of planning again from scratch.

use super::{Connectivity, GridPath, GridPlanner, SearchGrid, SearchLimits, octile};
use crate::PlanError;
use ferrobot_core::Cell;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::Instant;

/// A priority `[k1, k2]` of the paper. Keys are never negative, so ordering the IEEE bits as
/// integers orders the values (∞ included) and compares faster than floats.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Key(f64, f64);

impl Key {
    #[inline]
    fn bits(self) -> (u64, u64) {
        (self.0.to_bits(), self.1.to_bits())
    }

    fn less(self, other: Key) -> bool {
        self.bits() < other.bits()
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
    k1: u64,
    k2: u64,
    id: u32,
    /// The vertex's `version` when queued; a mismatch marks the entry stale.
    version: u32,
}

impl QueueEntry {
    fn key(&self) -> Key {
        Key(f64::from_bits(self.k1), f64::from_bits(self.k2))
    }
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
        (other.k1, other.k2).cmp(&(self.k1, self.k2))
    }
}

/// Everything D* Lite reads per vertex, in one 32-byte record: an expansion touches a vertex's
/// `g`, `rhs`, queue state and coordinates together, so one cache line serves them all.
#[derive(Clone, Copy, Debug)]
struct Vertex {
    g: f64,
    rhs: f64,
    /// Bumped whenever the vertex is (re)queued or leaves the queue; odd while queued.
    version: u32,
    x: u32,
    y: u32,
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
    vertices: Vec<Vertex>,
    heap: BinaryHeap<QueueEntry>,
    start: usize,
    start_xy: (u32, u32),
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
        let min_cost = grid.min_cost();
        let stride = grid.stride();
        let vertices = (0..len)
            .map(|i| Vertex {
                g: f64::INFINITY,
                rhs: f64::INFINITY,
                version: 0,
                x: (i % stride) as u32,
                y: (i / stride) as u32,
            })
            .collect();
        Self {
            grid,
            vertices,
            heap: BinaryHeap::new(),
            start: 0,
            start_xy: (0, 0),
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

    #[inline]
    fn distance_estimate(&self, (ax, ay): (u32, u32), (bx, by): (u32, u32)) -> f64 {
        let (dx, dy) = (ax.abs_diff(bx) as usize, ay.abs_diff(by) as usize);
        self.heuristic_scale
            * match self.grid.connectivity() {
                Connectivity::Eight => octile(dx, dy),
                Connectivity::Four => (dx + dy) as f64,
            }
    }

    #[inline]
    fn xy_of(&self, s: usize) -> (u32, u32) {
        let v = &self.vertices[s];
        (v.x, v.y)
    }

    #[inline]
    fn calculate_key(&self, s: usize) -> Key {
        let v = &self.vertices[s];
        let m = v.g.min(v.rhs);
        Key(m + self.distance_estimate(self.start_xy, (v.x, v.y)) + self.km, m)
    }

    /// Cost of a move entering `v` with the given step length.
    #[inline]
    fn cost(&self, v: usize, step: f64) -> f64 {
        step * self.grid.cost_at(v)
    }

    fn best_rhs(&self, u: usize) -> f64 {
        let (moves, n) = self.grid.legal_moves(u);
        moves[..n].iter().map(|&(v, step)| self.cost(v, step) + self.vertices[v].g).fold(f64::INFINITY, f64::min)
    }

    /// Queues `u` with `key`, superseding any entry it had.
    #[inline]
    fn enqueue(&mut self, u: usize, key: Key) {
        let v = &mut self.vertices[u];
        v.version = (v.version | 1).wrapping_add(2); // odd: queued, and different from before
        let (k1, k2) = key.bits();
        self.heap.push(QueueEntry { k1, k2, id: u as u32, version: v.version });
    }

    #[inline]
    fn dequeue(&mut self, u: usize) {
        let v = &mut self.vertices[u];
        if v.version & 1 == 1 {
            v.version = v.version.wrapping_add(1); // even: not queued; old entries go stale
        }
    }

    fn update_vertex(&mut self, u: usize) {
        let v = self.vertices[u];
        if v.g != v.rhs {
            let key = self.calculate_key(u);
            self.enqueue(u, key);
        } else {
            self.dequeue(u);
        }
    }

    /// Drops stale heap entries and returns the live top.
    fn top(&mut self) -> Option<QueueEntry> {
        while let Some(&entry) = self.heap.peek() {
            if self.vertices[entry.id as usize].version == entry.version {
                return Some(entry);
            }
            self.heap.pop();
        }
        None
    }

    /// Starts over for a new goal.
    fn initialize(&mut self, start: usize, goal: usize) {
        for v in &mut self.vertices {
            v.g = f64::INFINITY;
            v.rhs = f64::INFINITY;
            v.version = v.version.wrapping_add(v.version & 1); // leave the queue
        }
        self.heap.clear();
        self.start = start;
        self.start_xy = self.xy_of(start);
        self.last = start;
        self.goal = goal;
        self.km = 0.0;
        self.vertices[goal].rhs = 0.0;
        let key = Key(self.distance_estimate(self.start_xy, self.xy_of(goal)), 0.0);
        self.enqueue(goal, key);
        self.initialized = true;
    }

    fn compute_shortest_path(&mut self, limits: &SearchLimits, began: Instant) -> Result<(), PlanError> {
        let mut expansions = 0usize;
        loop {
            let start_key = self.calculate_key(self.start);
            let Some(top) = self.top() else { break };
            let start_vertex = self.vertices[self.start];
            if !(must_continue(top.key().0, start_key.0) || start_vertex.rhs > start_vertex.g) {
                break;
            }
            if limits.exceeded(expansions) {
                self.expansions += expansions;
                return Err(PlanError::LimitReached { expansions: self.expansions, elapsed: began.elapsed() });
            }
            expansions += 1;
            let u = top.id as usize;
            let old_key = top.key();
            let new_key = self.calculate_key(u);
            if old_key.less(new_key) {
                self.heap.pop();
                self.enqueue(u, new_key);
                continue;
            }
            let (moves, n) = self.grid.legal_moves(u);
            let Vertex { g, rhs, .. } = self.vertices[u];
            if g > rhs {
                self.vertices[u].g = rhs;
                self.dequeue(u);
                self.heap.pop();
                for &(s, step) in &moves[..n] {
                    if s != self.goal {
                        // s → u enters u. Only a lowered rhs changes s's queue state.
                        let through = self.cost(u, step) + rhs;
                        if through < self.vertices[s].rhs {
                            self.vertices[s].rhs = through;
                            self.update_vertex(s);
                        }
                    }
                }
            } else {
                self.vertices[u].g = f64::INFINITY;
                for &(s, _) in moves[..n].iter().chain(std::iter::once(&(u, 0.0))) {
                    if s != self.goal {
                        let best = self.best_rhs(s);
                        if best == self.vertices[s].rhs && s != u {
                            continue; // unchanged rhs: s's queue state is already right
                        }
                        self.vertices[s].rhs = best;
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
            self.km += self.distance_estimate(self.xy_of(self.last), self.xy_of(start));
            self.last = start;
            self.start = start;
            self.start_xy = self.xy_of(start);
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
                            self.vertices[u].rhs = self.best_rhs(u);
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
        let (start_id, goal_id) = self.grid.check_query(start, goal)?;
        if !self.initialized || goal_id != self.goal {
            self.initialize(start_id, goal_id);
        } else {
            self.move_start(start_id);
        }
        let before = self.expansions;
        self.compute_shortest_path(limits, began)?;
        let expansions = self.expansions - before;
        let start_vertex = self.vertices[start_id];
        if !start_vertex.g.is_finite() && !start_vertex.rhs.is_finite() {
            return Err(PlanError::NoPath { start, goal, expansions });
        }
        // Greedy descent along g from the start recovers the path.
        let mut cells = vec![start];
        let mut at = start_id;
        let mut length = 0.0;
        let limit = self.grid.len();
        while at != goal_id {
            let (moves, n) = self.grid.legal_moves(at);
            let mut best = (f64::INFINITY, usize::MAX, 0.0);
            for &(v, step) in &moves[..n] {
                let c = self.cost(v, step);
                let total = c + self.vertices[v].g;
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
    use crate::grid::SQRT_2;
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
