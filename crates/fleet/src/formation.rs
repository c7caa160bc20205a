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
use ferrobot_ros::{Context, NodeWatch, RosRobot, RosRobotOptions};
use ferrobot_swarm::{CostMatrix, DiffDriveLimits, Orca, OrcaParams, Shape, diff_drive_command, hungarian};
use serde::{Deserialize, Serialize};

use crate::contacts::Contacts;
use crate::error::{FleetError, Result};
use crate::protocol::now_s;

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
    arrived: bool,
}

impl SlotDriver {
    /// A TurtleBot3 Burger's driver.
    pub fn new(radius_m: f64, tolerance_m: f64, step_s: f64) -> SlotDriver {
        SlotDriver {
            limits: DiffDriveLimits {
                max_linear_mps: 0.22,
                max_angular_radps: 1.8,
                heading_gain: 3.0,
                ..DiffDriveLimits::default()
            },
            radius_m,
            tolerance_m,
            step_s,
            stop_gap_m: 0.05,
            slow_gap_m: 0.25,
            arrived: false,
        }
    }

    /// Forgets the arrival (a new goal).
    pub fn reset(&mut self) {
        self.arrived = false;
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
        if error <= 0.5 * self.tolerance_m {
            self.arrived = true;
        } else if error > self.tolerance_m {
            self.arrived = false;
        }
        if self.arrived {
            return DriveDecision { command: Command::STOP, arrived: true, scan_stop: false, closest_ahead_m };
        }
        // Full speed far away, slowing over the last 0.3 m so it stops on the slot.
        let speed = self.limits.max_linear_mps.min(0.75 * error).max(0.02);
        let wish = Vec2::new((goal.x - here.x) / error * speed, (goal.y - here.y) / error * speed);
        let near: Vec<&Other> = others.iter().filter(|o| o.position.distance(here) < 1.5).collect();
        let (ux, uy) = if near.is_empty() {
            (wish.x, wish.y)
        } else {
            let params = OrcaParams {
                time_step_s: self.step_s,
                neighbor_dist_m: 1.5,
                max_neighbors: 8,
                time_horizon_s: 1.5,
                time_horizon_obstacles_s: 1.0,
                radius_m: near.iter().map(|o| o.radius_m).fold(self.radius_m, f64::max) + 0.03,
                max_speed_mps: self.limits.max_linear_mps,
                safety_margin: 0.0,
            };
            match Orca::new(params) {
                Ok(mut orca) => {
                    let me = orca.add_agent(here.x, here.y);
                    orca.set_state(me, here.x, here.y, velocity.x, velocity.y);
                    orca.set_preferred_velocity(me, wish.x, wish.y);
                    for o in &near {
                        let i = orca.add_agent(o.position.x, o.position.y);
                        orca.set_state(i, o.position.x, o.position.y, o.velocity.x, o.velocity.y);
                        orca.set_preferred_velocity(i, o.velocity.x, o.velocity.y);
                    }
                    orca.compute_velocities();
                    orca.new_velocity(me)
                }
                Err(_) => (wish.x, wish.y),
            }
        };
        let twist = diff_drive_command(ux, uy, pose.theta, &self.limits);
        let mut linear = twist.linear;
        let mut scan_stop = false;
        if let Some(ahead) = closest_ahead_m {
            let gap = ahead - self.radius_m;
            if gap < self.stop_gap_m {
                scan_stop = linear > 0.0;
                linear = 0.0;
            } else if gap < self.slow_gap_m {
                linear *= (gap - self.stop_gap_m) / (self.slow_gap_m - self.stop_gap_m);
            }
        }
        DriveDecision { command: Command::new(linear, twist.angular), arrived: false, scan_stop, closest_ahead_m }
    }
}

/// The robot's velocity in the map frame.
fn world_velocity(robot: &dyn Robot) -> Vec2 {
    let v = robot.velocity();
    let theta = robot.pose().theta;
    Vec2::new(v.vx * theta.cos() - v.vy * theta.sin(), v.vx * theta.sin() + v.vy * theta.cos())
}

/// Connects to robot `name` (topics under `/<name>`) over ROS 2.
fn connect_robot(context: &Context, name: &str, radius_m: f64, step_s: f64, prior: SceneData) -> Result<RosRobot> {
    let mut options = RosRobotOptions::new(name, &format!("/{name}"));
    options.radius_m = radius_m;
    options.step_s = step_s;
    options.connect_timeout = Duration::from_secs(30);
    Ok(RosRobot::connect(context, options, prior)?)
}

/// Members heard lately, by name (not `me`).
#[derive(Debug, Default)]
struct Heard {
    states: HashMap<String, (MemberState, Instant)>,
}

impl Heard {
    fn take(&mut self, state: MemberState, me: &str) {
        if state.robot != me {
            self.states.insert(state.robot.clone(), (state, Instant::now()));
        }
    }

    fn others(&mut self, keep_clear: &[[f64; 2]], radius_m: f64) -> Vec<Other> {
        self.states.retain(|_, (_, at)| at.elapsed().as_secs_f64() < STATE_STALE_S);
        let mut out: Vec<Other> = self
            .states
            .values()
            .map(|(s, _)| Other {
                position: Vec2::new(s.pose[0], s.pose[1]),
                velocity: Vec2::new(s.velocity[0], s.velocity[1]),
                radius_m: s.radius_m,
            })
            .collect();
        out.extend(keep_clear.iter().map(|p| Other {
            position: Vec2::new(p[0], p[1]),
            velocity: Vec2::new(0.0, 0.0),
            radius_m,
        }));
        out
    }
}

/// How a follower process reaches its robot.
#[derive(Clone, Debug)]
pub struct FollowerOptions {
    /// The robot's name (its topics live under `/<name>`).
    pub robot: String,
    /// What the robot knows of the world beforehand.
    pub prior: SceneData,
    /// Footprint radius (m).
    pub radius_m: f64,
    /// Control period (s).
    pub step_s: f64,
    /// The formation's tolerance (m).
    pub tolerance_m: f64,
    /// Give up when no leader has been heard for this long after the start (s).
    pub leader_timeout_s: f64,
}

/// How a follower process ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FollowerSummary {
    /// The robot.
    pub robot: String,
    /// The last epoch it drove to.
    pub epoch: u32,
    /// Steps its LiDAR stopped it.
    pub scan_stops: u32,
    /// Why it stopped: the leader finished, or the leader's token vanished.
    pub reason: String,
}

/// Whether the leader is on the network, from its liveliness token.
struct LeaderWatch {
    watch: NodeWatch,
    seen: bool,
    gone_since: Option<Instant>,
}

impl LeaderWatch {
    fn update(&mut self) {
        for event in self.watch.drain() {
            if event.node.node == LEADER_NODE {
                self.seen |= event.alive;
                self.gone_since = if event.alive { None } else { Some(event.at) };
            }
        }
    }
}

/// A follower process's loop: connects to its robot, drives to the slot of the highest epoch
/// heard, avoiding the other members (ORCA from their states, lost robots from the target's
/// keep-clear list) and whatever its own LiDAR sees ahead, and publishes its state, until the
/// leader finishes or its liveliness token has been gone for 2 s.
pub fn run_follower(context: &Context, options: FollowerOptions) -> Result<FollowerSummary> {
    let node = context.node("/", &follower_node_name(&options.robot))?;
    let targets = node.subscription::<StringMessage>(TARGET_TOPIC, Qos::reliable(50))?;
    let states = node.subscription::<StringMessage>(STATE_TOPIC, Qos::reliable(500))?;
    let state_out = node.publisher::<StringMessage>(STATE_TOPIC, Qos::reliable(10))?;
    let mut leader = LeaderWatch { watch: context.watch_nodes()?, seen: false, gone_since: None };
    let mut robot = connect_robot(context, &options.robot, options.radius_m, options.step_s, options.prior.clone())?;
    let mut driver = SlotDriver::new(options.radius_m, options.tolerance_m, options.step_s);
    let mut heard = Heard::default();
    let mut target: Option<FormationTarget> = None;
    let mut slot: Option<Vec2> = None;
    let mut scan_stops = 0u32;
    let mut last_state: Option<Instant> = None;
    let started = Instant::now();
    let summary = |epoch: u32, scan_stops: u32, reason: &str| FollowerSummary {
        robot: options.robot.clone(),
        epoch,
        scan_stops,
        reason: reason.to_string(),
    };
    loop {
        leader.update();
        for r in targets.drain() {
            let Ok(t) = serde_json::from_str::<FormationTarget>(&r.message.data) else { continue };
            if target.as_ref().is_none_or(|old| t.epoch >= old.epoch) {
                let mine = t.slots.iter().find(|s| s.robot == options.robot).map(|s| Vec2::new(s.slot[0], s.slot[1]));
                if mine != slot {
                    driver.reset();
                    slot = mine;
                }
                target = Some(t);
            }
        }
        let epoch = target.as_ref().map_or(0, |t| t.epoch);
        if target.as_ref().is_some_and(|t| t.finished) {
            stop(&mut robot);
            return Ok(summary(epoch, scan_stops, "the leader finished"));
        }
        if leader.gone_since.is_some_and(|t| t.elapsed() > Duration::from_secs(2)) {
            stop(&mut robot);
            return Ok(summary(epoch, scan_stops, "the leader's liveliness token vanished"));
        }
        if !leader.seen && started.elapsed().as_secs_f64() > options.leader_timeout_s {
            stop(&mut robot);
            return Err(FleetError::Parameter {
                name: "leader",
                message: format!("no formation leader on the network after {:.0} s", options.leader_timeout_s),
            });
        }
        for r in states.drain() {
            if let Ok(s) = serde_json::from_str::<MemberState>(&r.message.data) {
                heard.take(s, &options.robot);
            }
        }
        let keep_clear = target.as_ref().map(|t| t.keep_clear.clone()).unwrap_or_default();
        let others = heard.others(&keep_clear, options.radius_m);
        let pose = robot.pose();
        let velocity = world_velocity(&robot);
        let scan = robot.last_scan();
        let decision = driver.command(pose, velocity, slot, &others, scan.as_ref());
        scan_stops += u32::from(decision.scan_stop);
        if let Some(drive) = robot.drive() {
            drive.send_command(&decision.command).map_err(robot_error)?;
        }
        robot.step().map_err(robot_error)?;
        if last_state.is_none_or(|t| t.elapsed().as_secs_f64() >= STATE_PERIOD_S) {
            last_state = Some(Instant::now());
            let pose = robot.pose();
            let v = world_velocity(&robot);
            let state = MemberState {
                robot: options.robot.clone(),
                role: Role::Follower,
                stamp_s: now_s(),
                epoch,
                pose: [pose.x, pose.y, pose.theta],
                velocity: [v.x, v.y],
                radius_m: options.radius_m,
                slot: slot.map(|s| [s.x, s.y]),
                error_m: slot.map(|s| s.distance(Vec2::new(pose.x, pose.y))),
                arrived: decision.arrived,
                scan_stops,
                closest_ahead_m: decision.closest_ahead_m,
            };
            if let Ok(data) = serde_json::to_string(&state) {
                // A state lost is replaced 0.1 s later.
                let _ = state_out.publish(&StringMessage { data });
            }
        }
    }
}

/// The robot's own failure (its odometry stopped: the world process is gone), said as such.
fn robot_error(e: ferrobot_core::CoreError) -> FleetError {
    FleetError::Parameter { name: "robot", message: e.to_string() }
}

fn stop(robot: &mut RosRobot) {
    if let Some(drive) = robot.drive() {
        let _ = drive.send_command(&Command::STOP);
    }
    let _ = robot.step();
}

/// How the leader process runs.
#[derive(Clone, Debug)]
pub struct LeaderOptions {
    /// The leader's own robot (its topics live under `/<name>`).
    pub robot: String,
    /// The follower robots.
    pub followers: Vec<String>,
    /// What it plans.
    pub spec: FormationSpec,
    /// What the robot knows of the world beforehand.
    pub prior: SceneData,
    /// Control period (s).
    pub step_s: f64,
    /// Wait this long for every follower to report (s).
    pub join_timeout_s: f64,
    /// Give up this long after the start (s).
    pub time_limit_s: f64,
}

/// A follower the leader lost.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LostFollower {
    /// The robot.
    pub robot: String,
    /// When its token vanished (s after the formation's start; negative: before it).
    pub lost_s: f64,
    /// The epoch the leader planned without it.
    pub epoch: u32,
}

/// What the leader measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeaderReport {
    /// Robots, the leader included.
    pub robots: usize,
    /// The shape.
    pub shape: String,
    /// The leader declared the formation complete.
    pub converged: bool,
    /// From hearing every follower to completion (or to giving up) (s, wall clock).
    pub time_s: f64,
    /// From the leader's start until it heard every follower (s): the processes' start-up.
    pub startup_s: f64,
    /// The leader's drive to the team's centroid (s), part of `time_s`.
    pub gather_s: f64,
    /// Largest distance of a live follower's reported pose from its slot at the end (m; none
    /// before the first plan).
    pub formation_error_m: Option<f64>,
    /// Contacts between members from their states (footprints overlapping by more than 1 cm),
    /// counted once until they part.
    pub collisions: u32,
    /// Smallest gap between two members' footprints over the run (m; none with no two heard).
    pub min_clearance_m: Option<f64>,
    /// Plans broadcast (1 + reassignments).
    pub epochs: u32,
    /// Followers lost (liveliness token gone) and the plan made without them.
    pub lost: Vec<LostFollower>,
    /// Live followers at the end.
    pub followers: usize,
    /// Steps the followers' LiDARs stopped them, summed from their last states.
    pub scan_stops: u32,
    /// Member states heard.
    pub states_heard: u64,
    /// Why the run ended without completion.
    pub aborted: Option<String>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Listening,
    Gathering,
    Monitoring,
}

/// The leader process's loop: drives its robot, waits for every follower, gathers at the
/// team's centroid, plans and broadcasts the slots, re-plans when a follower's liveliness token
/// vanishes, and returns when the formation is complete (or the time limit passes).
pub fn run_leader(context: &Context, options: LeaderOptions) -> Result<LeaderReport> {
    let node = context.node("/", LEADER_NODE)?;
    let target_out = node.publisher::<StringMessage>(TARGET_TOPIC, Qos::reliable(10))?;
    let states = node.subscription::<StringMessage>(STATE_TOPIC, Qos::reliable(1000))?;
    let state_out = node.publisher::<StringMessage>(STATE_TOPIC, Qos::reliable(10))?;
    let watch = context.watch_nodes()?;
    let radius = options.spec.radius_m;
    let mut robot = connect_robot(context, &options.robot, radius, options.step_s, options.prior.clone())?;
    let mut leader = FormationLeader::new(options.spec.clone(), &options.followers);
    let mut driver = SlotDriver::new(radius, options.spec.tolerance_m, options.step_s);
    let mut heard = Heard::default();
    let mut contacts = Contacts::new();
    let mut lost: Vec<LostFollower> = Vec::new();
    let mut phase = Phase::Listening;
    let begun = Instant::now();
    let mut started: Option<Instant> = None;
    let mut startup_s = 0.0;
    let mut gather_goal: Option<Vec2> = None;
    let mut gather_s = 0.0;
    // The gathering ends when the leader is there, or has not come 2 cm closer in 3 s (a
    // follower stands on the centroid): then it stands where it is, as the in-process one does.
    let mut best_gather = (f64::INFINITY, Instant::now());
    let mut last_target: Option<Instant> = None;
    let mut last_state: Option<Instant> = None;
    let mut states_heard = 0u64;
    let mut aborted = None;
    let mut converged: Option<f64> = None;
    let node_of: HashMap<String, String> =
        options.followers.iter().map(|f| (follower_node_name(f), f.clone())).collect();
    let elapsed = |started: Option<Instant>| started.map(|t| t.elapsed().as_secs_f64());
    loop {
        let here = robot.pose();
        let here_v = Vec2::new(here.x, here.y);
        let mut replan = false;
        for event in watch.drain() {
            if !event.alive
                && let Some(name) = node_of.get(&event.node.node)
                && leader.on_lost(name)
            {
                let lost_s = started
                    .map_or(-begun.elapsed().as_secs_f64(), |t| event.at.saturating_duration_since(t).as_secs_f64());
                eprintln!("formation leader: {name}'s liveliness token vanished ({lost_s:.2} s)");
                lost.push(LostFollower { robot: name.clone(), lost_s, epoch: 0 });
                heard.states.remove(name);
                replan |= phase == Phase::Monitoring;
            }
        }
        for r in states.drain() {
            let Ok(s) = serde_json::from_str::<MemberState>(&r.message.data) else { continue };
            states_heard += 1;
            leader.on_state(s.clone());
            heard.take(s, &options.robot);
        }
        let others = heard.others(&[], radius);
        let mut goal = None;
        match phase {
            Phase::Listening => {
                if leader.all_heard() {
                    started = Some(Instant::now());
                    startup_s = begun.elapsed().as_secs_f64();
                    gather_goal = Some(leader.centroid(here_v));
                    best_gather = (f64::INFINITY, Instant::now());
                    phase = Phase::Gathering;
                    eprintln!("formation leader: every follower heard after {startup_s:.2} s; gathering");
                } else if begun.elapsed().as_secs_f64() > options.join_timeout_s {
                    let missing: Vec<String> =
                        leader.live().into_iter().filter(|f| !heard.states.contains_key(f)).collect();
                    aborted = Some(format!(
                        "followers {} not heard within {:.0} s",
                        missing.join(", "),
                        options.join_timeout_s
                    ));
                }
            }
            Phase::Gathering => {
                let spot = gather_goal.unwrap_or(here_v);
                let d = here_v.distance(spot);
                if d < best_gather.0 - 0.02 {
                    best_gather = (d, Instant::now());
                }
                if d <= 0.5 * options.spec.tolerance_m || best_gather.1.elapsed() > Duration::from_secs(3) {
                    gather_s = elapsed(started).unwrap_or(0.0);
                    phase = Phase::Monitoring;
                    replan = true;
                } else {
                    goal = Some(spot);
                }
            }
            Phase::Monitoring => {}
        }
        if replan {
            if leader.live().is_empty() {
                aborted = Some("every follower was lost".into());
            } else {
                let epoch = leader.plan(here_v)?;
                for l in lost.iter_mut().filter(|l| l.epoch == 0) {
                    l.epoch = epoch;
                }
                eprintln!(
                    "formation leader: epoch {epoch}: {}",
                    leader
                        .slots()
                        .iter()
                        .map(|s| format!("{} → ({:.2}, {:.2})", s.robot, s.slot[0], s.slot[1]))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
                last_target = None;
            }
        }
        if phase == Phase::Monitoring && !replan && converged.is_none() {
            converged = leader.complete();
        }
        // Contacts, from the freshest states moved to one instant, and the leader's own pose.
        let t = now_s();
        let mut placed: Vec<(String, Vec2, f64)> = heard
            .states
            .values()
            .filter(|(s, _)| t - s.stamp_s < 0.5)
            .map(|(s, _)| {
                let dt = (t - s.stamp_s).max(0.0);
                (s.robot.clone(), Vec2::new(s.pose[0] + s.velocity[0] * dt, s.pose[1] + s.velocity[1] * dt), s.radius_m)
            })
            .collect();
        placed.push((options.robot.clone(), here_v, radius));
        contacts.measure(&placed);
        let done = converged.is_some() || aborted.is_some();
        let timed_out = begun.elapsed().as_secs_f64() > options.time_limit_s;
        if done || timed_out || last_target.is_none_or(|t| t.elapsed().as_secs_f64() >= TARGET_PERIOD_S) {
            last_target = Some(Instant::now());
            let target = FormationTarget {
                epoch: leader.epoch(),
                stamp_s: now_s(),
                elapsed_s: elapsed(started),
                shape: options.spec.shape_name.clone(),
                spacing_m: options.spec.spacing_m,
                leader: [here.x, here.y, here.theta],
                slots: leader.slots().to_vec(),
                keep_clear: leader.keep_clear().iter().map(|p| [p.x, p.y]).collect(),
                complete: converged.is_some(),
                finished: done || timed_out,
            };
            if let Ok(data) = serde_json::to_string(&target) {
                target_out.publish(&StringMessage { data })?;
            }
        }
        if done || timed_out {
            if timed_out && !done {
                aborted = Some(format!("the formation was not complete after {:.0} s", options.time_limit_s));
            }
            // Tell the followers a few more times that it is over (a lost message must not
            // leave one driving), then stop.
            for _ in 0..5 {
                std::thread::sleep(Duration::from_millis(100));
                let target = FormationTarget {
                    epoch: leader.epoch(),
                    stamp_s: now_s(),
                    elapsed_s: elapsed(started),
                    shape: options.spec.shape_name.clone(),
                    spacing_m: options.spec.spacing_m,
                    leader: [here.x, here.y, here.theta],
                    slots: leader.slots().to_vec(),
                    keep_clear: leader.keep_clear().iter().map(|p| [p.x, p.y]).collect(),
                    complete: converged.is_some(),
                    finished: true,
                };
                if let Ok(data) = serde_json::to_string(&target) {
                    target_out.publish(&StringMessage { data })?;
                }
            }
            stop(&mut robot);
            let scan_stops = heard.states.values().map(|(s, _)| s.scan_stops).sum();
            return Ok(LeaderReport {
                robots: options.followers.len() + 1,
                shape: options.spec.shape_name.clone(),
                converged: converged.is_some(),
                time_s: elapsed(started).unwrap_or(0.0),
                startup_s,
                gather_s,
                formation_error_m: Some(converged.unwrap_or_else(|| leader.formation_error()))
                    .filter(|e| e.is_finite()),
                collisions: contacts.collisions,
                min_clearance_m: Some(contacts.min_clearance_m).filter(|c| c.is_finite()),
                epochs: leader.epoch(),
                lost,
                followers: leader.live().len(),
                scan_stops,
                states_heard,
                aborted,
            });
        }
        let scan = robot.last_scan();
        let velocity = world_velocity(&robot);
        let decision = driver.command(here, velocity, goal, &others, scan.as_ref());
        if let Some(drive) = robot.drive() {
            drive.send_command(&decision.command).map_err(robot_error)?;
        }
        robot.step().map_err(robot_error)?;
        if last_state.is_none_or(|t| t.elapsed().as_secs_f64() >= STATE_PERIOD_S) {
            last_state = Some(Instant::now());
            let pose = robot.pose();
            let v = world_velocity(&robot);
            let state = MemberState {
                robot: options.robot.clone(),
                role: Role::Leader,
                stamp_s: now_s(),
                epoch: leader.epoch(),
                pose: [pose.x, pose.y, pose.theta],
                velocity: [v.x, v.y],
                radius_m: radius,
                slot: None,
                error_m: None,
                arrived: phase == Phase::Monitoring,
                scan_stops: 0,
                closest_ahead_m: decision.closest_ahead_m,
            };
            if let Ok(data) = serde_json::to_string(&state) {
                let _ = state_out.publish(&StringMessage { data });
            }
        }
    }
}
