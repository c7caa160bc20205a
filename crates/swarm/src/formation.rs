//! Shape formation with a leader, as real messages on a bus (the formation thesis's protocol):
//!
//! 1. every follower reports its position every `report_period_s`;
//! 2. the leader picks a position (the centroid of the team), drives there, assigns slots to
//!    followers optimally (Hungarian on squared distances, or the auction) and broadcasts the
//!    targets **relative to itself**;
//! 3. followers drive to their slots with ORCA and report arrival;
//! 4. the leader checks the formation error from the reports and broadcasts completion when
//!    every follower is within tolerance;
//! 5. a follower silent for `silent_timeout_s` is declared lost: the leader re-plans the shape
//!    for the remaining followers, keeping slots clear of the lost robot's last position, and
//!    broadcasts new targets.

use crate::assignment::{CostMatrix, auction, hungarian};
use crate::error::{Result, SwarmError};
use crate::orca::{Orca, OrcaParams};
use crate::shapes::Shape;
use rand::Rng;
use serde::Serialize;
use std::collections::VecDeque;

/// A message on the team's bus. Positions are in the world frame (m).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Message {
    /// A follower's periodic position report.
    Position {
        /// Sender.
        robot: usize,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
        /// Time of the reading (s).
        time_s: f64,
    },
    /// The leader's targets, relative to the leader's position.
    Targets {
        /// Plan number (increases when slots are reassigned).
        plan: u32,
        /// Where the leader stands (m).
        leader: (f64, f64),
        /// `(robot, dx, dy)`: each follower's slot relative to the leader (m).
        offsets: Vec<(usize, f64, f64)>,
    },
    /// A follower reached its slot of plan `plan`.
    Arrived {
        /// Sender.
        robot: usize,
        /// The plan it arrived for.
        plan: u32,
    },
    /// The leader declares the formation complete.
    Complete {
        /// The plan that was completed.
        plan: u32,
        /// Largest slot error among the reports (m).
        error_m: f64,
    },
}

/// A broadcast bus between robots. The in-process one is [`InProcessBus`]; a networked
/// implementation only has to deliver every published message to every other robot.
pub trait MessageBus {
    /// Publishes `message` from robot `from` to every other robot.
    fn publish(&mut self, from: usize, message: Message);
    /// Takes every message waiting for `robot`, oldest first.
    fn receive(&mut self, robot: usize) -> Vec<Message>;
    /// Messages published so far.
    fn published(&self) -> usize;
}

/// A bus inside one process: one mailbox per robot.
#[derive(Clone, Debug, Default)]
pub struct InProcessBus {
    mailboxes: Vec<VecDeque<Message>>,
    published: usize,
}

impl InProcessBus {
    /// A bus for `robots` robots.
    pub fn new(robots: usize) -> Self {
        Self { mailboxes: vec![VecDeque::new(); robots], published: 0 }
    }
}

impl MessageBus for InProcessBus {
    fn publish(&mut self, from: usize, message: Message) {
        self.published += 1;
        for (robot, mailbox) in self.mailboxes.iter_mut().enumerate() {
            if robot != from {
                mailbox.push_back(message.clone());
            }
        }
    }

    fn receive(&mut self, robot: usize) -> Vec<Message> {
        self.mailboxes.get_mut(robot).map(|m| m.drain(..).collect()).unwrap_or_default()
    }

    fn published(&self) -> usize {
        self.published
    }
}

/// How slots are assigned.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AssignmentMethod {
    /// Hungarian method on squared distances (optimal).
    Hungarian,
    /// Auction algorithm on squared distances (ε-optimal; distributed in spirit).
    Auction,
}

/// A formation run's set-up.
#[derive(Clone, Debug)]
pub struct FormationConfig {
    /// The shape.
    pub shape: Shape,
    /// Robots including the leader (robot 0).
    pub robots: usize,
    /// Seed of the start positions.
    pub seed: u64,
    /// Distance between neighbouring slots (m).
    pub spacing_m: f64,
    /// Robot radius (m).
    pub radius_m: f64,
    /// Speed limit (m/s).
    pub max_speed_mps: f64,
    /// Control and simulation step (s).
    pub time_step_s: f64,
    /// Followers report their position this often (s).
    pub report_period_s: f64,
    /// A follower not heard from for this long is declared lost (s).
    pub silent_timeout_s: f64,
    /// Largest slot error for a complete formation (m).
    pub tolerance_m: f64,
    /// Give up after this much simulated time (s).
    pub time_limit_s: f64,
    /// Make this follower fail (stop moving and talking) at this time (s).
    pub silent_robot: Option<(usize, f64)>,
    /// Assignment algorithm.
    pub assignment: AssignmentMethod,
}

impl FormationConfig {
    /// TurtleBot-sized robots (radius 0.15 m, 0.5 m/s) with slots 0.8 m apart, 0.1 s steps,
    /// reports every 0.5 s, 2 s silence timeout, 0.05 m tolerance.
    pub fn new(shape: Shape, robots: usize, seed: u64) -> Self {
        Self {
            shape,
            robots,
            seed,
            spacing_m: 0.8,
            radius_m: 0.15,
            max_speed_mps: 0.5,
            time_step_s: 0.1,
            report_period_s: 0.5,
            silent_timeout_s: 2.0,
            tolerance_m: 0.05,
            time_limit_s: 600.0,
            silent_robot: None,
            assignment: AssignmentMethod::Hungarian,
        }
    }
}

/// What a formation run measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FormationReport {
    /// Robots including the leader.
    pub robots: usize,
    /// Whether the leader declared the formation complete within the time limit.
    pub converged: bool,
    /// Simulated time until completion (or the limit) (s).
    pub time_s: f64,
    /// Largest true distance of an active follower from its slot at the end (m).
    pub formation_error_m: f64,
    /// Pairs of robots that came closer than two radii (counted once per contact episode).
    pub collisions: usize,
    /// Messages published on the bus.
    pub messages: usize,
    /// Robots the leader declared lost.
    pub lost: Vec<usize>,
    /// Plans broadcast (1 + reassignments).
    pub plans: u32,
    /// Closest approach between any two robots over the run, divided by two radii.
    pub min_separation_ratio: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum LeaderPhase {
    Listening,
    Moving,
    Monitoring,
    Done,
}

struct Leader {
    phase: LeaderPhase,
    spot: (f64, f64),
    last_heard: Vec<f64>,
    last_position: Vec<Option<(f64, f64)>>,
    arrived: Vec<bool>,
    active: Vec<bool>,
    lost: Vec<usize>,
    plan: u32,
    /// Absolute slot of each follower in the current plan.
    slot: Vec<Option<(f64, f64)>>,
}

struct Follower {
    target: Option<(f64, f64)>,
    plan: u32,
    reported_arrival: bool,
    next_report_s: f64,
    done: bool,
}

fn validate(config: &FormationConfig) -> Result<()> {
    if config.robots < 2 {
        return Err(SwarmError::Parameter {
            name: "robots",
            message: format!("a formation needs a leader and at least one follower, got {}", config.robots),
        });
    }
    for (name, v) in [
        ("spacing_m", config.spacing_m),
        ("radius_m", config.radius_m),
        ("max_speed_mps", config.max_speed_mps),
        ("time_step_s", config.time_step_s),
        ("report_period_s", config.report_period_s),
        ("silent_timeout_s", config.silent_timeout_s),
        ("tolerance_m", config.tolerance_m),
        ("time_limit_s", config.time_limit_s),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(SwarmError::Parameter { name, message: format!("must be positive, got {v}") });
        }
    }
    if config.spacing_m < 2.0 * config.radius_m * 1.5 {
        return Err(SwarmError::Parameter {
            name: "spacing_m",
            message: format!(
                "{} m is too tight for robots of radius {} m (need ≥ 3 radii)",
                config.spacing_m, config.radius_m
            ),
        });
    }
    if let Some((r, _)) = config.silent_robot
        && (r == 0 || r >= config.robots)
    {
        return Err(SwarmError::Parameter {
            name: "silent_robot",
            message: format!("must be a follower 1..{}, got {r}", config.robots - 1),
        });
    }
    Ok(())
}

/// Random, non-overlapping start positions in a square that holds them comfortably.
pub(crate) fn start_positions(config: &FormationConfig) -> Vec<(f64, f64)> {
    let mut rng = ferrobot_core::seeded_rng(config.seed);
    let clearance = 2.0 * config.radius_m + 0.3;
    let side = (config.robots as f64).sqrt() * 1.5 * clearance + 2.0;
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(config.robots);
    while out.len() < config.robots {
        let p = (rng.random_range(0.0..side), rng.random_range(0.0..side));
        if out.iter().all(|q| (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2) >= clearance * clearance) {
            out.push(p);
        }
    }
    out
}

/// Slots (relative to the leader) for `count` followers: the shape, shifted so none is near
/// the leader, rotated (in 5° steps) until none is near a lost robot.
pub(crate) fn plan_offsets(
    config: &FormationConfig,
    count: usize,
    leader: (f64, f64),
    avoid: &[(f64, f64)],
) -> Vec<(f64, f64)> {
    let mut offsets = config.shape.slots(count, config.spacing_m);
    let clearance = 2.0 * config.radius_m + 0.3;
    // Keep the leader's own spot free: push the whole shape up until it clears the origin.
    let nearest = offsets.iter().map(|p| (p.0 * p.0 + p.1 * p.1).sqrt()).fold(f64::INFINITY, f64::min);
    if nearest < clearance {
        let lowest = offsets.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let shift = clearance - lowest;
        offsets.iter_mut().for_each(|p| p.1 += shift);
    }
    // A lost robot may have stopped anywhere, up to one report period of travel from where it
    // was last heard: keep slots that far plus a body clear of it.
    let keep_out = 2.0 * config.radius_m + config.report_period_s * config.max_speed_mps + 0.1;
    // Try rotations in 5° steps, then the same shape scaled up (a ring grows past a robot
    // sitting on it), until no slot is near a lost robot.
    for scale in [1.0, 1.15, 1.3, 1.5, 1.75, 2.0, 2.5, 3.0] {
        for k in 0..72 {
            let a = (k as f64 * 5.0).to_radians();
            let (s, c) = a.sin_cos();
            let candidate: Vec<(f64, f64)> =
                offsets.iter().map(|p| (scale * (c * p.0 - s * p.1), scale * (s * p.0 + c * p.1))).collect();
            let clear = candidate.iter().all(|p| {
                avoid
                    .iter()
                    .all(|q| (leader.0 + p.0 - q.0).powi(2) + (leader.1 + p.1 - q.1).powi(2) >= keep_out * keep_out)
            });
            if clear {
                return candidate;
            }
        }
    }
    offsets
}

/// One recorded moment of a formation run (for pictures).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TraceFrame {
    /// Simulated time (s).
    pub time_s: f64,
    /// Every robot's position (m); robot 0 is the leader.
    pub positions: Vec<(f64, f64)>,
    /// Each robot's slot in the current plan (`None` for the leader, a lost robot or before
    /// the first plan).
    pub slots: Vec<Option<(f64, f64)>>,
    /// Robots that went silent (stopped moving and talking).
    pub silent: Vec<bool>,
    /// Whether the leader has declared the formation complete.
    pub complete: bool,
}

/// A formation run recorded every few steps.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FormationTrace {
    /// Robot radius (m).
    pub radius_m: f64,
    /// The recorded moments, oldest first (the first and the last step are always included).
    pub frames: Vec<TraceFrame>,
}

/// Runs the protocol on an [`InProcessBus`] and records a [`TraceFrame`] every
/// `every_steps` control steps (and at the start and the end).
pub fn run_formation_traced(config: &FormationConfig, every_steps: usize) -> Result<(FormationReport, FormationTrace)> {
    let every = every_steps.max(1);
    let mut bus = InProcessBus::new(config.robots);
    let mut frames = Vec::new();
    let report = run_protocol(config, &mut bus, |step, last, frame| {
        if step % every == 0 || last {
            frames.push(frame());
        }
    })?;
    Ok((report, FormationTrace { radius_m: config.radius_m, frames }))
}

/// Runs the leader–follower protocol over `bus` with ORCA-driven robots.
pub fn run_formation_with_bus(config: &FormationConfig, bus: &mut impl MessageBus) -> Result<FormationReport> {
    run_protocol(config, bus, |_, _, _| {})
}

/// The protocol; `observe(step, last, frame)` is called before the first step and after every
/// step, with a closure that builds the moment's [`TraceFrame`] on demand.
fn run_protocol(
    config: &FormationConfig,
    bus: &mut impl MessageBus,
    mut observe: impl FnMut(usize, bool, &dyn Fn() -> TraceFrame),
) -> Result<FormationReport> {
    validate(config)?;
    let n = config.robots;
    let params = OrcaParams {
        time_step_s: config.time_step_s,
        neighbor_dist_m: 10.0 * config.radius_m + 2.0 * config.max_speed_mps,
        max_neighbors: 10,
        time_horizon_s: 2.0,
        time_horizon_obstacles_s: 2.0,
        radius_m: config.radius_m,
        max_speed_mps: config.max_speed_mps,
        safety_margin: 0.1,
    };
    let mut sim = Orca::new(params)?;
    for p in start_positions(config) {
        sim.add_agent(p.0, p.1);
    }
    let mut leader = Leader {
        phase: LeaderPhase::Listening,
        spot: sim.position(0),
        last_heard: vec![0.0; n],
        last_position: vec![None; n],
        arrived: vec![false; n],
        active: (0..n).map(|i| i != 0).collect(),
        lost: Vec::new(),
        plan: 0,
        slot: vec![None; n],
    };
    let mut followers: Vec<Follower> = (0..n)
        .map(|_| Follower { target: None, plan: 0, reported_arrival: false, next_report_s: 0.0, done: false })
        .collect();
    let mut silent = vec![false; n];
    let mut in_contact = vec![false; n * n];
    let mut collisions = 0;
    let mut min_distance = f64::INFINITY;
    let dt = config.time_step_s;
    let max_steps = (config.time_limit_s / dt).ceil() as usize;
    let mut converged = false;
    let mut step = 0;
    let snapshot = |sim: &Orca, leader: &Leader, silent: &[bool], step: usize, complete: bool| TraceFrame {
        time_s: (step as f64 * dt * 1e6).round() / 1e6,
        positions: (0..n).map(|i| sim.position(i)).collect(),
        slots: (0..n).map(|i| if leader.active[i] { leader.slot[i] } else { None }).collect(),
        silent: silent.to_vec(),
        complete,
    };
    observe(0, false, &|| snapshot(&sim, &leader, &silent, 0, false));
    while step < max_steps {
        let now = step as f64 * dt;
        if let Some((r, at)) = config.silent_robot
            && now >= at
            && !silent[r]
        {
            silent[r] = true;
            sim.set_frozen(r, true);
            bus.receive(r);
        }

        // Followers: read, report, steer.
        for r in 1..n {
            if silent[r] {
                bus.receive(r);
                continue;
            }
            let f = &mut followers[r];
            for message in bus.receive(r) {
                match message {
                    Message::Targets { plan, leader: origin, offsets } => {
                        if let Some(&(_, dx, dy)) = offsets.iter().find(|o| o.0 == r) {
                            f.target = Some((origin.0 + dx, origin.1 + dy));
                            f.plan = plan;
                            f.reported_arrival = false;
                            f.done = false;
                        }
                    }
                    Message::Complete { plan, .. } if plan == f.plan => f.done = true,
                    _ => {}
                }
            }
            let (x, y) = sim.position(r);
            if now + 1e-9 >= f.next_report_s {
                bus.publish(r, Message::Position { robot: r, x, y, time_s: now });
                f.next_report_s = now + config.report_period_s;
            }
            let mut preferred = (0.0, 0.0);
            if let Some(t) = f.target {
                let (ex, ey) = (t.0 - x, t.1 - y);
                let error = (ex * ex + ey * ey).sqrt();
                if error <= 0.5 * config.tolerance_m && !f.reported_arrival {
                    bus.publish(r, Message::Position { robot: r, x, y, time_s: now });
                    bus.publish(r, Message::Arrived { robot: r, plan: f.plan });
                    f.reported_arrival = true;
                    f.next_report_s = now + config.report_period_s;
                }
                if !f.done {
                    // Reach the slot in one step when possible (no overshoot), else full speed.
                    let scale = (config.max_speed_mps / (error / dt).max(1e-12)).min(1.0) / dt;
                    preferred = (ex * scale, ey * scale);
                }
            }
            sim.set_preferred_velocity(r, preferred.0, preferred.1);
        }

        // Leader: read, check, plan.
        for message in bus.receive(0) {
            match message {
                Message::Position { robot, x, y, .. } if robot < n => {
                    leader.last_heard[robot] = now;
                    leader.last_position[robot] = Some((x, y));
                }
                Message::Arrived { robot, plan } if robot < n && plan == leader.plan => {
                    leader.last_heard[robot] = now;
                    leader.arrived[robot] = true;
                }
                _ => {}
            }
        }
        let mut replan = false;
        if leader.phase != LeaderPhase::Done {
            for r in 1..n {
                if leader.active[r] && now - leader.last_heard[r] > config.silent_timeout_s {
                    leader.active[r] = false;
                    leader.lost.push(r);
                    replan = leader.phase == LeaderPhase::Monitoring;
                }
            }
        }
        let (lx, ly) = sim.position(0);
        let mut leader_pref = (0.0, 0.0);
        match leader.phase {
            LeaderPhase::Listening => {
                let heard: Vec<(f64, f64)> = (1..n).filter_map(|r| leader.last_position[r]).collect();
                // Wait for every follower still thought alive (a silent one is dropped on timeout).
                if (1..n).all(|r| !leader.active[r] || leader.last_position[r].is_some()) {
                    let count = (heard.len() + 1) as f64;
                    let cx = (lx + heard.iter().map(|p| p.0).sum::<f64>()) / count;
                    let cy = (ly + heard.iter().map(|p| p.1).sum::<f64>()) / count;
                    leader.spot = (cx, cy);
                    leader.phase = LeaderPhase::Moving;
                }
            }
            LeaderPhase::Moving => {
                let (ex, ey) = (leader.spot.0 - lx, leader.spot.1 - ly);
                let error = (ex * ex + ey * ey).sqrt();
                // Close enough, or blocked for long: the leader stands where it is.
                if error <= 0.5 * config.tolerance_m || now > 60.0 {
                    replan = true;
                    leader.phase = LeaderPhase::Monitoring;
                } else {
                    let scale = (config.max_speed_mps / (error / dt).max(1e-12)).min(1.0) / dt;
                    leader_pref = (ex * scale, ey * scale);
                }
            }
            LeaderPhase::Monitoring => {
                let active: Vec<usize> = (1..n).filter(|&r| leader.active[r]).collect();
                if !replan && !active.is_empty() && active.iter().all(|&r| leader.arrived[r]) {
                    let error = active
                        .iter()
                        .filter_map(|&r| {
                            let (p, s) = (leader.last_position[r]?, leader.slot[r]?);
                            Some(((p.0 - s.0).powi(2) + (p.1 - s.1).powi(2)).sqrt())
                        })
                        .fold(0.0, f64::max);
                    if error <= config.tolerance_m {
                        bus.publish(0, Message::Complete { plan: leader.plan, error_m: error });
                        leader.phase = LeaderPhase::Done;
                        converged = true;
                    }
                }
            }
            LeaderPhase::Done => {}
        }
        if replan {
            let active: Vec<usize> = (1..n).filter(|&r| leader.active[r]).collect();
            let lost_positions: Vec<(f64, f64)> = leader.lost.iter().filter_map(|&r| leader.last_position[r]).collect();
            let offsets = plan_offsets(config, active.len(), (lx, ly), &lost_positions);
            let slots: Vec<(f64, f64)> = offsets.iter().map(|o| (lx + o.0, ly + o.1)).collect();
            let robots: Vec<(f64, f64)> = active.iter().map(|&r| leader.last_position[r].unwrap_or((lx, ly))).collect();
            let costs = CostMatrix::from_distances(&robots, &slots, true)?;
            let slot_of = match config.assignment {
                AssignmentMethod::Hungarian => hungarian(&costs),
                AssignmentMethod::Auction => auction(&costs).0,
            };
            leader.plan += 1;
            leader.slot = vec![None; n];
            leader.arrived = vec![false; n];
            let mut message_offsets = Vec::with_capacity(active.len());
            for (k, &r) in active.iter().enumerate() {
                leader.slot[r] = Some(slots[slot_of[k]]);
                message_offsets.push((r, offsets[slot_of[k]].0, offsets[slot_of[k]].1));
            }
            bus.publish(0, Message::Targets { plan: leader.plan, leader: (lx, ly), offsets: message_offsets });
        }
        sim.set_preferred_velocity(0, leader_pref.0, leader_pref.1);

        sim.step();
        step += 1;

        // Contact bookkeeping (brute force: formations are small).
        for i in 0..n {
            let (xi, yi) = sim.position(i);
            for j in i + 1..n {
                let (xj, yj) = sim.position(j);
                let d = ((xi - xj).powi(2) + (yi - yj).powi(2)).sqrt();
                min_distance = min_distance.min(d);
                let touching = d < 2.0 * config.radius_m;
                if touching && !in_contact[i * n + j] {
                    collisions += 1;
                }
                in_contact[i * n + j] = touching;
            }
        }
        let last = converged || step == max_steps;
        observe(step, last, &|| snapshot(&sim, &leader, &silent, step, converged));
        if converged {
            break;
        }
    }
    let formation_error_m = (1..n)
        .filter(|&r| leader.active[r])
        .filter_map(|r| {
            let s = leader.slot[r]?;
            let p = sim.position(r);
            Some(((p.0 - s.0).powi(2) + (p.1 - s.1).powi(2)).sqrt())
        })
        .fold(0.0, f64::max);
    Ok(FormationReport {
        robots: n,
        converged,
        // Rounded to the microsecond so reports print as the step multiples they are.
        time_s: (step as f64 * dt * 1e6).round() / 1e6,
        formation_error_m: if leader.plan == 0 { f64::INFINITY } else { formation_error_m },
        collisions,
        messages: bus.published(),
        lost: leader.lost.clone(),
        plans: leader.plan,
        min_separation_ratio: (min_distance / (2.0 * config.radius_m)).min(100.0),
    })
}

/// Runs the protocol on an [`InProcessBus`].
///
/// ```
/// use ferrobot_swarm::{FormationConfig, Shape, run_formation};
/// let report = run_formation(&FormationConfig::new(Shape::Circle, 6, 1))?;
/// assert!(report.converged && report.formation_error_m <= 0.05 && report.collisions == 0);
/// # Ok::<(), ferrobot_swarm::SwarmError>(())
/// ```
pub fn run_formation(config: &FormationConfig) -> Result<FormationReport> {
    let mut bus = InProcessBus::new(config.robots);
    run_formation_with_bus(config, &mut bus)
}
