//! The floor plan a fleet shares: which cells a robot fits in, travel distances over them
//! (what the dispatcher's costs are), and the narrow passages two robots cannot pass each
//! other in (the lanes robots take in turn).
//!
//! Every process builds the same plan from the same scene, so lane numbers agree across the
//! fleet without being sent anywhere.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use ferrobot_core::Vec2;
use ferrobot_core::scene::Scene;

/// Cell size of the plan (m).
pub const RESOLUTION_M: f64 = 0.05;
/// Clearance kept from walls and obstacles beyond the footprint when measuring distances (m).
const CLEARANCE_M: f64 = 0.03;

/// The floor plan.
#[derive(Clone, Debug)]
pub struct Floor {
    origin: Vec2,
    width: usize,
    height: usize,
    /// A robot's centre may be here.
    free: Vec<bool>,
    /// The narrow passage each cell belongs to.
    lane: Vec<Option<u32>>,
    lanes: u32,
}

#[derive(Clone, Copy, PartialEq)]
struct Open {
    cost: f64,
    cell: usize,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        other.cost.total_cmp(&self.cost).then_with(|| other.cell.cmp(&self.cell))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Floor {
    /// The plan of `scene`'s static geometry for robots of footprint radius `radius_m`: a
    /// passage counts as narrow where the free width across it (along any of four directions)
    /// is under two footprints side by side plus 6 cm, and the robot fits in it.
    pub fn new(scene: &dyn Scene, radius_m: f64) -> Floor {
        let bounds = scene.bounds();
        let width = (((bounds.max.x - bounds.min.x) / RESOLUTION_M).ceil() as usize).max(1);
        let height = (((bounds.max.y - bounds.min.y) / RESOLUTION_M).ceil() as usize).max(1);
        let origin = bounds.min;
        let centre = |x: usize, y: usize| {
            Vec2::new(origin.x + (x as f64 + 0.5) * RESOLUTION_M, origin.y + (y as f64 + 0.5) * RESOLUTION_M)
        };
        let mut free = vec![false; width * height];
        let mut open = vec![false; width * height];
        for y in 0..height {
            for x in 0..width {
                let p = centre(x, y);
                open[y * width + x] = scene.is_free_of_statics(p, 0.5 * RESOLUTION_M);
                free[y * width + x] = scene.is_free_of_statics(p, radius_m + CLEARANCE_M);
            }
        }
        // The free width through a cell along a direction: open cells both ways.
        let run = |x: usize, y: usize, dx: i64, dy: i64| -> f64 {
            let mut n = 0usize;
            let (mut cx, mut cy) = (x as i64 + dx, y as i64 + dy);
            while cx >= 0
                && cy >= 0
                && (cx as usize) < width
                && (cy as usize) < height
                && open[cy as usize * width + cx as usize]
            {
                n += 1;
                cx += dx;
                cy += dy;
            }
            n as f64 * RESOLUTION_M * ((dx * dx + dy * dy) as f64).sqrt()
        };
        let narrow_under = 4.0 * radius_m + 0.06;
        let mut narrow = vec![false; width * height];
        for y in 0..height {
            for x in 0..width {
                if !free[y * width + x] {
                    continue;
                }
                let width_along = |dx: i64, dy: i64| {
                    run(x, y, dx, dy) + run(x, y, -dx, -dy) + RESOLUTION_M * ((dx * dx + dy * dy) as f64).sqrt()
                };
                let axes = width_along(1, 0).min(width_along(0, 1));
                let diagonals = width_along(1, 1).min(width_along(1, -1));
                // A corner of a room is narrow along its diagonal only; a passage along an axis
                // is narrow across it, a diagonal passage along a diagonal with its axis widths
                // √2 times that.
                narrow[y * width + x] =
                    axes < narrow_under || (diagonals < narrow_under && axes < narrow_under * std::f64::consts::SQRT_2);
            }
        }
        // Narrow cells joined side to side are one passage, numbered in row-major order of
        // their first cell (the same on every process).
        let mut lane = vec![None; width * height];
        let mut lanes = 0u32;
        for start in 0..width * height {
            if !narrow[start] || lane[start].is_some() {
                continue;
            }
            let id = lanes;
            lanes += 1;
            let mut stack = vec![start];
            lane[start] = Some(id);
            while let Some(c) = stack.pop() {
                let (x, y) = (c % width, c / width);
                let neighbours = [
                    (x > 0).then(|| c - 1),
                    (x + 1 < width).then(|| c + 1),
                    (y > 0).then(|| c - width),
                    (y + 1 < height).then(|| c + width),
                ];
                for n in neighbours.into_iter().flatten() {
                    if narrow[n] && lane[n].is_none() {
                        lane[n] = Some(id);
                        stack.push(n);
                    }
                }
            }
        }
        Floor { origin, width, height, free, lane, lanes }
    }

    /// How many narrow passages there are.
    pub fn lane_count(&self) -> u32 {
        self.lanes
    }

    /// The cell holding `p`, if inside the plan.
    fn cell_of(&self, p: Vec2) -> Option<usize> {
        let x = ((p.x - self.origin.x) / RESOLUTION_M).floor();
        let y = ((p.y - self.origin.y) / RESOLUTION_M).floor();
        (x >= 0.0 && y >= 0.0 && (x as usize) < self.width && (y as usize) < self.height)
            .then(|| y as usize * self.width + x as usize)
    }

    fn centre(&self, cell: usize) -> Vec2 {
        Vec2::new(
            self.origin.x + ((cell % self.width) as f64 + 0.5) * RESOLUTION_M,
            self.origin.y + ((cell / self.width) as f64 + 0.5) * RESOLUTION_M,
        )
    }

    /// The cells of the square of half-side `reach_m` around `p` that lie inside the plan.
    fn cells_around(&self, p: Vec2, reach_m: f64) -> impl Iterator<Item = usize> + '_ {
        let reach = (reach_m / RESOLUTION_M).ceil() as i64;
        let cx = ((p.x - self.origin.x) / RESOLUTION_M).floor() as i64;
        let cy = ((p.y - self.origin.y) / RESOLUTION_M).floor() as i64;
        (-reach..=reach)
            .flat_map(move |dy| (-reach..=reach).map(move |dx| (cx + dx, cy + dy)))
            .filter(move |&(x, y)| x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height)
            .map(move |(x, y)| y as usize * self.width + x as usize)
    }

    /// The free cell nearest `p` (within 0.5 m), where a robot standing at `p` starts from.
    fn free_cell_near(&self, p: Vec2) -> Option<usize> {
        if let Some(c) = self.cell_of(p)
            && self.free[c]
        {
            return Some(c);
        }
        let mut best: Option<(f64, usize)> = None;
        for c in self.cells_around(p, 0.5) {
            if self.free[c] {
                let d = self.centre(c).distance(p);
                if best.is_none_or(|(b, _)| d < b) {
                    best = Some((d, c));
                }
            }
        }
        best.map(|(_, c)| c)
    }

    /// Whether a robot's centre may be at `p`.
    pub fn is_free(&self, p: Vec2) -> bool {
        self.cell_of(p).is_some_and(|c| self.free[c])
    }

    /// The narrow passage a disc of radius `radius_m` at `p` overlaps, if any.
    pub fn lane_at(&self, p: Vec2, radius_m: f64) -> Option<u32> {
        if let Some(c) = self.cell_of(p)
            && let Some(l) = self.lane[c]
        {
            return Some(l);
        }
        let mut found: Option<(f64, u32)> = None;
        for c in self.cells_around(p, radius_m) {
            if let Some(l) = self.lane[c] {
                let d = self.centre(c).distance(p);
                if d <= radius_m && found.is_none_or(|(b, _)| d < b) {
                    found = Some((d, l));
                }
            }
        }
        found.map(|(_, l)| l)
    }

    /// Travel distance (m) from every cell to `goal` over free cells (8-connected), `None`
    /// where the goal cannot be reached; `None` altogether when no free cell is near the goal.
    pub fn distances_to(&self, goal: Vec2) -> Option<DistanceField> {
        let start = self.free_cell_near(goal)?;
        let mut dist = vec![f64::INFINITY; self.free.len()];
        let mut heap = BinaryHeap::new();
        dist[start] = 0.0;
        heap.push(Open { cost: 0.0, cell: start });
        let diagonal = RESOLUTION_M * std::f64::consts::SQRT_2;
        while let Some(Open { cost, cell }) = heap.pop() {
            if cost > dist[cell] {
                continue;
            }
            let (x, y) = ((cell % self.width) as i64, (cell / self.width) as i64);
            for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx as usize >= self.width || ny as usize >= self.height {
                    continue;
                }
                let n = ny as usize * self.width + nx as usize;
                if !self.free[n] {
                    continue;
                }
                // No corner cutting: both side cells of a diagonal step must be free.
                if dx != 0 && dy != 0 {
                    let a = y as usize * self.width + nx as usize;
                    let b = ny as usize * self.width + x as usize;
                    if !self.free[a] || !self.free[b] {
                        continue;
                    }
                }
                let step = if dx != 0 && dy != 0 { diagonal } else { RESOLUTION_M };
                let next = cost + step;
                if next < dist[n] {
                    dist[n] = next;
                    heap.push(Open { cost: next, cell: n });
                }
            }
        }
        Some(DistanceField {
            floor_origin: self.origin,
            width: self.width,
            height: self.height,
            dist,
            free: self.free.clone(),
        })
    }
}

/// Travel distances to one goal (see [`Floor::distances_to`]).
#[derive(Clone, Debug)]
pub struct DistanceField {
    floor_origin: Vec2,
    width: usize,
    height: usize,
    dist: Vec<f64>,
    free: Vec<bool>,
}

impl DistanceField {
    /// Travel distance (m) from `p` to the goal: from the nearest free cell within 0.5 m of `p`
    /// (plus the gap to it); `None` if unreachable.
    pub fn from(&self, p: Vec2) -> Option<f64> {
        let reach = (0.5 / RESOLUTION_M).ceil() as i64;
        let cx = ((p.x - self.floor_origin.x) / RESOLUTION_M).floor() as i64;
        let cy = ((p.y - self.floor_origin.y) / RESOLUTION_M).floor() as i64;
        let mut best: Option<f64> = None;
        for r in 0..=reach {
            for dy in -r..=r {
                for dx in -r..=r {
                    if dx.abs() != r && dy.abs() != r {
                        continue;
                    }
                    let (x, y) = (cx + dx, cy + dy);
                    if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
                        continue;
                    }
                    let c = y as usize * self.width + x as usize;
                    if self.free[c] && self.dist[c].is_finite() {
                        let centre = Vec2::new(
                            self.floor_origin.x + (x as f64 + 0.5) * RESOLUTION_M,
                            self.floor_origin.y + (y as f64 + 0.5) * RESOLUTION_M,
                        );
                        let d = self.dist[c] + centre.distance(p);
                        if best.is_none_or(|b| d < b) {
                            best = Some(d);
                        }
                    }
                }
            }
            if best.is_some() {
                return best;
            }
        }
        best
    }
}
