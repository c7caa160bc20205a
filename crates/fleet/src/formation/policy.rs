//! The learned follower controller: the thesis's policy (trained by `ferrobot swarm
//! train-formation`, see `ferrobot_swarm::train_formation_policy`) driving a follower process's
//! TurtleBot3 to its slot on the same 24-value observation as in training, built from what the
//! process has: its odometry, its own LiDAR scan and the slot the leader broadcast.
//!
//! - **Observation**: `ferrobot_swarm::formation_observation`, the function the training
//!   environment itself uses, so the normalisation cannot drift: distance to the slot over the
//!   training arena's diagonal (the half side is stored in the policy file), the bearing of the
//!   slot, the robot's speed and turn rate, and 20 beams at −85.5° … +85.5° (9° apart) from the
//!   robot's scan: each scan ray goes to the observation beam nearest its bearing (within 4.5°),
//!   a beam reads the shortest of its rays (an obstacle seen by any ray in its 9° sector is
//!   seen), capped at 3.5 m; a beam with no return reads 3.5 m, as in training.
//! - **Action**: the environment's `[v, ω]` with `v ∈ [0.2, 0.5] m/s`, `ω ∈ [−π, π] rad/s` is a
//!   unicycle's, which a differential drive is, but a TurtleBot3 Burger drives at most 0.22 m/s.
//!   Both are multiplied by [`POLICY_SPEED_SCALE`] (0.44 = 0.22 / 0.5): the curvature ω / v is
//!   the policy's, so the robot drives the path the policy drives in training, at 44 % of the
//!   speed (0.088 … 0.22 m/s, |ω| ≤ 1.38 rad/s, inside the Burger's 2.84 rad/s). The speeds the
//!   observation reads are the odometry's divided by the same factor, in the policy's units.
//! - **Arrival** is the slot driver's (within half the formation's tolerance, then it stops and
//!   holds until pushed past the tolerance), and the LiDAR's forward veto is the slot driver's
//!   ([`scan_veto`](super::scan_veto)), so the leader's completion rule and the safety are the
//!   same for both controllers.

use ferrobot_core::hardware::{Command, LaserScan};
use ferrobot_core::{Pose2, Vec2};
use ferrobot_swarm::{
    FORMATION_BEAMS, FollowerView, FormationPolicy, LIDAR_RANGE_M, SavedFormationPolicy, formation_action,
    formation_beam_angle, formation_observation,
};

use super::{DriveDecision, Other, SlotDriver, scan_veto};

/// The policy's speeds times this are the robot's: a TurtleBot3 Burger's 0.22 m/s over the
/// policy's largest 0.5 m/s.
pub const POLICY_SPEED_SCALE: f64 = 0.22 / 0.5;

/// The 20 observation beams from a scan (m): each ray to the beam nearest its bearing within
/// half the beams' 9° spacing, the shortest ray per beam, capped at 3.5 m; no return: 3.5 m.
pub fn policy_beams(scan: &LaserScan) -> [f64; FORMATION_BEAMS] {
    let mut beams = [LIDAR_RANGE_M; FORMATION_BEAMS];
    let half_gap = 4.5f64.to_radians() + 1e-9;
    for (i, &range) in scan.ranges_m.iter().enumerate() {
        if !range.is_finite() || range < scan.range_min_m {
            continue;
        }
        let bearing = ferrobot_core::normalize_angle(scan.angle_of(i));
        let k = ((bearing.to_degrees() + 85.5) / 9.0).round();
        if !(0.0..FORMATION_BEAMS as f64).contains(&k) {
            continue;
        }
        let k = k as usize;
        if (bearing - formation_beam_angle(k)).abs() <= half_gap {
            beams[k] = beams[k].min(range.min(LIDAR_RANGE_M));
        }
    }
    beams
}

/// The policy's observation of a robot at `pose` whose odometry reads `velocity` (forward m/s,
/// yaw rate rad/s), heading for `goal`, with `scan` (none yet: nothing seen), normalising the
/// distance by a training arena of half side `half_side_m`.
pub fn policy_observation(
    pose: Pose2,
    velocity: Command,
    goal: Vec2,
    scan: Option<&LaserScan>,
    half_side_m: f64,
) -> Vec<f32> {
    let view = FollowerView {
        position: (pose.x, pose.y),
        yaw: pose.theta,
        v: velocity.vx / POLICY_SPEED_SCALE,
        w: velocity.omega / POLICY_SPEED_SCALE,
        goal: (goal.x, goal.y),
        half_side_m,
    };
    let beams = scan.map_or([LIDAR_RANGE_M; FORMATION_BEAMS], policy_beams);
    formation_observation(&view, &beams)
}

/// The robot's command for the policy's action: the environment's clamp to its ranges, then
/// both speeds times [`POLICY_SPEED_SCALE`].
pub fn policy_command(action: &[f32]) -> Command {
    let (v, w) = formation_action(action);
    Command::new(v * POLICY_SPEED_SCALE, w * POLICY_SPEED_SCALE)
}

/// A follower driven by a learned policy (see the module docs).
#[derive(Clone, Debug)]
pub struct PolicyDriver {
    policy: FormationPolicy,
    half_side_m: f64,
    /// Within this distance of the slot (m) the slot driver takes over (0: never). The policy
    /// was trained to come within the env's goal tolerance (0.1 m), where its episodes end: it
    /// has never seen what lies inside, and the formation's arrival needs 0.025 m.
    pub handover_m: f64,
    /// Arrival, holding and the LiDAR's veto: the slot driver's, with its parameters.
    slot: SlotDriver,
}

impl PolicyDriver {
    /// A TurtleBot3 Burger driven by `saved`, with the slot driver's arrival and veto.
    pub fn new(saved: &SavedFormationPolicy, radius_m: f64, tolerance_m: f64, step_s: f64) -> PolicyDriver {
        PolicyDriver {
            policy: saved.policy.clone(),
            half_side_m: saved.half_side_m,
            handover_m: 0.0,
            slot: SlotDriver::new(radius_m, tolerance_m, step_s),
        }
    }

    /// Forgets the arrival (a new goal).
    pub fn reset(&mut self) {
        self.slot.reset();
    }

    /// This step's command toward `goal` (none: stand still) from `pose` with odometry
    /// `velocity` (forward, yaw rate; `map_velocity` the same in the map frame, for the slot
    /// driver after a hand-over, as are `others`), vetoed by `scan`.
    pub fn command(
        &mut self,
        pose: Pose2,
        velocity: Command,
        goal: Option<Vec2>,
        scan: Option<&LaserScan>,
        (map_velocity, others): (Vec2, &[Other]),
    ) -> DriveDecision {
        let here = Vec2::new(pose.x, pose.y);
        let closest_ahead_m = scan.and_then(SlotDriver::closest_ahead);
        let Some(goal) = goal else {
            self.slot.reset();
            return DriveDecision { command: Command::STOP, arrived: false, scan_stop: false, closest_ahead_m };
        };
        let error = here.distance(goal);
        if error <= self.handover_m {
            return self.slot.command(pose, map_velocity, Some(goal), others, scan);
        }
        if self.slot.hold(error) {
            return DriveDecision { command: Command::STOP, arrived: true, scan_stop: false, closest_ahead_m };
        }
        let obs = policy_observation(pose, velocity, goal, scan, self.half_side_m);
        let command = policy_command(&self.policy.act(&obs));
        let (linear, scan_stop) = scan_veto(command.vx, closest_ahead_m, &self.slot);
        DriveDecision { command: Command::new(linear, command.omega), arrived: false, scan_stop, closest_ahead_m }
    }
}
