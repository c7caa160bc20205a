//! The skills the behavior tree's leaves run: navigation (grid A* on the inflated planning map,
//! line-of-sight smoothing, pure-pursuit tracking), line following, detection, pick, place,
//! wait, stop and dock. Each is a small state machine advanced once per control step; the
//! command it wants goes through the safety monitor (see [`Exec::command`]).

use ferrobot_core::scene::{Bin, Object};
use ferrobot_core::{Cell, GridMap, Pose2, normalize_angle};
use ferrobot_core::{Command, CoreError, Shape, Vec2};
use ferrobot_plan::grid::{AStar, Connectivity, GridPlanner, SearchGrid, SearchLimits};
use ferrobot_plan::tracking::PurePursuit;

use crate::exec::{Cause, Exec, SkillSpec};
use crate::world::line_of_sight;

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
/// Time to back off after letting go (s); the retreat also ends after 0.1 m.
const RETREAT_S: f64 = 0.8;
/// How far inside a bin's edge an object is put down (m).
const BIN_MARGIN_M: f64 = 0.05;
/// Arrival tolerance (m).
const GOAL_TOLERANCE_M: f64 = 0.04;
/// Clearance between the robot's edge and an object it approaches (m).
const APPROACH_GAP_M: f64 = 0.075;
/// Control steps spent looking before the detector answers.
const DETECT_STEPS: u32 = 8;
/// Control steps the gripper takes to close.
const GRASP_STEPS: u32 = 6;
/// Farthest the detector sees an object (m).
const DETECT_RANGE_M: f64 = 3.0;
/// A path whose end is farther than this from the goal (m) did not reach the goal.
const END_GAP_M: f64 = 0.06;

fn v(p: [f64; 2]) -> Vec2 {
    Vec2::new(p[0], p[1])
}

fn pos(ex: &Exec) -> Vec2 {
    let p = ex.pose();
    Vec2::new(p.x, p.y)
}

fn object_pos(ex: &Exec, object: usize) -> Vec2 {
    let o = &ex.scene().objects()[object];
    Vec2::new(o.pose.x, o.pose.y)
}

fn fmt_p(p: Vec2) -> String {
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
    goal: Vec2,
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
                let is_known = self.known.iter().any(|&(c, r)| c.distance(p) <= r + 0.03);
                if !is_target && !is_known && !crate::world::near_static(ex.scene(), p) {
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

/// Standoff from an object's centre to stand at to grasp it (m).
fn grasp_standoff(ex: &Exec, object: usize) -> f64 {
    let radius = ex.radius_m();
    radius + ex.robot.limits().min_obstacle_m + APPROACH_GAP_M - 0.04
        + ex.scene().objects()[object].shape.bounding_radius()
}

/// A skill in progress.
pub(crate) enum Run {
    Nav {
        nav: Navigator,
        then_log: Option<String>,
    },
    Line {
        to_start: Option<Navigator>,
        points: Vec<Vec2>,
        nav: Option<Navigator>,
        label: String,
    },
    Detect {
        steps: u32,
        object: usize,
    },
    Pick {
        object: usize,
        nav: Option<Navigator>,
        closing: u32,
    },
    Place {
        spots: Vec<Vec2>,
        current: usize,
        nav: Option<Navigator>,
        label: String,
        bin: Option<String>,
        retreat: Option<(f64, Vec2)>,
    },
    Wait {
        until_s: f64,
    },
    BackAway {
        until_s: f64,
        from: Vec2,
    },
    Search(crate::perceive::Search),
    Done,
}

/// Starts skill `index`; `Err` when it fails at once (the failure is recorded).
pub(crate) fn start_skill(ex: &mut Exec, index: usize) -> Result<Run, (Cause, String)> {
    let Some(spec) = ex.skills.get(index).cloned() else {
        return Err((Cause::Fatal, format!("no skill {index}")));
    };
    let via = ex.progress[index].via;
    match spec {
        SkillSpec::Navigate { goal, label } => {
            let nav = Navigator::plan(ex, v(goal), via, None, None, &format!("go to {label}"))
                .map_err(|m| (Cause::NoPath, m))?;
            reachable(&nav, &label)?;
            Ok(Run::Nav { nav, then_log: Some(format!("arrived at {label}")) })
        }
        SkillSpec::Dock { at } => {
            let nav = Navigator::plan(ex, v(at), via, None, None, "dock").map_err(|m| (Cause::NoPath, m))?;
            reachable(&nav, "the dock")?;
            Ok(Run::Nav { nav, then_log: Some("docked: charging".into()) })
        }
        SkillSpec::Approach { object } => {
            if ex.scene().objects()[object].held_by.is_some() {
                return Ok(Run::Done);
            }
            // Look from where the arm can reach: the pick that follows then only has to turn.
            let target = object_pos(ex, object);
            let standoff = grasp_standoff(ex, object);
            let name = ex.scene().objects()[object].name.clone();
            if (pos(ex).distance(target) - standoff).abs() < 0.05 {
                return Ok(Run::Done);
            }
            let k = ex.progress[index].angle;
            let p = approach_point(ex, target, standoff, k, None)
                .ok_or_else(|| (Cause::NoPath, format!("no free side to approach `{name}` from")))?;
            let nav = Navigator::plan(ex, p, via, Some(object), Some(target), &format!("approach {name}"))
                .map_err(|m| (Cause::NoPath, m))?;
            Ok(Run::Nav { nav, then_log: None })
        }
        SkillSpec::FollowLine { goal, label } => start_line(ex, v(goal), &label),
        SkillSpec::Detect { object } => Ok(Run::Detect { steps: 0, object }),
        SkillSpec::Search { query, hints } => Ok(Run::Search(crate::perceive::Search::new(ex, query, &hints))),
        SkillSpec::Pick { object } => start_pick(ex, index, object),
        SkillSpec::Place { to } => start_place(ex, index, &to),
        SkillSpec::Wait { seconds } => Ok(Run::Wait { until_s: ex.now() + seconds.max(0.0) }),
        SkillSpec::Stop => {
            ex.command(Command::STOP);
            ex.log("stopped".into());
            Ok(Run::Done)
        }
    }
}

/// A goal the person named must be reached, not the nearest free point to it: driving there and
/// saying "arrived" would report a success that did not happen.
fn reachable(nav: &Navigator, label: &str) -> Result<(), (Cause, String)> {
    if nav.end_gap_m > END_GAP_M {
        return Err((
            Cause::Fatal,
            format!(
                "{label} is not reachable: it is not free space (the nearest free point is {} m away, at {})",
                format_args!("{:.2}", nav.end_gap_m),
                fmt_p(nav.goal)
            ),
        ));
    }
    Ok(())
}

fn start_line(ex: &mut Exec, goal: Vec2, label: &str) -> Result<Run, (Cause, String)> {
    let graph = ex.scene().line_graph().clone();
    let target = (0..graph.nodes.len())
        .min_by(|&a, &b| graph.nodes[a].position.distance(goal).total_cmp(&graph.nodes[b].position.distance(goal)))
        .filter(|&i| graph.nodes[i].position.distance(goal) < 0.05)
        .ok_or_else(|| (Cause::Fatal, format!("{label} is not a node of the floor lines")))?;
    let on_lines = |i: usize| graph.edges.iter().any(|&(a, b)| a == i || b == i);
    if !on_lines(target) {
        return Err((Cause::Fatal, format!("{label} is not on the floor lines")));
    }
    let here = pos(ex);
    let start = (0..graph.nodes.len())
        .filter(|&i| on_lines(i))
        .min_by(|&a, &b| graph.nodes[a].position.distance(here).total_cmp(&graph.nodes[b].position.distance(here)))
        .ok_or_else(|| (Cause::Fatal, "the world has no floor lines".to_string()))?;
    let timer = ex.plan_timer();
    let route = ferrobot_plan::graph::dijkstra(&graph.to_graph(), start).ok().and_then(|s| s.path_to(target));
    ex.add_planning(timer);
    let route = route.ok_or_else(|| (Cause::Fatal, format!("{label} cannot be reached along the floor lines")))?;
    let start_pos = graph.nodes[start].position;
    let mut points: Vec<Vec2> = route.iter().map(|&i| graph.nodes[i].position).collect();
    let to_start = if here.distance(start_pos) > 0.08 {
        Some(
            Navigator::plan(ex, start_pos, None, None, None, &format!("to the line at {}", graph.nodes[start].name))
                .map_err(|m| (Cause::NoPath, m))?,
        )
    } else {
        points.insert(0, here);
        None
    };
    if points.len() < 2 {
        points.insert(0, start_pos);
    }
    Ok(Run::Line { to_start, points, nav: None, label: label.to_string() })
}

fn start_pick(ex: &mut Exec, index: usize, object: usize) -> Result<Run, (Cause, String)> {
    let o = &ex.scene().objects()[object];
    let name = o.name.clone();
    let me = ex.robot.robot();
    if o.held_by == Some(me.scene_index()) {
        return Ok(Run::Done);
    }
    let Some((arm, held)) = me.manipulator_state() else {
        return Err((Cause::Fatal, format!("robot `{}` has no arm to pick `{name}` with", me.name())));
    };
    if let Some(h) = held {
        return Err((Cause::Fatal, format!("the gripper already holds `{}`", ex.scene().objects()[h].name)));
    }
    if !o.graspable {
        return Err((Cause::Fatal, format!("`{name}` cannot be picked up: it is not graspable")));
    }
    if o.mass_kg > arm.payload_kg {
        return Err((Cause::Fatal, format!("`{name}` weighs {} kg; the arm lifts {} kg", o.mass_kg, arm.payload_kg)));
    }
    if o.shape.grasp_width() > arm.gripper_max_width_m {
        return Err((Cause::Fatal, format!("`{name}` is wider than the gripper opens")));
    }
    let target = object_pos(ex, object);
    let standoff = grasp_standoff(ex, object);
    let k = ex.progress[index].angle;
    let here = pos(ex);
    let via = ex.progress[index].via;
    let close_enough = (here.distance(target) - standoff).abs() < 0.05 && ex.progress[index].recoveries == 0;
    let nav = if close_enough {
        Navigator::plan(ex, here, None, Some(object), Some(target), &format!("face {name}")).ok()
    } else {
        let p = approach_point(ex, target, standoff, k, None)
            .ok_or_else(|| (Cause::NoPath, format!("no free side to reach `{name}` from")))?;
        Some(
            Navigator::plan(ex, p, via, Some(object), Some(target), &format!("reach {name}"))
                .map_err(|m| (Cause::NoPath, m))?,
        )
    };
    Ok(Run::Pick { object, nav, closing: 0 })
}

fn place_spots(ex: &Exec, to: &crate::plan::Destination) -> Vec<Vec2> {
    let held = ex.held();
    let clearance = held.map_or(0.05, |h| ex.scene().objects()[h].shape.bounding_radius()) + 0.015;
    let b = ex.scene().bounds();
    let ok = |p: Vec2| {
        p.x > b.min.x + 0.1
            && p.x < b.max.x - 0.1
            && p.y > b.min.y + 0.1
            && p.y < b.max.y - 0.1
            && ex.scene().is_free(p, clearance)
    };
    let mut spots = Vec::new();
    let bin = to.bin.as_ref().and_then(|name| ex.scene().bins().iter().find(|b| &b.name == name));
    if let Some(bin) = bin {
        let centre = Vec2::new(bin.pose.x, bin.pose.y);
        let reach = bin.shape.bounding_radius();
        let mut candidates = Vec::new();
        let step = 0.06;
        let n = (reach / step).ceil() as i64;
        for iy in -n..=n {
            for ix in -n..=n {
                let p = centre + Vec2::new(ix as f64 * step, iy as f64 * step);
                if bin.shape.contains(&bin.pose, p) {
                    candidates.push(p);
                }
            }
        }
        // The spot nearest the robot that is still well inside the bin: driving to the bin's
        // centre costs up to a bin's half-width there and back on every delivery.
        let here = pos(ex);
        let inside: Vec<Vec2> = candidates.iter().copied().filter(|&p| well_inside(bin, p, BIN_MARGIN_M)).collect();
        if !inside.is_empty() {
            candidates = inside;
        }
        candidates.sort_by(|a, c| a.distance(here).total_cmp(&c.distance(here)));
        spots.extend(candidates.into_iter().filter(|&p| ok(p)));
    } else {
        let centre = v(to.point);
        if ok(centre) {
            spots.push(centre);
        }
        for ring in 1..=4 {
            let r = 0.09 * ring as f64;
            for k in 0..8 {
                let p = centre + Vec2::from_angle(k as f64 * std::f64::consts::FRAC_PI_4) * r;
                if ok(p) {
                    spots.push(p);
                }
            }
        }
    }
    spots.truncate(6);
    spots
}

fn start_place(ex: &mut Exec, index: usize, to: &crate::plan::Destination) -> Result<Run, (Cause, String)> {
    if ex.held().is_none() {
        return Err((Cause::Fatal, format!("nothing in the gripper to put at {}", to.label)));
    }
    let spots = place_spots(ex, to);
    if spots.is_empty() {
        return Err((Cause::Fatal, format!("no free spot at {}", to.label)));
    }
    let mut run =
        Run::Place { spots, current: 0, nav: None, label: to.label.clone(), bin: to.bin.clone(), retreat: None };
    approach_spot(ex, index, &mut run)?;
    Ok(run)
}

/// Plans the approach to the current place spot.
fn approach_spot(ex: &mut Exec, index: usize, run: &mut Run) -> Result<(), (Cause, String)> {
    let Run::Place { spots, current, nav, label, .. } = run else { return Ok(()) };
    let spot = spots[*current];
    let k = ex.progress[index].angle;
    let p = approach_point(ex, spot, 0.2, k, None)
        .ok_or_else(|| (Cause::NoPath, format!("no free side to reach {label} from")))?;
    let via = ex.progress[index].via;
    *nav = Some(Navigator::plan(ex, p, via, None, Some(spot), &format!("to {label}")).map_err(|m| (Cause::NoPath, m))?);
    Ok(())
}

/// Advances a skill by one control step.
pub(crate) fn update_skill(ex: &mut Exec, index: usize, run: &mut Run) -> Result<Poll, (Cause, String)> {
    match run {
        Run::Done => Ok(Poll::Done),
        Run::Nav { nav, then_log } => {
            let p = nav.update(ex)?;
            if p == Poll::Done
                && let Some(m) = then_log.take()
            {
                ex.log(m);
            }
            Ok(p)
        }
        Run::Line { to_start, points, nav, label } => {
            if let Some(n) = to_start {
                if n.update(ex)? == Poll::Done {
                    *to_start = None;
                }
                return Ok(Poll::Running);
            }
            if nav.is_none() {
                let mut pts = points.clone();
                pts.insert(0, pos(ex));
                pts.dedup_by(|a, b| a.distance(*b) < 1e-6);
                *nav = Some(Navigator::along(ex, pts, None, &format!("follow the line to {label}")));
            }
            let p = nav.as_mut().map_or(Ok(Poll::Done), |n| n.update(ex))?;
            if p == Poll::Done {
                ex.log(format!("followed the line to {label}"));
            }
            Ok(p)
        }
        Run::Wait { until_s } => {
            ex.command(Command::STOP);
            Ok(if ex.now() + 1e-9 >= *until_s { Poll::Done } else { Poll::Running })
        }
        Run::BackAway { until_s, from } => {
            if ex.now() >= *until_s || pos(ex).distance(*from) >= 0.15 {
                ex.command(Command::STOP);
                return Ok(Poll::Done);
            }
            ex.command(Command::new(-0.1, 0.0));
            Ok(Poll::Running)
        }
        Run::Detect { steps, object } => {
            ex.command(Command::STOP);
            ex.detection_s += ex.step_s();
            *steps += 1;
            if *steps < DETECT_STEPS {
                return Ok(Poll::Running);
            }
            let o = *object;
            let name = ex.scene().objects()[o].name.clone();
            if ex.scene().objects()[o].held_by.is_some() {
                return Ok(Poll::Done);
            }
            let here = pos(ex);
            let target = object_pos(ex, o);
            if crate::faults::FaultState::take(&mut ex.faults.detector_misses) {
                return Err((
                    Cause::NotDetected,
                    format!("the detector did not see `{name}` from {} (injected miss)", fmt_p(here)),
                ));
            }
            if ex.detector == crate::exec::Detector::Camera {
                let seen = camera_sees(ex, o)?;
                ex.log(format!("camera: {seen}"));
            } else if here.distance(target) > DETECT_RANGE_M
                || !line_of_sight(ex.scene(), ex.robot.robot().scene_index(), here, o)
            {
                return Err((Cause::NotDetected, format!("`{name}` is not in view from {}", fmt_p(here))));
            }
            ex.log(format!("detected `{name}` at {}", fmt_p(target)));
            Ok(Poll::Done)
        }
        Run::Pick { object, nav, closing } => {
            if let Some(n) = nav {
                if n.update(ex)? == Poll::Done {
                    *nav = None;
                }
                return Ok(Poll::Running);
            }
            ex.command(Command::STOP);
            *closing += 1;
            if *closing < GRASP_STEPS {
                return Ok(Poll::Running);
            }
            let o = *object;
            let name = ex.scene().objects()[o].name.clone();
            let force = ex.apply_grip_force(ex.grip_force_n);
            ex.grasps += 1;
            if crate::faults::FaultState::take(&mut ex.faults.force_trips) {
                let reading = force * 1.8;
                if let Some(i) = ex.robot.check_force_reading(reading) {
                    ex.intervene(i.action, i.reason.clone());
                    return Err((Cause::ForceLimit, format!("grasping `{name}`: {} (injected)", i.reason)));
                }
            }
            let needed = ex.scene().objects()[o].mass_kg * 9.81 / (2.0 * 0.5) * 1.5;
            if force + 1e-9 < needed {
                return Err((
                    Cause::GraspFailed,
                    format!("grip force {force:.1} N too low to hold `{name}` ({needed:.1} N needed)"),
                ));
            }
            if crate::faults::FaultState::take(&mut ex.faults.grasp_failures) {
                return Err((Cause::GraspFailed, format!("`{name}` slipped out of the gripper (injected)")));
            }
            match ex.robot.pick(o) {
                Ok(()) => {
                    ex.log(format!("picked `{name}` with {force:.1} N"));
                    Ok(Poll::Done)
                }
                Err(CoreError::Manipulation { out_of_reach_m: Some(distance_m), .. }) => {
                    Err((Cause::OutOfReach, format!("`{name}` is {distance_m:.3} m from the shoulder: out of reach")))
                }
                Err(e) => Err((Cause::Fatal, format!("cannot pick `{name}`: {e}"))),
            }
        }
        Run::Place { .. } => update_place(ex, index, run),
        Run::Search(search) => search.update(ex),
    }
}

/// Looks for object `o` in the robot's camera image: a blob of its colour (ferrobot-perception's
/// HSV segmentation) whose columns cover the object's bearing.
fn camera_sees(ex: &mut Exec, o: usize) -> Result<String, (Cause, String)> {
    let object = ex.scene().objects()[o].clone();
    let name = object.name.clone();
    let miss = |why: String| (Cause::NotDetected, format!("the camera does not see `{name}`: {why}"));
    let colour = object.colour_name.clone().ok_or_else(|| miss("it has no named colour".into()))?;
    let spec = ex.robot.robot().camera_spec().ok_or_else(|| miss("the robot has no camera".into()))?;
    let frame = ex.robot.capture().ok_or_else(|| miss("no image".into()))?;
    let image = ferrobot_perception::from_color_image(&frame).map_err(|e| miss(e.to_string()))?;
    let colors = ferrobot_perception::palette_for(&[colour.as_str()]).map_err(|e| miss(e.to_string()))?;
    let config = ferrobot_perception::DetectorConfig { colors, ..ferrobot_perception::DetectorConfig::default() };
    let found = ferrobot_perception::detect(&image, &config).map_err(|e| miss(e.to_string()))?;
    // The column the object's centre projects to (pinhole camera at the robot's front edge).
    let pose = ex.pose();
    let eye = Vec2::new(pose.x, pose.y) + Vec2::from_angle(pose.theta) * ex.radius_m();
    let bearing = normalize_angle((object.pose.y - eye.y).atan2(object.pose.x - eye.x) - pose.theta);
    let w = f64::from(spec.width);
    let focal = (w / 2.0) / (spec.fov_rad / 2.0).tan();
    if bearing.abs() >= std::f64::consts::FRAC_PI_2 {
        return Err(miss("it is behind the camera".into()));
    }
    let column = w / 2.0 - focal * bearing.tan();
    let hit = found.iter().find(|d| d.color == colour && d.bbox.x_min - 2.0 <= column && column <= d.bbox.x_max + 2.0);
    match hit {
        Some(d) => Ok(format!(
            "{} {:?} at columns {:.0}–{:.0} (expected {column:.0})",
            d.color, d.class, d.bbox.x_min, d.bbox.x_max
        )),
        None => Err(miss(format!("no {colour} blob at column {column:.0} ({} blobs)", found.len()))),
    }
}

fn update_place(ex: &mut Exec, index: usize, run: &mut Run) -> Result<Poll, (Cause, String)> {
    let Run::Place { spots, current, nav, label, bin, retreat } = run else { return Ok(Poll::Done) };
    // After letting go, back off a little so the next drive does not start nose to the object.
    if let Some((until_s, from)) = *retreat {
        if ex.now() >= until_s || pos(ex).distance(from) >= 0.1 {
            ex.command(Command::STOP);
            return Ok(Poll::Done);
        }
        ex.command(Command::new(-0.08, 0.0));
        return Ok(Poll::Running);
    }
    if let Some(n) = nav {
        if n.update(ex)? == Poll::Done {
            *nav = None;
        }
        return Ok(Poll::Running);
    }
    ex.command(Command::STOP);
    let spot = spots[*current];
    let held = ex.held();
    let name = held.map_or_else(|| "?".to_string(), |h| ex.scene().objects()[h].name.clone());
    match ex.robot.place(spot) {
        Ok(landed) => {
            let where_ = landed.map_or_else(|| label.clone(), |b| ex.scene().bins()[b].name.clone());
            if bin.is_some() && landed.map(|b| ex.scene().bins()[b].name.clone()) != *bin {
                // Never report a delivery that did not happen.
                return Err((
                    Cause::Fatal,
                    format!("put `{name}` down at {} but it landed outside {label}", fmt_p(spot)),
                ));
            }
            ex.log(format!("placed `{name}` in {where_} at {}", fmt_p(spot)));
            *retreat = Some((ex.now() + RETREAT_S, pos(ex)));
            Ok(Poll::Running)
        }
        Err(e) => {
            *current += 1;
            if *current >= spots.len() {
                return Err((Cause::Fatal, format!("cannot put `{name}` at {label}: {e}")));
            }
            ex.log(format!("place at {} failed ({e}); trying another spot", fmt_p(spot)));
            approach_spot(ex, index, run)?;
            Ok(Poll::Running)
        }
    }
}

/// Whether a disc of radius `margin_m` about `p` lies inside the bin (probed in 8 directions).
fn well_inside(bin: &Bin, p: Vec2, margin_m: f64) -> bool {
    bin.shape.contains(&bin.pose, p)
        && (0..8).all(|k| {
            let q = p + Vec2::from_angle(k as f64 * std::f64::consts::FRAC_PI_4) * margin_m;
            bin.shape.contains(&bin.pose, q)
        })
}

/// Yaw rate for a turn on the spot with heading error `err` (rad): a deceleration profile.
fn turn_rate(err: f64) -> f64 {
    err.signum() * (2.0 * TURN_DECEL_RADPS2 * err.abs()).sqrt().clamp(TURN_MIN_RADPS, TURN_MAX_RADPS)
}
