//! The planning map: a rasterized, inflated occupancy grid of a robot's scene, and the
//! geometric questions the skills ask of the scene (line of sight, what is static).

use ferrobot_core::hardware::LaserScan;
use ferrobot_core::scene::{Scene, Thing};
use ferrobot_core::{Cell, GridMap, Pose2, Vec2};

/// Cell size of the planning map (m).
pub(crate) const MAP_RESOLUTION_M: f64 = 0.05;

/// A planning map of a world: cells closer than `hard_m` to anything solid are lethal, cells
/// closer than `soft_m` cost extra (the planner keeps its distance where it can), the rest are
/// free. Statics are rasterized once; objects and LiDAR marks are laid over them per plan.
#[derive(Clone, Debug)]
pub(crate) struct PlanningMap {
    statics: GridMap,
    /// Obstacle points seen by the LiDAR during the run (m), marked after a blocked path.
    pub marks: Vec<Vec2>,
    hard_m: f64,
    soft_m: f64,
}

/// Traversal cost of a cell inside the soft margin.
const SOFT_COST: f32 = 6.0;

impl PlanningMap {
    /// Rasterizes the world's static geometry (walls, obstacles, map) for a robot of
    /// `robot_radius_m`, with lethal and soft margins added to it.
    pub fn new(world: &dyn Scene, robot_radius_m: f64, hard_margin_m: f64, soft_margin_m: f64) -> PlanningMap {
        let b = world.bounds();
        let w = ((b.max.x - b.min.x) / MAP_RESOLUTION_M).ceil().max(1.0) as usize;
        let h = ((b.max.y - b.min.y) / MAP_RESOLUTION_M).ceil().max(1.0) as usize;
        let mut map = GridMap::new(w, h).with_frame(MAP_RESOLUTION_M, Pose2::new(b.min.x, b.min.y, 0.0));
        let hard = robot_radius_m + hard_margin_m;
        let soft = robot_radius_m + soft_margin_m;
        for y in 0..h {
            for x in 0..w {
                let (px, py) = map.cell_to_world(x, y);
                let p = Vec2::new(px, py);
                let cell = if !world.is_free_of_statics(p, hard) {
                    Cell::Lethal
                } else if !world.is_free_of_statics(p, soft) {
                    Cell::Cost(SOFT_COST)
                } else {
                    Cell::Free
                };
                // In range by construction.
                let _ = map.set(x, y, cell);
            }
        }
        PlanningMap { statics: map, marks: Vec::new(), hard_m: hard, soft_m: soft }
    }

    /// The grid for one plan: statics, plus every free object except `exclude`, plus marks.
    pub fn grid(&self, world: &dyn Scene, exclude: Option<usize>) -> GridMap {
        let mut map = self.statics.clone();
        for (i, o) in world.objects().iter().enumerate() {
            if Some(i) == exclude || o.held_by.is_some() {
                continue;
            }
            let reach = o.shape.bounding_radius() + self.soft_m;
            self.stamp(&mut map, Vec2::new(o.pose.x, o.pose.y), reach, |p| o.shape.distance_to(&o.pose, p));
        }
        for &m in &self.marks {
            self.stamp(&mut map, m, self.soft_m, |p| p.distance(m));
        }
        map
    }

    /// Lays the margins of one thing (its distance function) over the cells within `reach`.
    fn stamp(&self, map: &mut GridMap, centre: Vec2, reach: f64, distance: impl Fn(Vec2) -> f64) {
        let (Some((x0, y1)), Some((x1, y0))) = (
            map.world_to_cell(centre.x - reach, centre.y - reach)
                .or_else(|| clamp_cell(map, centre.x - reach, centre.y - reach)),
            map.world_to_cell(centre.x + reach, centre.y + reach)
                .or_else(|| clamp_cell(map, centre.x + reach, centre.y + reach)),
        ) else {
            return;
        };
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = map.cell_to_world(x, y);
                let d = distance(Vec2::new(px, py));
                let current = map.get(x, y).unwrap_or(Cell::Lethal);
                let cell = if d < self.hard_m {
                    Cell::Lethal
                } else if d < self.soft_m && current == Cell::Free {
                    Cell::Cost(SOFT_COST)
                } else {
                    current
                };
                let _ = map.set(x, y, cell);
            }
        }
    }

    /// Marks the returns of `scan`, taken at `pose`, within `range_m` as obstacles, except
    /// those on the discs of `movers` (centre, radius: robots that will move on).
    pub fn mark_scan(
        &mut self,
        world: &dyn Scene,
        scan: Option<&LaserScan>,
        pose: Pose2,
        range_m: f64,
        movers: &[(Vec2, f64)],
    ) -> usize {
        let Some(scan) = scan else { return 0 };
        let mut added = 0;
        for (k, &r) in scan.ranges_m.iter().enumerate() {
            if !r.is_finite() || r > range_m {
                continue;
            }
            let a = pose.theta + scan.angle_min_rad + scan.angle_increment_rad * k as f64;
            let p = Vec2::new(pose.x + r * a.cos(), pose.y + r * a.sin());
            if movers.iter().any(|&(c, radius)| c.distance(p) <= radius) {
                continue;
            }
            // Walls and known obstacles are in the statics already; marks are for new things.
            let cell = self.statics.world_to_cell(p.x, p.y);
            let known = cell.and_then(|(x, y)| self.statics.get(x, y)) == Some(Cell::Lethal) && near_static(world, p);
            if !known && self.marks.iter().all(|m| m.distance(p) > 0.03) {
                self.marks.push(p);
                added += 1;
            }
        }
        added
    }
}

/// Whether a point lies on (within 2 cm of) a wall or obstacle.
pub(crate) fn near_static(world: &dyn Scene, p: Vec2) -> bool {
    let b = world.bounds();
    let wall = (p.x - b.min.x).abs().min((p.x - b.max.x).abs()).min((p.y - b.min.y).abs()).min((p.y - b.max.y).abs());
    wall < 0.02 || world.obstacles().iter().any(|o| o.shape.distance_to(&o.pose, p) < 0.02)
}

/// The nearest cell of the map to a point outside it.
fn clamp_cell(map: &GridMap, x: f64, y: f64) -> Option<(usize, usize)> {
    let o = map.origin();
    let res = map.resolution();
    let lx = ((x - o.x) / res).floor().clamp(0.0, map.width() as f64 - 1.0) as usize;
    let row_from_bottom = ((y - o.y) / res).floor().clamp(0.0, map.height() as f64 - 1.0) as usize;
    Some((lx, map.height() - 1 - row_from_bottom))
}

/// Whether the first thing a ray from `from` towards object `object` meets is that object.
pub(crate) fn line_of_sight(world: &dyn Scene, robot: usize, from: Vec2, object: usize) -> bool {
    let Some(o) = world.objects().get(object) else { return false };
    let target = Vec2::new(o.pose.x, o.pose.y);
    let d = target.distance(from);
    if d < 1e-9 {
        return true;
    }
    let dir = (target - from) * (1.0 / d);
    world.first_hit(from, dir, d + 0.2, Some(robot)).is_some_and(|(thing, _)| thing == Thing::Object(object))
}
