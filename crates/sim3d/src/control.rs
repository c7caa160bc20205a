//! Arm control at the physics rate (500 Hz): inverse kinematics, joint trajectories, Cartesian
//! and guarded moves, and grasping to a target finger force.

use nalgebra::{Isometry3, Matrix3, Rotation3, UnitQuaternion, Vector3};

use ferrobot_plan::trajectory::{Limits, time_parameterize_path};

use crate::error::{Result, Sim3dError};
use crate::safety::{Audit, SafetyMonitor};
use crate::world::{ArmWorld, GripCommand, JointCommand};

/// A TCP pose pointing straight down at (x, y, z) with the pads closing along `yaw` (world, rad).
pub fn top_down(x: f64, y: f64, z: f64, yaw: f64) -> Isometry3<f64> {
    // Tool x (approach) → world −z; tool y (closing) → (cos yaw, sin yaw, 0); z completes.
    let ax = Vector3::new(0.0, 0.0, -1.0);
    let ay = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
    let az = ax.cross(&ay);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[ax, ay, az]));
    Isometry3::from_parts(nalgebra::Translation3::new(x, y, z), UnitQuaternion::from_rotation_matrix(&r))
}

/// Wraps `a` to within π of `reference`.
fn nearest_turn(a: f64, reference: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    a - ((a - reference) / tau).round() * tau
}

/// The joint values that put the TCP at `tcp` (world), the closed-form solution nearest `near`
/// (each joint wrapped to the turn nearest its current value) within the joint limits.
pub fn solve_ik(world: &ArmWorld, tcp: &Isometry3<f64>, near: &[f64; 6]) -> Result<[f64; 6]> {
    solve_ik_branch(world, tcp, near, None).map(|(q, _)| q)
}

/// As [`solve_ik`], restricted to one closed-form branch when `branch` is given (a straight-line
/// move keeps the branch it started on, so it never jumps to another solution mid-way); returns
/// the branch too.
pub fn solve_ik_branch(
    world: &ArmWorld,
    tcp: &Isometry3<f64>,
    near: &[f64; 6],
    branch: Option<u8>,
) -> Result<([f64; 6], u8)> {
    let flange = world.world_from_base().inverse() * tcp * world.tcp_offset().inverse();
    let ur = world.ur();
    let limits = world.chain().limits();
    let mut best: Option<([f64; 6], u8, f64)> = None;
    for solution in ur.solve(&flange) {
        if branch.is_some_and(|b| b != solution.branch) {
            continue;
        }
        let mut q = solution.joints;
        for (v, r) in q.iter_mut().zip(near) {
            *v = nearest_turn(*v, *r);
        }
        if !q.iter().zip(&limits).all(|(v, l)| l.contains(*v)) {
            continue;
        }
        // Weighted: moving the big joints costs more than the wrist.
        let cost: f64 =
            q.iter().zip(near).zip([2.0, 2.0, 1.5, 1.0, 1.0, 0.5]).map(|((a, b), w)| w * (a - b).abs()).sum();
        if best.is_none_or(|(_, _, c)| cost < c) {
            best = Some((q, solution.branch, cost));
        }
    }
    best.map(|(q, b, _)| (q, b)).ok_or_else(|| Sim3dError::Refused {
        what: format!("reach ({:.3}, {:.3}, {:.3})", tcp.translation.x, tcp.translation.y, tcp.translation.z),
        reason: if branch.is_some() {
            "no inverse-kinematics solution on the arm's current branch within the joint limits".into()
        } else {
            "no inverse-kinematics solution within the joint limits (out of reach)".into()
        },
    })
}

/// What [`Arm::tap`] holds: called with the world after each step; `false` stops the arm.
pub type Tap<'w> = Box<dyn FnMut(&ArmWorld) -> bool + 'w>;

/// The arm under its safety monitor, with an independent audit: every motion steps through here.
pub struct Arm<'w> {
    /// The world.
    pub world: &'w mut ArmWorld,
    /// The monitor (brakes on the first violation).
    pub monitor: SafetyMonitor,
    /// The independent count.
    pub audit: Audit,
    /// Fraction of the URDF joint velocity limits motions plan with.
    pub speed_fraction: f64,
    /// Joint acceleration limit motions plan with (rad/s²).
    pub acceleration_rad_s2: f64,
    /// Called after every step that passed the monitor (a live view, the robot seam's motion
    /// sink); `false` is the emergency stop: the arm brakes and the step fails.
    pub tap: Option<Tap<'w>>,
}

impl<'w> Arm<'w> {
    /// The arm of `world` with default limits.
    pub fn new(world: &'w mut ArmWorld) -> Arm<'w> {
        Arm {
            world,
            monitor: SafetyMonitor::default(),
            audit: Audit::default(),
            speed_fraction: 0.3,
            acceleration_rad_s2: 3.0,
            tap: None,
        }
    }

    /// One control step under the monitor.
    pub fn step(&mut self) -> Result<()> {
        let r = self.monitor.step(self.world);
        self.audit.observe(self.world, &self.monitor.limits);
        r.map_err(|v| Sim3dError::SafetyStop(format!("{} at {:.3} s: {}", v.rule, v.time_s, v.detail)))?;
        if let Some(tap) = self.tap.as_mut()
            && !tap(self.world)
        {
            self.world.brake();
            return Err(Sim3dError::SafetyStop(format!("emergency stop at {:.3} s", self.world.time_s())));
        }
        Ok(())
    }

    /// Holds the current joint targets for `steps` steps.
    pub fn hold(&mut self, steps: u64) -> Result<()> {
        let c = self.world.joint_command();
        self.world.command_joints(JointCommand { position: c.position, velocity: [0.0; 6] });
        for _ in 0..steps {
            self.step()?;
        }
        Ok(())
    }

    fn limits(&self, scale: f64) -> Vec<Limits> {
        self.world
            .chain()
            .velocity_limits()
            .into_iter()
            .map(|v| Limits::new(v * self.speed_fraction * scale, self.acceleration_rad_s2 * scale * scale))
            .collect()
    }

    /// The fastest the TCP moves along a timed joint trajectory (m/s), sampled every 5 ms.
    fn peak_tcp_speed(&self, trajectory: &ferrobot_plan::trajectory::JointTrajectory) -> f64 {
        let chain = self.world.chain();
        let tool = self.world.tcp_offset();
        let at = |t: f64| chain.fk(&trajectory.sample(t).positions).map(|p| (p * tool).translation.vector).ok();
        let (dt, mut peak, mut t) = (0.005, 0.0f64, 0.0);
        let mut last = at(0.0);
        while t < trajectory.duration() {
            t += dt;
            let now = at(t.min(trajectory.duration()));
            if let (Some(a), Some(b)) = (last, now) {
                peak = peak.max((b - a).norm() / dt);
            }
            last = now;
        }
        peak
    }

    /// Follows a joint-space polyline, timed under the joint limits and slowed where needed so
    /// the planned TCP speed stays under 60 % of the monitor's limit (the tracking adds to it),
    /// at the control rate.
    pub fn follow_path(&mut self, waypoints: &[Vec<f64>]) -> Result<()> {
        let time = |scale: f64| {
            time_parameterize_path(waypoints, &self.limits(scale))
                .map_err(|e| Sim3dError::Refused { what: "joint motion".into(), reason: e.to_string() })
        };
        let mut trajectory = time(1.0)?;
        let allowed = 0.6 * self.monitor.limits.tcp_speed_mps;
        let peak = self.peak_tcp_speed(&trajectory);
        if peak > allowed {
            trajectory = time(allowed / peak)?;
        }
        let dt = self.world.dt_s();
        let steps = (trajectory.duration() / dt).ceil() as u64;
        for k in 1..=steps {
            let s = trajectory.sample(k as f64 * dt);
            let mut command = JointCommand { position: [0.0; 6], velocity: [0.0; 6] };
            for i in 0..6 {
                command.position[i] = s.positions[i];
                command.velocity[i] = s.velocities[i];
            }
            self.world.command_joints(command);
            self.step()?;
        }
        self.hold(50)
    }

    /// A collision-free move to the TCP pose `tcp` (world): planned by RRT-Connect around the
    /// fixtures and objects (`holding` rides in the gripper), shortcut, retimed under this arm's
    /// speed limits and followed; `ignore` is an object it may come close to.
    pub fn move_planned(
        &mut self,
        tcp: &Isometry3<f64>,
        holding: Option<usize>,
        ignore: Option<usize>,
        seed: u64,
    ) -> Result<()> {
        let plan = crate::plan::plan_to(self.world, tcp, holding, ignore, seed)?;
        self.follow_path(&plan.path)
    }

    /// A straight joint-space move to `goal`.
    pub fn move_joints(&mut self, goal: &[f64; 6]) -> Result<()> {
        let start = self.world.joint_command().position.to_vec();
        self.follow_path(&[start, goal.to_vec()])
    }

    /// A straight-line TCP move to `goal` (position; orientation interpolated) at `speed_mps`,
    /// with inverse kinematics every control step.
    pub fn move_linear(&mut self, goal: &Isometry3<f64>, speed_mps: f64) -> Result<()> {
        self.move_linear_until(goal, speed_mps, |_| false).map(|_| ())
    }

    /// A straight-line TCP move that stops early when `stop` says so; returns whether it did.
    pub fn move_linear_until(
        &mut self,
        goal: &Isometry3<f64>,
        speed_mps: f64,
        mut stop: impl FnMut(&ArmWorld) -> bool,
    ) -> Result<bool> {
        // From where the arm is commanded to be (under load it sags a little from there: starting
        // from the measured pose would jump back by that much in the first step).
        let start = self.world.commanded_tcp_pose();
        let distance = (goal.translation.vector - start.translation.vector).norm();
        let angle = start.rotation.angle_to(&goal.rotation);
        let duration = (distance / speed_mps).max(angle / 0.8).max(self.world.dt_s());
        let dt = self.world.dt_s();
        let steps = (duration / dt).ceil() as u64;
        let mut q_prev = self.world.joint_command().position;
        let (_, branch) = solve_ik_branch(self.world, &start, &q_prev, None)?;
        for k in 1..=steps {
            // Smooth start and stop: s(τ) = 3τ² − 2τ³.
            let tau = k as f64 / steps as f64;
            let s = tau * tau * (3.0 - 2.0 * tau);
            let p = start.translation.vector.lerp(&goal.translation.vector, s);
            let r = start.rotation.slerp(&goal.rotation, s);
            let target = Isometry3::from_parts(p.into(), r);
            let (q, _) = solve_ik_branch(self.world, &target, &q_prev, Some(branch))?;
            let mut velocity = [0.0; 6];
            let vmax = self.world.chain().velocity_limits();
            for i in 0..6 {
                velocity[i] = (q[i] - q_prev[i]) / dt;
                // Near a singularity a straight line needs joint speeds the arm does not have:
                // refuse rather than whip the wrist.
                if velocity[i].abs() > vmax[i] * self.speed_fraction.max(0.9) {
                    self.world.command_joints(JointCommand { position: q_prev, velocity: [0.0; 6] });
                    return Err(Sim3dError::Refused {
                        what: "straight-line move".into(),
                        reason: format!(
                            "joint {i} would need {:.2} rad/s near ({:.3}, {:.3}, {:.3}): too close to a singularity",
                            velocity[i], p.x, p.y, p.z
                        ),
                    });
                }
            }
            self.world.command_joints(JointCommand { position: q, velocity });
            q_prev = q;
            self.step()?;
            if stop(self.world) {
                self.world.command_joints(JointCommand { position: self.world.joint_positions(), velocity: [0.0; 6] });
                return Ok(true);
            }
        }
        self.world.command_joints(JointCommand { position: q_prev, velocity: [0.0; 6] });
        Ok(false)
    }

    /// A guarded move: straight down (world −z) at `speed_mps` until the wrist feels `force_n`
    /// more push along the tool axis than when it started ("down until 5 N"), at most `max_m`.
    /// Returns the distance travelled (m); fails if it never touched.
    pub fn guarded_down(&mut self, speed_mps: f64, force_n: f64, max_m: f64) -> Result<f64> {
        let start = self.world.tcp_pose();
        let mut goal = start;
        goal.translation.vector.z -= max_m;
        // The reading's baseline (the gripper and what it holds), averaged over 20 steps.
        let mut bias = 0.0;
        for _ in 0..20 {
            self.step()?;
            bias += self.world.wrist_wrench().force_n[0] / 20.0;
        }
        let touched = self.move_linear_until(&goal, speed_mps, |w| bias - w.wrist_wrench().force_n[0] > force_n)?;
        let travelled = start.translation.z - self.world.tcp_pose().translation.z;
        if !touched {
            return Err(Sim3dError::SkillFailed {
                skill: "guarded move".into(),
                reason: format!("went down {max_m:.3} m without feeling {force_n} N"),
            });
        }
        Ok(travelled)
    }

    /// Opens the pads to `width_m` (waits until there, at most 1 s).
    pub fn open(&mut self, width_m: f64) -> Result<()> {
        self.world.command_gripper(GripCommand::Open { width_m });
        for _ in 0..500 {
            self.step()?;
            if (self.world.finger_opening_m() - width_m).abs() < 0.002 {
                break;
            }
        }
        Ok(())
    }

    /// Closes until each pad pushes with `force_n` (the seed's "close until 20 N"); returns the
    /// opening at which it stopped (m). Fails if the pads close on nothing.
    pub fn grasp(&mut self, force_n: f64) -> Result<f64> {
        self.world.command_gripper(GripCommand::Close { force_n });
        // Settled: both pads pushing with most of the force and the pads no longer closing, for
        // 100 ms. A pad that first meets a corner turns the object square under the squeeze;
        // stopping at the first touch would lift it by its corners.
        let mut settled = 0;
        let mut last_opening = self.world.finger_opening_m();
        for _ in 0..750 {
            self.step()?;
            let [a, b] = self.world.pad_forces_n();
            let opening = self.world.finger_opening_m();
            let closing = (last_opening - opening) / self.world.dt_s();
            last_opening = opening;
            if a.min(b) >= 0.85 * force_n && closing.abs() < 0.002 {
                settled += 1;
                if settled >= 50 {
                    return Ok(self.world.finger_opening_m());
                }
            } else {
                settled = 0;
            }
        }
        let [a, b] = self.world.pad_forces_n();
        Err(Sim3dError::SkillFailed {
            skill: "grasp".into(),
            reason: format!(
                "the pads closed to {:.1} mm without reaching {force_n} N (pad forces {a:.1} N, {b:.1} N)",
                self.world.finger_opening_m() * 1000.0
            ),
        })
    }
}
