//! A probabilistic roadmap in the C-space of a 2-link planar arm (the torus of its two joint
//! angles), answered by Dijkstra, and a picture of it: the C-space with roadmap and path next
//! to the arm's motion in its workspace.

use std::collections::HashSet;
use std::f64::consts::PI;
use std::path::Path;

use ferrobot_core::Graph;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use tiny_skia::{Color, FillRule, LineCap, Paint, PathBuilder, Pixmap, Stroke, Transform};

use crate::cspace::{CSpaceMap, Rect, TwoLinkArm};
use crate::error::KinError;
use crate::pose::wrap_angle;

/// How the roadmap is built.
#[derive(Debug, Clone, Serialize)]
pub struct CSpacePrmSettings {
    /// Collision-free configurations in the roadmap.
    pub nodes: usize,
    /// Nearest neighbours (torus distance) each node tries to connect to.
    pub k: usize,
    /// Edges are checked with the arm's exact geometry at configurations at most this far
    /// apart on each joint (rad).
    pub resolution_rad: f64,
    /// Seed of the samples.
    pub seed: u64,
}

impl Default for CSpacePrmSettings {
    fn default() -> Self {
        CSpacePrmSettings { nodes: 400, k: 10, resolution_rad: 0.01, seed: 1 }
    }
}

/// Distance (rad) on the torus of two unlimited revolute joints: each joint goes the short way.
pub fn torus_distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    wrap_angle(b[0] - a[0]).hypot(wrap_angle(b[1] - a[1]))
}

/// A roadmap of collision-free configurations joined by collision-free straight motions.
#[derive(Debug, Clone)]
pub struct CSpaceRoadmap {
    arm: TwoLinkArm,
    obstacles: Vec<Rect>,
    settings: CSpacePrmSettings,
    nodes: Vec<[f64; 2]>,
    edges: Vec<(usize, usize, f64)>,
    samples_drawn: usize,
}

/// A roadmap answer.
#[derive(Debug, Clone, Serialize)]
pub struct CSpacePath {
    /// Configurations (rad) from start to goal, the endpoints exactly as asked and roadmap
    /// nodes in [−π, π); consecutive ones are joined the short way round on each joint.
    pub configurations: Vec<[f64; 2]>,
    /// Sum of torus distances (rad).
    pub length_rad: f64,
}

impl CSpaceRoadmap {
    /// Samples `settings.nodes` collision-free configurations uniformly and connects each to
    /// its `k` nearest neighbours where the straight motion is collision-free.
    pub fn build(arm: &TwoLinkArm, obstacles: &[Rect], settings: &CSpacePrmSettings) -> Result<Self, KinError> {
        if settings.nodes == 0 || settings.k == 0 {
            return Err(KinError::InvalidParameter {
                name: "roadmap nodes and k".into(),
                value: settings.nodes.min(settings.k) as f64,
                reason: "both must be at least 1",
            });
        }
        if !(settings.resolution_rad.is_finite() && settings.resolution_rad > 0.0) {
            return Err(KinError::InvalidParameter {
                name: "resolution (rad)".into(),
                value: settings.resolution_rad,
                reason: "must be a finite number > 0",
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
        let mut nodes = Vec::with_capacity(settings.nodes);
        let mut samples_drawn = 0;
        let max_draws = settings.nodes.saturating_mul(1000);
        while nodes.len() < settings.nodes {
            if samples_drawn >= max_draws {
                return Err(KinError::PlanFailed {
                    stage: "planning",
                    message: format!("only {} free configurations in {samples_drawn} samples", nodes.len()),
                });
            }
            samples_drawn += 1;
            let q = [rng.random_range(-PI..PI), rng.random_range(-PI..PI)];
            if !arm.in_collision(q, obstacles) {
                nodes.push(q);
            }
        }
        let mut roadmap = CSpaceRoadmap {
            arm: *arm,
            obstacles: obstacles.to_vec(),
            settings: settings.clone(),
            nodes,
            edges: Vec::new(),
            samples_drawn,
        };
        let mut seen = HashSet::new();
        for i in 0..roadmap.nodes.len() {
            for (j, _) in roadmap.nearest(roadmap.nodes[i], settings.k, Some(i)) {
                let key = (i.min(j), i.max(j));
                if seen.insert(key) && roadmap.motion_free(roadmap.nodes[i], roadmap.nodes[j])? {
                    // Measured from the lower index, so the stored length does not depend on
                    // which end found the edge.
                    let d = torus_distance(roadmap.nodes[key.0], roadmap.nodes[key.1]);
                    roadmap.edges.push((key.0, key.1, d));
                }
            }
        }
        Ok(roadmap)
    }

    /// The `k` nodes nearest to `q` (torus distance, ties by index), skipping `except`.
    fn nearest(&self, q: [f64; 2], k: usize, except: Option<usize>) -> Vec<(usize, f64)> {
        let mut all: Vec<(usize, f64)> = self
            .nodes
            .iter()
            .enumerate()
            .filter(|(j, _)| Some(*j) != except)
            .map(|(j, &p)| (j, torus_distance(q, p)))
            .collect();
        all.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        all.truncate(k);
        all
    }

    fn motion_free(&self, a: [f64; 2], b: [f64; 2]) -> Result<bool, KinError> {
        self.arm.motion_is_free(&self.obstacles, a, b, self.settings.resolution_rad)
    }

    /// The roadmap's configurations (rad).
    pub fn nodes(&self) -> &[[f64; 2]] {
        &self.nodes
    }

    /// Its edges `(a, b, length_rad)` with `a < b`.
    pub fn edges(&self) -> &[(usize, usize, f64)] {
        &self.edges
    }

    /// Configurations drawn to find the free nodes.
    pub fn samples_drawn(&self) -> usize {
        self.samples_drawn
    }

    /// The arm.
    pub fn arm(&self) -> &TwoLinkArm {
        &self.arm
    }

    /// The workspace rectangles.
    pub fn obstacles(&self) -> &[Rect] {
        &self.obstacles
    }

    /// Connected components of the roadmap (isolated nodes count).
    pub fn components(&self) -> usize {
        let mut parent: Vec<usize> = (0..self.nodes.len()).collect();
        fn find(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        let mut count = self.nodes.len();
        for &(a, b, _) in &self.edges {
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                parent[ra.max(rb)] = ra.min(rb);
                count -= 1;
            }
        }
        count
    }

    /// Shortest roadmap path from `start` to `goal`: both are joined to up to `k` nearest
    /// nodes by free motions (or to each other directly), then Dijkstra runs on the graph.
    /// `Ok(None)` when they are not connected; an error when either is in collision.
    pub fn query(&self, start: [f64; 2], goal: [f64; 2]) -> Result<Option<CSpacePath>, KinError> {
        for (name, q) in [("start", start), ("goal", goal)] {
            if !q.iter().all(|v| v.is_finite()) || self.arm.in_collision(q, &self.obstacles) {
                return Err(KinError::PlanFailed {
                    stage: "planning",
                    message: format!("{name} configuration {q:?} is not finite or in collision"),
                });
            }
        }
        let (s, g) = (self.nodes.len(), self.nodes.len() + 1);
        let mut edges: Vec<(usize, usize, f64)> = Vec::with_capacity(2 * self.edges.len() + 4 * self.settings.k + 2);
        for &(a, b, d) in &self.edges {
            edges.push((a, b, d));
            edges.push((b, a, d));
        }
        for (index, q) in [(s, start), (g, goal)] {
            for (j, d) in self.nearest(q, self.settings.k, None) {
                if self.motion_free(q, self.nodes[j])? {
                    edges.push((index, j, d));
                    edges.push((j, index, d));
                }
            }
        }
        if self.motion_free(start, goal)? {
            let d = torus_distance(start, goal);
            edges.push((s, g, d));
            edges.push((g, s, d));
        }
        let graph = Graph::from_edges(self.nodes.len() + 2, &edges)
            .map_err(|e| KinError::PlanFailed { stage: "planning", message: e.to_string() })?;
        let tree = ferrobot_plan::graph::dijkstra(&graph, s)
            .map_err(|e| KinError::PlanFailed { stage: "planning", message: e.to_string() })?;
        let Some(indices) = tree.path_to(g) else {
            return Ok(None);
        };
        let configurations: Vec<[f64; 2]> = indices
            .iter()
            .map(|&i| match i {
                i if i == s => start,
                i if i == g => goal,
                i => self.nodes[i],
            })
            .collect();
        let length_rad = configurations.windows(2).map(|w| torus_distance(w[0], w[1])).sum();
        Ok(Some(CSpacePath { configurations, length_rad }))
    }
}

/// Configurations along `path` at most `step_rad` apart on each joint, unwrapped so that
/// consecutive ones differ by less than π (for drawing and animation).
pub fn densify_path(path: &CSpacePath, step_rad: f64) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    let Some(&first) = path.configurations.first() else {
        return out;
    };
    let mut at = first;
    out.push(at);
    for w in path.configurations.windows(2) {
        let delta = [wrap_angle(w[1][0] - w[0][0]), wrap_angle(w[1][1] - w[0][1])];
        let steps = ((delta[0].abs().max(delta[1].abs()) / step_rad).ceil() as usize).max(1);
        let from = at;
        for k in 1..=steps {
            let t = k as f64 / steps as f64;
            at = [from[0] + t * delta[0], from[1] + t * delta[1]];
            out.push(at);
        }
    }
    out
}

const PANEL: f32 = 520.0;
const MARGIN: f32 = 20.0;

fn paint(r: u8, g: u8, b: u8, a: u8) -> Paint<'static> {
    let mut paint = Paint::default();
    paint.set_color_rgba8(r, g, b, a);
    paint.anti_alias = true;
    paint
}

fn line(pixmap: &mut Pixmap, points: &[(f32, f32)], paint: &Paint, width: f32) {
    let mut builder = PathBuilder::new();
    let Some(&(x, y)) = points.first() else { return };
    builder.move_to(x, y);
    for &(x, y) in &points[1..] {
        builder.line_to(x, y);
    }
    if let Some(path) = builder.finish() {
        let stroke = Stroke { width, line_cap: LineCap::Round, ..Stroke::default() };
        pixmap.stroke_path(&path, paint, &stroke, Transform::identity(), None);
    }
}

fn dot(pixmap: &mut Pixmap, (x, y): (f32, f32), radius: f32, paint: &Paint) {
    if let Some(path) = PathBuilder::from_circle(x, y, radius) {
        pixmap.fill_path(&path, paint, FillRule::Winding, Transform::identity(), None);
    }
}

/// Draws the figure as PNG: left, the C-space (q1 from −π left to π right, q2 from −π bottom
/// to π top; obstacles dark) with the roadmap's edges (light blue), nodes, and the path (red)
/// from start (green) to goal (blue); right, the workspace with the rectangles (grey), the arm
/// at intervals along the path (faded red), at start (green) and at goal (blue), and the tip's
/// trace. `map` supplies the C-space image.
pub fn draw_cspace_prm(
    map: &CSpaceMap,
    roadmap: &CSpaceRoadmap,
    path: Option<&CSpacePath>,
    start: [f64; 2],
    goal: [f64; 2],
    out: impl AsRef<Path>,
) -> Result<(), KinError> {
    let out = out.as_ref();
    let image_error = |message: String| KinError::Image { path: out.display().to_string(), message };
    let width = (2.0 * PANEL + 3.0 * MARGIN) as u32;
    let height = (PANEL + 2.0 * MARGIN) as u32;
    let mut pixmap = Pixmap::new(width, height).ok_or_else(|| image_error("image too large".into()))?;
    pixmap.fill(Color::from_rgba8(245, 245, 245, 255));

    // C-space panel.
    let origin = (MARGIN, MARGIN);
    let scale = PANEL / (2.0 * PI as f32);
    let to_c =
        |q: [f64; 2]| (origin.0 + (q[0] as f32 + PI as f32) * scale, origin.1 + (PI as f32 - q[1] as f32) * scale);
    let white = paint(255, 255, 255, 255);
    if let Some(rect) = tiny_skia::Rect::from_xywh(origin.0, origin.1, PANEL, PANEL) {
        pixmap.fill_rect(rect, &white, Transform::identity(), None);
    }
    let n = map.cells_per_axis();
    let cell = PANEL / n as f32;
    let mut dark = paint(55, 60, 80, 255);
    dark.anti_alias = false;
    for i2 in 0..n {
        for i1 in 0..n {
            if map.is_occupied_cell(i1, i2) {
                let x = origin.0 + i1 as f32 * cell;
                let y = origin.1 + PANEL - (i2 + 1) as f32 * cell;
                if let Some(rect) = tiny_skia::Rect::from_xywh(x, y, cell + 0.5, cell + 0.5) {
                    pixmap.fill_rect(rect, &dark, Transform::identity(), None);
                }
            }
        }
    }
    let axis = paint(190, 190, 190, 255);
    line(&mut pixmap, &[to_c([0.0, -PI]), to_c([0.0, PI])], &axis, 1.0);
    line(&mut pixmap, &[to_c([-PI, 0.0]), to_c([PI, 0.0])], &axis, 1.0);
    // Edges that cross the ±π seam are drawn twice, once from each end, and clipped.
    let mut clip = tiny_skia::Mask::new(width, height).ok_or_else(|| image_error("mask".into()))?;
    if let Some(rect) = tiny_skia::Rect::from_xywh(origin.0, origin.1, PANEL, PANEL) {
        clip.fill_path(&PathBuilder::from_rect(rect), FillRule::Winding, false, Transform::identity());
    }
    let seam_line = |pixmap: &mut Pixmap, a: [f64; 2], b: [f64; 2], paint: &Paint, width: f32| {
        let delta = [wrap_angle(b[0] - a[0]), wrap_angle(b[1] - a[1])];
        let far_a = [a[0] + delta[0], a[1] + delta[1]];
        let far_b = [b[0] - delta[0], b[1] - delta[1]];
        for (p, q) in [(a, far_a), (far_b, b)] {
            let (p, q) = (to_c(p), to_c(q));
            let mut builder = PathBuilder::new();
            builder.move_to(p.0, p.1);
            builder.line_to(q.0, q.1);
            if let Some(path) = builder.finish() {
                let stroke = Stroke { width, line_cap: LineCap::Round, ..Stroke::default() };
                pixmap.stroke_path(&path, paint, &stroke, Transform::identity(), Some(&clip));
            }
        }
    };
    let edge_paint = paint(120, 160, 230, 150);
    for &(a, b, _) in roadmap.edges() {
        seam_line(&mut pixmap, roadmap.nodes()[a], roadmap.nodes()[b], &edge_paint, 1.0);
    }
    let node_paint = paint(40, 90, 200, 255);
    for &q in roadmap.nodes() {
        dot(&mut pixmap, to_c(q), 1.8, &node_paint);
    }
    let red = paint(220, 40, 40, 255);
    if let Some(path) = path {
        for w in path.configurations.windows(2) {
            seam_line(&mut pixmap, w[0], w[1], &red, 3.0);
        }
    }
    let green = paint(30, 160, 60, 255);
    let blue = paint(30, 80, 220, 255);
    dot(&mut pixmap, to_c(start), 6.0, &green);
    dot(&mut pixmap, to_c(goal), 6.0, &blue);

    // Workspace panel.
    let arm = roadmap.arm();
    let reach = (arm.link_lengths_m[0] + arm.link_lengths_m[1]) * 1.1;
    let w_origin = (2.0 * MARGIN + PANEL, MARGIN);
    let w_scale = PANEL / (2.0 * reach as f32);
    let to_w =
        |p: [f64; 2]| (w_origin.0 + (p[0] + reach) as f32 * w_scale, w_origin.1 + (reach - p[1]) as f32 * w_scale);
    if let Some(rect) = tiny_skia::Rect::from_xywh(w_origin.0, w_origin.1, PANEL, PANEL) {
        pixmap.fill_rect(rect, &white, Transform::identity(), None);
    }
    line(&mut pixmap, &[to_w([-reach, 0.0]), to_w([reach, 0.0])], &axis, 1.0);
    line(&mut pixmap, &[to_w([0.0, -reach]), to_w([0.0, reach])], &axis, 1.0);
    let circle = paint(215, 215, 215, 255);
    let reach_path = PathBuilder::from_circle(to_w([0.0, 0.0]).0, to_w([0.0, 0.0]).1, (reach / 1.1) as f32 * w_scale);
    if let Some(circle_path) = reach_path {
        let stroke = Stroke { width: 1.0, ..Stroke::default() };
        pixmap.stroke_path(&circle_path, &circle, &stroke, Transform::identity(), None);
    }
    let grey = paint(110, 110, 120, 255);
    for r in roadmap.obstacles() {
        let (x0, y0) = to_w([r.x_min, r.y_max]);
        let (x1, y1) = to_w([r.x_max, r.y_min]);
        if let Some(rect) = tiny_skia::Rect::from_ltrb(x0, y0, x1, y1) {
            pixmap.fill_rect(rect, &grey, Transform::identity(), None);
        }
    }
    let arm_width = (2.0 * arm.link_radius_m as f32 * w_scale).max(3.0);
    let draw_arm = |pixmap: &mut Pixmap, q: [f64; 2], paint: &Paint, width: f32| {
        let points = arm.points(q);
        let screen: Vec<(f32, f32)> = points.iter().map(|&p| to_w(p)).collect();
        line(pixmap, &screen, paint, width);
        for &p in &screen[..2] {
            dot(pixmap, p, width * 0.6, paint);
        }
    };
    if let Some(path) = path {
        let dense = densify_path(path, 0.01);
        let ghost = paint(220, 60, 60, 70);
        let frames = 14;
        for f in 1..frames {
            let q = dense[f * (dense.len() - 1) / frames];
            draw_arm(&mut pixmap, q, &ghost, arm_width);
        }
        let trace: Vec<(f32, f32)> = dense.iter().map(|&q| to_w(arm.points(q)[2])).collect();
        line(&mut pixmap, &trace, &red, 2.0);
    }
    draw_arm(&mut pixmap, start, &green, arm_width);
    draw_arm(&mut pixmap, goal, &blue, arm_width);
    dot(&mut pixmap, to_w([0.0, 0.0]), 5.0, &paint(20, 20, 20, 255));

    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| KinError::Io { path: parent.display().to_string(), message: e.to_string() })?;
    }
    pixmap.save_png(out).map_err(|e| image_error(e.to_string()))
}
