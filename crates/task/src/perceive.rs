//! The perception world model's eyes ([`Detector::Perception`](crate::Detector::Perception)):
//! camera images → ferrobot-perception detections (colour + shape class) → world positions →
//! the run's list of perceived objects, and the Search skill that drives between viewpoints
//! until what was asked for is seen. Nothing here reads the simulator's object list.
//!
//! The camera is a top-down view centred on the robot: the robot's own camera when it is a
//! top-down one, otherwise a [`SEARCH_VIEW_M`] window at [`SEARCH_PX`] pixels a side. Shape
//! classes need it: a first-person image draws balls and cubes alike as upright rectangles.

use ferrobot_core::hardware::{CameraKind, CameraSpec};
use ferrobot_core::{Command, Vec2};

use crate::navigate::{Navigator, Poll};
use crate::run_state::{Cause, Exec};
use crate::spec::ObjectQuery;
use crate::world_model::ObjectInfo;

/// Side of the top-down search window (m).
pub(crate) const SEARCH_VIEW_M: f64 = 3.0;
/// Its pixels a side (0.5 cm a pixel: a 5 cm cube is 10 px across).
pub(crate) const SEARCH_PX: u32 = 600;
/// Spacing of the search viewpoints (m): every point of the room lies within a window's
/// inscribed circle of one of them, whatever the robot's heading.
const VIEWPOINT_SPACING_M: f64 = 1.5;
/// Blobs larger than this are not movable objects (bins, floor lines, furniture) (m).
const MAX_OBJECT_M: f64 = 0.2;
/// A new detection within this of a perceived object of the same colour and type is that
/// object seen again (m).
const SAME_OBJECT_M: f64 = 0.15;
/// How far from a perceived object the actuator looks for the simulated one it stands for (m).
const ACTUATE_M: f64 = 0.2;

/// "blue cube", "red object".
pub(crate) fn describe_query(q: &ObjectQuery) -> String {
    let kind = q.kind.as_deref().or(q.name.as_deref()).unwrap_or("object");
    match &q.colour {
        Some(c) => format!("{c} {kind}"),
        None => kind.to_string(),
    }
}

/// The simulated object that perceived object `name` stands for: the nearest one to where it
/// was seen, for the actuator (World::pick); `None` when none lies within [`ACTUATE_M`].
pub(crate) fn actuated_object(ex: &Exec, name: &str) -> Option<usize> {
    let seen = ex.perceived.iter().find(|o| o.name == name)?;
    let p = Vec2::new(seen.position[0], seen.position[1]);
    ex.scene()
        .objects()
        .iter()
        .enumerate()
        .map(|(i, o)| (i, Vec2::new(o.pose.x, o.pose.y).distance(p)))
        .filter(|&(_, d)| d <= ACTUATE_M)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

/// Captures one top-down image around the robot, detects objects in it and merges them into
/// `ex.perceived`. Returns how many objects the image showed.
pub(crate) fn perceive(ex: &mut Exec) -> Result<usize, String> {
    let own = ex.robot.robot().camera_spec();
    let spec = match own {
        Some(c) if c.kind == CameraKind::TopDown => c,
        _ => CameraSpec {
            kind: CameraKind::TopDown,
            width: SEARCH_PX,
            height: SEARCH_PX,
            fov_rad: 1.0,
            view_m: SEARCH_VIEW_M,
        },
    };
    let frame = ex.robot.overhead_view(spec).map_err(|_| "the robot has no camera")?;
    ex.detection_s += ex.step_s();
    let image = ferrobot_perception::from_color_image(&frame).map_err(|e| e.to_string())?;
    let found = ferrobot_perception::detect(&image, &ferrobot_perception::DetectorConfig::default())
        .map_err(|e| e.to_string())?;
    let pose = ex.pose();
    let radius = ex.radius_m();
    let (w, h) = (f64::from(spec.width), f64::from(spec.height));
    let metres_per_px = spec.view_m / w.max(h);
    let mut seen = 0;
    for d in &found {
        let b = &d.bbox;
        // Cut by the window's edge: a later viewpoint sees it whole.
        if b.x_min <= 0.5 || b.y_min <= 0.5 || b.x_max >= w - 0.5 || b.y_max >= h - 0.5 {
            continue;
        }
        let extent_m = (b.x_max - b.x_min).max(b.y_max - b.y_min) * metres_per_px;
        if extent_m > MAX_OBJECT_M {
            continue;
        }
        let p = ferrobot_perception::top_down_to_world(d.centroid, pose, spec.view_m, spec.width, spec.height);
        // What the robot carries sits on top of it.
        if Vec2::new(p[0], p[1]).distance(Vec2::new(pose.x, pose.y)) <= radius + 0.1 {
            continue;
        }
        seen += 1;
        merge(ex, &d.color, d.class.name(), p, extent_m);
    }
    Ok(seen)
}

/// Updates the perceived object this detection is (same colour and type, close by) or adds one.
fn merge(ex: &mut Exec, colour: &str, kind: &str, position: [f64; 2], size_m: f64) {
    let near = |o: &ObjectInfo| {
        o.colour.as_deref() == Some(colour)
            && o.kind == kind
            && (o.position[0] - position[0]).hypot(o.position[1] - position[1]) <= SAME_OBJECT_M
    };
    let p = Vec2::new(position[0], position[1]);
    let in_bin = ex.scene().bins().iter().find(|b| b.shape.contains(&b.pose, p)).map(|b| b.name.clone());
    if let Some(o) = ex.perceived.iter_mut().find(|o| near(o)) {
        o.position = position;
        o.size_m = size_m;
        o.in_bin = in_bin;
        return;
    }
    let name = format!("seen_{colour}_{kind}_{}", ex.perceived.len() + 1);
    let message = format!("perception: new object `{name}` at ({:.2}, {:.2})", position[0], position[1]);
    ex.perceived.push(ObjectInfo {
        name,
        kind: kind.to_string(),
        colour: Some(colour.to_string()),
        position,
        size_m,
        // Unknown to a camera: assumed liftable and light; the actuator finds out.
        mass_kg: 0.0,
        graspable: true,
        in_bin,
        held: false,
        title: None,
    });
    ex.log(message);
}

/// The Search skill's state: viewpoints still to visit and the drive to the current one.
#[derive(Clone, Debug)]
pub(crate) struct Search {
    query: ObjectQuery,
    viewpoints: Vec<Vec2>,
    next: usize,
    nav: Option<Navigator>,
}

impl Search {
    /// Looks from where the robot is first, then from `hints`, then from a grid of viewpoints
    /// over the room, visited nearest first.
    pub fn new(ex: &mut Exec, query: ObjectQuery, hints: &[[f64; 2]]) -> Search {
        let b = ex.scene().bounds();
        let mut grid = Vec::new();
        let mut y = b.min.y + VIEWPOINT_SPACING_M / 2.0;
        while y < b.max.y {
            let mut x = b.min.x + VIEWPOINT_SPACING_M / 2.0;
            while x < b.max.x {
                grid.push(Vec2::new(x, y));
                x += VIEWPOINT_SPACING_M;
            }
            y += VIEWPOINT_SPACING_M;
        }
        let mut viewpoints: Vec<Vec2> = hints.iter().map(|p| Vec2::new(p[0], p[1])).collect();
        let mut at = viewpoints.last().copied().unwrap_or_else(|| {
            let p = ex.pose();
            Vec2::new(p.x, p.y)
        });
        while !grid.is_empty() {
            let k = (0..grid.len()).min_by(|&i, &j| grid[i].distance(at).total_cmp(&grid[j].distance(at))).unwrap_or(0);
            at = grid.remove(k);
            viewpoints.push(at);
        }
        ex.log(format!("search for {}: {} viewpoints", describe_query(&query), viewpoints.len()));
        Search { query, viewpoints, next: 0, nav: None }
    }

    /// One control step: drive, or look and then drive on.
    pub fn update(&mut self, ex: &mut Exec) -> Result<Poll, (Cause, String)> {
        if let Some(nav) = self.nav.as_mut() {
            match nav.update(ex) {
                Ok(Poll::Running) => return Ok(Poll::Running),
                Ok(Poll::Done) => self.nav = None,
                Err((_, message)) => {
                    // A viewpoint that cannot be reached is skipped, not fatal: look from here.
                    ex.log(format!("search: {message}; looking from here"));
                    self.nav = None;
                }
            }
        }
        ex.command(Command::STOP);
        let what = describe_query(&self.query);
        let seen = perceive(ex).map_err(|e| (Cause::Fatal, format!("perception failed: {e}")))?;
        let here = ex.pose();
        ex.log(format!("camera at ({:.2}, {:.2}): {seen} objects", here.x, here.y));
        if let Some(o) = ex.perceived.iter().find(|o| crate::matching::matches(&self.query, o)) {
            let message = format!("detected {what} `{}` at ({:.2}, {:.2})", o.name, o.position[0], o.position[1]);
            ex.log(message);
            return Ok(Poll::Done);
        }
        while self.next < self.viewpoints.len() {
            let goal = self.viewpoints[self.next];
            self.next += 1;
            match Navigator::plan(ex, goal, None, None, None, &format!("search viewpoint {}", self.next)) {
                Ok(nav) => {
                    self.nav = Some(nav);
                    return Ok(Poll::Running);
                }
                Err(message) => ex.log(format!("search: {message}; next viewpoint")),
            }
        }
        Err((Cause::NotDetected, format!("searched {} viewpoints and did not see a {what}", self.viewpoints.len())))
    }
}
