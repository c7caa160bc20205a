//! Cooperative transport across processes (issue 22, "Robots that work together"): two robot
//! processes carry a beam too long for one robot (1.5 m) from one room to another through a
//! doorway, on the fleet's ROS 2 / Zenoh wire.
//!
//! - The beam lives in the world process ([`run_carry_world`]): it steps the 2-D simulator,
//!   serves every robot over ROS 2 as `ferrobot sim ros --namespaced` does, and every step
//!   checks the beam against the robots' true poses ([`Beam::check`]). Its ends rest on the two
//!   robots' centres on swivel mounts: the distance between the centres must stay within
//!   ±5 cm of the beam's length and the two robots' headings within
//!   [`HEADING_TOLERANCE_RAD`] of each other, or the beam falls and the task fails with the
//!   reason. It publishes what it measured on [`BEAM_TOPIC`].
//! - The pair plans as one body ([`plan_pair`]): a path for the beam's centre and axis in SE(2)
//!   with the footprint of both robots and the beam (a capsule: the segment between the robot
//!   centres, swept by the robot radius and a margin), by RRT-Connect and shortcutting from
//!   `ferrobot-plan` over [`PairSpace`], whose motions are the ones a rigid pair of
//!   differential-drive robots can make.
//! - The leader ([`run_carrier`] with [`Role::Leader`]) follows its end of the timed plan
//!   ([`PairTrajectory`]); the follower tracks its slot, one beam length behind the leader
//!   along the beam's axis, from the leader's published state ([`LEADER_TOPIC`]), with the
//!   leader's heading. Both watch the other's liveliness token and stop when it vanishes.
//!
//! ## How a rigid pair of differential-drive robots moves
//! A robot on wheels moves along its heading only, and a rigid body moves (at any instant) by
//! turning about a point that must lie on every wheel axle's line. Two robots facing along the
//! beam have parallel axles 1.5 m apart: they can only translate along the beam. Two robots
//! facing across the beam share one axle line (the beam's): they can turn about any point of
//! it, the beam's centre among them, one driving forward and the other backward on a circle
//! of half the beam's length, or (the point at infinity) translate across the beam, both
//! driving alike. So the pair has three motions, and the swivel mounts let the robots switch
//! between them by turning in place together (the beam stays still):
//!
//! - **translate** along the beam's axis (robots facing along it),
//! - **translate** across it (robots facing across it), and
//! - **rotate** about the beam's centre (robots facing across it),
//!
//! and [`PairSpace`] moves between two poses by rotate, translate, rotate (the translation
//! along the beam's axis or across it, forward or backward, whichever turns least), so every
//! motion the planner checks is one the pair can drive. Both robots keep the same heading throughout.

use std::f64::consts::{FRAC_PI_2, PI};

use ferrobot_core::scene::Scene;
use ferrobot_core::{Pose2, Vec2, normalize_angle};
use ferrobot_plan::sampling::{ConfigSpace, PlannerLimits, Problem, RrtConnect, shortcut};
use ferrobot_plan::trajectory::{Limits, MotionProfile};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::{FleetError, Result};

mod process;
mod task;

pub use process::{CarrierOptions, CarrierSummary, WorldOptions, run_carrier, run_carry_world};
pub use task::{CarryTask, parse_carry};

/// The carry world (`worlds/carry.yaml`): two rooms, a door 0.6 m wide off the beam's line,
/// the places `living_room`, `door` and `kitchen`, and robot_0 and robot_1 holding the beam.
pub const CARRY_WORLD_YAML: &str = include_str!("../../worlds/carry.yaml");
/// What the world says about the beam, 20 times a second ([`BeamState`]).
pub const BEAM_TOPIC: &str = "/carry/beam";
/// The leader's state and plan progress, 20 times a second ([`CarrierState`]).
pub const LEADER_TOPIC: &str = "/carry/leader";
/// The follower's state, 20 times a second ([`CarrierState`]).
pub const FOLLOWER_TOPIC: &str = "/carry/follower";
/// The carry world's node name.
pub const WORLD_NODE: &str = "carry_world";
/// The beam's length (m): too long for one TurtleBot3.
pub const BEAM_LENGTH_M: f64 = 1.5;
/// How far the holding points' distance may stray from the beam's length (m).
pub const SPACING_TOLERANCE_M: f64 = 0.05;
/// How far the two robots' headings may differ (rad, 15°). The swivel mounts take any angle
/// between robot and beam, so what keeps the beam on is the two robots turning together: a
/// follower a control step and a world step (0.1 s) behind a swivel at 1.5 rad/s lags 0.15 rad,
/// and 15° leaves room over that without letting the two bodies twist the beam far.
pub const HEADING_TOLERANCE_RAD: f64 = 0.26;
/// What each turn of the pair costs in [`PairSpace`]'s distance besides its angle (m): a turn
/// means two swivels of the robots under the beam (1.5 s each, as long as 0.3 m of travel), so
/// the shortcutting prefers paths that turn less often.
pub const TURN_COST_M: f64 = 0.3;
/// Clearance kept between the pair's footprint and walls when planning (m).
pub const PLAN_MARGIN_M: f64 = 0.03;

/// The node name of robot `robot`'s carrier process.
pub fn carrier_node_name(robot: &str) -> String {
    format!("carry_{}", robot.replace(|c: char| !c.is_ascii_alphanumeric() && c != '_', "_"))
}

/// A beam carried by two robots, each end on one robot's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beam {
    /// Length between the holding points (m).
    pub length_m: f64,
    /// Largest deviation of the holding points' distance from the length (m).
    pub spacing_tolerance_m: f64,
    /// Largest difference of the two robots' headings (rad).
    pub heading_tolerance_rad: f64,
}

/// What one check of the beam measured.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeamReading {
    /// Distance between the holding points less the beam's length (m).
    pub spacing_error_m: f64,
    /// The two robots' heading difference (rad, 0 … π).
    pub heading_difference_rad: f64,
}

impl Default for Beam {
    fn default() -> Beam {
        Beam::LONG
    }
}

impl Beam {
    /// The long beam of the carry task.
    pub const LONG: Beam = Beam {
        length_m: BEAM_LENGTH_M,
        spacing_tolerance_m: SPACING_TOLERANCE_M,
        heading_tolerance_rad: HEADING_TOLERANCE_RAD,
    };

    /// Measures the beam held at the centres of robots at `a` and `b` (true poses).
    pub fn reading(&self, a: Pose2, b: Pose2) -> BeamReading {
        BeamReading {
            spacing_error_m: (a.x - b.x).hypot(a.y - b.y) - self.length_m,
            heading_difference_rad: normalize_angle(a.theta - b.theta).abs(),
        }
    }

    /// The beam held by robots at `a` and `b` (true poses): its reading while it stays on,
    /// `Err(why it fell)` when the spacing or the headings are past their tolerance.
    pub fn check(&self, a: Pose2, b: Pose2) -> std::result::Result<BeamReading, String> {
        let r = self.reading(a, b);
        if r.spacing_error_m.abs() > self.spacing_tolerance_m {
            return Err(format!(
                "the beam fell: its holding points are {:.3} m apart (it needs {:.2} ± {:.2} m)",
                self.length_m + r.spacing_error_m,
                self.length_m,
                self.spacing_tolerance_m
            ));
        }
        if r.heading_difference_rad > self.heading_tolerance_rad {
            return Err(format!(
                "the beam fell: the carriers' headings differ by {:.3} rad (at most {:.2} rad)",
                r.heading_difference_rad, self.heading_tolerance_rad
            ));
        }
        Ok(r)
    }

    /// The leader's (`+1`) or the follower's (`-1`) holding point for a pair at `pose` (the
    /// beam's centre and its axis, from the follower's end to the leader's).
    pub fn end(&self, pose: Pose2, sign: f64) -> Vec2 {
        let h = 0.5 * self.length_m * sign;
        Vec2::new(pose.x + h * pose.theta.cos(), pose.y + h * pose.theta.sin())
    }
}

/// What the world publishes on [`BEAM_TOPIC`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeamState {
    /// When (s, Unix time).
    pub stamp_s: f64,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// The beam is still on both robots.
    pub held: bool,
    /// Why it fell, once it has.
    pub dropped: Option<String>,
    /// The latest reading (true poses).
    pub reading: BeamReading,
    /// Largest |spacing error| while held (m).
    pub max_spacing_error_m: f64,
    /// Largest heading difference while held (rad).
    pub max_heading_difference_rad: f64,
    /// Contacts of a robot with a wall or the other robot (the simulator's count) and of the
    /// beam with a wall (counted once until it is clear again).
    pub collisions: u64,
    /// The beam's centre and axis (true poses).
    pub pose: [f64; 3],
}

/// A carrier's part.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Plans the pair's path and drives its end of it.
    Leader,
    /// Tracks its slot behind the leader.
    Follower,
}

/// Where a carrier is in the task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "phase", content = "reason")]
pub enum Phase {
    /// Connected, waiting for the other carrier (and, for the leader, planning).
    Waiting,
    /// Carrying.
    Moving,
    /// The beam is at the goal.
    Done,
    /// Stopped: why.
    Failed(String),
}

/// What a carrier publishes on [`LEADER_TOPIC`] or [`FOLLOWER_TOPIC`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CarrierState {
    /// The robot.
    pub robot: String,
    /// When (s, Unix time).
    pub stamp_s: f64,
    /// Its phase.
    #[serde(flatten)]
    pub phase: Phase,
    /// Its pose (odometry in the map frame): x, y (m), yaw (rad).
    pub pose: [f64; 3],
    /// The beam's planned axis now (rad) and its rate (rad/s): the follower's slot lies one
    /// beam length behind the leader along it.
    pub axis: [f64; 2],
    /// The leader's reference velocity now (m/s, map frame) and turn rate (rad/s), scaled by
    /// the plan's progress rate, for the follower to extrapolate the leader's pose (the
    /// follower's: its measured velocity and turn rate).
    pub velocity: [f64; 3],
    /// The robots' planned heading now (rad; leader only). The follower turns with this
    /// reference rather than with the leader's measured heading, which reaches it a control
    /// step and a world step late: both then lag the same reference alike.
    pub heading: f64,
    /// The follower's feed-forward from the plan, scaled as `velocity`: forward speed (m/s)
    /// and turn rate (rad/s).
    pub follower_feed_forward: [f64; 2],
    /// Seconds of plan time done and in all (leader only).
    pub progress_s: [f64; 2],
    /// Seconds since the pair started moving (leader only).
    pub elapsed_s: Option<f64>,
    /// The planned path's length for the beam's centre (m) and its turning (rad) (leader only).
    pub plan: Option<PlanSummary>,
}

/// The plan the leader made.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanSummary {
    /// Distance the beam's centre travels (m).
    pub length_m: f64,
    /// Total turning of the beam about its centre (rad).
    pub turning_rad: f64,
    /// Pieces of motion: translations, rotations and swivels.
    pub pieces: usize,
    /// Planned duration at full rate (s).
    pub duration_s: f64,
    /// Planning time (s, wall clock).
    pub planning_s: f64,
}

/// The pair's configuration space: the beam's centre (x, y) and its axis. A motion between two
/// poses is what the pair can drive: rotate about the centre to the line joining them (facing
/// either way along it or across it, whichever turns less in all), translate, rotate to the
/// end's axis. Distance: the centre's travel plus the turning times half the beam's length
/// (the distance the ends travel while turning) plus [`TURN_COST_M`] a turn.
#[derive(Clone, Debug, PartialEq)]
pub struct PairSpace {
    min: Vec2,
    max: Vec2,
    half_length_m: f64,
}

/// One motion of [`PairSpace`]: turn `first`, travel `distance` (signed) along the axis then
/// (or across it, robots facing across), turn `last`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairMotion {
    /// The first rotation (rad).
    pub first: f64,
    /// The translation after it (m, negative: backward), along the axis or across it.
    pub distance: f64,
    /// The translation is across the axis (to its left for a positive distance).
    pub across: bool,
    /// The last rotation (rad).
    pub last: f64,
}

impl PairMotion {
    /// The direction of travel for a positive distance, relative to the axis (rad).
    pub fn offset(&self) -> f64 {
        if self.across { FRAC_PI_2 } else { 0.0 }
    }
}

impl PairSpace {
    /// Centres in `[min, max)`, any axis; `length_m` is the beam's.
    pub fn new(min: Vec2, max: Vec2, length_m: f64) -> PairSpace {
        PairSpace { min, max, half_length_m: 0.5 * length_m }
    }

    /// The rotate-translate-rotate motion from `a` to `b`: of the four ways to put the line
    /// from `a` to `b` along the beam or across it (forward, backward, left, right), the one
    /// that turns least in all.
    pub fn motion(a: &Pose2, b: &Pose2) -> PairMotion {
        let d = (b.x - a.x).hypot(b.y - a.y);
        if d < 1e-9 {
            return PairMotion { first: normalize_angle(b.theta - a.theta), distance: 0.0, across: false, last: 0.0 };
        }
        let dir = (b.y - a.y).atan2(b.x - a.x);
        let cost = |axis: f64| normalize_angle(axis - a.theta).abs() + normalize_angle(b.theta - axis).abs();
        // (axis, signed distance, across): travel = axis + offset, times the sign.
        let ways = [(dir, d, false), (dir + PI, -d, false), (dir - FRAC_PI_2, d, true), (dir + FRAC_PI_2, -d, true)];
        let mut best = ways[0];
        for w in &ways[1..] {
            if cost(w.0) < cost(best.0) - 1e-12 {
                best = *w;
            }
        }
        let (axis, distance, across) = best;
        let axis = normalize_angle(axis);
        PairMotion { first: normalize_angle(axis - a.theta), distance, across, last: normalize_angle(b.theta - axis) }
    }
}

impl ConfigSpace for PairSpace {
    type State = Pose2;

    fn dimension(&self) -> usize {
        3
    }

    fn distance(&self, a: &Pose2, b: &Pose2) -> f64 {
        let m = Self::motion(a, b);
        let turns = [m.first, m.last].iter().filter(|r| r.abs() >= 1e-3).count() as f64;
        m.distance.abs() + self.half_length_m * (m.first.abs() + m.last.abs()) + TURN_COST_M * turns
    }

    fn interpolate(&self, from: &Pose2, to: &Pose2, t: f64) -> Pose2 {
        if t <= 0.0 {
            return *from;
        }
        if t >= 1.0 {
            return *to;
        }
        let m = Self::motion(from, to);
        let (r1, d, r2) = (self.half_length_m * m.first.abs(), m.distance.abs(), self.half_length_m * m.last.abs());
        let total = r1 + d + r2;
        if total <= 0.0 {
            return *from;
        }
        let mut s = t * total;
        if s < r1 {
            return Pose2::new(from.x, from.y, normalize_angle(from.theta + m.first * s / r1));
        }
        s -= r1;
        let axis = normalize_angle(from.theta + m.first);
        if s < d || r2 <= 0.0 {
            let k = (s / d.max(1e-12)).min(1.0) * m.distance;
            let travel = axis + m.offset();
            return Pose2::new(from.x + k * travel.cos(), from.y + k * travel.sin(), axis);
        }
        s -= d;
        Pose2::new(to.x, to.y, normalize_angle(axis + m.last * (s / r2).min(1.0)))
    }

    fn sample_uniform<R: Rng + ?Sized>(&self, rng: &mut R) -> Pose2 {
        Pose2::new(
            self.min.x + (self.max.x - self.min.x) * rng.random::<f64>(),
            self.min.y + (self.max.y - self.min.y) * rng.random::<f64>(),
            -PI + 2.0 * PI * rng.random::<f64>(),
        )
    }

    fn contains(&self, s: &Pose2) -> bool {
        s.theta.is_finite() && s.x >= self.min.x && s.x < self.max.x && s.y >= self.min.y && s.y < self.max.y
    }

    fn maximum_extent(&self) -> f64 {
        (self.max.x - self.min.x).hypot(self.max.y - self.min.y) + self.half_length_m * 2.0 * PI
    }

    fn measure(&self) -> f64 {
        (self.max.x - self.min.x) * (self.max.y - self.min.y) * 2.0 * PI * self.half_length_m
    }
}

/// Whether the pair at `pose` (beam centre and axis) is clear of every wall and obstacle of
/// `scene`: discs of `radius_m` every 5 cm along the segment between the robot centres (the
/// robots' bodies and the beam between them).
pub fn pair_is_free(scene: &dyn Scene, beam: &Beam, pose: &Pose2, radius_m: f64) -> bool {
    let n = (beam.length_m / 0.05).ceil() as usize;
    (0..=n).all(|k| {
        let s = -0.5 * beam.length_m + beam.length_m * k as f64 / n as f64;
        scene.is_free_of_statics(Vec2::new(pose.x + s * pose.theta.cos(), pose.y + s * pose.theta.sin()), radius_m)
    })
}

/// The pair's path from `start` (beam centre and axis) to the beam centred on `goal`, through
/// `scene`, for robots of footprint `radius_m`: RRT-Connect over [`PairSpace`] (seeded), then
/// shortcut. The goal's axis is the start's if the beam fits there so, else the nearest of
/// the start's turned by multiples of 22.5° that fits.
pub fn plan_pair(
    scene: &dyn Scene,
    beam: &Beam,
    radius_m: f64,
    start: Pose2,
    goal: Vec2,
    seed: u64,
) -> Result<Vec<Pose2>> {
    let footprint = radius_m + PLAN_MARGIN_M;
    let b = scene.bounds();
    let space = PairSpace::new(b.min, b.max, beam.length_m);
    let refuse = |message: String| FleetError::Parameter { name: "carry", message };
    if !pair_is_free(scene, beam, &start, radius_m) {
        return Err(refuse(format!(
            "the pair's start (beam centre ({:.2}, {:.2}), axis {:.2} rad) touches a wall",
            start.x, start.y, start.theta
        )));
    }
    // The start's axis first, then the others by how far they turn from it.
    let mut axes: Vec<f64> = (0..16).map(|k| normalize_angle(start.theta + k as f64 * PI / 8.0)).collect();
    axes.sort_by(|p, q| normalize_angle(p - start.theta).abs().total_cmp(&normalize_angle(q - start.theta).abs()));
    let Some(axis) = axes.into_iter().find(|&a| pair_is_free(scene, beam, &Pose2::new(goal.x, goal.y, a), footprint))
    else {
        return Err(refuse(format!(
            "the beam does not fit at ({:.2}, {:.2}) at any heading: no room for two robots 1.5 m apart",
            goal.x, goal.y
        )));
    };
    let goal = Pose2::new(goal.x, goal.y, axis);
    // Checked every 2 cm of the motion (travel, or the ends' travel while turning).
    let resolution = 0.02 / space.maximum_extent();
    let checker_scene = scene_box(scene);
    let problem = Problem::new(space, start, goal, resolution, {
        let beam = *beam;
        move |p: &Pose2| {
            // The start may sit closer to a wall than the planning margin: it is where the
            // robots stand, so only the bodies are required to be clear there.
            let r = if (p.x - start.x).hypot(p.y - start.y) < 1e-9 && p.theta == start.theta {
                radius_m
            } else {
                footprint
            };
            pair_is_free(&checker_scene, &beam, p, r)
        }
    })
    .map_err(|e| refuse(format!("planning the pair's path: {e}")))?;
    let limits = PlannerLimits { max_iterations: Some(50_000), time_limit: Some(std::time::Duration::from_secs(10)) };
    let solution = RrtConnect::default()
        .solve(&problem, &limits, seed)
        .map_err(|e| refuse(format!("no path for the pair (two robots and the beam) to the goal: {e}")))?;
    let path = shortcut(&problem, &solution.path, 200, seed);
    Ok(align_turns(&problem, path))
}

/// Turns fewer: each inner pose of `path` takes the heading of the travel into it or out of it
/// (along or across, either way) when that shortens the path in [`PairSpace`]'s distance and
/// both motions stay valid — the turn at a corner then happens once, not before and after
/// it. The shortcutting moves points, never headings, so it leaves these turns in.
fn align_turns(problem: &Problem<PairSpace>, mut path: Vec<Pose2>) -> Vec<Pose2> {
    let space = problem.space();
    for _ in 0..3 {
        for i in 1..path.len().saturating_sub(1) {
            let (a, b, c) = (path[i - 1], path[i], path[i + 1]);
            let cost = |m: &Pose2| space.distance(&a, m) + space.distance(m, &c);
            let mut best = (cost(&b), b);
            for (from, to) in [(a, b), (b, c)] {
                let dir = (to.y - from.y).atan2(to.x - from.x);
                for k in 0..4 {
                    let candidate = Pose2::new(b.x, b.y, normalize_angle(dir + k as f64 * FRAC_PI_2));
                    let c_cost = cost(&candidate);
                    if c_cost < best.0 - 1e-9
                        && problem.is_valid(&candidate)
                        && problem.motion_valid(&a, &candidate)
                        && problem.motion_valid(&candidate, &c)
                    {
                        best = (c_cost, candidate);
                    }
                }
            }
            path[i] = best.1;
        }
    }
    path
}

/// The scene's static geometry as owned data the validity checker can keep.
fn scene_box(scene: &dyn Scene) -> ferrobot_core::scene::SceneData {
    ferrobot_core::scene::SceneData {
        name: scene.name().to_string(),
        bounds: scene.bounds(),
        walls: true,
        map: scene.static_map().cloned(),
        obstacles: scene.obstacles().to_vec(),
        objects: Vec::new(),
        bins: Vec::new(),
        line_graph: Default::default(),
        robots: Vec::new(),
    }
}

/// Speed limits of the pair's motions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairLimits {
    /// Translation (m/s, m/s²).
    pub translate: Limits,
    /// Rotation of the pair about its centre (rad/s, rad/s²).
    pub rotate: Limits,
    /// Both robots turning in place under the beam (rad/s, rad/s²).
    pub swivel: Limits,
}

impl Default for PairLimits {
    /// TurtleBot3 Burgers (0.22 m/s, 2.84 rad/s, 3.2 rad/s²), with room left for the follower
    /// to catch up; turning the pair at 0.22 rad/s drives a wheel of the end robots at
    /// 0.83 × 0.22 = 0.18 m/s.
    fn default() -> PairLimits {
        PairLimits { translate: Limits::new(0.2, 0.5), rotate: Limits::new(0.22, 0.5), swivel: Limits::new(1.5, 3.0) }
    }
}

/// What a piece of the timed plan does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PieceKind {
    /// Both robots turn in place; the beam stays still.
    Swivel,
    /// The pair moves along the beam's axis, or across it (robots facing across).
    Translate,
    /// The pair turns about the beam's centre.
    Rotate,
}

#[derive(Clone, Debug)]
struct Piece {
    kind: PieceKind,
    start_s: f64,
    /// The beam's centre and axis, and the robots' heading, at the piece's start.
    centre: Vec2,
    axis: f64,
    heading: f64,
    /// A translation's direction for a positive amount (rad).
    travel: f64,
    /// Signed amount: m for a translation, rad otherwise.
    amount: f64,
    profile: MotionProfile,
}

/// The reference of the pair at one instant of the plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairReference {
    /// Beam centre (m).
    pub centre: Vec2,
    /// Beam axis (rad) and its rate (rad/s).
    pub axis: f64,
    /// Rate of the axis (rad/s).
    pub axis_rate: f64,
    /// The robots' common heading (rad).
    pub heading: f64,
    /// Its rate (rad/s).
    pub heading_rate: f64,
    /// The centre's velocity (m/s).
    pub velocity: Vec2,
}

/// One end's reference: pose, map-frame velocity, forward speed and turn rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EndReference {
    /// Where the robot should be and its heading.
    pub pose: Pose2,
    /// Its velocity (m/s, map frame).
    pub velocity: Vec2,
    /// Forward speed along its heading (m/s).
    pub forward: f64,
    /// Turn rate (rad/s).
    pub turn: f64,
}

impl PairReference {
    /// The reference of the end at `sign` (`+1` leader, `-1` follower) of `beam`.
    pub fn end(&self, beam: &Beam, sign: f64) -> EndReference {
        let h = 0.5 * beam.length_m * sign;
        let (s, c) = self.axis.sin_cos();
        let velocity = Vec2::new(self.velocity.x - h * self.axis_rate * s, self.velocity.y + h * self.axis_rate * c);
        let forward = velocity.x * self.heading.cos() + velocity.y * self.heading.sin();
        EndReference {
            pose: Pose2::new(self.centre.x + h * c, self.centre.y + h * s, self.heading),
            velocity,
            forward,
            turn: self.heading_rate,
        }
    }
}

/// The pair's plan in time: swivels, translations and rotations, each on a trapezoidal
/// profile (at rest between pieces).
#[derive(Clone, Debug)]
pub struct PairTrajectory {
    pieces: Vec<Piece>,
    end: PairReference,
    duration_s: f64,
    length_m: f64,
    turning_rad: f64,
    /// The direction of the translation being added.
    travel: f64,
}

impl PairTrajectory {
    /// The timed plan along `path` (beam centres and axes, as [`plan_pair`] gives) for robots
    /// now facing `heading`.
    pub fn new(path: &[Pose2], heading: f64, limits: &PairLimits) -> Result<PairTrajectory> {
        let first = path
            .first()
            .ok_or_else(|| FleetError::Parameter { name: "carry", message: "an empty path for the pair".into() })?;
        let mut t = PairTrajectory {
            pieces: Vec::new(),
            end: PairReference {
                centre: Vec2::new(first.x, first.y),
                axis: first.theta,
                axis_rate: 0.0,
                heading,
                heading_rate: 0.0,
                velocity: Vec2::new(0.0, 0.0),
            },
            duration_s: 0.0,
            length_m: 0.0,
            turning_rad: 0.0,
            travel: 0.0,
        };
        for w in path.windows(2) {
            let m = PairSpace::motion(&w[0], &w[1]);
            t.rotate(m.first, limits)?;
            t.translate(m.distance, m.offset(), limits)?;
            t.rotate(m.last, limits)?;
        }
        Ok(t)
    }

    fn push(&mut self, kind: PieceKind, amount: f64, limits: Limits) -> Result<()> {
        let profile = MotionProfile::trapezoidal(0.0, amount.abs(), limits)
            .map_err(|e| FleetError::Parameter { name: "carry", message: e.to_string() })?;
        let e = self.end;
        let d = profile.duration();
        self.pieces.push(Piece {
            travel: self.travel,
            kind,
            start_s: self.duration_s,
            centre: e.centre,
            axis: e.axis,
            heading: e.heading,
            amount,
            profile,
        });
        self.duration_s += d;
        if let Some(last) = self.pieces.last() {
            // At rest at the piece's end.
            self.end =
                PairReference { axis_rate: 0.0, heading_rate: 0.0, velocity: Vec2::new(0.0, 0.0), ..piece_at(last, d) };
        }
        Ok(())
    }

    /// Turns the robots (in place) to `target` mod π's nearest representative of heading.
    fn swivel_to(&mut self, target: f64, limits: &PairLimits) -> Result<()> {
        // Either way along (or across) the beam will do: the nearer one.
        let now = self.end.heading;
        let a = normalize_angle(target - now);
        let b = normalize_angle(target + PI - now);
        let turn = if a.abs() <= b.abs() { a } else { b };
        if turn.abs() > 1e-3 {
            self.push(PieceKind::Swivel, turn, limits.swivel)?;
        }
        Ok(())
    }

    fn rotate(&mut self, angle: f64, limits: &PairLimits) -> Result<()> {
        if angle.abs() < 1e-3 {
            return Ok(());
        }
        self.swivel_to(self.end.axis + FRAC_PI_2, limits)?;
        self.turning_rad += angle.abs();
        self.push(PieceKind::Rotate, angle, limits.rotate)
    }

    fn translate(&mut self, distance: f64, offset: f64, limits: &PairLimits) -> Result<()> {
        if distance.abs() < 1e-3 {
            return Ok(());
        }
        self.travel = normalize_angle(self.end.axis + offset);
        self.swivel_to(self.travel, limits)?;
        self.length_m += distance.abs();
        self.push(PieceKind::Translate, distance, limits.translate)
    }

    /// The planned duration (s).
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Distance the beam's centre travels (m).
    pub fn length_m(&self) -> f64 {
        self.length_m
    }

    /// Total turning of the beam (rad).
    pub fn turning_rad(&self) -> f64 {
        self.turning_rad
    }

    /// The pieces' kinds, in order.
    pub fn kinds(&self) -> Vec<PieceKind> {
        self.pieces.iter().map(|p| p.kind).collect()
    }

    /// The pair's reference `t_s` seconds into the plan (at rest at the end after it).
    pub fn sample(&self, t_s: f64) -> PairReference {
        if t_s >= self.duration_s {
            return self.end;
        }
        match self.pieces.iter().rev().find(|p| p.start_s <= t_s) {
            Some(p) => piece_at(p, t_s - p.start_s),
            None => self.pieces.first().map_or(self.end, |p| piece_at(p, 0.0)),
        }
    }
}

/// Piece `p`'s reference `tau` seconds into it.
fn piece_at(p: &Piece, tau: f64) -> PairReference {
    let s = p.profile.sample(tau);
    let sign = p.amount.signum();
    let (pos, rate) = (sign * s.position, sign * s.velocity);
    let still = Vec2::new(0.0, 0.0);
    match p.kind {
        PieceKind::Swivel => PairReference {
            centre: p.centre,
            axis: p.axis,
            axis_rate: 0.0,
            heading: normalize_angle(p.heading + pos),
            heading_rate: rate,
            velocity: still,
        },
        PieceKind::Rotate => PairReference {
            centre: p.centre,
            axis: normalize_angle(p.axis + pos),
            axis_rate: rate,
            heading: normalize_angle(p.heading + pos),
            heading_rate: rate,
            velocity: still,
        },
        PieceKind::Translate => {
            let (sn, cs) = p.travel.sin_cos();
            PairReference {
                centre: Vec2::new(p.centre.x + pos * cs, p.centre.y + pos * sn),
                axis: p.axis,
                axis_rate: 0.0,
                heading: p.heading,
                heading_rate: 0.0,
                velocity: Vec2::new(rate * cs, rate * sn),
            }
        }
    }
}

/// A differential-drive robot's command to track a moving reference (Kanayama et al. 1990):
/// forward speed and turn rate from the reference's, corrected by the error in the robot's
/// frame. Works driving backward (the lateral term follows the reference speed's sign) and on
/// the spot (a pure heading term). Clamped to TurtleBot3 Burger limits.
pub fn track(pose: Pose2, reference: Pose2, forward: f64, turn: f64) -> (f64, f64) {
    let (dx, dy) = (reference.x - pose.x, reference.y - pose.y);
    let (s, c) = pose.theta.sin_cos();
    let ex = c * dx + s * dy;
    let ey = -s * dx + c * dy;
    let et = normalize_angle(reference.theta - pose.theta);
    let (kx, ky, kt, kh) = (2.0, 12.0, 3.0, 4.0);
    let v = forward * et.cos() + kx * ex;
    let w = turn + forward * ky * ey + (kt * forward.abs() + kh) * et.sin();
    (v.clamp(-0.22, 0.22), w.clamp(-2.84, 2.84))
}

#[cfg(test)]
mod tests;
