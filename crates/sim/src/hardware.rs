//! ferrobot-core's hardware traits for simulated robots, so behaviour code written against
//! `DriveBase`, `LaserScanner`, `Camera`, `Arm` and `Gripper` runs unchanged on the simulator.
//!
//! Handles share the world through `Arc<Mutex<World>>`; whoever owns the loop calls
//! `world.lock().step()`. Commands take effect at the next step.

use crate::geometry::Vec2;
use crate::robot::Command;
use crate::world::World;
use ferrobot_core::hardware::{Arm, Camera, ColorImage, DriveBase, Gripper, LaserScan, LaserScanner};
use ferrobot_core::{CoreError, Pose2, Twist2};
use std::sync::{Arc, Mutex, MutexGuard};

/// A world shared between the stepping loop and hardware handles.
pub type SharedWorld = Arc<Mutex<World>>;

/// Wraps a world for sharing.
pub fn share(world: World) -> SharedWorld {
    Arc::new(Mutex::new(world))
}

/// Hardware handles for one simulated robot.
#[derive(Clone, Debug)]
pub struct SimRobot {
    world: SharedWorld,
    robot: usize,
}

fn hw(device: &'static str, message: impl Into<String>) -> CoreError {
    CoreError::Hardware { device, message: message.into() }
}

impl SimRobot {
    /// Handles for robot `robot` of `world`.
    pub fn new(world: SharedWorld, robot: usize) -> Self {
        Self { world, robot }
    }

    fn lock(&self, device: &'static str) -> Result<MutexGuard<'_, World>, CoreError> {
        self.world.lock().map_err(|_| hw(device, "the simulator panicked while holding the world"))
    }

    fn check(&self, world: &World, device: &'static str) -> Result<(), CoreError> {
        if self.robot < world.robots.len() { Ok(()) } else { Err(hw(device, format!("no robot {}", self.robot))) }
    }
}

impl DriveBase for SimRobot {
    fn send_velocity(&mut self, twist: &Twist2) -> ferrobot_core::Result<()> {
        if !(twist.linear.is_finite() && twist.angular.is_finite()) {
            return Err(hw("drive base", "velocity must be finite"));
        }
        let mut w = self.lock("drive base")?;
        self.check(&w, "drive base")?;
        w.set_command(self.robot, Command::from(*twist));
        Ok(())
    }

    fn odometry(&self) -> ferrobot_core::Result<Pose2> {
        let w = self.lock("drive base")?;
        self.check(&w, "drive base")?;
        Ok(w.robots[self.robot].odometry)
    }

    fn current_velocity(&self) -> ferrobot_core::Result<Twist2> {
        let w = self.lock("drive base")?;
        self.check(&w, "drive base")?;
        let v = w.robots[self.robot].velocity;
        Ok(Twist2::new(v.vx, v.omega))
    }
}

impl LaserScanner for SimRobot {
    fn scan(&mut self) -> ferrobot_core::Result<LaserScan> {
        let w = self.lock("laser scanner")?;
        w.laser_scan(self.robot).ok_or_else(|| hw("laser scanner", format!("robot {} has no LiDAR", self.robot)))
    }
}

impl Camera for SimRobot {
    fn capture(&mut self) -> ferrobot_core::Result<ColorImage> {
        let w = self.lock("camera")?;
        crate::camera::capture(&w, self.robot)
            .ok_or_else(|| hw("camera", format!("robot {} has no camera", self.robot)))
    }

    fn horizontal_fov_rad(&self) -> f64 {
        self.lock("camera")
            .ok()
            .and_then(|w| w.robots.get(self.robot).and_then(|r| r.spec.camera.map(|c| c.fov_rad)))
            .unwrap_or(0.0)
    }
}

impl Arm for SimRobot {
    fn joint_count(&self) -> usize {
        2
    }

    fn joint_positions(&self) -> ferrobot_core::Result<Vec<f64>> {
        let w = self.lock("arm")?;
        self.check(&w, "arm")?;
        let state = w.robots[self.robot].arm.ok_or_else(|| hw("arm", "this robot has no arm"))?;
        Ok(state.joints.to_vec())
    }

    fn move_to(&mut self, joint_positions: &[f64], duration_s: f64) -> ferrobot_core::Result<()> {
        if joint_positions.len() != 2 {
            return Err(hw("arm", format!("{} joint positions given for a 2-joint arm", joint_positions.len())));
        }
        if !(duration_s.is_finite() && duration_s >= 0.0) {
            return Err(hw("arm", format!("duration must be ≥ 0 s, found {duration_s}")));
        }
        for (i, q) in joint_positions.iter().enumerate() {
            if !(q.is_finite() && q.abs() <= std::f64::consts::PI) {
                return Err(hw("arm", format!("joint {i} target {q} is outside [-π, π]")));
            }
        }
        let mut w = self.lock("arm")?;
        self.check(&w, "arm")?;
        let r = &mut w.robots[self.robot];
        let state = r.arm.as_mut().ok_or_else(|| hw("arm", "this robot has no arm"))?;
        state.joints = [joint_positions[0], joint_positions[1]];
        Ok(())
    }
}

impl SimRobot {
    /// World position of the gripper (m).
    fn gripper_position(w: &World, robot: usize) -> Option<Vec2> {
        let r = w.robots.get(robot)?;
        let (spec, state) = (r.spec.arm?, r.arm?);
        Some(spec.forward_kinematics(state.joints).1.transformed(&spec.shoulder(&r.pose)))
    }
}

impl Gripper for SimRobot {
    fn open(&mut self, width_m: f64) -> ferrobot_core::Result<()> {
        let mut w = self.lock("gripper")?;
        self.check(&w, "gripper")?;
        let spec = w.robots[self.robot].spec.arm.ok_or_else(|| hw("gripper", "this robot has no gripper"))?;
        if !(0.0..=spec.gripper_max_width_m).contains(&width_m) {
            return Err(hw("gripper", format!("opening {width_m} m is outside [0, {}] m", spec.gripper_max_width_m)));
        }
        let held = w.robots[self.robot].arm.and_then(|a| a.held);
        if held.is_some() {
            let tip = Self::gripper_position(&w, self.robot).ok_or_else(|| hw("gripper", "no gripper"))?;
            w.place(self.robot, tip).map_err(|e| hw("gripper", e.to_string()))?;
        }
        if let Some(a) = w.robots[self.robot].arm.as_mut() {
            a.gripper_width_m = width_m;
        }
        Ok(())
    }

    fn close(&mut self, force_n: f64) -> ferrobot_core::Result<bool> {
        if !(force_n.is_finite() && force_n > 0.0) {
            return Err(hw("gripper", format!("force must be > 0 N, found {force_n}")));
        }
        let mut w = self.lock("gripper")?;
        self.check(&w, "gripper")?;
        let state = w.robots[self.robot].arm.ok_or_else(|| hw("gripper", "this robot has no gripper"))?;
        if state.held.is_some() {
            return Ok(true);
        }
        let tip = Self::gripper_position(&w, self.robot).ok_or_else(|| hw("gripper", "no gripper"))?;
        // The object between the fingers: its centre within half its width (plus 1 cm) of the
        // gripper, and no wider than the current opening.
        let candidate = w.objects.iter().position(|o| {
            o.held_by.is_none()
                && tip.distance(Vec2::new(o.pose.x, o.pose.y)) <= o.shape.grasp_width() / 2.0 + 0.01
                && o.shape.grasp_width() <= state.gripper_width_m
        });
        match candidate {
            Some(i) if w.pick(self.robot, i).is_ok() => Ok(true),
            _ => {
                if let Some(a) = w.robots[self.robot].arm.as_mut() {
                    a.gripper_width_m = 0.0;
                }
                Ok(false)
            }
        }
    }

    fn width_m(&self) -> ferrobot_core::Result<f64> {
        let w = self.lock("gripper")?;
        self.check(&w, "gripper")?;
        Ok(w.robots[self.robot].arm.ok_or_else(|| hw("gripper", "this robot has no gripper"))?.gripper_width_m)
    }

    fn is_holding(&self) -> ferrobot_core::Result<bool> {
        let w = self.lock("gripper")?;
        self.check(&w, "gripper")?;
        Ok(w.robots[self.robot].arm.is_some_and(|a| a.held.is_some()))
    }
}
