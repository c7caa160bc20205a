//! The formation thesis's deployment across processes: one leader process and one process per
//! follower robot, each a ROS 2 node over Zenoh, talking on two topics of `std_msgs/String`
//! carrying JSON (as the fleet's [`protocol`](crate::protocol) does):
//!
//! - [`TARGET_TOPIC`], from the leader, 5 times a second: the shape, the spacing, the leader's
//!   pose, every follower's slot by robot name, the places to keep clear of (lost robots), and
//!   an epoch number that grows each time the slots are reassigned. Repeated, so a lost message
//!   costs 0.2 s, never the plan.
//! - [`STATE_TOPIC`], from every member (the leader included), 10 times a second: its pose,
//!   velocity, the epoch and slot it drives to, its error, and how often its own LiDAR made it
//!   stop. Followers avoid each other with ORCA from these; the leader checks completion and
//!   counts contacts from them.
//!
//! The protocol is the in-process one of `ferrobot_swarm::run_formation`: the leader waits for
//! every follower, drives to the team's centroid, assigns slots (Hungarian on squared
//! distances), and declares the formation complete when every live follower has arrived
//! (within half the tolerance) and is within the tolerance of its slot. What differs is how a
//! follower is declared lost: not after a silence but when its process's liveliness token
//! vanishes ([`Context::watch_nodes`]); the leader then plans the shape again for the others,
//! keeping clear of the lost robot's last pose, under a new epoch.
//!
//! [`FormationLeader`] and [`SlotDriver`] are the pure parts (no network); [`run_leader`] and
//! [`run_follower`] the processes' loops.

use std::collections::{BTreeMap, HashMap};
use std::time::{Duration, Instant};

use ferrobot_core::hardware::{Command, LaserScan};
use ferrobot_core::robot::Robot;
use ferrobot_core::scene::SceneData;
use ferrobot_core::{Pose2, Vec2};
use ferrobot_ros::msgs::std_msgs::StringMessage;
use ferrobot_ros::wire::Qos;
use ferrobot_ros::{Context, NodeWatch, Publisher, RosRobot, RosRobotOptions};
use ferrobot_swarm::{CostMatrix, DiffDriveLimits, Shape, diff_drive_command, hungarian};
use serde::{Deserialize, Serialize};

use crate::error::{FleetError, Result};

mod policy;
mod process;

pub use policy::{POLICY_SPEED_SCALE, PolicyDriver, policy_beams, policy_command, policy_observation};
pub use process::{
    FollowerController, FollowerOptions, FollowerSummary, LeaderOptions, LeaderReport, LostFollower, run_follower,
    run_leader,
};

/// The leader's targets.
pub const TARGET_TOPIC: &str = "/formation/target";
/// Every member's state.
pub const STATE_TOPIC: &str = "/formation/state";
/// The leader's node name (followers watch its liveliness token).
pub const LEADER_NODE: &str = "formation_leader";
/// Prefix of a follower's node name: `formation_follower_<robot>`.
pub const FOLLOWER_NODE_PREFIX: &str = "formation_follower_";
/// How often members publish their state (s).
pub const STATE_PERIOD_S: f64 = 0.1;
/// How often the leader repeats its target (s).
pub const TARGET_PERIOD_S: f64 = 0.2;
/// A member not heard from for this long is not avoided any more (s).
const STATE_STALE_S: f64 = 1.0;

/// The node name of robot `robot`'s follower process.
pub fn follower_node_name(robot: &str) -> String {
    format!("{FOLLOWER_NODE_PREFIX}{}", robot.replace(|c: char| !c.is_ascii_alphanumeric() && c != '_', "_"))
}

/// One follower's slot in a plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlotAssignment {
    /// The follower robot.
    pub robot: String,
    /// Its slot in the map frame (m).
    pub slot: [f64; 2],
}

/// What the leader broadcasts on [`TARGET_TOPIC`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FormationTarget {
    /// The plan's number: 0 while the leader gathers the team (no slots yet), then 1, 2, … each
    /// time the slots are (re)assigned. Followers drive to the highest epoch they have heard.
    pub epoch: u32,
    /// When it was sent (s, Unix time).
    pub stamp_s: f64,
    /// Seconds since the leader heard every follower (the formation's start), if it has.
    pub elapsed_s: Option<f64>,
    /// The shape's name (`line`, `circle`, …).
    pub shape: String,
    /// Distance between neighbouring slots (m).
    pub spacing_m: f64,
    /// The leader's pose: x, y (m), yaw (rad).
    pub leader: [f64; 3],
    /// Every live follower's slot.
    pub slots: Vec<SlotAssignment>,
    /// Where lost robots were last heard (m): their bodies may still stand there.
    pub keep_clear: Vec<[f64; 2]>,
    /// The leader has declared this epoch's formation complete.
    pub complete: bool,
    /// The leader is done: followers stop and exit.
    pub finished: bool,
}

/// Who sends a [`MemberState`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// The leader (robot 0).
    Leader,
    /// A follower.
    Follower,
}

/// What a member publishes on [`STATE_TOPIC`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MemberState {
    /// The robot's name.
    pub robot: String,
    /// Leader or follower.
    pub role: Role,
    /// When (s, Unix time).
    pub stamp_s: f64,
    /// The epoch whose slot it drives to (0: none yet).
    pub epoch: u32,
    /// Where it is: x, y (m), yaw (rad).
    pub pose: [f64; 3],
    /// Its velocity in the map frame (m/s).
    pub velocity: [f64; 2],
    /// Its footprint radius (m).
    pub radius_m: f64,
    /// Its slot in that epoch.
    pub slot: Option<[f64; 2]>,
    /// Its distance from the slot (m).
    pub error_m: Option<f64>,
    /// It reached the slot (within half the tolerance) in this epoch and holds it.
    pub arrived: bool,
    /// Control steps its own LiDAR stopped its forward motion (a return too close ahead).
    pub scan_stops: u32,
    /// The closest LiDAR return ahead in its latest scan (m from the sensor).
    pub closest_ahead_m: Option<f64>,
    /// How far it has driven since its process started, from its odometry (m).
    #[serde(default)]
    pub path_m: f64,
}

/// The leader's formation: what it plans with.
#[derive(Clone, Debug)]
pub struct FormationSpec {
    /// The shape.
    pub shape: Shape,
    /// Its name, as broadcast.
    pub shape_name: String,
    /// Distance between neighbouring slots (m).
    pub spacing_m: f64,
    /// Robot footprint radius (m).
    pub radius_m: f64,
    /// Largest slot error of a complete formation (m).
    pub tolerance_m: f64,
    /// How far a lost robot may have rolled after it was last heard, besides its body (m).
    pub keep_out_slack_m: f64,
}

/// Slots (absolute, m) for `count` followers around a leader at `leader`: the shape, pushed up
/// until none is near the leader, rotated in 5° steps (then scaled up) until none is near a
/// place in `keep_clear` — the in-process formation's rule.
pub fn plan_slots(spec: &FormationSpec, count: usize, leader: Vec2, keep_clear: &[Vec2]) -> Vec<Vec2> {
    let mut offsets = spec.shape.slots(count, spec.spacing_m);
    let clearance = 2.0 * spec.radius_m + 0.3;
    let nearest = offsets.iter().map(|p| p.0.hypot(p.1)).fold(f64::INFINITY, f64::min);
    if nearest < clearance {
        let lowest = offsets.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let shift = clearance - lowest;
        offsets.iter_mut().for_each(|p| p.1 += shift);
    }
    let keep_out = 2.0 * spec.radius_m + spec.keep_out_slack_m;
    for scale in [1.0, 1.15, 1.3, 1.5, 1.75, 2.0, 2.5, 3.0] {
        for k in 0..72 {
            let (s, c) = (k as f64 * 5.0).to_radians().sin_cos();
            let candidate: Vec<Vec2> = offsets
                .iter()
                .map(|p| Vec2::new(leader.x + scale * (c * p.0 - s * p.1), leader.y + scale * (s * p.0 + c * p.1)))
                .collect();
            if candidate.iter().all(|p| keep_clear.iter().all(|q| p.distance(*q) >= keep_out)) {
                return candidate;
            }
        }
    }
    offsets.iter().map(|p| Vec2::new(leader.x + p.0, leader.y + p.1)).collect()
}

/// Each robot's slot: the Hungarian method on squared distances (the sum of squared travel is
/// smallest, so paths do not cross needlessly). `robots` and `slots` have the same length.
pub fn assign_slots(robots: &[(String, Vec2)], slots: &[Vec2]) -> Result<Vec<SlotAssignment>> {
    if robots.len() != slots.len() {
        return Err(FleetError::Parameter {
            name: "slots",
            message: format!("{} robots for {} slots", robots.len(), slots.len()),
        });
    }
    if robots.is_empty() {
        return Ok(Vec::new());
    }
    let from: Vec<(f64, f64)> = robots.iter().map(|(_, p)| (p.x, p.y)).collect();
    let to: Vec<(f64, f64)> = slots.iter().map(|p| (p.x, p.y)).collect();
    let costs = CostMatrix::from_distances(&from, &to, true)
        .map_err(|e| FleetError::Parameter { name: "slots", message: e.to_string() })?;
    let slot_of = hungarian(&costs);
    Ok(robots
        .iter()
        .zip(slot_of)
        .map(|((name, _), k)| SlotAssignment { robot: name.clone(), slot: [slots[k].x, slots[k].y] })
        .collect())
}

/// What the leader knows of one follower.
#[derive(Clone, Debug, Default)]
struct Member {
    alive: bool,
    state: Option<MemberState>,
}

/// The leader's bookkeeping, without any network: who is alive, the current plan, the
/// completion rule. [`run_leader`] feeds it what it hears.
#[derive(Clone, Debug)]
pub struct FormationLeader {
    spec: FormationSpec,
    members: BTreeMap<String, Member>,
    lost: Vec<(String, Option<Vec2>)>,
    epoch: u32,
    slots: Vec<SlotAssignment>,
}

impl FormationLeader {
    /// A leader expecting `followers`.
    pub fn new(spec: FormationSpec, followers: &[String]) -> FormationLeader {
        let members = followers.iter().map(|f| (f.clone(), Member { alive: true, state: None })).collect();
        FormationLeader { spec, members, lost: Vec::new(), epoch: 0, slots: Vec::new() }
    }

    /// The spec it plans with.
    pub fn spec(&self) -> &FormationSpec {
        &self.spec
    }

    /// Takes a follower's state (others' and unknown robots' are ignored; a lost robot stays lost).
    pub fn on_state(&mut self, state: MemberState) {
        if state.role != Role::Follower {
            return;
        }
        if let Some(m) = self.members.get_mut(&state.robot)
            && m.alive
        {
            m.state = Some(state);
        }
    }

    /// Marks `robot` lost (its liveliness token vanished); `true` when it was a live follower.
    pub fn on_lost(&mut self, robot: &str) -> bool {
        let Some(m) = self.members.get_mut(robot) else { return false };
        if !m.alive {
            return false;
        }
        m.alive = false;
        let last = m.state.as_ref().map(|s| Vec2::new(s.pose[0], s.pose[1]));
        self.lost.push((robot.to_string(), last));
        self.slots.retain(|s| s.robot != robot);
        true
    }

    /// The live followers, by name.
    pub fn live(&self) -> Vec<String> {
        self.members.iter().filter(|(_, m)| m.alive).map(|(n, _)| n.clone()).collect()
    }

    /// The followers lost so far, in the order they were lost.
    pub fn lost(&self) -> Vec<String> {
        self.lost.iter().map(|(n, _)| n.clone()).collect()
    }

    /// Every live follower has reported at least once.
    pub fn all_heard(&self) -> bool {
        self.members.values().all(|m| !m.alive || m.state.is_some())
    }

    /// The current epoch (0 before the first plan).
    pub fn epoch(&self) -> u32 {
        self.epoch
    }

    /// The current plan's slots.
    pub fn slots(&self) -> &[SlotAssignment] {
        &self.slots
    }

    /// The centroid of the leader at `leader` and every live follower heard.
    pub fn centroid(&self, leader: Vec2) -> Vec2 {
        let mut sum = leader;
        let mut count = 1.0;
        for s in self.members.values().filter(|m| m.alive).filter_map(|m| m.state.as_ref()) {
            sum = Vec2::new(sum.x + s.pose[0], sum.y + s.pose[1]);
            count += 1.0;
        }
        Vec2::new(sum.x / count, sum.y / count)
    }

    /// Plans the shape for the live followers around the leader at `leader`, keeping clear of
    /// lost robots' last places, and starts a new epoch.
    pub fn plan(&mut self, leader: Vec2) -> Result<u32> {
        let live: Vec<(String, Vec2)> = self
            .members
            .iter()
            .filter(|(_, m)| m.alive)
            .map(|(n, m)| (n.clone(), m.state.as_ref().map_or(leader, |s| Vec2::new(s.pose[0], s.pose[1]))))
            .collect();
        let slots = plan_slots(&self.spec, live.len(), leader, &self.keep_clear());
        self.slots = assign_slots(&live, &slots)?;
        self.epoch += 1;
        Ok(self.epoch)
    }

    /// Where lost robots were last heard.
    pub fn keep_clear(&self) -> Vec<Vec2> {
        self.lost.iter().filter_map(|(_, p)| *p).collect()
    }

    /// The completion rule (the in-process one): every live follower's latest state is of the
    /// current epoch, says it arrived, and puts it within the tolerance of its slot (the
    /// leader measures the distance from the reported pose). `Some(largest error)` when
    /// complete; `None` before the first plan, with no live follower, or while one is off.
    pub fn complete(&self) -> Option<f64> {
        if self.epoch == 0 || self.slots.is_empty() {
            return None;
        }
        let mut worst: f64 = 0.0;
        for (name, m) in self.members.iter().filter(|(_, m)| m.alive) {
            let slot = self.slots.iter().find(|s| &s.robot == name)?;
            let state = m.state.as_ref()?;
            if state.epoch != self.epoch || !state.arrived {
                return None;
            }
            let error = (state.pose[0] - slot.slot[0]).hypot(state.pose[1] - slot.slot[1]);
            if error > self.spec.tolerance_m {
                return None;
            }
            worst = worst.max(error);
        }
        Some(worst)
    }

    /// The largest distance of a live follower's latest reported pose from its slot (m;
    /// infinite before the first plan).
    pub fn formation_error(&self) -> f64 {
        if self.epoch == 0 {
            return f64::INFINITY;
        }
        self.slots
            .iter()
            .filter_map(|s| {
                let state = self.members.get(&s.robot)?.state.as_ref()?;
                Some((state.pose[0] - s.slot[0]).hypot(state.pose[1] - s.slot[1]))
            })
            .fold(0.0, f64::max)
    }
}

/// The LiDAR's forward veto on a forward speed `linear` (m/s) with the closest return ahead
/// `closest_ahead_m` (m from the sensor), by `driver`'s radius and gaps: no forward motion
/// within `stop_gap_m` of the body, slower within `slow_gap_m`. The speed to drive, and whether
/// it stopped a forward motion.
pub fn scan_veto(linear: f64, closest_ahead_m: Option<f64>, driver: &SlotDriver) -> (f64, bool) {
    let Some(ahead) = closest_ahead_m else { return (linear, false) };
    let gap = ahead - driver.radius_m;
    if gap < driver.stop_gap_m {
        (0.0, linear > 0.0)
    } else if gap < driver.slow_gap_m {
        (linear * (gap - driver.stop_gap_m) / (driver.slow_gap_m - driver.stop_gap_m), false)
    } else {
        (linear, false)
    }
}

/// What [`SlotDriver::command`] decided.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveDecision {
    /// The command for the drive.
    pub command: Command,
    /// The robot holds its goal (reached within half the tolerance, not pushed off by more
    /// than the tolerance since).
    pub arrived: bool,
    /// Its LiDAR stopped its forward motion this step.
    pub scan_stop: bool,
    /// The closest return ahead (m from the sensor).
    pub closest_ahead_m: Option<f64>,
}

/// Another member as its state says (or a lost robot's body, standing still).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Other {
    /// Where it is (m).
    pub position: Vec2,
    /// Its velocity (m/s).
    pub velocity: Vec2,
    /// Its footprint radius (m).
    pub radius_m: f64,
}

/// A differential-drive robot's way to its goal: a holonomic wish toward the goal, ORCA
/// against the others, turned into forward speed and turn rate, and its own LiDAR's veto: no
/// forward motion while a return lies within `stop_gap_m` of its body in the ±30° ahead,
/// slower within `slow_gap_m`.
#[derive(Clone, Debug)]
pub struct SlotDriver {
    /// Drive limits (TurtleBot3 Burger: 0.22 m/s).
    pub limits: DiffDriveLimits,
    /// Footprint radius (m).
    pub radius_m: f64,
    /// The formation's tolerance (m): arrival within half of it, held until pushed past it.
    pub tolerance_m: f64,
    /// Control period (s).
    pub step_s: f64,
    /// No forward motion with a return this close to the body ahead (m).
    pub stop_gap_m: f64,
    /// Slower with a return this close to the body ahead (m).
    pub slow_gap_m: f64,
    /// The deceleration it plans its stop on the slot with (m/s²), well under the Burger's
    /// 2.5 m/s² so the state's and command's latency (≈ 0.1 s) does not overshoot the slot.
    pub brake_mps2: f64,
    arrived: bool,
}

impl SlotDriver {
    /// A TurtleBot3 Burger's driver.
    pub fn new(radius_m: f64, tolerance_m: f64, step_s: f64) -> SlotDriver {
        SlotDriver {
            // The Burger's own limits (ROBOTIS): 0.22 m/s and 2.84 rad/s; it turns toward the
            // slot while it drives (forward speed times the cosine of the heading error).
            limits: DiffDriveLimits {
                max_linear_mps: 0.22,
                max_angular_radps: 2.84,
                heading_gain: 3.0,
                ..DiffDriveLimits::default()
            },
            radius_m,
            tolerance_m,
            step_s,
            stop_gap_m: 0.05,
            slow_gap_m: 0.25,
            brake_mps2: 0.5,
            arrived: false,
        }
    }

    /// Forgets the arrival (a new goal).
    pub fn reset(&mut self) {
        self.arrived = false;
    }

    /// The arrival rule, `error` m from the goal: arrived within half the tolerance, held until
    /// pushed past the tolerance. Whether the robot holds its goal now.
    pub fn hold(&mut self, error: f64) -> bool {
        if error <= 0.5 * self.tolerance_m {
            self.arrived = true;
        } else if error > self.tolerance_m {
            self.arrived = false;
        }
        self.arrived
    }

    /// The closest return within ±30° of straight ahead (m from the sensor).
    pub fn closest_ahead(scan: &LaserScan) -> Option<f64> {
        let cone = 30f64.to_radians();
        scan.ranges_m
            .iter()
            .enumerate()
            .filter(|(i, r)| {
                r.is_finite()
                    && **r >= scan.range_min_m
                    && ferrobot_core::normalize_angle(scan.angle_of(*i)).abs() <= cone
            })
            .map(|(_, r)| *r)
            .fold(None, |best: Option<f64>, r| Some(best.map_or(r, |b| b.min(r))))
    }

    /// This step's command toward `goal` (none: stand still) from `pose` moving at `velocity`
    /// (map frame), avoiding `others`, vetoed by `scan`.
    pub fn command(
        &mut self,
        pose: Pose2,
        velocity: Vec2,
        goal: Option<Vec2>,
        others: &[Other],
        scan: Option<&LaserScan>,
    ) -> DriveDecision {
        let here = Vec2::new(pose.x, pose.y);
        let closest_ahead_m = scan.and_then(Self::closest_ahead);
        let Some(goal) = goal else {
            self.arrived = false;
            return DriveDecision { command: Command::STOP, arrived: false, scan_stop: false, closest_ahead_m };
        };
        let error = here.distance(goal);
        if self.hold(error) {
            return DriveDecision { command: Command::STOP, arrived: true, scan_stop: false, closest_ahead_m };
        }
        // Full speed until a braking distance from the slot, then as fast as a constant
        // deceleration of `brake_mps2` allows to stop on it (the in-process agents reach their
        // slot at full speed in one step; a linear slow-down over the last 0.3 m, as here
        // before, spent some 2 s per robot creeping the last centimetres).
        let speed = self.limits.max_linear_mps.min((2.0 * self.brake_mps2 * error).sqrt()).max(0.02);
        let wish = Vec2::new((goal.x - here.x) / error * speed, (goal.y - here.y) / error * speed);
        let near: Vec<&Other> = others.iter().filter(|o| o.position.distance(here) < 1.5).collect();
        let (ux, uy) = if near.is_empty() {
            (wish.x, wish.y)
        } else {
            let nearby: Vec<(Vec2, Vec2, f64)> = near.iter().map(|o| (o.position, o.velocity, o.radius_m)).collect();
            let limits = (self.step_s, self.limits.max_linear_mps, 1.5);
            crate::traffic::orca_velocity(here, velocity, wish, self.radius_m, limits, &nearby)
                .unwrap_or((wish.x, wish.y))
        };
        let twist = diff_drive_command(ux, uy, pose.theta, &self.limits);
        let (linear, scan_stop) = scan_veto(twist.linear, closest_ahead_m, self);
        DriveDecision { command: Command::new(linear, twist.angular), arrived: false, scan_stop, closest_ahead_m }
    }
}
