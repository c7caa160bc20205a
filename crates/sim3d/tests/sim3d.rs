//! The arm world's tests: physics against closed form, determinism, the world format, control,
//! safety and skills.

use std::path::Path;

use ferrobot_sim3d::control::{Arm, top_down};
use ferrobot_sim3d::{ArmWorld, GripCommand, Sim3dError, checks, parse_world_spec, skills, spec};

#[test]
fn a_block_at_rest_reads_m_g_within_one_percent() {
    let c = checks::resting_contact(1).unwrap();
    assert!(c.pass, "{c:?}");
}

#[test]
fn a_block_slides_at_atan_mu() {
    for mu in [0.3, 0.6] {
        let c = checks::slip_angle(mu);
        assert!(c.pass, "{c:?}");
    }
}

#[test]
fn a_pendulum_keeps_its_period() {
    let c = checks::pendulum(0.5);
    assert!(c.pass, "{c:?}");
}

#[test]
fn a_grip_below_the_friction_limit_slips_and_above_holds() {
    for c in checks::grip_limit(0.8, 0.5, 1).unwrap() {
        assert!(c.pass, "{c:?}");
    }
}

#[test]
fn the_same_seed_gives_the_same_trajectory_and_randomization_changes_it() {
    let run = |seed, randomize: bool| {
        let mut s = spec::bookshelf();
        if randomize {
            s.randomize.position_m = 0.01;
            s.randomize.mass = 0.1;
        }
        let mut w = ArmWorld::new(s, seed, None).unwrap();
        w.run(300);
        w.trajectory_hash()
    };
    assert_eq!(run(3, false), run(3, false));
    assert_eq!(run(3, true), run(3, true));
    assert_ne!(run(3, true), run(4, true));
    // Without randomization the seed has nothing to change.
    assert_eq!(run(3, false), run(4, false));
}

#[test]
fn the_arm_holds_home_under_gravity_and_the_wrist_reads_the_gripper() {
    let mut w = ArmWorld::bookshelf(1).unwrap();
    let home = w.spec().arm.home;
    w.run(1000);
    let q = w.joint_positions();
    let err = q.iter().zip(&home).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(err < 1e-4, "joint error {err} rad at {q:?}");
    // The tool axis (flange x) points down at home: the palm and pads (0.99 kg) hang on it.
    let f = w.wrist_wrench().force_n;
    let weight = 0.99 * 9.81;
    assert!((f[0] - weight).abs() < 0.02 * weight && f[1].abs() < 0.1 && f[2].abs() < 0.1, "{f:?}");
    assert!((w.finger_opening_m() - 0.16).abs() < 1e-3);
}

#[test]
fn the_e_stop_holds_the_arm_within_a_step_and_ignores_commands() {
    let mut w = ArmWorld::bookshelf(1).unwrap();
    let home = w.spec().arm.home;
    // The shoulder turning at 0.5 rad/s; the brake at 0.2 s; the commands go on.
    let mut at = [0.0; 6];
    for k in 1..=600 {
        let mut q = home;
        q[0] += 0.5 * k as f64 * w.dt_s();
        let mut v = [0.0; 6];
        v[0] = 0.5;
        w.command_joints(ferrobot_sim3d::JointCommand { position: q, velocity: v });
        w.step();
        if k == 100 {
            w.brake();
            at = w.joint_positions();
        }
    }
    let after = w.joint_positions();
    assert!(w.braked());
    assert!((at[0] - home[0] - 0.1).abs() < 0.01, "{at:?}");
    // Braked at 0.5 rad/s: it stops within a few millimetres of travel, and stays.
    assert!((after[0] - at[0]).abs() < 0.01, "moved {} rad after the brake", after[0] - at[0]);
    w.release_brake();
    let mut q = after;
    q[0] += 0.1;
    w.command_joints(ferrobot_sim3d::JointCommand { position: q, velocity: [0.0; 6] });
    w.run(500);
    assert!((w.joint_positions()[0] - q[0]).abs() < 1e-3);
}

#[test]
fn a_guarded_move_stops_at_five_newtons_on_the_table() {
    let mut bare = spec::bookshelf();
    bare.objects.clear();
    let mut w = ArmWorld::new(bare, 2, None).unwrap();
    let mut arm = Arm::new(&mut w);
    // Pads closed, 5 cm above a bare spot of the table.
    arm.world.command_gripper(GripCommand::Open { width_m: 0.02 });
    let table = arm.world.spec().table.height_m;
    let pad = arm.world.spec().gripper.pad_length_m;
    let above = top_down(0.32, -0.45, table + pad / 2.0 + 0.12, 0.0);
    arm.move_planned(&above, None, None, 1).unwrap();
    let travelled = arm.guarded_down(0.02, 5.0, 0.2).unwrap();
    assert!((travelled - 0.12).abs() < 0.005, "travelled {travelled} m");
    let push = arm.world.pad_forces_n()[0] + arm.world.pad_forces_n()[1];
    assert!(push < 40.0, "the pads press {push} N into the table");
    assert_eq!(arm.audit.total(), 0, "{:?}", arm.monitor.violations);
}

#[test]
fn grasping_closes_to_the_target_force() {
    let mut w = ArmWorld::bookshelf(1).unwrap();
    let i = w.object_index("green book").unwrap();
    let mut arm = Arm::new(&mut w);
    let report = skills::pick(&mut arm, i).unwrap();
    let [a, b] = arm.world.pad_forces_n();
    let f = report.grip_force_n;
    assert!((a - f).abs() < 0.1 * f && (b - f).abs() < 0.1 * f, "pads {a} N and {b} N for {f} N");
    // The book is 12 cm wide: the pads stopped there.
    assert!((report.opening_m - 0.12).abs() < 0.01, "opening {}", report.opening_m);
}

#[test]
fn pick_the_red_book_and_put_it_on_the_top_shelf() {
    let mut w = ArmWorld::bookshelf(1).unwrap();
    let i = w.object_index("red book").unwrap();
    let mut arm = Arm::new(&mut w);
    let r = skills::pick(&mut arm, i).unwrap();
    assert_eq!(r.attempts, 1, "{r:?}");
    skills::place_on_shelf(&mut arm, 2, 0.25).unwrap();
    arm.hold(250).unwrap();
    let p = arm.world.object_pose(i);
    assert!((p.translation.z - (1.04 + 0.0075)).abs() < 0.005, "{p:?}");
    assert!((p.translation.x - 0.25).abs() < 0.02, "{p:?}");
    assert_eq!(arm.world.held_object(), None);
    assert_eq!(arm.audit.total(), 0, "{:?}", arm.monitor.violations);
    assert!(arm.world.time_s() < 20.0, "{} s", arm.world.time_s());
}

#[test]
fn a_slipping_grasp_is_regrasped_harder() {
    let mut w = ArmWorld::bookshelf(1).unwrap();
    let i = w.object_index("green book").unwrap();
    // Worn pads: μ 0.1, so the 20 N the book's 0.56 kg asks for (at least 20 N) holds 4 N of its
    // 5.5 N weight.
    w.set_pad_friction(0.1);
    let mut arm = Arm::new(&mut w);
    let r = skills::pick(&mut arm, i).unwrap();
    assert!(r.attempts >= 2, "{r:?}");
    assert!(r.recoveries[0].contains("slipped"), "{r:?}");
    let weight = arm.world.objects()[i].mass_kg * 9.81;
    assert!(2.0 * 0.1 * r.grip_force_n > weight, "{r:?}");
    assert_eq!(arm.world.held_object(), Some(i));
    assert_eq!(arm.audit.total(), 0, "{:?}", arm.monitor.violations);
}

#[test]
fn the_planner_sees_the_shelf_and_home_is_free() {
    let w = ArmWorld::bookshelf(1).unwrap();
    let (p, _) = ferrobot_sim3d::plan::planner(&w, None, None).unwrap();
    assert!(p.model().first_contact(&w.joint_command().position).unwrap().is_none());
    // Fixtures and the ten objects, each a box.
    assert_eq!(p.model().obstacles().len(), 8 + 10);
    // Straight into the top board is refused.
    let inside = top_down(0.3, 0.5, 1.03, 0.0);
    assert!(ferrobot_sim3d::plan::plan_to(&w, &inside, None, None, 1).is_err());
}

#[test]
fn world_errors_name_the_file_line_and_field() {
    let text = spec::BOOKSHELF_YAML.replace("stroke_m: 0.16", "stroke_m: -1");
    let e = parse_world_spec(&text, Path::new("w.yaml")).unwrap_err().to_string();
    assert_eq!(e, "w.yaml:12:3: gripper.stroke_m: must be between 0.01 and 0.5, found -1");
    let text = spec::BOOKSHELF_YAML.replace("stroke_m: 0.16", "strok_m: 0.16");
    let e = parse_world_spec(&text, Path::new("w.yaml")).unwrap_err().to_string();
    assert!(e.starts_with("w.yaml:12:3: gripper: unknown field `strok_m`"), "{e}");
    let text = spec::BOOKSHELF_YAML.replace("xy: [0.42, -0.12]", "xy: [2.0, -0.12]");
    let e = parse_world_spec(&text, Path::new("w.yaml")).unwrap_err().to_string();
    assert!(e.starts_with("w.yaml:28:") && e.contains("objects[0].on.table.xy: (2, -0.12) is not on the table"), "{e}");
    let text = spec::BOOKSHELF_YAML.replace("level: 2, x: 0.55", "level: 3, x: 0.55");
    let e = parse_world_spec(&text, Path::new("w.yaml")).unwrap_err().to_string();
    assert!(e.contains("objects[9].on.shelf.level: the shelf has 3 boards (0–2)"), "{e}");
    let w = ArmWorld::bookshelf(1).unwrap();
    match w.object_index("red bok") {
        Err(Sim3dError::UnknownObject { hint, .. }) => assert_eq!(hint, ", did you mean `red book`?"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_cameras_see_the_world_where_the_physics_has_it() {
    use ferrobot_sim3d::camera::{CameraName, Cameras};
    let mut w = ArmWorld::bookshelf(1).unwrap();
    w.run(50);
    let mut cams = Cameras::new(&w, 320, 240).unwrap();
    let frame = cams.render(&w, CameraName::Overhead).unwrap();
    let camera = cams.camera(&w, CameraName::Overhead).unwrap();
    // Each table object shows at the pixel its top centre projects to, at that depth.
    for name in ["red book", "green book", "yellow box"] {
        let i = w.object_index(name).unwrap();
        let p = w.object_pose(i).translation.vector;
        let top = nalgebra::Point3::new(p.x, p.y, p.z + w.objects()[i].half_extents[2]);
        let (u, v) = camera.project_world(&top).unwrap();
        let (u, v) = (u.round() as u32, v.round() as u32);
        assert_eq!(frame.id(u, v), Some(i as u32 + 1), "{name} at ({u}, {v})");
        let seen = frame.back_project(u, v).map(|q| camera.world_from_camera * q).unwrap();
        assert!((seen.z - top.z).abs() < 0.005, "{name}: depth puts its top at {} m, not {}", seen.z, top.z);
    }
    // Same world, same bytes.
    let again = cams.render(&w, CameraName::Overhead).unwrap();
    assert_eq!(frame.content_hash(), again.content_hash());
    // The wrist camera, with the arm over the red book, sees it ahead.
    let i = w.object_index("red book").unwrap();
    let p = w.object_pose(i).translation.vector;
    let q = ferrobot_sim3d::control::solve_ik(&w, &top_down(p.x, p.y, p.z + 0.25, 0.0), &w.joint_positions()).unwrap();
    w.set_joint_positions(&q);
    w.run(20);
    let wrist = cams.render(&w, CameraName::Wrist).unwrap();
    let seen = (0..240)
        .flat_map(|v| (0..320).map(move |u| (u, v)))
        .filter(|&(u, v)| wrist.id(u, v) == Some(i as u32 + 1))
        .count();
    assert!(seen > 2000, "the wrist camera sees {seen} pixels of the red book");
}

#[test]
fn the_arm_world_is_a_robot_behind_the_seam() {
    use ferrobot_core::robot::{Capability, Robot};
    let mut arm = ferrobot_sim3d::ArmRobot::bookshelf(1).unwrap();
    // Where the arm will find room on the top board for the red book (nothing stands there yet
    // that picking it changes).
    let red_index = arm.world().objects().iter().position(|o| o.spec.name == "red book").unwrap();
    let spot = ferrobot_sim3d::skills::free_spot_on_top_board(arm.world(), red_index).unwrap();
    let robot: &mut dyn Robot = &mut arm;
    let caps = robot.capabilities();
    assert!(caps.has(Capability::Manipulator) && caps.has(Capability::ForceTorque) && caps.has(Capability::Camera));
    assert!(robot.drive().is_none());
    assert_eq!(caps.require(robot.name(), Capability::Drive).unwrap_err().to_string(), "robot `ur5` has no drive base");
    // The scene seen from above: the table and the shelf, ten objects, two drop zones.
    let red = robot.scene().objects().iter().position(|o| o.name == "red book").unwrap();
    assert_eq!(robot.scene().objects().len(), 10);
    assert_eq!(robot.scene().objects()[red].kind, "book");
    assert_eq!(robot.scene().bins().iter().map(|b| b.name.as_str()).collect::<Vec<_>>(), ["table", "top shelf"]);
    // The wrist sensor reads the gripper's weight.
    let f = robot.force_torque().unwrap().wrench().unwrap().force_n;
    assert!((f[0] - 0.99 * 9.81).abs() < 0.3, "{f:?}");
    // Pick and place through the seam.
    robot.manipulator().unwrap().pick(red).unwrap();
    assert_eq!(robot.manipulator_state().unwrap().1, Some(red));
    assert_eq!(robot.scene().objects()[red].held_by, Some(0));
    // Over the shelf: the top board, at the free spot the arm finds there (in 3-D).
    let zone = robot.manipulator().unwrap().place(ferrobot_core::Vec2::new(0.1, 0.45)).unwrap();
    assert_eq!(zone, Some(1));
    assert_eq!(robot.manipulator_state().unwrap().1, None);
    let on_shelf = robot.scene().objects()[red].pose;
    assert!((on_shelf.x - spot).abs() < 0.02 && on_shelf.y > 0.37, "{on_shelf:?} (spot x = {spot})");
    // Nowhere to put it: a sentence.
    let green = robot.scene().objects().iter().position(|o| o.name == "green book").unwrap();
    robot.manipulator().unwrap().pick(green).unwrap();
    let err = robot.manipulator().unwrap().place(ferrobot_core::Vec2::new(-0.8, -0.8)).unwrap_err();
    assert_eq!(err.to_string(), "(-0.80, -0.80) is neither on the table nor over the shelf");
    // The wrist camera captures an image.
    let image = robot.camera().unwrap().capture().unwrap();
    assert_eq!((image.width, image.height, image.rgb.len()), (320, 240, 320 * 240 * 3));
}

#[test]
fn a_pick_shows_its_motion_to_the_sink_and_the_sink_can_stop_it() {
    use std::sync::{Arc, Mutex};

    use ferrobot_core::robot::Robot;
    use ferrobot_core::view3d::{BodyRole, MotionFrame, MotionReply};
    let mut arm = ferrobot_sim3d::ArmRobot::bookshelf(1).unwrap();
    let robot: &mut dyn Robot = &mut arm;
    let bodies = robot.bodies_3d().unwrap();
    let red = robot.scene().objects().iter().position(|o| o.name == "red book").unwrap();
    // One body per object, the six links, the palm and two pads, and the fixtures.
    let objects = bodies.iter().filter(|b| b.role == BodyRole::Object).count();
    assert_eq!(objects, robot.scene().objects().len());
    assert_eq!(bodies.iter().filter(|b| b.role == BodyRole::Gripper).count(), 3);
    assert!(bodies.iter().any(|b| b.role == BodyRole::Fixture && b.name == "table"), "{bodies:?}");
    let red_body = bodies.iter().position(|b| b.object == Some(red)).unwrap();
    assert_eq!(bodies[red_body].name, "red book");
    assert_eq!(bodies[red_body].label.as_deref(), Some("Swarm Intelligence"));
    // Lying on the table, its spine is its −x face; a book standing on a shelf shows −y.
    assert_eq!(bodies[red_body].spine_face(), Some("-x"));
    let purple = bodies.iter().find(|b| b.name == "purple book").unwrap();
    assert_eq!(purple.spine_face(), Some("-y"));
    let before = robot.poses_3d().unwrap();
    assert_eq!(before.len(), bodies.len());
    // The pick's frames reach the sink: 30 per simulated second, the book rising in them.
    let frames: Arc<Mutex<Vec<MotionFrame>>> = Arc::default();
    let kept = frames.clone();
    robot.set_motion_sink(Some(Box::new(move |f: &MotionFrame| {
        kept.lock().unwrap().push(f.clone());
        MotionReply { go_on: true, views: true }
    })));
    let t0 = robot.time_s();
    robot.manipulator().unwrap().pick(red).unwrap();
    let frames = std::mem::take(&mut *frames.lock().unwrap());
    let duration = robot.time_s() - t0;
    assert!((frames.len() as f64 - 30.0 * duration).abs() <= 2.0, "{} frames in {duration} s", frames.len());
    assert!(frames.windows(2).all(|w| w[1].t_s > w[0].t_s));
    let lifted = frames.last().unwrap().poses[red_body].position[2] - before[red_body].position[2];
    assert!(lifted > 0.05, "the book rose {lifted} m");
    assert_eq!(frames[0].joints.as_ref().unwrap().names.len(), 7);
    // Asked for, every sixth frame carries both cameras' images.
    let with_views: Vec<&MotionFrame> = frames.iter().filter(|f| !f.views.is_empty()).collect();
    assert!(
        (with_views.len() as f64 - frames.len() as f64 / 6.0).abs() <= 2.0,
        "{} of {}",
        with_views.len(),
        frames.len()
    );
    let names: Vec<&str> = with_views[0].views.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["overhead", "wrist"]);
    assert!(
        with_views[0]
            .views
            .iter()
            .all(|v| (v.image.width, v.image.height, v.image.rgb.len()) == (320, 240, 320 * 240 * 3))
    );
    assert_eq!(robot.camera_views().len(), 2);
    // A sink that says stop (the e-stop) brakes the arm at once and the place fails.
    let seen = Arc::new(Mutex::new(0usize));
    let count = seen.clone();
    robot.set_motion_sink(Some(Box::new(move |f: &MotionFrame| {
        assert!(f.views.is_empty(), "images nobody asked for");
        *count.lock().unwrap() += 1;
        MotionReply { go_on: *count.lock().unwrap() < 5, views: false }
    })));
    let err = robot.manipulator().unwrap().place(ferrobot_core::Vec2::new(0.1, 0.45)).unwrap_err();
    assert!(err.to_string().starts_with("safety stop: emergency stop at "), "{err}");
    assert_eq!(*seen.lock().unwrap(), 5);
    assert!(arm.world().braked());
}
