//! YAML scenario files → [`Scenario`].
//!
//! Parsing happens in two passes. serde checks shapes and types (and rejects unknown fields, so a
//! typo like `lidr:` is an error, not silently ignored) and reports the field path and line.
//! Then every value is range-checked and cross-referenced (edge ends name nodes, routes follow
//! edges); those errors name the field path too, and the line is found by walking the YAML text
//! along that path, so "robots[1].lidar.beams" points at the line that holds `beams:`.

use crate::arm::ArmSpec;
use crate::control::{Controller, LineFollower, Pid, PurePursuit, Wander};
use crate::error::{Result, SimError};
use crate::geometry::{Shape, Vec2};
use crate::robot::{CameraKind, CameraSpec, Command, DriveModel, ImuSpec, LidarSpec, OdometrySpec, RobotSpec};
use crate::world::{Bin, LineGraph, LineNode, Object, Obstacle, Randomization, Scenario, World};
use ferrobot_core::{GridMap, Pose2};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The largest number a scenario may give for a coordinate or size (m), a speed or an angle.
const MAX_MAGNITUDE: f64 = 10_000.0;

/// The longest command latency a scenario may ask for (steps): the randomized draw adds one to
/// the range's width, which overflowed for `[0, 18446744073709551615]`.
const MAX_LATENCY_STEPS: usize = 100_000;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Option<String>,
    step_s: Option<f64>,
    bounds: RawBounds,
    map: Option<RawMap>,
    #[serde(default)]
    obstacles: Vec<RawShape>,
    #[serde(default)]
    objects: Vec<RawObject>,
    #[serde(default)]
    bins: Vec<RawBin>,
    line_graph: Option<RawLineGraph>,
    #[serde(default)]
    robots: Vec<RawRobot>,
    randomization: Option<RawRandomization>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBounds {
    min: [f64; 2],
    max: [f64; 2],
    walls: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMap {
    path: String,
    resolution: Option<f64>,
    origin: Option<[f64; 2]>,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
enum ShapeKind {
    Circle,
    Box,
    Polygon,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RawColour {
    Name(String),
    Rgb([u8; 3]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShape {
    name: Option<String>,
    shape: ShapeKind,
    center: Option<[f64; 2]>,
    angle: Option<f64>,
    radius: Option<f64>,
    size: Option<[f64; 2]>,
    points: Option<Vec<[f64; 2]>>,
    colour: Option<RawColour>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    name: String,
    #[serde(rename = "type")]
    kind: String,
    colour: RawColour,
    shape: ShapeKind,
    center: [f64; 2],
    angle: Option<f64>,
    radius: Option<f64>,
    size: Option<[f64; 2]>,
    points: Option<Vec<[f64; 2]>>,
    mass: f64,
    graspable: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBin {
    name: String,
    colour: RawColour,
    shape: ShapeKind,
    center: Option<[f64; 2]>,
    angle: Option<f64>,
    radius: Option<f64>,
    size: Option<[f64; 2]>,
    points: Option<Vec<[f64; 2]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLineGraph {
    nodes: Vec<RawNode>,
    #[serde(default)]
    edges: Vec<[String; 2]>,
    width: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNode {
    name: String,
    position: [f64; 2],
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
enum DriveKind {
    DiffDrive,
    Unicycle,
    Holonomic,
    Fixed,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
enum DrivePreset {
    Turtlebot3Burger,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDrive {
    model: Option<DriveKind>,
    preset: Option<DrivePreset>,
    wheel_radius: Option<f64>,
    track: Option<f64>,
    max_linear: Option<f64>,
    max_angular: Option<f64>,
    max_linear_accel: Option<f64>,
    max_angular_accel: Option<f64>,
    slip_std: Option<f64>,
    latency_steps: Option<usize>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLidar {
    beams: Option<usize>,
    fov_deg: Option<f64>,
    range_min: Option<f64>,
    range_max: Option<f64>,
    noise_std: Option<f64>,
    offset: Option<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOdometry {
    linear_noise: Option<f64>,
    angular_noise: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawImu {
    gyro_noise_std: Option<f64>,
    gyro_bias: Option<f64>,
    accel_noise_std: Option<f64>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
enum RawCameraKind {
    FirstPerson,
    TopDown,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    kind: RawCameraKind,
    width: Option<u32>,
    height: Option<u32>,
    fov_deg: Option<f64>,
    view: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawArm {
    links: Option<[f64; 2]>,
    mount: Option<[f64; 2]>,
    gripper_max_width: Option<f64>,
    payload: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFollow {
    speed: Option<f64>,
    lookahead: Option<f64>,
    kp: Option<f64>,
    ki: Option<f64>,
    kd: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    name: String,
    pose: [f64; 3],
    radius: Option<f64>,
    colour: Option<RawColour>,
    drive: Option<RawDrive>,
    lidar: Option<RawLidar>,
    odometry: Option<RawOdometry>,
    imu: Option<RawImu>,
    camera: Option<RawCamera>,
    arm: Option<RawArm>,
    line_route: Option<Vec<String>>,
    path: Option<Vec<[f64; 2]>>,
    command: Option<[f64; 2]>,
    wander: Option<bool>,
    follow: Option<RawFollow>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRandomization {
    slip_std: Option<[f64; 2]>,
    lidar_noise_std: Option<[f64; 2]>,
    odometry_noise: Option<[f64; 2]>,
    mass_scale: Option<[f64; 2]>,
    latency_steps: Option<[usize; 2]>,
}

pub use ferrobot_core::colour::{COLOURS, colour_by_name};

/// Reads a scenario file. Relative map paths are resolved against the scenario's folder.
pub fn load_scenario(path: impl AsRef<Path>) -> Result<Scenario> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|reason| SimError::Io { path: path.to_path_buf(), reason })?;
    parse_scenario(&text, path)
}

/// Reads a scenario file and builds its world from `seed`; errors about the world (a robot
/// starting inside a wall) are located in the file too.
pub fn load_world(path: impl AsRef<Path>, seed: u64) -> Result<World> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|reason| SimError::Io { path: path.to_path_buf(), reason })?;
    let scenario = parse_scenario(&text, path)?;
    World::new(scenario, seed).map_err(|e| match e {
        SimError::Scenario { field, message, .. } => {
            let (line, column) = locate(&text, &field);
            SimError::Scenario { path: path.to_path_buf(), line, column, field, message }
        }
        other => other,
    })
}

/// Parses scenario text; `path` names it in errors and anchors relative map paths.
pub fn parse_scenario(text: &str, path: &Path) -> Result<Scenario> {
    let raw: RawScenario = serde_norway::from_str(text).map_err(|e| yaml_error(&e, path))?;
    let mut checker = Checker { text, path };
    checker.build(raw)
}

/// Turns the YAML parser's "robots[0].pose: invalid length 2, … at line 3 column 11" into a located
/// error with the field path separated from the message.
fn yaml_error(e: &serde_norway::Error, path: &Path) -> SimError {
    let located = ferrobot_core::yaml::split_error(e, "scenario");
    SimError::Scenario {
        path: path.to_path_buf(),
        line: located.line,
        column: located.column,
        field: located.field,
        message: located.message,
    }
}

pub use ferrobot_core::yaml::locate;

struct Checker<'a> {
    text: &'a str,
    path: &'a Path,
}

impl Checker<'_> {
    fn error(&self, field: impl Into<String>, message: impl Into<String>) -> SimError {
        let field = field.into();
        let (line, column) = locate(self.text, &field);
        SimError::Scenario { path: self.path.to_path_buf(), line, column, field, message: message.into() }
    }

    fn positive(&self, field: &str, value: f64) -> Result<f64> {
        if value.is_finite() && value > 0.0 {
            self.within_limit(field, &[value])?;
            Ok(value)
        } else {
            Err(self.error(field, format!("must be a positive number, found {value}")))
        }
    }

    /// Every number a scenario gives (coordinates and sizes in m, speeds, angles) is at most
    /// [`MAX_MAGNITUDE`] in size: the world cuts walls and edges into half-metre pieces, so a
    /// wall 1e9 m long would be two billion of them.
    fn within_limit(&self, field: &str, values: &[f64]) -> Result<()> {
        match values.iter().find(|v| v.abs() > MAX_MAGNITUDE) {
            Some(v) => Err(self.error(field, format!("{v} is more than the {MAX_MAGNITUDE} supported (m)"))),
            None => Ok(()),
        }
    }

    fn non_negative(&self, field: &str, value: f64) -> Result<f64> {
        if value.is_finite() && value >= 0.0 {
            Ok(value)
        } else {
            Err(self.error(field, format!("must be ≥ 0, found {value}")))
        }
    }

    fn finite(&self, field: &str, values: &[f64]) -> Result<()> {
        match values.iter().find(|v| !v.is_finite()) {
            Some(v) => Err(self.error(field, format!("must be finite, found {v}"))),
            None => self.within_limit(field, values),
        }
    }

    fn colour(&self, field: &str, colour: &RawColour) -> Result<([u8; 3], Option<String>)> {
        match colour {
            RawColour::Rgb(rgb) => Ok((*rgb, None)),
            RawColour::Name(name) => match colour_by_name(name) {
                Some(rgb) => Ok((rgb, Some(name.to_ascii_lowercase()))),
                None => Err(self.error(
                    field,
                    format!(
                        "unknown colour `{name}`: use [r, g, b] or one of {}",
                        COLOURS.iter().map(|c| c.0).collect::<Vec<_>>().join(", ")
                    ),
                )),
            },
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn shape(
        &self,
        field: &str,
        kind: ShapeKind,
        center: Option<[f64; 2]>,
        angle: Option<f64>,
        radius: Option<f64>,
        size: Option<[f64; 2]>,
        points: &Option<Vec<[f64; 2]>>,
    ) -> Result<(Shape, Pose2)> {
        let angle = angle.unwrap_or(0.0);
        self.finite(&format!("{field}.angle"), &[angle])?;
        let need_center = || -> Result<[f64; 2]> {
            let c = center.ok_or_else(|| self.error(field, format!("a {} needs `center: [x, y]`", kind_name(kind))))?;
            self.finite(&format!("{field}.center"), &c)?;
            Ok(c)
        };
        let only = |present: bool, name: &str| -> Result<()> {
            if present {
                Err(self.error(format!("{field}.{name}"), format!("a {} has no `{name}`", kind_name(kind))))
            } else {
                Ok(())
            }
        };
        match kind {
            ShapeKind::Circle => {
                only(size.is_some(), "size")?;
                only(points.is_some(), "points")?;
                let c = need_center()?;
                let r = radius.ok_or_else(|| self.error(field, "a circle needs `radius` (m)"))?;
                let r = self.positive(&format!("{field}.radius"), r)?;
                Ok((Shape::Circle { radius: r }, Pose2::new(c[0], c[1], angle)))
            }
            ShapeKind::Box => {
                only(radius.is_some(), "radius")?;
                only(points.is_some(), "points")?;
                let c = need_center()?;
                let s = size.ok_or_else(|| self.error(field, "a box needs `size: [width, height]` (m)"))?;
                self.positive(&format!("{field}.size"), s[0])?;
                self.positive(&format!("{field}.size"), s[1])?;
                Ok((Shape::Box { width: s[0], height: s[1] }, Pose2::new(c[0], c[1], angle)))
            }
            ShapeKind::Polygon => {
                only(radius.is_some(), "radius")?;
                only(size.is_some(), "size")?;
                let pts = points.as_ref().ok_or_else(|| self.error(field, "a polygon needs `points: [[x, y], …]`"))?;
                if pts.len() < 3 {
                    return Err(self.error(
                        format!("{field}.points"),
                        format!("a polygon needs at least 3 points, found {}", pts.len()),
                    ));
                }
                for p in pts {
                    self.finite(&format!("{field}.points"), p)?;
                }
                // Points are world coordinates unless a centre is given, then they are relative to it.
                let c = center.unwrap_or([0.0, 0.0]);
                let points = pts.iter().map(|p| Vec2::new(p[0], p[1])).collect();
                Ok((Shape::Polygon { points }, Pose2::new(c[0], c[1], angle)))
            }
        }
    }

    fn build(&mut self, raw: RawScenario) -> Result<Scenario> {
        let step_s = self.positive("step_s", raw.step_s.unwrap_or(0.05))?;
        self.finite("bounds.min", &raw.bounds.min)?;
        self.finite("bounds.max", &raw.bounds.max)?;
        let (min, max) =
            (Vec2::new(raw.bounds.min[0], raw.bounds.min[1]), Vec2::new(raw.bounds.max[0], raw.bounds.max[1]));
        if !(max.x > min.x && max.y > min.y) {
            return Err(
                self.error("bounds.max", format!("must be above and right of bounds.min ({}, {})", min.x, min.y))
            );
        }
        let mut scenario = Scenario::empty(min, max);
        scenario.step_s = step_s;
        scenario.walls = raw.bounds.walls.unwrap_or(true);
        scenario.name = raw
            .name
            .unwrap_or_else(|| self.path.file_stem().map_or("scenario".into(), |s| s.to_string_lossy().into_owned()));

        if let Some(m) = &raw.map {
            let file = resolve(self.path, &m.path);
            let map = GridMap::load(&file).map_err(|source| SimError::Map {
                path: self.path.to_path_buf(),
                line: locate(self.text, "map.path").0,
                source,
            })?;
            let resolution = self.positive("map.resolution", m.resolution.unwrap_or(map.resolution()))?;
            let origin = m.origin.map_or(map.origin(), |o| Pose2::new(o[0], o[1], 0.0));
            self.finite("map.origin", &[origin.x, origin.y])?;
            let extent = map.width().max(map.height()) as f64 * resolution;
            if extent > MAX_MAGNITUDE {
                return Err(self.error(
                    "map.resolution",
                    format!(
                        "{}×{} cells of {resolution} m is {extent} m across, more than the {MAX_MAGNITUDE} supported",
                        map.width(),
                        map.height()
                    ),
                ));
            }
            scenario.map = Some(map.with_frame(resolution, origin));
        }

        for (i, o) in raw.obstacles.iter().enumerate() {
            let field = format!("obstacles[{i}]");
            let (shape, pose) = self.shape(&field, o.shape, o.center, o.angle, o.radius, o.size, &o.points)?;
            let colour = match &o.colour {
                Some(c) => self.colour(&format!("{field}.colour"), c)?.0,
                None => [90, 90, 100],
            };
            scenario.obstacles.push(Obstacle { name: o.name.clone(), shape, pose, colour });
        }

        for (i, o) in raw.objects.iter().enumerate() {
            let field = format!("objects[{i}]");
            if scenario.objects.iter().any(|p: &Object| p.name == o.name) {
                return Err(self.error(format!("{field}.name"), format!("duplicate object name `{}`", o.name)));
            }
            let (shape, pose) = self.shape(&field, o.shape, Some(o.center), o.angle, o.radius, o.size, &o.points)?;
            let (colour, colour_name) = self.colour(&format!("{field}.colour"), &o.colour)?;
            let mass_kg = self.positive(&format!("{field}.mass"), o.mass)?;
            scenario.objects.push(Object {
                name: o.name.clone(),
                kind: o.kind.clone(),
                colour,
                colour_name,
                shape,
                pose,
                mass_kg,
                graspable: o.graspable,
                held_by: None,
            });
        }

        for (i, b) in raw.bins.iter().enumerate() {
            let field = format!("bins[{i}]");
            let (shape, pose) = self.shape(&field, b.shape, b.center, b.angle, b.radius, b.size, &b.points)?;
            let (colour, colour_name) = self.colour(&format!("{field}.colour"), &b.colour)?;
            scenario.bins.push(Bin { name: b.name.clone(), colour, colour_name, shape, pose });
        }

        if let Some(g) = &raw.line_graph {
            let mut graph = LineGraph { width_m: 0.03, ..Default::default() };
            if let Some(w) = g.width {
                graph.width_m = self.positive("line_graph.width", w)?;
            }
            for (i, n) in g.nodes.iter().enumerate() {
                let field = format!("line_graph.nodes[{i}]");
                if graph.node(&n.name).is_some() {
                    return Err(self.error(format!("{field}.name"), format!("duplicate node name `{}`", n.name)));
                }
                self.finite(&format!("{field}.position"), &n.position)?;
                graph.nodes.push(LineNode { name: n.name.clone(), position: Vec2::new(n.position[0], n.position[1]) });
            }
            for (i, [a, b]) in g.edges.iter().enumerate() {
                let field = format!("line_graph.edges[{i}]");
                let lookup =
                    |name: &str| graph.node(name).ok_or_else(|| self.error(&field, format!("unknown node `{name}`")));
                let (ia, ib) = (lookup(a)?, lookup(b)?);
                if ia == ib {
                    return Err(self.error(&field, format!("an edge must join two different nodes, found `{a}` twice")));
                }
                graph.edges.push((ia, ib));
            }
            scenario.line_graph = graph;
        }

        for (i, r) in raw.robots.iter().enumerate() {
            let spec = self.robot(i, r, &scenario)?;
            if scenario.robots.iter().any(|s| s.name == spec.name) {
                return Err(self.error(format!("robots[{i}].name"), format!("duplicate robot name `{}`", spec.name)));
            }
            scenario.robots.push(spec);
        }

        if let Some(rr) = &raw.randomization {
            let range = |field: &str, v: Option<[f64; 2]>| -> Result<Option<(f64, f64)>> {
                match v {
                    None => Ok(None),
                    Some([lo, hi]) => {
                        self.non_negative(field, lo)?;
                        self.non_negative(field, hi)?;
                        if hi < lo {
                            return Err(self.error(
                                field,
                                format!("range [{lo}, {hi}] is empty: the second value must be ≥ the first"),
                            ));
                        }
                        Ok(Some((lo, hi)))
                    }
                }
            };
            scenario.randomization = Randomization {
                slip_std: range("randomization.slip_std", rr.slip_std)?,
                lidar_noise_std_m: range("randomization.lidar_noise_std", rr.lidar_noise_std)?,
                odometry_noise: range("randomization.odometry_noise", rr.odometry_noise)?,
                mass_scale: range("randomization.mass_scale", rr.mass_scale)?,
                latency_steps: match rr.latency_steps {
                    None => None,
                    Some([_, hi]) if hi > MAX_LATENCY_STEPS => {
                        return Err(self.error(
                            "randomization.latency_steps",
                            format!("{hi} steps is more than the {MAX_LATENCY_STEPS} supported"),
                        ));
                    }
                    Some([lo, hi]) if hi >= lo => Some((lo, hi)),
                    Some([lo, hi]) => {
                        return Err(self.error("randomization.latency_steps", format!("range [{lo}, {hi}] is empty")));
                    }
                },
            };
        }
        Ok(scenario)
    }

    fn robot(&self, i: usize, r: &RawRobot, scenario: &Scenario) -> Result<RobotSpec> {
        let field = format!("robots[{i}]");
        let f = |sub: &str| format!("{field}.{sub}");
        self.finite(&f("pose"), &r.pose)?;
        let mut spec = RobotSpec::turtlebot3_burger(&r.name, Pose2::new(r.pose[0], r.pose[1], r.pose[2]));
        spec.lidar = None;
        if let Some(radius) = r.radius {
            spec.radius_m = self.positive(&f("radius"), radius)?;
        }
        if let Some(c) = &r.colour {
            spec.colour = self.colour(&f("colour"), c)?.0;
        }
        if let Some(d) = &r.drive {
            let preset = d.preset.map(|p| match p {
                DrivePreset::Turtlebot3Burger => DriveModel::TURTLEBOT3_BURGER,
            });
            let base = preset.unwrap_or(DriveModel::TURTLEBOT3_BURGER);
            let DriveModel::DifferentialDrive {
                wheel_radius_m,
                track_m,
                max_linear_mps,
                max_angular_radps,
                max_linear_accel_mps2,
                max_angular_accel_radps2,
            } = base
            else {
                unreachable!("the only preset is a differential drive")
            };
            let get = |name: &str, v: Option<f64>, default: f64| -> Result<f64> {
                self.positive(&f(&format!("drive.{name}")), v.unwrap_or(default))
            };
            let max_linear = get("max_linear", d.max_linear, max_linear_mps)?;
            let max_angular = get("max_angular", d.max_angular, max_angular_radps)?;
            spec.drive = match d.model.unwrap_or(DriveKind::DiffDrive) {
                DriveKind::DiffDrive => DriveModel::DifferentialDrive {
                    wheel_radius_m: get("wheel_radius", d.wheel_radius, wheel_radius_m)?,
                    track_m: get("track", d.track, track_m)?,
                    max_linear_mps: max_linear,
                    max_angular_radps: max_angular,
                    max_linear_accel_mps2: get("max_linear_accel", d.max_linear_accel, max_linear_accel_mps2)?,
                    max_angular_accel_radps2: get("max_angular_accel", d.max_angular_accel, max_angular_accel_radps2)?,
                },
                DriveKind::Unicycle => {
                    DriveModel::Unicycle { max_linear_mps: max_linear, max_angular_radps: max_angular }
                }
                DriveKind::Holonomic => {
                    DriveModel::Holonomic { max_speed_mps: max_linear, max_angular_radps: max_angular }
                }
                DriveKind::Fixed => DriveModel::Fixed,
            };
            if let Some(s) = d.slip_std {
                spec.slip_std = self.non_negative(&f("drive.slip_std"), s)?;
            }
            spec.latency_steps = d.latency_steps.unwrap_or(0);
            if spec.latency_steps > MAX_LATENCY_STEPS {
                return Err(self.error(
                    f("drive.latency_steps"),
                    format!("{} steps is more than the {MAX_LATENCY_STEPS} supported", spec.latency_steps),
                ));
            }
        }
        if let Some(l) = &r.lidar {
            let mut lidar = LidarSpec::LDS01;
            if let Some(b) = l.beams {
                if b == 0 {
                    return Err(self.error(f("lidar.beams"), "must be at least 1"));
                }
                if b > 100_000 {
                    return Err(self.error(f("lidar.beams"), format!("{b} beams is more than the 100000 supported")));
                }
                lidar.beams = b;
            }
            if let Some(fov) = l.fov_deg {
                let fov = self.positive(&f("lidar.fov_deg"), fov)?;
                if fov > 360.0 {
                    return Err(self.error(f("lidar.fov_deg"), format!("must be ≤ 360°, found {fov}")));
                }
                lidar.fov_rad = fov.to_radians();
            }
            lidar.range_max_m = self.positive(&f("lidar.range_max"), l.range_max.unwrap_or(lidar.range_max_m))?;
            lidar.range_min_m = self.non_negative(&f("lidar.range_min"), l.range_min.unwrap_or(lidar.range_min_m))?;
            if lidar.range_min_m >= lidar.range_max_m {
                return Err(
                    self.error(f("lidar.range_min"), format!("must be below range_max ({} m)", lidar.range_max_m))
                );
            }
            lidar.noise_std_m = self.non_negative(&f("lidar.noise_std"), l.noise_std.unwrap_or(0.0))?;
            if let Some(o) = l.offset {
                self.finite(&f("lidar.offset"), &o)?;
                lidar.offset = Vec2::new(o[0], o[1]);
            }
            spec.lidar = Some(lidar);
        }
        if let Some(o) = &r.odometry {
            spec.odometry = OdometrySpec {
                linear_noise: self.non_negative(&f("odometry.linear_noise"), o.linear_noise.unwrap_or(0.0))?,
                angular_noise: self.non_negative(&f("odometry.angular_noise"), o.angular_noise.unwrap_or(0.0))?,
            };
        }
        if let Some(m) = &r.imu {
            spec.imu = Some(ImuSpec {
                gyro_noise_std: self.non_negative(&f("imu.gyro_noise_std"), m.gyro_noise_std.unwrap_or(0.0))?,
                gyro_bias: m.gyro_bias.unwrap_or(0.0),
                accel_noise_std: self.non_negative(&f("imu.accel_noise_std"), m.accel_noise_std.unwrap_or(0.0))?,
            });
        }
        if let Some(c) = &r.camera {
            let width = c.width.unwrap_or(64);
            let height = c.height.unwrap_or(if matches!(c.kind, RawCameraKind::TopDown) { 64 } else { 1 });
            if width == 0 || height == 0 || width > 4096 || height > 4096 {
                return Err(self.error(f("camera"), format!("image size must be 1–4096 px, found {width}×{height}")));
            }
            spec.camera = Some(CameraSpec {
                kind: match c.kind {
                    RawCameraKind::FirstPerson => CameraKind::FirstPerson,
                    RawCameraKind::TopDown => CameraKind::TopDown,
                },
                width,
                height,
                fov_rad: self.positive(&f("camera.fov_deg"), c.fov_deg.unwrap_or(62.2))?.to_radians(),
                view_m: self.positive(&f("camera.view"), c.view.unwrap_or(2.0))?,
            });
        }
        if let Some(a) = &r.arm {
            let mut arm = ArmSpec::OPEN_MANIPULATOR;
            if let Some(l) = a.links {
                self.positive(&f("arm.links"), l[0])?;
                self.positive(&f("arm.links"), l[1])?;
                arm.link_lengths_m = l;
            }
            if let Some(m) = a.mount {
                self.finite(&f("arm.mount"), &m)?;
                arm.mount = Vec2::new(m[0], m[1]);
            }
            arm.gripper_max_width_m =
                self.positive(&f("arm.gripper_max_width"), a.gripper_max_width.unwrap_or(arm.gripper_max_width_m))?;
            arm.payload_kg = self.positive(&f("arm.payload"), a.payload.unwrap_or(arm.payload_kg))?;
            spec.arm = Some(arm);
        }
        let follow = r.follow.as_ref();
        let speed = self.positive(&f("follow.speed"), follow.and_then(|x| x.speed).unwrap_or(0.15))?;
        let controllers = [r.line_route.is_some(), r.path.is_some(), r.command.is_some(), r.wander == Some(true)]
            .iter()
            .filter(|x| **x)
            .count();
        if controllers > 1 {
            return Err(self.error(&field, "give at most one of `line_route`, `path`, `command`, `wander: true`"));
        }
        if let Some(route) = &r.line_route {
            let graph = &scenario.line_graph;
            let mut nodes = Vec::new();
            for (k, name) in route.iter().enumerate() {
                let n = graph
                    .node(name)
                    .ok_or_else(|| self.error(f("line_route"), format!("unknown node `{name}` (entry {k})")))?;
                if let Some(&prev) = nodes.last()
                    && !graph.has_edge(prev, n)
                {
                    return Err(self.error(
                        f("line_route"),
                        format!(
                            "no floor line joins `{}` and `{name}` (entries {} and {k})",
                            graph.nodes[prev].name,
                            k - 1
                        ),
                    ));
                }
                nodes.push(n);
            }
            if nodes.len() < 2 {
                return Err(self.error(f("line_route"), "a route needs at least two nodes"));
            }
            let mut follower = LineFollower::new(nodes, speed);
            if let Some(x) = follow {
                follower.pid = Pid::new(
                    x.kp.unwrap_or(follower.pid.kp),
                    x.ki.unwrap_or(follower.pid.ki),
                    x.kd.unwrap_or(follower.pid.kd),
                );
            }
            spec.controller = Controller::LineFollower(follower);
        } else if let Some(path) = &r.path {
            if path.is_empty() {
                return Err(self.error(f("path"), "a path needs at least one waypoint"));
            }
            for p in path {
                self.finite(&f("path"), p)?;
            }
            let lookahead = self.positive(&f("follow.lookahead"), follow.and_then(|x| x.lookahead).unwrap_or(0.25))?;
            spec.controller = Controller::PurePursuit(PurePursuit::new(
                path.iter().map(|p| Vec2::new(p[0], p[1])).collect(),
                lookahead,
                speed,
            ));
        } else if let Some(c) = r.command {
            self.finite(&f("command"), &c)?;
            spec.controller = Controller::Constant(Command::new(c[0], c[1]));
        } else if r.wander == Some(true) {
            spec.controller = Controller::Wander(Wander { speed_mps: speed, clearance_m: spec.radius_m + 0.25 });
        }
        Ok(spec)
    }
}

fn kind_name(kind: ShapeKind) -> &'static str {
    match kind {
        ShapeKind::Circle => "circle",
        ShapeKind::Box => "box",
        ShapeKind::Polygon => "polygon",
    }
}

fn resolve(scenario: &Path, file: &str) -> PathBuf {
    let p = Path::new(file);
    if p.is_absolute() { p.to_path_buf() } else { scenario.parent().unwrap_or(Path::new(".")).join(p) }
}
