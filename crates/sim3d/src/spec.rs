//! The arm world's YAML format, in the style of the 2-D simulator's scenarios: every field
//! checked, unknown keys refused, and every error located by file, line and field path.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Result, Sim3dError};

/// Paper's density (kg/m³): a book's mass is its volume times this unless the file says otherwise.
/// Coated and uncoated book papers range 0.6–1.2 g/cm³; a bound book with its air gaps sits low.
pub const PAPER_DENSITY_KG_M3: f64 = 700.0;

/// The bundled default world (the capstone's table and bookshelf).
pub const BOOKSHELF_YAML: &str = include_str!("../worlds/bookshelf.yaml");

/// A checked arm world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// The world's name.
    pub name: String,
    /// Physics settings.
    #[serde(default)]
    pub physics: PhysicsSpec,
    /// The arm.
    pub arm: ArmSpec,
    /// Its gripper.
    #[serde(default)]
    pub gripper: GripperSpec,
    /// The table in front of the arm.
    pub table: TableSpec,
    /// The bookcase beside it.
    pub shelf: ShelfSpec,
    /// Books, boxes and cylinders.
    #[serde(default)]
    pub objects: Vec<ObjectSpec>,
    /// Domain randomization, drawn from the run's seed.
    #[serde(default)]
    pub randomize: RandomizeSpec,
}

/// Physics settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsSpec {
    /// Step (s): also the control period (0.002 s = 500 Hz).
    pub dt_s: f64,
    /// Solver iterations per step.
    pub solver_iterations: usize,
    /// Gravity (m/s², pointing down −z).
    pub gravity_mps2: f64,
}

impl Default for PhysicsSpec {
    fn default() -> Self {
        PhysicsSpec { dt_s: 0.002, solver_iterations: 8, gravity_mps2: 9.81 }
    }
}

/// The arm: a URDF and where its base stands.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// `ur5` (the bundled UR5) or a URDF file's path (relative to the world file).
    #[serde(default = "default_urdf")]
    pub urdf: String,
    /// Base position in the world (m).
    pub base_xyz: [f64; 3],
    /// Base yaw (rad).
    #[serde(default)]
    pub base_yaw: f64,
    /// Joint values at the start (rad).
    pub home: [f64; 6],
}

fn default_urdf() -> String {
    "ur5".into()
}

/// A parallel-jaw gripper: two prismatic fingers with friction pads, a finger-force sensor,
/// and a wrist force/torque sensor between it and the flange.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GripperSpec {
    /// Largest opening between the pads (m).
    pub stroke_m: f64,
    /// Largest grip force (N per finger).
    pub max_force_n: f64,
    /// Friction coefficient of the pads.
    pub pad_friction: f64,
    /// Mass of the palm (kg; each finger adds 5 % of it).
    pub mass_kg: f64,
    /// Pad length along the approach axis (m).
    pub pad_length_m: f64,
}

impl Default for GripperSpec {
    fn default() -> Self {
        GripperSpec { stroke_m: 0.16, max_force_n: 100.0, pad_friction: 1.0, mass_kg: 0.9, pad_length_m: 0.06 }
    }
}

/// The table: a solid block from the floor to its top.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSpec {
    /// Centre of the top (x, y; m).
    pub center_xy: [f64; 2],
    /// Size of the top (x, y; m).
    pub size_m: [f64; 2],
    /// Height of the top above the floor (m).
    pub height_m: f64,
    /// Friction coefficient of the top.
    #[serde(default = "default_friction")]
    pub friction: f64,
}

fn default_friction() -> f64 {
    0.5
}

/// A bookcase: two sides, a back and boards, its open front facing −y (towards the arm).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShelfSpec {
    /// Centre of its footprint (x, y; m).
    pub center_xy: [f64; 2],
    /// Width along x (m).
    pub width_m: f64,
    /// Depth along y (m).
    pub depth_m: f64,
    /// Height of each board's top surface above the floor, bottom first (m).
    pub levels_m: Vec<f64>,
    /// Board and panel thickness (m).
    #[serde(default = "default_board")]
    pub board_m: f64,
    /// Friction coefficient of the boards.
    #[serde(default = "default_friction")]
    pub friction: f64,
}

fn default_board() -> f64 {
    0.02
}

/// What an object is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectKind {
    /// A book: `size_m` is thickness, width, height.
    Book,
    /// A box: `size_m` is its x, y, z extent.
    Box,
    /// An upright cylinder: `size_m` is diameter, diameter, height.
    Cylinder,
}

impl ObjectKind {
    /// The type word people use for it (`book`, `box`, `cylinder`).
    pub fn word(self) -> &'static str {
        match self {
            ObjectKind::Book => "book",
            ObjectKind::Box => "box",
            ObjectKind::Cylinder => "cylinder",
        }
    }
}

/// Where an object starts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawPlacement", into = "RawPlacement")]
pub enum Placement {
    /// Lying on the table at (x, y) with a yaw (rad).
    Table {
        /// Position of its centre (m).
        xy: [f64; 2],
        /// Rotation about z (rad).
        yaw: f64,
    },
    /// Standing spine-out on shelf `level` (0 = bottom), its centre `x` along the shelf.
    Shelf {
        /// Board index, bottom first.
        level: usize,
        /// World x of its centre (m).
        x: f64,
    },
}

/// `on: { table: { xy: [x, y], yaw: a } }` or `on: { shelf: { level: n, x: x } }`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlacement {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    table: Option<RawTable>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    shelf: Option<RawShelf>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTable {
    xy: [f64; 2],
    #[serde(default)]
    yaw: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShelf {
    level: usize,
    x: f64,
}

impl TryFrom<RawPlacement> for Placement {
    type Error = String;
    fn try_from(raw: RawPlacement) -> std::result::Result<Self, String> {
        match (raw.table, raw.shelf) {
            (Some(t), None) => Ok(Placement::Table { xy: t.xy, yaw: t.yaw }),
            (None, Some(s)) => Ok(Placement::Shelf { level: s.level, x: s.x }),
            _ => Err("give exactly one of `table: { xy, yaw }` or `shelf: { level, x }`".into()),
        }
    }
}

impl From<Placement> for RawPlacement {
    fn from(p: Placement) -> Self {
        match p {
            Placement::Table { xy, yaw } => RawPlacement { table: Some(RawTable { xy, yaw }), shelf: None },
            Placement::Shelf { level, x } => RawPlacement { table: None, shelf: Some(RawShelf { level, x }) },
        }
    }
}

/// A book, box or cylinder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Unique name ("red book").
    pub name: String,
    /// What it is.
    pub kind: ObjectKind,
    /// Extents (m): see [`ObjectKind`].
    pub size_m: [f64; 3],
    /// Mass (kg); books default to volume × paper density, others to 500 kg/m³.
    #[serde(default)]
    pub mass_kg: Option<f64>,
    /// Colour name or `#rrggbb`.
    #[serde(default = "default_colour")]
    pub colour: String,
    /// A book's title (what its spine says).
    #[serde(default)]
    pub title: Option<String>,
    /// Friction coefficient of its surface.
    #[serde(default = "default_object_friction")]
    pub friction: f64,
    /// Where it starts.
    pub on: Placement,
}

fn default_colour() -> String {
    "grey".into()
}

fn default_object_friction() -> f64 {
    0.6
}

/// Domain randomization: each value is drawn per run from the seed.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomizeSpec {
    /// Relative spread of every friction coefficient (0.1 = ±10 %).
    pub friction: f64,
    /// Relative spread of every object's mass.
    pub mass: f64,
    /// Spread of every table object's position (m, each axis).
    pub position_m: f64,
}

impl ObjectSpec {
    /// Its mass (kg): given, or from its volume.
    pub fn mass(&self) -> f64 {
        let [a, b, c] = self.size_m;
        match (self.mass_kg, self.kind) {
            (Some(m), _) => m,
            (None, ObjectKind::Book) => a * b * c * PAPER_DENSITY_KG_M3,
            (None, ObjectKind::Box) => a * b * c * 500.0,
            (None, ObjectKind::Cylinder) => std::f64::consts::PI * (a / 2.0) * (b / 2.0) * c * 500.0,
        }
    }

    /// Half extents of its box in its own frame (x, y, z; m) as it stands in the world: a book
    /// lying on the table has its thickness up, one standing on a shelf its height up.
    pub fn half_extents(&self) -> [f64; 3] {
        let [a, b, c] = self.size_m;
        match (self.kind, &self.on) {
            (ObjectKind::Book, Placement::Table { .. }) => [b / 2.0, c / 2.0, a / 2.0],
            (ObjectKind::Book, Placement::Shelf { .. }) => [a / 2.0, b / 2.0, c / 2.0],
            _ => [a / 2.0, b / 2.0, c / 2.0],
        }
    }
}

/// Reads a world file.
pub fn load_world_spec(path: impl AsRef<Path>) -> Result<WorldSpec> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|reason| Sim3dError::Io { path: path.to_path_buf(), reason })?;
    parse_world_spec(&text, path)
}

/// Parses and checks world text; `path` names it in errors.
pub fn parse_world_spec(text: &str, path: &Path) -> Result<WorldSpec> {
    let spec: WorldSpec = serde_norway::from_str(text).map_err(|e| {
        let located = ferrobot_core::yaml::split_error(&e, "world");
        Sim3dError::World {
            path: path.to_path_buf(),
            line: located.line,
            column: located.column,
            field: located.field,
            message: located.message,
        }
    })?;
    check(&spec).map_err(|(field, message)| {
        let (line, column) = ferrobot_core::yaml::locate(text, &field);
        Sim3dError::World { path: path.to_path_buf(), line, column, field, message }
    })?;
    Ok(spec)
}

/// The bundled bookshelf world.
pub fn bookshelf() -> WorldSpec {
    // The bundled file is checked by a test; a failure here is a build defect, not input.
    parse_world_spec(BOOKSHELF_YAML, &PathBuf::from("worlds/bookshelf.yaml")).unwrap_or_else(|e| panic!("{e}"))
}

type Check = std::result::Result<(), (String, String)>;

fn positive(field: &str, v: f64) -> Check {
    if v.is_finite() && v > 0.0 { Ok(()) } else { Err((field.into(), format!("must be a positive number, found {v}"))) }
}

fn in_range(field: &str, v: f64, lo: f64, hi: f64) -> Check {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err((field.into(), format!("must be between {lo} and {hi}, found {v}")))
    }
}

fn finite(field: &str, values: &[f64]) -> Check {
    match values.iter().find(|v| !v.is_finite()) {
        Some(v) => Err((field.into(), format!("must be finite, found {v}"))),
        None => Ok(()),
    }
}

fn check(spec: &WorldSpec) -> Check {
    in_range("physics.dt_s", spec.physics.dt_s, 1e-4, 0.02)?;
    if !(1..=100).contains(&spec.physics.solver_iterations) {
        return Err((
            "physics.solver_iterations".into(),
            format!("must be 1–100, found {}", spec.physics.solver_iterations),
        ));
    }
    in_range("physics.gravity_mps2", spec.physics.gravity_mps2, 0.0, 30.0)?;
    if spec.arm.urdf.trim().is_empty() {
        return Err(("arm.urdf".into(), "must be `ur5` or a URDF file".into()));
    }
    finite("arm.base_xyz", &spec.arm.base_xyz)?;
    finite("arm.base_yaw", &[spec.arm.base_yaw])?;
    finite("arm.home", &spec.arm.home)?;
    let g = &spec.gripper;
    in_range("gripper.stroke_m", g.stroke_m, 0.01, 0.5)?;
    positive("gripper.max_force_n", g.max_force_n)?;
    in_range("gripper.pad_friction", g.pad_friction, 0.0, 3.0)?;
    positive("gripper.mass_kg", g.mass_kg)?;
    in_range("gripper.pad_length_m", g.pad_length_m, 0.01, 0.3)?;
    finite("table.center_xy", &spec.table.center_xy)?;
    positive("table.size_m[0]", spec.table.size_m[0])?;
    positive("table.size_m[1]", spec.table.size_m[1])?;
    positive("table.height_m", spec.table.height_m)?;
    in_range("table.friction", spec.table.friction, 0.0, 3.0)?;
    let s = &spec.shelf;
    finite("shelf.center_xy", &s.center_xy)?;
    positive("shelf.width_m", s.width_m)?;
    positive("shelf.depth_m", s.depth_m)?;
    in_range("shelf.board_m", s.board_m, 0.002, 0.1)?;
    in_range("shelf.friction", s.friction, 0.0, 3.0)?;
    if s.levels_m.is_empty() {
        return Err(("shelf.levels_m".into(), "needs at least one board".into()));
    }
    for (i, &l) in s.levels_m.iter().enumerate() {
        positive(&format!("shelf.levels_m[{i}]"), l)?;
    }
    for (i, w) in s.levels_m.windows(2).enumerate() {
        if w[1] <= w[0] + s.board_m {
            return Err((
                format!("shelf.levels_m[{}]", i + 1),
                format!("boards must rise bottom to top: {} after {}", w[1], w[0]),
            ));
        }
    }
    let r = &spec.randomize;
    in_range("randomize.friction", r.friction, 0.0, 0.5)?;
    in_range("randomize.mass", r.mass, 0.0, 0.5)?;
    in_range("randomize.position_m", r.position_m, 0.0, 0.1)?;
    let mut names = std::collections::BTreeSet::new();
    for (i, o) in spec.objects.iter().enumerate() {
        let f = |name: &str| format!("objects[{i}].{name}");
        if o.name.trim().is_empty() {
            return Err((f("name"), "must not be empty".into()));
        }
        if !names.insert(o.name.as_str()) {
            return Err((f("name"), format!("`{}` is used by an earlier object", o.name)));
        }
        for (k, &v) in o.size_m.iter().enumerate() {
            in_range(&format!("objects[{i}].size_m[{k}]"), v, 0.005, 1.0)?;
        }
        if o.kind == ObjectKind::Cylinder && o.size_m[0] != o.size_m[1] {
            return Err((f("size_m"), "a cylinder's first two sizes are its diameter and must match".into()));
        }
        if let Some(m) = o.mass_kg {
            positive(&f("mass_kg"), m)?;
        }
        in_range(&f("friction"), o.friction, 0.0, 3.0)?;
        if ferrobot_core::colour::parse(&o.colour).is_none() {
            return Err((f("colour"), format!("unknown colour `{}` (a name such as red, or #rrggbb)", o.colour)));
        }
        match &o.on {
            Placement::Table { xy, yaw } => {
                finite(&f("on.table.xy"), xy)?;
                finite(&f("on.table.yaw"), &[*yaw])?;
                let t = &spec.table;
                let inside = (0..2).all(|k| (xy[k] - t.center_xy[k]).abs() <= t.size_m[k] / 2.0);
                if !inside {
                    return Err((f("on.table.xy"), format!("({}, {}) is not on the table", xy[0], xy[1])));
                }
            }
            Placement::Shelf { level, x } => {
                if *level >= s.levels_m.len() {
                    return Err((
                        f("on.shelf.level"),
                        format!("the shelf has {} boards (0–{})", s.levels_m.len(), s.levels_m.len() - 1),
                    ));
                }
                let half = o.half_extents()[0];
                let (lo, hi) =
                    (s.center_xy[0] - s.width_m / 2.0 + s.board_m, s.center_xy[0] + s.width_m / 2.0 - s.board_m);
                finite(&f("on.shelf.x"), &[*x])?;
                if x - half < lo || x + half > hi {
                    return Err((f("on.shelf.x"), format!("{x} puts it outside the shelf ({lo:.3}–{hi:.3} m)")));
                }
                if let Some(&above) = s.levels_m.get(level + 1)
                    && s.levels_m[*level] + o.half_extents()[2] * 2.0 > above - s.board_m
                {
                    return Err((
                        f("size_m"),
                        format!("{} m tall does not fit under the board above", o.half_extents()[2] * 2.0),
                    ));
                }
            }
        }
    }
    Ok(())
}
