//! The robot seam from the other side: a scripted robot with its own tiny kinematics and a
//! plain-data scene (no ferrobot-sim inside) runs plain-language tasks through the same
//! session, executor, behavior tree and safety monitor as the simulator.

use std::sync::{Arc, Mutex};

use ferrobot_core::hardware::{
    Camera, CameraSpec, Command, DriveBase, LaserScan, LaserScanner, Manipulator, ManipulatorSpec,
};
use ferrobot_core::robot::{Capabilities, Capability, Robot};
use ferrobot_core::scene::{Bin, Object, RobotView, Scene, SceneData, Thing};
use ferrobot_core::{CoreError, Pose2, Shape, Twist2, Vec2};
use ferrobot_task::{NoObserver, RunOptions, SafetyLimits, Session};

/// Beams of the scripted robot's scanner (one every 5°).
const BEAMS: usize = 72;
/// How far its scanner sees (m).
const RANGE_M: f64 = 3.5;
/// Its footprint radius (m).
const RADIUS_M: f64 = 0.1;
/// How far from its centre the arm reaches (m).
const REACH_M: f64 = 0.32;

/// A unicycle that integrates its command exactly over each 50 ms step, brakes at a given
/// deceleration, scans by casting rays into its scene, and picks what lies within reach.
struct Scripted {
    scene: SceneData,
    pose: Pose2,
    velocity: Command,
    command: Command,
    brake_mps2: Option<f64>,
    time_s: f64,
    held: Option<usize>,
    has_arm: bool,
    /// A faulty arm: it lets go 0.6 m short of where it was asked to put things.
    drops_short: bool,
    /// Every command the drive received, for the test to check against the limits.
    sent: Arc<Mutex<Vec<Command>>>,
}

impl Scripted {
    fn new(scene: SceneData, pose: Pose2, has_arm: bool) -> Scripted {
        let mut robot = Scripted {
            scene,
            pose,
            velocity: Command::STOP,
            command: Command::STOP,
            brake_mps2: None,
            time_s: 0.0,
            held: None,
            has_arm,
            drops_short: false,
            sent: Arc::new(Mutex::new(Vec::new())),
        };
        robot.sense();
        robot
    }

    fn sense(&mut self) {
        let scan = self.scan_now();
        self.scene.robots = vec![RobotView {
            name: "scripted".into(),
            pose: self.pose,
            radius_m: RADIUS_M,
            velocity: self.velocity,
            scan: Some(scan),
            path: Vec::new(),
        }];
    }

    fn scan_now(&self) -> LaserScan {
        let origin = Vec2::new(self.pose.x, self.pose.y);
        let increment = std::f64::consts::TAU / BEAMS as f64;
        let ranges_m = (0..BEAMS)
            .map(|k| {
                let dir = Vec2::from_angle(self.pose.theta + increment * k as f64);
                self.scene.first_hit(origin, dir, RANGE_M, Some(0)).map_or(f64::INFINITY, |(_, d)| d)
            })
            .collect();
        LaserScan {
            angle_min_rad: 0.0,
            angle_increment_rad: increment,
            range_min_m: 0.0,
            range_max_m: RANGE_M,
            ranges_m,
            stamp_s: self.time_s,
        }
    }
}

impl Robot for Scripted {
    fn name(&self) -> &str {
        "scripted"
    }
    fn capabilities(&self) -> Capabilities {
        let mut caps = vec![Capability::Drive, Capability::Laser];
        if self.has_arm {
            caps.push(Capability::Manipulator);
        }
        Capabilities::of(caps)
    }
    fn footprint_radius_m(&self) -> f64 {
        RADIUS_M
    }
    fn time_s(&self) -> f64 {
        self.time_s
    }
    fn step_s(&self) -> f64 {
        0.05
    }
    fn step(&mut self) -> ferrobot_core::Result<()> {
        let dt = self.step_s();
        self.velocity = match self.brake_mps2 {
            Some(a) => Command::new((self.velocity.vx.abs() - a * dt).max(0.0) * self.velocity.vx.signum(), 0.0),
            None => self.command,
        };
        self.pose = self.pose.integrate(&Twist2::new(self.velocity.vx, self.velocity.omega), dt);
        if let Some(i) = self.held {
            self.scene.objects[i].pose = self.pose;
        }
        self.time_s += dt;
        self.sense();
        Ok(())
    }
    fn pose(&self) -> Pose2 {
        self.pose
    }
    fn velocity(&self) -> Command {
        self.velocity
    }
    fn scene(&self) -> &dyn Scene {
        &self.scene
    }
    fn scene_index(&self) -> usize {
        0
    }
    fn in_contact(&self) -> bool {
        false
    }
    fn contacts(&self) -> Vec<Thing> {
        Vec::new()
    }
    fn drive(&mut self) -> Option<&mut dyn DriveBase> {
        Some(self)
    }
    fn laser(&mut self) -> Option<&mut dyn LaserScanner> {
        Some(self)
    }
    fn last_scan(&self) -> Option<LaserScan> {
        self.scene.robots.first().and_then(|r| r.scan.clone())
    }
    fn camera(&mut self) -> Option<&mut dyn Camera> {
        None
    }
    fn camera_spec(&self) -> Option<CameraSpec> {
        None
    }
    fn manipulator(&mut self) -> Option<&mut dyn Manipulator> {
        if self.has_arm { Some(self) } else { None }
    }
    fn manipulator_state(&self) -> Option<(ManipulatorSpec, Option<usize>)> {
        self.has_arm.then(|| (Manipulator::spec(self), self.held))
    }
}

impl DriveBase for Scripted {
    fn send_velocity(&mut self, twist: &Twist2) -> ferrobot_core::Result<()> {
        self.send_command(&Command::from(*twist))
    }
    fn send_command(&mut self, command: &Command) -> ferrobot_core::Result<()> {
        self.sent.lock().expect("log").push(*command);
        self.command = *command;
        Ok(())
    }
    fn odometry(&self) -> ferrobot_core::Result<Pose2> {
        Ok(self.pose)
    }
    fn current_velocity(&self) -> ferrobot_core::Result<Twist2> {
        Ok(Twist2::new(self.velocity.vx, self.velocity.omega))
    }
    fn emergency_brake(&mut self, decel_mps2: f64) -> ferrobot_core::Result<()> {
        self.brake_mps2 = Some(decel_mps2);
        Ok(())
    }
    fn release_brake(&mut self) -> ferrobot_core::Result<()> {
        self.brake_mps2 = None;
        Ok(())
    }
}

impl LaserScanner for Scripted {
    fn scan(&mut self) -> ferrobot_core::Result<LaserScan> {
        Ok(self.scan_now())
    }
}

impl Manipulator for Scripted {
    fn spec(&self) -> ManipulatorSpec {
        ManipulatorSpec { gripper_max_width_m: 0.08, payload_kg: 1.0, reach_m: (0.0, REACH_M) }
    }
    fn holding(&self) -> Option<usize> {
        self.held
    }
    fn pick(&mut self, object: usize) -> ferrobot_core::Result<()> {
        let o = &self.scene.objects[object];
        let d = Vec2::new(o.pose.x, o.pose.y).distance(Vec2::new(self.pose.x, self.pose.y));
        if d > REACH_M {
            return Err(CoreError::Manipulation {
                out_of_reach_m: Some(d),
                message: format!("`{}` is {d:.3} m away", o.name),
            });
        }
        self.scene.objects[object].held_by = Some(0);
        self.held = Some(object);
        Ok(())
    }
    fn place(&mut self, at: Vec2) -> ferrobot_core::Result<Option<usize>> {
        let held =
            self.held.ok_or_else(|| CoreError::Manipulation { out_of_reach_m: None, message: "empty".into() })?;
        let d = at.distance(Vec2::new(self.pose.x, self.pose.y));
        if d > REACH_M {
            return Err(CoreError::Manipulation { out_of_reach_m: Some(d), message: format!("{d:.3} m away") });
        }
        let at = if self.drops_short { at + Vec2::new(0.6, 0.0) } else { at };
        let o = &mut self.scene.objects[held];
        o.pose = Pose2::new(at.x, at.y, 0.0);
        o.held_by = None;
        self.held = None;
        Ok(self.scene.bin_of(held))
    }
}

/// A 4 m × 3 m walled room with a pillar, a red ball and a red bin.
fn room() -> SceneData {
    let mut scene = SceneData::empty(Vec2::new(0.0, 0.0), Vec2::new(4.0, 3.0));
    scene.name = "scripted room".into();
    scene.obstacles.push(ferrobot_core::scene::Obstacle {
        name: None,
        shape: Shape::Circle { radius: 0.2 },
        pose: Pose2::new(2.0, 2.0, 0.0),
        colour: [90, 90, 90],
    });
    let mut ball = Object::new("red_ball", "ball", Shape::Circle { radius: 0.03 }, Pose2::new(3.2, 0.8, 0.0));
    ball.colour = [220, 30, 30];
    ball.colour_name = Some("red".into());
    scene.objects.push(ball);
    scene.bins.push(Bin {
        name: "red_bin".into(),
        colour: [220, 30, 30],
        colour_name: Some("red".into()),
        shape: Shape::Box { width: 0.5, height: 0.5 },
        pose: Pose2::new(0.6, 2.4, 0.0),
    });
    scene
}

/// Every drive command of a run obeys the monitor's speed limits.
fn assert_within_limits(sent: &[Command]) {
    let limits = SafetyLimits::for_robot([0.0, 0.0], [4.0, 3.0], RADIUS_M);
    assert!(!sent.is_empty());
    for c in sent {
        assert!(c.vx.abs() <= limits.max_linear_mps + 1e-12, "{c:?}");
        assert!(c.omega.abs() <= limits.max_angular_radps + 1e-12, "{c:?}");
        assert_eq!(c.vy, 0.0);
    }
}

#[test]
fn a_scripted_robot_goes_to_a_point_through_the_executor() {
    let robot = Scripted::new(room(), Pose2::new(0.5, 0.5, 0.0), true);
    let sent = robot.sent.clone();
    let mut session = Session::new(Box::new(robot));
    let report = session.execute("go to (2, 1)", &RunOptions::default(), &mut NoObserver).expect("understood");
    assert!(report.success, "{:?}", report.failure_reason);
    assert_eq!(report.safety_violations, 0);
    let p = session.robot().pose();
    assert!(Vec2::new(p.x, p.y).distance(Vec2::new(2.0, 1.0)) < 0.05, "{p:?}");
    assert!(report.tree_xml.contains("NavigateTo"), "{}", report.tree_xml);
    assert_within_limits(&sent.lock().expect("log"));
}

#[test]
fn a_scripted_robot_puts_the_ball_in_the_bin() {
    let robot = Scripted::new(room(), Pose2::new(0.5, 0.5, 0.0), true);
    let sent = robot.sent.clone();
    let mut session = Session::new(Box::new(robot));
    let report = session
        .execute("put the red ball in the red bin", &RunOptions::default(), &mut NoObserver)
        .expect("understood");
    assert!(report.success, "{:?}", report.failure_reason);
    assert_eq!(report.safety_violations, 0);
    let scene = session.robot().scene();
    assert_eq!(scene.bin_of(0), Some(0), "the ball lies in the red bin");
    assert_eq!(session.robot().manipulator_state().and_then(|(_, held)| held), None);
    assert_within_limits(&sent.lock().expect("log"));
}

#[test]
fn a_robot_without_an_arm_is_told_so_before_anything_moves() {
    let robot = Scripted::new(room(), Pose2::new(0.5, 0.5, 0.0), false);
    let sent = robot.sent.clone();
    let mut session = Session::new(Box::new(robot));
    let answer = session.parse("put the red ball in the red bin").expect_err("no arm");
    assert_eq!(answer.error, "I can't move anything: scripted has no arm or gripper.");
    assert!(sent.lock().expect("log").is_empty(), "nothing was sent to the drive");
}

#[test]
fn the_emergency_stop_brakes_the_scripted_robot_through_its_drive() {
    let robot = Scripted::new(room(), Pose2::new(0.5, 0.5, 0.0), true);
    let mut session = Session::new(Box::new(robot));
    session.estop().press();
    let report = session.execute("go to (3, 2)", &RunOptions::default(), &mut NoObserver).expect("understood");
    assert!(!report.success);
    assert_eq!(report.failure_reason.as_deref(), Some("emergency stop"));
    session.step_idle().expect("idle step");
    assert_eq!(session.robot().pose(), Pose2::new(0.5, 0.5, 0.0), "it never moved");
}

#[test]
fn a_place_that_drops_short_is_a_failure_not_a_success() {
    let mut robot = Scripted::new(room(), Pose2::new(0.5, 0.5, 0.0), true);
    robot.drops_short = true;
    let mut session = Session::new(Box::new(robot));
    let report = session
        .execute("put the red ball in the red bin", &RunOptions::default(), &mut NoObserver)
        .expect("understood");
    assert!(!report.success, "the ball is not in the bin");
    let reason = report.failure_reason.unwrap_or_default();
    assert!(reason.contains("landed outside red_bin"), "{reason}");
    assert_eq!(session.robot().scene().bin_of(0), None);
}

/// The 3-D arm world (rapier physics, a UR5 with a gripper at a table and a bookcase) behind the
/// same seam: a robot with no drive base. The session runs a typed pick-and-shelve task on it
/// with the arm's own skills doing the picking and placing, and refuses driving with the seam's
/// sentence.
#[test]
fn a_stationary_arm_runs_pick_and_shelve_tasks_through_the_session() {
    let robot = ferrobot_sim3d::ArmRobot::bookshelf(7).expect("the bundled arm world loads");
    let mut session = Session::new(Box::new(robot));
    let command = "pick up the red book, then put it on the top shelf";
    let spec = session.parse(command).expect("the command parses");
    let report = session.run(command, &spec, &RunOptions::default(), &mut NoObserver);
    assert!(report.success, "{:?}: {:#?}", report.failure_reason, report.events);
    assert_eq!(report.safety_violations, 0);
    let scene = session.robot().scene();
    let book = scene.objects().iter().position(|o| o.name == "red_book" || o.colour_name.as_deref() == Some("red"));
    let book = book.expect("a red book");
    assert_eq!(scene.bin_of(book).map(|b| scene.bins()[b].name.as_str()), Some("top shelf"), "it is on the top board");
    assert!(report.sim_time_s > 1.0, "the physics ran: {} s", report.sim_time_s);
    // Driving is refused with the seam's sentence, not attempted.
    let spec = session.parse("go to (0.5, 0.2)").expect("parses");
    let report = session.run("go to (0.5, 0.2)", &spec, &RunOptions::default(), &mut NoObserver);
    assert!(!report.success);
    assert!(
        report.failure_reason.as_deref().is_some_and(|r| r.contains("has no drive base")),
        "{:?}",
        report.failure_reason
    );
}

#[test]
fn the_sessions_estop_stops_an_arm_inside_its_pick() {
    use ferrobot_core::view3d::{MotionFrame, MotionReply};
    let robot = ferrobot_sim3d::ArmRobot::bookshelf(7).expect("the bundled arm world loads");
    let mut session = Session::new(Box::new(robot));
    // A live view that presses the session's e-stop at the pick's tenth frame (a third of a
    // simulated second in) and itself never asks to stop: the session's latch stops the arm.
    let estop = session.estop();
    let mut frames = 0;
    session.set_motion_sink(Some(Box::new(move |_: &MotionFrame| {
        frames += 1;
        if frames == 10 {
            estop.press();
        }
        MotionReply { go_on: true, views: false }
    })));
    let command = "pick up the red book";
    let spec = session.parse(command).expect("the command parses");
    let report = session.run(command, &spec, &RunOptions::default(), &mut NoObserver);
    assert!(!report.success, "{report:?}");
    assert!(report.sim_time_s < 2.0, "stopped inside the pick (a whole one is 5 s): {} s", report.sim_time_s);
    assert_eq!(session.robot().manipulator_state().map(|(_, held)| held), Some(None), "nothing held");
    assert_eq!(report.safety_violations, 0);
}
