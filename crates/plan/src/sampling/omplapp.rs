use super::{DEFAULT_RESOLUTION, PlanError, Problem, Se2Space};
use ferrobot_core::Pose2;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A triangle in the plane (m).
pub type Triangle2 = [[f64; 2]; 3];

/// One of omplapp's planar rigid-body problems (`resources/2D/*.cfg` with COLLADA meshes).
///
/// The `.cfg` names a robot mesh and a world mesh, the start and goal poses and the position
/// bounds. Both meshes are read with their node transforms and turned Y-up as Assimp (omplapp's
/// loader) does, projected onto the x–y plane (the meshes are extruded outlines, so the
/// projection is their footprint) and kept as triangles.
/// As in omplapp, the robot is first moved so that the mean of its vertices is at the origin;
/// a pose (x, y, θ) then rotates it by θ and moves it to (x, y). A pose is valid iff it lies
/// within the bounds and no robot triangle overlaps a world triangle (touching counts).
#[derive(Debug, Clone)]
pub struct OmplAppProblem {
    name: String,
    robot: Arc<Vec<Triangle2>>,
    world: Arc<WorldIndex>,
    start: Pose2,
    goal: Pose2,
    bounds: [f64; 4],
    time_limit_s: Option<f64>,
    run_count: Option<usize>,
}

impl OmplAppProblem {
    /// Reads a `.cfg` and the meshes it names (paths relative to the `.cfg`).
    pub fn load(cfg: &Path) -> Result<Self, PlanError> {
        let text = std::fs::read_to_string(cfg)
            .map_err(|source| PlanError::Io { path: cfg.to_path_buf(), source: Arc::new(source) })?;
        let err = |line: usize, reason: String| PlanError::Parse { path: cfg.to_path_buf(), line, reason };
        let mut section = String::new();
        let mut values: HashMap<String, (usize, String)> = HashMap::new();
        for (index, raw) in text.lines().enumerate() {
            let line = raw.split(['#', ';']).next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
                section = name.trim().to_string();
                continue;
            }
            let Some((key, value)) = line.split_once('=') else {
                return Err(err(index + 1, format!("expected `key = value`, got `{line}`")));
            };
            values.insert(format!("{section}.{}", key.trim()), (index + 1, value.trim().to_string()));
        }
        let text_of = |key: &str| -> Result<(usize, String), PlanError> {
            values
                .get(&format!("problem.{key}"))
                .cloned()
                .ok_or_else(|| err(0, format!("missing `{key}` in [problem]")))
        };
        let number = |key: &str| -> Result<f64, PlanError> {
            let (line, value) = text_of(key)?;
            value
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(line, format!("`{key}` = `{value}` is not a finite number")))
        };
        let pose = |prefix: &str| -> Result<Pose2, PlanError> {
            Ok(Pose2 {
                x: number(&format!("{prefix}.x"))?,
                y: number(&format!("{prefix}.y"))?,
                theta: number(&format!("{prefix}.theta"))?,
            })
        };
        // Numbers first: a typo there is reported without reading any mesh.
        let (start, goal) = (pose("start")?, pose("goal")?);
        let bounds =
            [number("volume.min.x")?, number("volume.max.x")?, number("volume.min.y")?, number("volume.max.y")?];
        let dir = cfg.parent().unwrap_or(Path::new("."));
        let robot_mesh = load_collada(&dir.join(text_of("robot")?.1))?;
        let world_mesh = load_collada(&dir.join(text_of("world")?.1))?;
        if robot_mesh.triangles.is_empty() || world_mesh.triangles.is_empty() {
            return Err(err(0, "the robot or world mesh has no triangles".into()));
        }
        let center = robot_mesh.vertex_mean;
        let robot: Vec<Triangle2> =
            robot_mesh.triangles.iter().filter_map(|t| footprint(t, [center[0], center[1]])).collect();
        let world: Vec<Triangle2> = world_mesh.triangles.iter().filter_map(|t| footprint(t, [0.0, 0.0])).collect();
        let reach = robot.iter().flatten().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max);
        let benchmark = |key: &str| values.get(&format!("benchmark.{key}")).map(|(_, v)| v.clone());
        Ok(Self {
            name: values.get("problem.name").map_or_else(|| cfg.display().to_string(), |(_, v)| v.clone()),
            world: Arc::new(WorldIndex::new(world, reach.max(1e-3))),
            robot: Arc::new(robot),
            start,
            goal,
            bounds,
            time_limit_s: benchmark("time_limit").and_then(|v| v.parse().ok()),
            run_count: benchmark("run_count").and_then(|v| v.parse().ok()),
        })
    }

    /// The problem's name (`[problem] name`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The start pose.
    pub fn start(&self) -> Pose2 {
        self.start
    }

    /// The goal pose.
    pub fn goal(&self) -> Pose2 {
        self.goal
    }

    /// `[min_x, max_x, min_y, max_y]` of the positions (m).
    pub fn bounds(&self) -> [f64; 4] {
        self.bounds
    }

    /// `[benchmark] time_limit` (s), if given.
    pub fn time_limit_s(&self) -> Option<f64> {
        self.time_limit_s
    }

    /// `[benchmark] run_count`, if given.
    pub fn run_count(&self) -> Option<usize> {
        self.run_count
    }

    /// The robot's footprint triangles, centred (m).
    pub fn robot_triangles(&self) -> &[Triangle2] {
        &self.robot
    }

    /// The world's footprint triangles (m).
    pub fn world_triangles(&self) -> &[Triangle2] {
        &self.world.triangles
    }

    /// Whether the robot at `pose` is inside the bounds and overlaps no world triangle.
    pub fn is_valid(&self, pose: &Pose2) -> bool {
        pose_valid(&self.robot, &self.world, self.bounds, pose)
    }

    /// The query as a [`Problem`] in SE(2) at OMPL's default resolution (1 % of the extent).
    pub fn problem(&self) -> Result<Problem<Se2Space>, PlanError> {
        self.problem_at(DEFAULT_RESOLUTION)
    }

    /// The query with motions checked every `resolution` × the space's maximum extent.
    pub fn problem_at(&self, resolution: f64) -> Result<Problem<Se2Space>, PlanError> {
        let [x0, x1, y0, y1] = self.bounds;
        let space = Se2Space::new(x0, x1, y0, y1)?;
        let (robot, world, bounds) = (Arc::clone(&self.robot), Arc::clone(&self.world), self.bounds);
        Problem::new(space, self.start, self.goal, resolution, move |p: &Pose2| pose_valid(&robot, &world, bounds, p))
    }

    /// Reads a stored omplapp solution (`*.path`: one `x y theta` per line).
    pub fn load_path(path: &Path) -> Result<Vec<Pose2>, PlanError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| PlanError::Io { path: path.to_path_buf(), source: Arc::new(source) })?;
        let mut out = Vec::new();
        for (index, line) in text.lines().enumerate() {
            let fields: Vec<f64> = line.split_whitespace().filter_map(|f| f.parse().ok()).collect();
            match fields.as_slice() {
                [] if line.trim().is_empty() => {}
                [x, y, theta] => out.push(Pose2 { x: *x, y: *y, theta: *theta }),
                _ => {
                    return Err(PlanError::Parse {
                        path: path.to_path_buf(),
                        line: index + 1,
                        reason: format!("expected `x y theta`, got `{line}`"),
                    });
                }
            }
        }
        Ok(out)
    }
}

/// The x–y projection of a 3-D triangle shifted by `-shift`, or `None` when it projects to a
/// line (vertical faces add nothing the extruded outline's caps do not cover).
fn footprint(t: &[[f64; 3]; 3], shift: [f64; 2]) -> Option<Triangle2> {
    let p = t.map(|v| [v[0] - shift[0], v[1] - shift[1]]);
    let area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
    (area.abs() > 1e-12).then_some(p)
}

fn pose_valid(robot: &[Triangle2], world: &WorldIndex, bounds: [f64; 4], pose: &Pose2) -> bool {
    if !(pose.x >= bounds[0] && pose.x < bounds[1] && pose.y >= bounds[2] && pose.y < bounds[3]) {
        return false;
    }
    let (s, c) = pose.theta.sin_cos();
    let place = |p: [f64; 2]| [c * p[0] - s * p[1] + pose.x, s * p[0] + c * p[1] + pose.y];
    let placed: Vec<Triangle2> = robot.iter().map(|t| t.map(place)).collect();
    let (lo, hi) = aabb(placed.iter().flatten());
    world.candidates(lo, hi, |w| placed.iter().any(|r| triangles_overlap(r, w)))
}

fn aabb<'a>(points: impl Iterator<Item = &'a [f64; 2]>) -> ([f64; 2], [f64; 2]) {
    points.fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), p| {
        ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])])
    })
}

/// Whether two closed triangles overlap: separating-axis test on their six edge normals.
pub(crate) fn triangles_overlap(a: &Triangle2, b: &Triangle2) -> bool {
    for tri in [a, b] {
        for i in 0..3 {
            let (p, q) = (tri[i], tri[(i + 1) % 3]);
            let axis = [q[1] - p[1], p[0] - q[0]];
            let project = |t: &Triangle2| {
                t.iter()
                    .map(|v| v[0] * axis[0] + v[1] * axis[1])
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| (lo.min(d), hi.max(d)))
            };
            let (a0, a1) = project(a);
            let (b0, b1) = project(b);
            if a1 < b0 || b1 < a0 {
                return false;
            }
        }
    }
    true
}

/// World triangles bucketed in a uniform grid by their bounding boxes.
#[derive(Debug)]
struct WorldIndex {
    triangles: Vec<Triangle2>,
    boxes: Vec<([f64; 2], [f64; 2])>,
    origin: [f64; 2],
    cell: f64,
    size: [usize; 2],
    cells: Vec<Vec<usize>>,
}

impl WorldIndex {
    fn new(triangles: Vec<Triangle2>, cell: f64) -> Self {
        let boxes: Vec<_> = triangles.iter().map(|t| aabb(t.iter())).collect();
        let (lo, hi) = aabb(triangles.iter().flatten());
        // At most 1024 buckets a side whatever the meshes' scale: a world 1e9 m wide bucketed by
        // a 1 m robot would otherwise ask for 1e18 buckets. Non-finite extents get one bucket.
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let cell = if extent.is_finite() { cell.max(extent / 1024.0) } else { f64::INFINITY };
        let size =
            [(((hi[0] - lo[0]) / cell).ceil() as usize).max(1), (((hi[1] - lo[1]) / cell).ceil() as usize).max(1)];
        let mut index = Self { triangles, boxes, origin: lo, cell, size, cells: vec![Vec::new(); size[0] * size[1]] };
        for i in 0..index.boxes.len() {
            let (b0, b1) = index.boxes[i];
            let ([i0, j0], [i1, j1]) = (index.cell_of(b0), index.cell_of(b1));
            for j in j0..=j1 {
                for k in i0..=i1 {
                    index.cells[j * size[0] + k].push(i);
                }
            }
        }
        index
    }

    fn cell_of(&self, p: [f64; 2]) -> [usize; 2] {
        let f = |v: f64, o: f64, n: usize| (((v - o) / self.cell).floor().max(0.0) as usize).min(n - 1);
        [f(p[0], self.origin[0], self.size[0]), f(p[1], self.origin[1], self.size[1])]
    }

    /// `true` when no triangle whose box meets `[lo, hi]` makes `hit` true.
    fn candidates(&self, lo: [f64; 2], hi: [f64; 2], hit: impl Fn(&Triangle2) -> bool) -> bool {
        let ([i0, j0], [i1, j1]) = (self.cell_of(lo), self.cell_of(hi));
        for j in j0..=j1 {
            for k in i0..=i1 {
                for &t in &self.cells[j * self.size[0] + k] {
                    let (b0, b1) = self.boxes[t];
                    if b0[0] <= hi[0] && lo[0] <= b1[0] && b0[1] <= hi[1] && lo[1] <= b1[1] && hit(&self.triangles[t]) {
                        return false;
                    }
                }
            }
        }
        true
    }
}

/// Triangles of a COLLADA file in scene coordinates, and the mean of its mesh vertices.
struct ColladaMesh {
    triangles: Vec<[[f64; 3]; 3]>,
    vertex_mean: [f64; 3],
}

type Mat4 = [[f64; 4]; 4];

fn mat_mul(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut m = [[0.0; 4]; 4];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = (0..4).map(|k| a[r][k] * b[k][c]).sum();
        }
    }
    m
}

fn apply(m: &Mat4, p: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|r| m[r][0] * p[0] + m[r][1] * p[1] + m[r][2] * p[2] + m[r][3])
}

const IDENTITY: Mat4 = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];

/// Reads the `<triangles>` and `<polylist>`/`<polygons>` (fan-triangulated) of every
/// `<instance_geometry>` in the visual scene, through the nodes' `<matrix>`, `<translate>`,
/// `<rotate>` and `<scale>` transforms. Lines and points are ignored.
fn load_collada(path: &Path) -> Result<ColladaMesh, PlanError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| PlanError::Io { path: path.to_path_buf(), source: Arc::new(source) })?;
    let err = |node: Option<roxmltree::Node>, reason: String| PlanError::Parse {
        path: PathBuf::from(path),
        line: node.map_or(0, |n| n.document().text_pos_at(n.range().start).row as usize),
        reason,
    };
    let doc = roxmltree::Document::parse(&text).map_err(|e| err(None, format!("not XML: {e}")))?;
    let numbers = |node: roxmltree::Node| -> Result<Vec<f64>, PlanError> {
        node.text()
            .unwrap_or("")
            .split_whitespace()
            .map(|v| v.parse::<f64>().map_err(|e| err(Some(node), format!("`{v}`: {e}"))))
            .collect()
    };
    let by_id: HashMap<&str, roxmltree::Node> =
        doc.descendants().filter_map(|n| n.attribute("id").map(|id| (id, n))).collect();
    let lookup = |node: roxmltree::Node, url: &str| -> Result<roxmltree::Node, PlanError> {
        let id = url.strip_prefix('#').unwrap_or(url);
        by_id.get(id).copied().ok_or_else(|| err(Some(node), format!("reference `{url}` names no element")))
    };

    let mut mesh = ColladaMesh { triangles: Vec::new(), vertex_mean: [0.0; 3] };
    let mut vertex_sum = [0.0; 3];
    let mut vertex_count = 0usize;
    // Assimp, which omplapp loads meshes with, turns every scene Y-up: a Z_UP file's (x, y, z)
    // becomes (x, z, −y), so omplapp's planar x–y is the file's x–z. Do the same.
    let up = doc.descendants().find(|n| n.tag_name().name() == "up_axis").and_then(|n| n.text()).unwrap_or("Y_UP");
    let root = match up.trim() {
        "Z_UP" => [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]],
        "X_UP" => [[0.0, -1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]],
        _ => IDENTITY,
    };
    let mut stack: Vec<(roxmltree::Node, Mat4)> = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "visual_scene")
        .flat_map(|scene| scene.children().filter(|c| c.tag_name().name() == "node"))
        .map(|n| (n, root))
        .collect();
    stack.reverse();
    while let Some((node, parent)) = stack.pop() {
        let mut transform = parent;
        for element in node.children().filter(|c| c.is_element()) {
            let v = || numbers(element);
            let local = match element.tag_name().name() {
                "matrix" => {
                    let m = v()?;
                    if m.len() != 16 {
                        return Err(err(Some(element), format!("<matrix> has {} numbers, not 16", m.len())));
                    }
                    std::array::from_fn(|r| std::array::from_fn(|c| m[4 * r + c]))
                }
                "translate" => match v()?.as_slice() {
                    [x, y, z] => [[1.0, 0.0, 0.0, *x], [0.0, 1.0, 0.0, *y], [0.0, 0.0, 1.0, *z], [0.0, 0.0, 0.0, 1.0]],
                    _ => return Err(err(Some(element), "<translate> needs 3 numbers".into())),
                },
                "scale" => match v()?.as_slice() {
                    [x, y, z] => [[*x, 0.0, 0.0, 0.0], [0.0, *y, 0.0, 0.0], [0.0, 0.0, *z, 0.0], [0.0, 0.0, 0.0, 1.0]],
                    _ => return Err(err(Some(element), "<scale> needs 3 numbers".into())),
                },
                "rotate" => match v()?.as_slice() {
                    [x, y, z, degrees] => rotation(*x, *y, *z, degrees.to_radians()),
                    _ => return Err(err(Some(element), "<rotate> needs 4 numbers".into())),
                },
                _ => continue,
            };
            transform = mat_mul(&transform, &local);
        }
        for element in node.children().filter(|c| c.is_element()) {
            match element.tag_name().name() {
                "node" => stack.push((element, transform)),
                "instance_geometry" => {
                    let url = element.attribute("url").unwrap_or("");
                    let geometry = lookup(element, url)?;
                    let Some(m) = child(geometry, "mesh") else { continue };
                    // POSITION source of each <vertices>.
                    let mut positions: HashMap<&str, Vec<[f64; 3]>> = HashMap::new();
                    for vertices in m.children().filter(|c| c.tag_name().name() == "vertices") {
                        let input = vertices
                            .children()
                            .find(|c| c.tag_name().name() == "input" && c.attribute("semantic") == Some("POSITION"))
                            .ok_or_else(|| err(Some(vertices), "<vertices> without a POSITION input".into()))?;
                        let source = lookup(input, input.attribute("source").unwrap_or(""))?;
                        let array = child(source, "float_array")
                            .ok_or_else(|| err(Some(source), "<source> without <float_array>".into()))?;
                        let values = numbers(array)?;
                        let points: Vec<[f64; 3]> =
                            values.chunks_exact(3).map(|c| apply(&transform, [c[0], c[1], c[2]])).collect();
                        for p in &points {
                            for k in 0..3 {
                                vertex_sum[k] += p[k];
                            }
                        }
                        vertex_count += points.len();
                        positions.insert(vertices.attribute("id").unwrap_or(""), points);
                    }
                    for primitive in m.children().filter(|c| c.is_element()) {
                        let kind = primitive.tag_name().name();
                        if !matches!(kind, "triangles" | "polylist" | "polygons") {
                            continue;
                        }
                        let inputs: Vec<roxmltree::Node> =
                            primitive.children().filter(|c| c.tag_name().name() == "input").collect();
                        let stride = inputs
                            .iter()
                            .filter_map(|i| i.attribute("offset").and_then(|o| o.parse::<usize>().ok()))
                            .max()
                            .map_or(1, |o| o.saturating_add(1));
                        let vertex_input = inputs
                            .iter()
                            .find(|i| i.attribute("semantic") == Some("VERTEX"))
                            .ok_or_else(|| err(Some(primitive), format!("<{kind}> without a VERTEX input")))?;
                        let offset = vertex_input.attribute("offset").and_then(|o| o.parse().ok()).unwrap_or(0);
                        let id = vertex_input.attribute("source").unwrap_or("").trim_start_matches('#');
                        let points = positions
                            .get(id)
                            .ok_or_else(|| err(Some(primitive), format!("VERTEX source `{id}` is not this mesh's")))?;
                        let vcount: Option<Vec<usize>> = child(primitive, "vcount")
                            .map(|v| numbers(v).map(|n| n.into_iter().map(|x| x as usize).collect()))
                            .transpose()?;
                        for p in primitive.children().filter(|c| c.tag_name().name() == "p") {
                            let indices: Vec<usize> =
                                numbers(p)?.chunks_exact(stride).map(|c| c[offset] as usize).collect();
                            let corner = |i: usize| -> Result<[f64; 3], PlanError> {
                                points.get(i).copied().ok_or_else(|| {
                                    err(Some(p), format!("vertex index {i} is out of range ({})", points.len()))
                                })
                            };
                            // Polygon sizes: all 3 for triangles, <vcount> for polylists, the whole
                            // <p> for each <polygons> entry.
                            let sizes = match (kind, &vcount) {
                                ("triangles", _) => vec![3; indices.len() / 3],
                                ("polylist", Some(v)) => v.clone(),
                                _ => vec![indices.len()],
                            };
                            let mut at = 0;
                            for n in sizes {
                                // `at ≤ len` holds, so this can't overflow as `at + n` could.
                                if n > indices.len() - at {
                                    return Err(err(Some(p), "fewer indices than the polygon sizes need".into()));
                                }
                                for k in 1..n.saturating_sub(1) {
                                    mesh.triangles.push([
                                        corner(indices[at])?,
                                        corner(indices[at + k])?,
                                        corner(indices[at + k + 1])?,
                                    ]);
                                }
                                at += n;
                            }
                        }
                    }
                }
                _ => {}
            }
        }
    }
    if vertex_count > 0 {
        mesh.vertex_mean = vertex_sum.map(|s| s / vertex_count as f64);
    }
    Ok(mesh)
}

/// The first child element of `node` named `name`.
fn child<'a, 'input>(node: roxmltree::Node<'a, 'input>, name: &str) -> Option<roxmltree::Node<'a, 'input>> {
    node.children().find(|c| c.tag_name().name() == name)
}

/// Rotation by `angle` (rad) about the axis (x, y, z), as a 4×4 matrix.
fn rotation(x: f64, y: f64, z: f64, angle: f64) -> Mat4 {
    let n = (x * x + y * y + z * z).sqrt();
    if n == 0.0 {
        return IDENTITY;
    }
    let (x, y, z) = (x / n, y / n, z / n);
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    [
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y, 0.0],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x, 0.0],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_overlap_cases() {
        let a: Triangle2 = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(triangles_overlap(&a, &[[0.2, 0.2], [2.0, 0.2], [0.2, 2.0]]));
        assert!(!triangles_overlap(&a, &[[0.6, 0.6], [2.0, 0.6], [0.6, 2.0]]));
        // Touching along the hypotenuse counts.
        assert!(triangles_overlap(&a, &[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]));
        // One inside the other.
        assert!(triangles_overlap(&a, &[[0.1, 0.1], [0.2, 0.1], [0.1, 0.2]]));
    }

    #[test]
    fn rotation_turns_x_into_y() {
        let m = rotation(0.0, 0.0, 1.0, std::f64::consts::FRAC_PI_2);
        let p = apply(&m, [1.0, 0.0, 0.0]);
        assert!((p[0]).abs() < 1e-15 && (p[1] - 1.0).abs() < 1e-15);
    }
}
