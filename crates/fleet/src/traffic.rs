//! Sharing the floor: between a robot's skills and its drive, ORCA against the other robots
//! (from the poses and velocities they publish), and narrow passages taken in turn.
//!
//! ORCA alone deadlocks where two robots meet in a passage one robot wide: each waits for the
//! other to make room that does not exist. So a robot claims the passage its path is about to
//! enter (or is in); a robot whose path needs a passage someone else claimed first waits
//! outside it, still under ORCA (so it steps aside for the one coming out), and goes when the
//! claim is released. The earlier claim wins, ties go to the smaller name; a robot already in a
//! passage keeps it. Every robot decides alone from the same published claims: no negotiation
//! rounds, no central traffic server.

use std::sync::Arc;

use ferrobot_core::hardware::Command;
use ferrobot_core::{Pose2, Vec2};
use ferrobot_swarm::{DiffDriveLimits, Orca, OrcaParams, diff_drive_command};

use crate::floor::Floor;
use crate::protocol::LaneClaim;

/// How far ahead along its path a robot claims a passage (m): at 0.22 m/s, 2.7 s before it
/// enters, far more than a status message takes to reach the others.
pub const CLAIM_AHEAD_M: f64 = 0.6;
/// Robots farther than this are not avoided (m).
pub const NEIGHBOUR_DIST_M: f64 = 1.2;

/// Another robot, as its status says.
#[derive(Clone, Debug, PartialEq)]
pub struct Neighbour {
    /// Its name.
    pub name: String,
    /// Where it is (m, map frame).
    pub position: Vec2,
    /// Its velocity (m/s, map frame).
    pub velocity: Vec2,
    /// Its footprint radius (m).
    pub radius_m: f64,
    /// The passage it claims.
    pub claim: Option<LaneClaim>,
}

/// What the traffic layer does with one control step's command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// The command to send to the drive.
    pub command: Command,
    /// The robot is held back for another at a passage.
    pub holding: bool,
    /// The passage this robot claims now.
    pub claim: Option<LaneClaim>,
    /// ORCA changed the command.
    pub avoiding: bool,
}

/// One robot's traffic layer.
#[derive(Clone, Debug)]
pub struct Traffic {
    name: String,
    floor: Arc<Floor>,
    radius_m: f64,
    step_s: f64,
    limits: DiffDriveLimits,
    claim: Option<LaneClaim>,
}

impl Traffic {
    /// The layer of robot `name` (footprint `radius_m`, control period `step_s`) on `floor`.
    pub fn new(name: &str, floor: Arc<Floor>, radius_m: f64, step_s: f64) -> Traffic {
        let limits = DiffDriveLimits {
            max_linear_mps: 0.22,
            max_angular_radps: 1.4,
            heading_gain: 3.0,
            ..DiffDriveLimits::default()
        };
        Traffic { name: name.to_string(), floor, radius_m, step_s, limits, claim: None }
    }

    /// The passage claimed now.
    pub fn claim(&self) -> Option<LaneClaim> {
        self.claim
    }

    /// The first passage along `path` within [`CLAIM_AHEAD_M`] of the path point nearest
    /// `here` (or straight ahead when there is no path and the robot drives forward).
    fn lane_ahead(&self, pose: Pose2, desired: Command, path: &[Vec2]) -> Option<u32> {
        let here = Vec2::new(pose.x, pose.y);
        if path.len() >= 2 {
            // Where the robot is along its path: the nearest point on any segment.
            let mut at = (0usize, 0.0f64, f64::INFINITY);
            for k in 0..path.len() - 1 {
                let (a, b) = (path[k], path[k + 1]);
                let ab = Vec2::new(b.x - a.x, b.y - a.y);
                let length2 = ab.x * ab.x + ab.y * ab.y;
                let t = if length2 > 0.0 {
                    (((here.x - a.x) * ab.x + (here.y - a.y) * ab.y) / length2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let p = Vec2::new(a.x + ab.x * t, a.y + ab.y * t);
                let d = p.distance(here);
                if d < at.2 {
                    at = (k, t, d);
                }
            }
            let (mut k, mut t, _) = at;
            let mut travelled = 0.0;
            while k + 1 < path.len() && travelled <= CLAIM_AHEAD_M {
                let (a, b) = (path[k], path[k + 1]);
                let length = a.distance(b);
                let p = Vec2::new(a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t);
                if let Some(lane) = self.floor.lane_at(p, self.radius_m) {
                    return Some(lane);
                }
                // 5 cm steps along the segment, then on to the next one.
                if length <= 1e-9 || t >= 1.0 {
                    k += 1;
                    t = 0.0;
                    continue;
                }
                let dt = (0.05 / length).min(1.0 - t);
                t += dt;
                travelled += dt * length;
            }
            return None;
        }
        if desired.vx > 0.0 {
            let heading = Vec2::new(pose.theta.cos(), pose.theta.sin());
            let mut d = 0.05;
            while d <= CLAIM_AHEAD_M {
                if let Some(lane) =
                    self.floor.lane_at(Vec2::new(here.x + heading.x * d, here.y + heading.y * d), self.radius_m)
                {
                    return Some(lane);
                }
                d += 0.05;
            }
        }
        None
    }

    /// What an idle robot does when it stands on or next to the end of another robot's path
    /// (`goals`): drive to the nearest free spot at least two footprints and 15 cm from every
    /// such goal, off any narrow passage (`None`: nothing to make way for). Without it an idle
    /// robot parked where a task ends blocks that task for ever: ORCA stops the arriving robot
    /// short of the goal, and nothing moves the one standing on it.
    pub fn make_way(&self, pose: Pose2, goals: &[Vec2]) -> Option<Command> {
        let here = Vec2::new(pose.x, pose.y);
        let clear = 2.0 * self.radius_m + 0.15;
        let blocking: Vec<Vec2> = goals.iter().copied().filter(|g| g.distance(here) < clear).collect();
        if blocking.is_empty() {
            return None;
        }
        let mut best: Option<(f64, Vec2)> = None;
        for ring in 1..=8 {
            let r = 0.1 * ring as f64;
            for k in 0..24 {
                let a = std::f64::consts::TAU * k as f64 / 24.0;
                let p = Vec2::new(here.x + r * a.cos(), here.y + r * a.sin());
                let away = goals.iter().all(|g| g.distance(p) >= clear + 0.05);
                if away && self.floor.is_free(p) && self.floor.lane_at(p, self.radius_m).is_none() {
                    let d = p.distance(here);
                    if best.is_none_or(|(b, _)| d < b) {
                        best = Some((d, p));
                    }
                }
            }
            if best.is_some() {
                break;
            }
        }
        let (_, spot) = best?;
        let error = ferrobot_core::normalize_angle((spot.y - here.y).atan2(spot.x - here.x) - pose.theta);
        Some(if error.abs() > 0.5 {
            Command::new(0.0, 1.2 * error.signum())
        } else {
            Command::new(0.15, (2.0 * error).clamp(-1.2, 1.2))
        })
    }

    /// Decides this step's command: `desired` is what the skill asked for, `velocity` the
    /// robot's own (map frame), `path` the path its skill follows, `neighbours` the other
    /// robots heard from lately, `now_s` the time (s, any clock shared with the neighbours').
    pub fn decide(
        &mut self,
        now_s: f64,
        pose: Pose2,
        velocity: Vec2,
        desired: Command,
        path: &[Vec2],
        neighbours: &[Neighbour],
    ) -> Decision {
        let here = Vec2::new(pose.x, pose.y);
        // In a passage: its centre within half a footprint of it (a robot touching the mouth
        // with its bumper can still wait where it is).
        let inside = self.floor.lane_at(here, 0.5 * self.radius_m);
        let wanted = inside.or_else(|| self.lane_ahead(pose, desired, path));
        let mut holding = false;
        self.claim = match wanted {
            None => None,
            Some(lane) => {
                let mine = self.claim.filter(|c| c.lane == lane).unwrap_or(LaneClaim { lane, since_s: now_s });
                let first_other = neighbours
                    .iter()
                    .filter_map(|n| n.claim.filter(|c| c.lane == lane).map(|c| (c.since_s, n.name.as_str())))
                    .min_by(|a, b| a.0.total_cmp(&b.0).then_with(|| a.1.cmp(b.1)));
                let beaten = first_other.is_some_and(|(since, name)| {
                    since.total_cmp(&mine.since_s).then_with(|| name.cmp(self.name.as_str())).is_lt()
                });
                if beaten && inside != Some(lane) {
                    holding = true;
                    None
                } else {
                    Some(mine)
                }
            }
        };
        let heading = Vec2::new(pose.theta.cos(), pose.theta.sin());
        let wish = if holding { Command::STOP } else { desired };
        let preferred = Vec2::new(heading.x * wish.vx, heading.y * wish.vx);
        let near: Vec<&Neighbour> =
            neighbours.iter().filter(|n| n.position.distance(here) < NEIGHBOUR_DIST_M).collect();
        if near.is_empty() {
            return Decision { command: wish, holding, claim: self.claim, avoiding: false };
        }
        let nearby: Vec<(Vec2, Vec2, f64)> = near.iter().map(|n| (n.position, n.velocity, n.radius_m)).collect();
        let limits = (self.step_s, self.limits.max_linear_mps, NEIGHBOUR_DIST_M);
        let Some((ux, uy)) = orca_velocity(here, velocity, preferred, self.radius_m, limits, &nearby) else {
            return Decision { command: wish, holding, claim: self.claim, avoiding: false };
        };
        if (ux - preferred.x).hypot(uy - preferred.y) < 0.01 {
            return Decision { command: wish, holding, claim: self.claim, avoiding: false };
        }
        if ux.hypot(uy) < 0.02 {
            return Decision { command: Command::STOP, holding, claim: self.claim, avoiding: true };
        }
        let twist = diff_drive_command(ux, uy, pose.theta, &self.limits);
        Decision { command: Command::new(twist.linear, twist.angular), holding, claim: self.claim, avoiding: true }
    }
}

/// One robot's ORCA velocity (m/s) at `here` moving at `velocity` and wishing for `preferred`,
/// among `neighbours` (position, velocity, radius) that are taken to keep their velocities:
/// every disc is the largest footprint plus 3 cm, horizons 1.5 s. `limits` is the control step
/// (s), the speed limit (m/s) and the distance beyond which neighbours are ignored (m). `None`
/// when those are not valid ORCA parameters.
pub(crate) fn orca_velocity(
    here: Vec2,
    velocity: Vec2,
    preferred: Vec2,
    radius_m: f64,
    limits: (f64, f64, f64),
    neighbours: &[(Vec2, Vec2, f64)],
) -> Option<(f64, f64)> {
    let (step_s, max_speed_mps, neighbor_dist_m) = limits;
    let params = OrcaParams {
        time_step_s: step_s,
        neighbor_dist_m,
        max_neighbors: 8,
        time_horizon_s: 1.5,
        time_horizon_obstacles_s: 1.0,
        radius_m: neighbours.iter().map(|n| n.2).fold(radius_m, f64::max) + 0.03,
        max_speed_mps,
        safety_margin: 0.0,
    };
    let mut orca = Orca::new(params).ok()?;
    let me = orca.add_agent(here.x, here.y);
    orca.set_state(me, here.x, here.y, velocity.x, velocity.y);
    orca.set_preferred_velocity(me, preferred.x, preferred.y);
    for &(position, v, _) in neighbours {
        let i = orca.add_agent(position.x, position.y);
        orca.set_state(i, position.x, position.y, v.x, v.y);
        orca.set_preferred_velocity(i, v.x, v.y);
    }
    orca.compute_velocities();
    Some(orca.new_velocity(me))
}
