//! The arm's safety monitor: joint position, velocity and torque limits, a Cartesian speed limit
//! on the tool, a contact-force limit on every link, and collision of anything but the finger
//! pads. A violation brakes the arm within the step it is seen in.
//!
//! [`Audit`] counts the same rules again from the raw world state, in code of its own, so a
//! bench's violation count does not rest on the monitor it checks.

use serde::Serialize;

use crate::world::{ArmWorld, Part, UR5_EFFORT_NM};

/// The limits.
#[derive(Clone, Debug, Serialize)]
pub struct SafetyLimits {
    /// Largest TCP speed (m/s).
    pub tcp_speed_mps: f64,
    /// Largest contact force on any part (N): the pads squeezing included.
    pub contact_force_n: f64,
    /// Fraction of each joint's URDF velocity limit allowed.
    pub velocity_fraction: f64,
}

impl Default for SafetyLimits {
    fn default() -> Self {
        // 1 m/s: the tool speed limit UR's safety system ships with; 150 N: ISO/TS 15066's
        // quasi-static limit for the hand and fingers.
        SafetyLimits { tcp_speed_mps: 1.0, contact_force_n: 150.0, velocity_fraction: 1.0 }
    }
}

/// One violation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Violation {
    /// Simulated time (s).
    pub time_s: f64,
    /// Which rule.
    pub rule: &'static str,
    /// What was seen, with the numbers.
    pub detail: String,
}

/// Checks the rules on the world's state after a step.
fn violations(
    world: &ArmWorld,
    limits: &SafetyLimits,
    contacts: &[(Part, Part, f64)],
    tcp_window: &[nalgebra::Vector3<f64>],
    pad_window: &[f64],
    q_window: &[[f64; 6]],
) -> Vec<Violation> {
    let t = world.time_s();
    let mut out = Vec::new();
    let q = world.joint_positions();
    // Joint speeds as the change of position over the window (a filtered speed, as on the arm's
    // safety controller), so one step's solver jitter under an impact is not a speed.
    let mut v_mean = [0.0; 6];
    if let (Some(first), Some(last)) = (q_window.first(), q_window.last())
        && q_window.len() > 1
    {
        for i in 0..6 {
            v_mean[i] = (last[i] - first[i]) / (world.dt_s() * (q_window.len() - 1) as f64);
        }
    }
    let chain_limits = world.chain().limits();
    let vmax = world.chain().velocity_limits();
    for i in 0..6 {
        let name = &world.link_names()[i];
        if !chain_limits[i].contains(q[i]) {
            out.push(Violation {
                time_s: t,
                rule: "joint position",
                detail: format!("joint {i} ({name}) at {:.3} rad", q[i]),
            });
        }
        if v_mean[i].abs() > vmax[i] * limits.velocity_fraction * 1.001 {
            out.push(Violation {
                time_s: t,
                rule: "joint velocity",
                detail: format!(
                    "joint {i} ({name}) at {:.3} rad/s over 20 ms (limit {:.3})",
                    v_mean[i],
                    vmax[i] * limits.velocity_fraction
                ),
            });
        }
    }
    for (i, tau) in world.joint_torques().into_iter().enumerate() {
        if tau.abs() >= UR5_EFFORT_NM[i] {
            out.push(Violation {
                time_s: t,
                rule: "joint torque",
                detail: format!("joint {i} at its {} N·m limit", UR5_EFFORT_NM[i]),
            });
        }
    }
    // Speed over the last 10 steps (20 ms at 500 Hz), as a safety controller filters it: one
    // step's displacement carries the contact solver's jitter.
    if let (Some(first), Some(last)) = (tcp_window.first(), tcp_window.last())
        && tcp_window.len() > 1
    {
        let speed = (last - first).norm() / (world.dt_s() * (tcp_window.len() - 1) as f64);
        if speed > limits.tcp_speed_mps {
            out.push(Violation {
                time_s: t,
                rule: "tcp speed",
                detail: format!("{speed:.3} m/s (limit {})", limits.tcp_speed_mps),
            });
        }
    }
    for (a, b, f) in contacts {
        let arm = |p: &Part| matches!(p, Part::Link(_) | Part::Palm);
        if arm(a) || arm(b) {
            out.push(Violation { time_s: t, rule: "collision", detail: format!("{a:?} touched {b:?} with {f:.1} N") });
        }
    }
    // The pads' contact force, averaged over the same 20 ms window as the speed.
    if let Some(mean) = pad_window.iter().copied().reduce(|x, y| x + y).map(|s| s / pad_window.len() as f64)
        && mean > limits.contact_force_n
    {
        out.push(Violation {
            time_s: t,
            rule: "contact force",
            detail: format!("the pads' contacts carry {mean:.1} N (limit {})", limits.contact_force_n),
        });
    }
    out
}

/// The larger of the two pads' total contact force this step (N).
fn pad_contact_n(contacts: &[(Part, Part, f64)]) -> f64 {
    let mut per = [0.0f64; 2];
    for (a, b, f) in contacts {
        for p in [a, b] {
            if let Part::Pad(i) = p {
                per[*i] += f;
            }
        }
    }
    per[0].max(per[1])
}

/// The monitor: checked after every step; the first violation brakes the arm.
#[derive(Clone, Debug, Default)]
pub struct SafetyMonitor {
    /// The limits.
    pub limits: SafetyLimits,
    tcp_window: std::collections::VecDeque<nalgebra::Vector3<f64>>,
    pad_window: std::collections::VecDeque<f64>,
    q_window: std::collections::VecDeque<[f64; 6]>,
    /// Violations seen (the first one braked the arm).
    pub violations: Vec<Violation>,
}

impl SafetyMonitor {
    /// A monitor with `limits`.
    pub fn new(limits: SafetyLimits) -> Self {
        SafetyMonitor {
            limits,
            tcp_window: Default::default(),
            pad_window: Default::default(),
            q_window: Default::default(),
            violations: Vec::new(),
        }
    }

    /// Steps the world once and checks it; brakes and returns the violation if there is one.
    pub fn step(&mut self, world: &mut ArmWorld) -> Result<(), Violation> {
        if self.tcp_window.is_empty() {
            self.tcp_window.push_back(world.tcp_pose().translation.vector);
            self.q_window.push_back(world.joint_positions());
        }
        world.step();
        self.tcp_window.push_back(world.tcp_pose().translation.vector);
        if self.tcp_window.len() > 11 {
            self.tcp_window.pop_front();
        }
        self.q_window.push_back(world.joint_positions());
        if self.q_window.len() > 11 {
            self.q_window.pop_front();
        }
        // One contact list for every rule of this step.
        let contacts = world.contacts();
        self.pad_window.push_back(pad_contact_n(&contacts));
        if self.pad_window.len() > 10 {
            self.pad_window.pop_front();
        }
        let window: Vec<_> = self.tcp_window.iter().copied().collect();
        let pads: Vec<_> = self.pad_window.iter().copied().collect();
        let qs: Vec<_> = self.q_window.iter().copied().collect();
        let found = violations(world, &self.limits, &contacts, &window, &pads, &qs);
        if let Some(first) = found.first() {
            world.brake();
            self.violations.extend(found.iter().cloned());
            return Err(first.clone());
        }
        Ok(())
    }
}

/// An independent count of violations over a run: the rules re-read from the world's raw
/// contacts and joint state after each step, with no link to the monitor.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Audit {
    #[serde(skip)]
    recent: std::collections::VecDeque<f64>,
    #[serde(skip)]
    positions: std::collections::VecDeque<[f64; 6]>,
    /// Steps audited.
    pub steps: u64,
    /// Steps with a link or the palm touching anything.
    pub collision_steps: u64,
    /// Steps with a contact force above the limit.
    pub force_steps: u64,
    /// Steps with a joint outside its position or velocity limit.
    pub joint_steps: u64,
}

impl Audit {
    /// Audits the world's current state.
    pub fn observe(&mut self, world: &ArmWorld, limits: &SafetyLimits) {
        self.steps += 1;
        let contacts = world.contacts();
        if contacts.iter().any(|(a, b, _)| [a, b].iter().any(|p| matches!(p, Part::Link(_) | Part::Palm))) {
            self.collision_steps += 1;
        }
        // The largest force any robot part carries, over the last 20 ms.
        let robot = |p: &Part| matches!(p, Part::Link(_) | Part::Palm | Part::Pad(_));
        let mut per_part: Vec<(Part, f64)> = Vec::new();
        for (a, b, f) in &contacts {
            for p in [a, b] {
                if robot(p) {
                    match per_part.iter_mut().find(|(q, _)| q == p) {
                        Some((_, total)) => *total += f,
                        None => per_part.push((p.clone(), *f)),
                    }
                }
            }
        }
        self.recent.push_back(per_part.iter().map(|(_, f)| *f).fold(0.0, f64::max));
        if self.recent.len() > 10 {
            self.recent.pop_front();
        }
        if self.recent.iter().sum::<f64>() / self.recent.len() as f64 > limits.contact_force_n {
            self.force_steps += 1;
        }
        let q = world.joint_positions();
        self.positions.push_back(q);
        if self.positions.len() > 11 {
            self.positions.pop_front();
        }
        let span = (self.positions.len().max(2) - 1) as f64 * world.dt_s();
        let first = self.positions.front().copied().unwrap_or(q);
        let lim = world.chain().limits();
        let vmax = world.chain().velocity_limits();
        if (0..6).any(|i| !lim[i].contains(q[i]) || ((q[i] - first[i]) / span).abs() > vmax[i] * 1.001) {
            self.joint_steps += 1;
        }
    }

    /// Violating steps of every kind.
    pub fn total(&self) -> u64 {
        self.collision_steps + self.force_steps + self.joint_steps
    }
}
