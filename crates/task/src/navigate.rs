//! Navigation, the skill every other one drives with: grid A* on the inflated planning map,
//! line-of-sight smoothing, pure-pursuit tracking with a speed profile, watching for unknown
//! obstacles, contacts and lack of progress ([`Navigator`]); and where to stand to reach or see
//! a point ([`approach_point`]).

use ferrobot_core::scene::Object;
use ferrobot_core::{Cell, GridMap, Pose2, normalize_angle};
use ferrobot_core::{Command, Shape, Vec2};
use ferrobot_plan::grid::{AStar, Connectivity, GridPlanner, SearchGrid, SearchLimits};
use ferrobot_plan::tracking::PurePursuit;

use crate::run_state::{Cause, Exec};

/// What a skill says after one step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Poll {
    Running,
    Done,
}

/// Cruise speed (m/s): the safety monitor's limit (0.22 m/s, the TurtleBot3's top speed). The
/// monitor clamps only what is above it, so driving at it costs no interventions.
const CRUISE_MPS: f64 = 0.22;
/// Deceleration the speed profile plans for on the way into a goal (m/s²): v = √(2·a·d), well
/// under the base's 2.5 m/s², so the robot drives at cruise until a few centimetres out instead
/// of creeping in over the last 0.3 m.
const ARRIVAL_DECEL_MPS2: f64 = 0.5;
/// Fastest turn on the spot (rad/s), just under the monitor's 1.5 rad/s.
const TURN_MAX_RADPS: f64 = 1.45;
/// Angular deceleration a turn on the spot plans for (rad/s²): ω = √(2·α·|error|), under the
/// base's 3.2 rad/s², so a turn runs at full rate until just before the heading is reached
/// rather than decaying exponentially under a proportional gain.
const TURN_DECEL_RADPS2: f64 = 2.5;
/// Slowest turn on the spot (rad/s), so the last few hundredths of a radian do not crawl.
const TURN_MIN_RADPS: f64 = 0.15;
/// Arrival tolerance (m).
pub(crate) const GOAL_TOLERANCE_M: f64 = 0.04;
/// A path whose end is farther than this from the goal (m) did not reach the goal.
pub(crate) const END_GAP_M: f64 = 0.06;

pub(crate) fn v(p: [f64; 2]) -> Vec2 {
    Vec2::new(p[0], p[1])
}

pub(crate) fn pos(ex: &Exec) -> Vec2 {
    let p = ex.pose();
    Vec2::new(p.x, p.y)
}

pub(crate) fn object_pos(ex: &Exec, object: usize) -> Vec2 {
    let o = &ex.scene().objects()[object];
    Vec2::new(o.pose.x, o.pose.y)
}

pub(crate) fn fmt_p(p: Vec2) -> String {
    format!("({:.2}, {:.2})", p.x, p.y)
}

/// Whether a point's cell is traversable.
fn traversable(grid: &GridMap, p: Vec2) -> bool {
    grid.world_to_cell(p.x, p.y).and_then(|(x, y)| grid.get(x, y)).is_some_and(|c| c.is_traversable())
}

/// The nearest traversable cell to `p` within `radius_m`, by rings.
fn nearest_traversable(grid: &GridMap, p: Vec2, radius_m: f64) -> Option<(usize, usize)> {
    let (cx, cy) = grid.world_to_cell(p.x, p.y).or_else(|| {
        let o = grid.origin();
        let r = grid.resolution();
        let x = ((p.x - o.x) / r).floor().clamp(0.0, grid.width() as f64 - 1.0) as usize;
        let yb = ((p.y - o.y) / r).floor().clamp(0.0, grid.height() as f64 - 1.0) as usize;
        Some((x, grid.height() - 1 - yb))
    })?;
    let rings = (radius_m / grid.resolution()).ceil() as i64;
    for ring in 0..=rings {
        let mut best: Option<((usize, usize), f64)> = None;
        for dy in -ring..=ring {
            for dx in -ring..=ring {
                if dx.abs().max(dy.abs()) != ring {
                    continue;
                }
                let (x, y) = (cx as i64 + dx, cy as i64 + dy);
                if !grid.contains(x, y) {
                    continue;
                }
                let (x, y) = (x as usize, y as usize);
                if grid.get(x, y).is_some_and(|c| c.is_traversable()) {
                    let (wx, wy) = grid.cell_to_world(x, y);
                    let d = Vec2::new(wx, wy).distance(p);
                    if best.is_none_or(|(_, b)| d < b) {
                        best = Some(((x, y), d));
                    }
                }
            }
        }
        if let Some((c, _)) = best {
            return Some(c);
        }
    }
    None
}

/// Whether the straight segment a→b crosses only traversable cells (only free ones unless
/// `allow_cost`).
fn segment_clear(grid: &GridMap, a: Vec2, b: Vec2, allow_cost: bool) -> bool {
    let n = (a.distance(b) / 0.02).ceil().max(1.0) as usize;
    (0..=n).all(|k| {
        let p = a + (b - a) * (k as f64 / n as f64);
        match grid.world_to_cell(p.x, p.y).and_then(|(x, y)| grid.get(x, y)) {
            Some(Cell::Free) => true,
            Some(c) => allow_cost && c.is_traversable(),
            None => false,
        }
    })
}

/// A* from `from` to `to` on the planning map (object `exclude` left out of it), smoothed by
/// line-of-sight shortcuts that never cut into a costlier zone than the grid path crossed.
pub(crate) fn plan_path(ex: &mut Exec, from: Vec2, to: Vec2, exclude: Option<usize>) -> Result<Vec<Vec2>, String> {
    if crate::faults::FaultState::take(&mut ex.faults.planner_failures) {
        return Err(format!("the planner gave up on a path from {} to {} (injected)", fmt_p(from), fmt_p(to)));
    }
    let timer = ex.plan_timer();
    let grid = ex.map.grid(ex.scene(), exclude);
    let result = plan_on(&grid, from, to);
    ex.add_planning(timer);
    result
}

fn plan_on(grid: &GridMap, from: Vec2, to: Vec2) -> Result<Vec<Vec2>, String> {
    let start =
        nearest_traversable(grid, from, 0.35).ok_or_else(|| format!("the robot at {} is boxed in", fmt_p(from)))?;
    let goal = nearest_traversable(grid, to, 0.35)
        .ok_or_else(|| format!("{} is not reachable: no free space there", fmt_p(to)))?;
    let search = SearchGrid::new(grid, Connectivity::Eight);
    let limits = SearchLimits { max_expansions: Some(400_000), deadline: None };
    let path = AStar::new(&search)
        .plan(start, goal, &limits)
        .map_err(|e| format!("no path from {} to {}: {e}", fmt_p(from), fmt_p(to)))?;
    let centre = |c: (usize, usize)| {
        let (x, y) = grid.cell_to_world(c.0, c.1);
        Vec2::new(x, y)
    };
    let cells = &path.cells;
    let costly: Vec<bool> = cells.iter().map(|&(x, y)| grid.get(x, y) != Some(Cell::Free)).collect();
    let mut points = vec![from];
    let mut i = 0;
    while i + 1 < cells.len() {
        let mut j = (i + 80).min(cells.len() - 1);
        while j > i + 1 {
            let allow = costly[i..=j].iter().any(|&c| c);
            if segment_clear(grid, centre(cells[i]), centre(cells[j]), allow) {
                break;
            }
            j -= 1;
        }
        points.push(centre(cells[j]));
        i = j;
    }
    let goal_exact = traversable(grid, to);
    if goal_exact {
        if points.len() > 1 {
            let n = points.len();
            points[n - 1] = to;
        } else {
            points.push(to);
        }
    }
    points.dedup_by(|a, b| a.distance(*b) < 1e-9);
    Ok(points)
}

/// Length of the planned path between two points (m); unreachable pairs cost twice the
/// straight line plus 5 m, so an order still exists.
pub(crate) fn path_length(grid: &GridMap, a: Vec2, b: Vec2) -> f64 {
    match plan_on(grid, a, b) {
        Ok(points) => points.windows(2).map(|w| w[0].distance(w[1])).sum(),
        Err(_) => 2.0 * a.distance(b) + 5.0,
    }
}

/// Drives along a path with pure pursuit, watching for obstacles, contacts and lack of
/// progress, then turns to face a point.
#[derive(Clone, Debug)]
pub(crate) struct Navigator {
    path: Vec<Pose2>,
    pub goal: Vec2,
    face: Option<Vec2>,
    label: String,
    deadline_s: f64,
    window_start_s: f64,
    window_pose: Pose2,
    blocked_steps: u32,
    veto_steps: u32,
    turning: bool,
    target: Option<(Vec2, f64)>,
    /// Objects on the map when the path was planned (centre, radius): the path already keeps
    /// its margin from them, so their LiDAR returns are not an unknown obstacle in the way.
    known: Vec<(Vec2, f64)>,
    aligned: bool,
    /// Length of the planned path (m).
    pub length_m: f64,
    /// How far the path's end is from the goal asked for (m): more than a few centimetres means
    /// the goal itself is not free and the path ends at the nearest free point.
    pub end_gap_m: f64,
}

impl Navigator {
    /// Plans to `goal` (via a waypoint if recovery set one) and starts driving. `target` is
    /// the object being approached: it stays on the map (the path goes round it) but is not
    /// mistaken for an obstacle in the way.
    pub fn plan(
        ex: &mut Exec,
        goal: Vec2,
        via: Option<Vec2>,
        target: Option<usize>,
        face: Option<Vec2>,
        label: &str,
    ) -> Result<Navigator, String> {
        let from = pos(ex);
        let exclude = None;
        let points = if from.distance(goal) <= GOAL_TOLERANCE_M {
            vec![from, goal]
        } else if let Some(w) = via {
            let mut a = plan_path(ex, from, w, exclude)?;
            let b = plan_path(ex, w, goal, exclude)?;
            a.extend(b.into_iter().skip(1));
            a
        } else {
            plan_path(ex, from, goal, exclude)?
        };
        let end = *points.last().unwrap_or(&goal);
        ex.new_path = Some(points.clone());
        let mut nav = Navigator::along(ex, points, face, label);
        nav.target = target
            .and_then(|i| ex.scene().objects().get(i))
            .map(|o| (Vec2::new(o.pose.x, o.pose.y), o.shape.bounding_radius()));
        nav.end_gap_m = end.distance(goal);
        if nav.end_gap_m > END_GAP_M {
            ex.log(format!("{label}: {} is not free; driving to {} instead", fmt_p(goal), fmt_p(end)));
        }
        Ok(nav)
    }

    /// Drives along given points (no planning): the floor lines.
    pub fn along(ex: &mut Exec, points: Vec<Vec2>, face: Option<Vec2>, label: &str) -> Navigator {
        let goal = *points.last().unwrap_or(&pos(ex));
        let path: Vec<Pose2> = points.iter().map(|p| Pose2::new(p.x, p.y, 0.0)).collect();
        let length_m: f64 = points.windows(2).map(|w| w[0].distance(w[1])).sum();
        let now = ex.now();
        ex.log(format!("{label}: path of {:.2} m with {} waypoints to {}", length_m, points.len(), fmt_p(goal)));
        let mut nav = Navigator {
            path,
            goal,
            face,
            label: label.to_string(),
            deadline_s: now + length_m / 0.12 + 25.0,
            window_start_s: now,
            window_pose: ex.pose(),
            blocked_steps: 0,
            veto_steps: 0,
            turning: false,
            target: None,
            known: ex
                .scene()
                .objects()
                .iter()
                .filter(|o| o.held_by.is_none())
                .map(|o| (Vec2::new(o.pose.x, o.pose.y), o.shape.bounding_radius()))
                .collect(),
            aligned: false,
            length_m,
            end_gap_m: 0.0,
        };
        // After `known` is taken: an obstacle that appears now is one the map did not have.
        maybe_block_corridor(ex, &mut nav);
        nav
    }

    /// One control step.
    pub fn update(&mut self, ex: &mut Exec) -> Result<Poll, (Cause, String)> {
        let pose = ex.pose();
        let here = Vec2::new(pose.x, pose.y);
        let now = ex.now();
        if ex.robot.robot().in_contact() {
            ex.command(Command::STOP);
            return Err((Cause::Collision, format!("{}: the robot touched something at {}", self.label, fmt_p(here))));
        }
        if now > self.deadline_s {
            return Err((
                Cause::Stuck,
                format!("{}: too slow, {} still {:.2} m away", self.label, fmt_p(here), here.distance(self.goal)),
            ));
        }
        let traffic = ex.robot.robot().traffic();
        if traffic.is_some_and(|t| t.holding) {
            // Waiting for another robot to clear a passage is not being stuck: the progress
            // window and the deadline start again when the fleet lets the robot go.
            self.window_start_s = now;
            self.window_pose = pose;
            self.deadline_s += ex.robot.robot().step_s();
        }
        if now - self.window_start_s >= 6.0 {
            let moved = pose.distance(&self.window_pose);
            let turned = normalize_angle(pose.theta - self.window_pose.theta).abs();
            if moved < 0.03 && turned < 0.1 {
                return Err((Cause::Stuck, format!("{}: no progress for 6 s at {}", self.label, fmt_p(here))));
            }
            self.window_start_s = now;
            self.window_pose = pose;
        }
        let remaining = here.distance(self.goal);
        if !self.turning && remaining <= GOAL_TOLERANCE_M {
            self.turning = true;
        }
        if self.turning {
            let Some(face) = self.face else {
                ex.command(Command::STOP);
                return Ok(Poll::Done);
            };
            let want = (face.y - pose.y).atan2(face.x - pose.x);
            let err = normalize_angle(want - pose.theta);
            if err.abs() < 0.05 || here.distance(face) < 0.02 {
                ex.command(Command::STOP);
                return Ok(Poll::Done);
            }
            ex.command(Command::new(0.0, turn_rate(err)));
            return Ok(Poll::Running);
        }
        if !self.aligned {
            // A differential drive turns on the spot towards the path first, rather than
            // arcing forward into whatever it is facing.
            let points: Vec<Vec2> = self.path.iter().map(|p| Vec2::new(p.x, p.y)).collect();
            let (ahead, _) = point_at(&points, 0.3f64.min(self.length_m));
            let err = normalize_angle((ahead.y - pose.y).atan2(ahead.x - pose.x) - pose.theta);
            if err.abs() > 0.5 && here.distance(ahead) > 0.02 {
                ex.command(Command::new(0.0, turn_rate(err)));
                return Ok(Poll::Running);
            }
            self.aligned = true;
        }
        // Full speed until the braking distance; a small floor so the last centimetres end.
        let braking = (2.0 * ARRIVAL_DECEL_MPS2 * (remaining - 0.5 * GOAL_TOLERANCE_M).max(0.0)).sqrt();
        let mut tracker = PurePursuit::new(0.3, CRUISE_MPS.min(braking + 0.03));
        tracker.max_angular = 1.4;
        tracker.goal_tolerance_m = 0.0;
        let twist = tracker.compute(&pose, &self.path);
        // Unknown obstacles ahead (walls and known obstacles are in the map already).
        let radius = ex.radius_m();
        let mut blocked: Option<f64> = None;
        // With a fleet's traffic layer, the other robots are its to avoid, not obstacles.
        // Their poses arrive a message late: a few centimetres of slack.
        let fleet = fleet_robots(ex.robot.robot(), 0.04);
        if let Some(scan) = ex.robot.robot().last_scan() {
            let (a0, inc) = (scan.angle_min_rad, scan.angle_increment_rad);
            for (k, &range) in scan.ranges_m.iter().enumerate() {
                let bearing = normalize_angle(a0 + inc * k as f64);
                if bearing.abs() > 0.35 || range > radius + 0.2 || range > remaining + 0.05 {
                    continue;
                }
                let a = pose.theta + bearing;
                let p = Vec2::new(pose.x + range * a.cos(), pose.y + range * a.sin());
                let is_target = self.target.is_some_and(|(c, r)| c.distance(p) <= r + 0.03);
                let is_known = self.known.iter().chain(&fleet).any(|&(c, r)| c.distance(p) <= r + 0.03);
                if !is_target && !is_known && !crate::planning_map::near_static(ex.scene(), p) {
                    blocked = Some(blocked.map_or(range, |b: f64| b.min(range)));
                }
            }
        }
        // Only what lies in the way of forward motion counts (not what the robot turns away from).
        self.blocked_steps = if blocked.is_some() && twist.linear > 0.0 { self.blocked_steps + 1 } else { 0 };
        if self.blocked_steps >= 4 {
            ex.command(Command::STOP);
            let d = blocked.unwrap_or(0.0);
            return Err((
                Cause::Blocked,
                format!("{}: path blocked by an obstacle {:.2} m ahead at {}", self.label, d, fmt_p(here)),
            ));
        }
        self.veto_steps = if ex.vetoed { self.veto_steps + 1 } else { 0 };
        if self.veto_steps >= 20 {
            ex.command(Command::STOP);
            return Err((
                Cause::Blocked,
                format!("{}: the safety monitor keeps vetoing forward motion at {}", self.label, fmt_p(here)),
            ));
        }
        ex.command(Command::new(twist.linear, twist.angular));
        Ok(Poll::Running)
    }
}

/// The discs (centre, radius plus `slack_m`) of the other robots in `robot`'s scene when a
/// fleet's traffic layer drives it (see [`ferrobot_core::robot::Robot::traffic`]): robots that
/// layer keeps clear of and that move on, so skills neither stop for them nor map them. Empty
/// without one.
pub(crate) fn fleet_robots(robot: &dyn ferrobot_core::robot::Robot, slack_m: f64) -> Vec<(Vec2, f64)> {
    if robot.traffic().is_none() {
        return Vec::new();
    }
    let me = robot.scene_index();
    robot
        .scene()
        .robots()
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != me)
        .map(|(_, r)| (Vec2::new(r.pose.x, r.pose.y), r.radius_m + slack_m))
        .collect()
}

/// The blocked-corridor fault: a wall segment appears across the first long path, ahead of
/// the robot, after the path was planned.
fn maybe_block_corridor(ex: &mut Exec, nav: &mut Navigator) {
    // 1.4 m: long enough to leave room for the obstacle ahead of the robot and before the goal.
    if !ex.faults.block_corridor || nav.length_m < 1.4 {
        return;
    }
    let points: Vec<Vec2> = nav.path.iter().map(|p| Vec2::new(p.x, p.y)).collect();
    let mut s_target = 0.8f64.max(nav.length_m * 0.4).min(nav.length_m - 0.7);
    for _ in 0..6 {
        let (p, dir) = point_at(&points, s_target);
        let normal = Vec2::new(-dir.y, dir.x);
        let angle = normal.y.atan2(normal.x);
        let robot = pos(ex);
        let clear_of_objects = ex.scene().objects().iter().all(|o| Vec2::new(o.pose.x, o.pose.y).distance(p) > 0.5);
        if robot.distance(p) > 0.6 && clear_of_objects && ex.scene().is_free(p, 0.15) {
            let shape = Shape::Box { width: 0.7, height: 0.12 };
            let blocker = Object {
                name: "blocker".into(),
                kind: "obstacle".into(),
                colour: [90, 90, 90],
                colour_name: Some("grey".into()),
                shape,
                pose: Pose2::new(p.x, p.y, angle),
                mass_kg: 50.0,
                graspable: false,
                held_by: None,
            };
            if let Err(e) = ex.robot.spawn_obstacle(blocker) {
                ex.log(format!("fault: cannot block the corridor: {e}"));
                ex.faults.block_corridor = false;
                return;
            }
            ex.faults.block_corridor = false;
            ex.log(format!("fault: a new obstacle blocks the path at {}", fmt_p(p)));
            return;
        }
        s_target += 0.2;
        if s_target > nav.length_m - 0.5 {
            return;
        }
    }
}

/// The point at arc length `s` of a polyline and the direction there.
fn point_at(points: &[Vec2], s: f64) -> (Vec2, Vec2) {
    let mut left = s;
    for w in points.windows(2) {
        let len = w[0].distance(w[1]);
        if len > 0.0 && left <= len {
            return (w[0] + (w[1] - w[0]) * (left / len), (w[1] - w[0]) * (1.0 / len));
        }
        left -= len;
    }
    let n = points.len();
    let dir = if n >= 2 {
        (points[n - 1] - points[n - 2]) * (1.0 / points[n - 1].distance(points[n - 2]).max(1e-9))
    } else {
        Vec2::new(1.0, 0.0)
    };
    (points[n - 1], dir)
}

/// Where to stand to reach or see `target` from `standoff_m` away: the `k`-th free side,
/// starting with the side facing the robot.
pub(crate) fn approach_point(
    ex: &Exec,
    target: Vec2,
    standoff_m: f64,
    k: usize,
    exclude: Option<usize>,
) -> Option<Vec2> {
    let grid = ex.map.grid(ex.scene(), exclude);
    let here = pos(ex);
    let base = (here.y - target.y).atan2(here.x - target.x);
    let offsets = [0.0, 0.785, -0.785, 1.571, -1.571, 2.356, -2.356, std::f64::consts::PI, 0.39, -0.39, 1.18, -1.18];
    let cell = |p: &Vec2| grid.world_to_cell(p.x, p.y).and_then(|(x, y)| grid.get(x, y));
    let candidates: Vec<Vec2> = offsets.iter().map(|o| target + Vec2::from_angle(base + o) * standoff_m).collect();
    // Free sides first, then sides inside the soft margin, each in the order above.
    let mut sorted: Vec<Vec2> = candidates.iter().copied().filter(|p| cell(p) == Some(Cell::Free)).collect();
    sorted
        .extend(candidates.iter().copied().filter(|p| cell(p).is_some_and(|c| c.is_traversable() && c != Cell::Free)));
    if sorted.is_empty() {
        return None;
    }
    Some(sorted[k % sorted.len()])
}

/// Yaw rate for a turn on the spot with heading error `err` (rad): a deceleration profile.
fn turn_rate(err: f64) -> f64 {
    err.signum() * (2.0 * TURN_DECEL_RADPS2 * err.abs()).sqrt().clamp(TURN_MIN_RADPS, TURN_MAX_RADPS)
}
