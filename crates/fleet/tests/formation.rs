//! The formation across processes, its pure parts: slot assignment, reassignment when a
//! follower is lost, the completion rule, and a follower's driver (arrival, its LiDAR's veto).

use ferrobot_core::hardware::{Command, LaserScan};
use ferrobot_core::{Pose2, Vec2};
use ferrobot_fleet::formation::{
    FormationLeader, FormationSpec, MemberState, Role, SlotDriver, assign_slots, follower_node_name, plan_slots,
};
use ferrobot_swarm::Shape;

fn spec(shape: Shape) -> FormationSpec {
    FormationSpec {
        shape,
        shape_name: "line".into(),
        spacing_m: 0.8,
        radius_m: 0.105,
        tolerance_m: 0.05,
        keep_out_slack_m: 0.2,
    }
}

fn names(n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("robot_{i}")).collect()
}

fn state(robot: &str, epoch: u32, x: f64, y: f64, arrived: bool) -> MemberState {
    MemberState {
        robot: robot.into(),
        role: Role::Follower,
        stamp_s: 0.0,
        epoch,
        pose: [x, y, 0.0],
        velocity: [0.0, 0.0],
        radius_m: 0.105,
        slot: None,
        error_m: None,
        arrived,
        scan_stops: 0,
        closest_ahead_m: None,
        path_m: 0.0,
    }
}

/// A leader that heard three followers at known places and planned a line at the origin.
fn planned() -> FormationLeader {
    let mut leader = FormationLeader::new(spec(Shape::Line), &names(3));
    for (i, name) in names(3).iter().enumerate() {
        leader.on_state(state(name, 0, -2.0 + 2.0 * i as f64, 2.0, false));
    }
    assert!(leader.all_heard());
    assert_eq!(leader.plan(Vec2::new(0.0, 0.0)).unwrap(), 1);
    leader
}

/// Every follower at its slot (offset by `off` m in x), arrived, in the current epoch.
fn report_at_slots(leader: &mut FormationLeader, off: f64) {
    for s in leader.slots().to_vec() {
        leader.on_state(state(&s.robot, leader.epoch(), s.slot[0] + off, s.slot[1], true));
    }
}

#[test]
fn slots_go_to_the_robots_nearest_them() {
    let robots = vec![("west".to_string(), Vec2::new(-1.0, 0.0)), ("east".to_string(), Vec2::new(1.0, 0.0))];
    let slots = [Vec2::new(1.2, 0.5), Vec2::new(-1.2, 0.5)];
    let assigned = assign_slots(&robots, &slots).unwrap();
    assert_eq!(assigned[0].robot, "west");
    assert_eq!(assigned[0].slot, [-1.2, 0.5]);
    assert_eq!(assigned[1].robot, "east");
    assert_eq!(assigned[1].slot, [1.2, 0.5]);
    let err = assign_slots(&robots, &slots[..1]).unwrap_err();
    assert_eq!(err.to_string(), "slots: 2 robots for 1 slots");
}

#[test]
fn the_shape_keeps_clear_of_the_leader_and_of_lost_robots() {
    let spec = spec(Shape::Line);
    let leader = Vec2::new(1.0, 1.0);
    let slots = plan_slots(&spec, 3, leader, &[]);
    assert_eq!(slots.len(), 3);
    for s in &slots {
        assert!(s.distance(leader) >= 2.0 * 0.105 + 0.3 - 1e-9, "{s:?}");
    }
    // Neighbouring slots keep the spacing.
    assert!((slots[0].distance(slots[1]) - 0.8).abs() < 1e-9);
    // A lost robot standing on the middle slot: the shape turns away from it.
    let lost = slots[1];
    let moved = plan_slots(&spec, 3, leader, &[lost]);
    for s in &moved {
        assert!(s.distance(lost) >= 2.0 * 0.105 + 0.2 - 1e-9, "{s:?} too near {lost:?}");
    }
}

#[test]
fn a_lost_follower_is_dropped_and_the_others_get_new_slots() {
    let mut leader = planned();
    assert_eq!(leader.slots().len(), 3);
    report_at_slots(&mut leader, 0.0);
    let where_lost = leader.slots().iter().find(|s| s.robot == "robot_2").unwrap().slot;
    assert!(leader.on_lost("robot_2"));
    // Once only, and only followers it knows.
    assert!(!leader.on_lost("robot_2"));
    assert!(!leader.on_lost("robot_9"));
    assert_eq!(leader.live(), vec!["robot_1".to_string(), "robot_3".to_string()]);
    assert_eq!(leader.lost(), vec!["robot_2".to_string()]);
    assert_eq!(leader.keep_clear(), vec![Vec2::new(where_lost[0], where_lost[1])]);
    // The old plan is incomplete without it until the leader plans again.
    assert_eq!(leader.plan(Vec2::new(0.0, 0.0)).unwrap(), 2);
    let slots = leader.slots().to_vec();
    assert_eq!(slots.iter().map(|s| s.robot.as_str()).collect::<Vec<_>>(), ["robot_1", "robot_3"]);
    for s in &slots {
        let d = (s.slot[0] - where_lost[0]).hypot(s.slot[1] - where_lost[1]);
        assert!(d >= 2.0 * 0.105 + 0.2 - 1e-9, "{} is given a slot {d:.3} m from the lost robot", s.robot);
    }
    // A late state from the lost robot does not bring it back.
    leader.on_state(state("robot_2", 2, 0.0, 0.0, true));
    assert_eq!(leader.live().len(), 2);
    // States of the old epoch do not complete the new one; the new epoch's do.
    assert_eq!(leader.complete(), None);
    report_at_slots(&mut leader, 0.01);
    let error = leader.complete().unwrap();
    assert!((error - 0.01).abs() < 1e-9, "{error}");
}

#[test]
fn the_formation_is_complete_only_when_every_live_follower_arrived_within_the_tolerance() {
    let before = FormationLeader::new(spec(Shape::Line), &names(2));
    assert_eq!(before.complete(), None, "no plan yet");
    assert!(!before.all_heard());
    let mut leader = planned();
    assert_eq!(leader.complete(), None, "nobody reported in this epoch");
    report_at_slots(&mut leader, 0.03);
    assert!((leader.complete().unwrap() - 0.03).abs() < 1e-9);
    // One follower pushed 6 cm off: not complete.
    let s = leader.slots()[1].clone();
    leader.on_state(state(&s.robot, 1, s.slot[0], s.slot[1] + 0.06, true));
    assert_eq!(leader.complete(), None);
    assert!((leader.formation_error() - 0.06).abs() < 1e-9);
    // Within the tolerance but not (yet) arrived: not complete either.
    leader.on_state(state(&s.robot, 1, s.slot[0], s.slot[1] + 0.02, false));
    assert_eq!(leader.complete(), None);
    leader.on_state(state(&s.robot, 1, s.slot[0], s.slot[1] + 0.02, true));
    assert!((leader.complete().unwrap() - 0.03).abs() < 1e-9);
    // The last laggard lost: the others alone are the formation once re-planned.
    let mut leader = planned();
    let slots = leader.slots().to_vec();
    for s in &slots[..2] {
        leader.on_state(state(&s.robot, 1, s.slot[0], s.slot[1], true));
    }
    assert_eq!(leader.complete(), None);
    assert!(leader.on_lost(&slots[2].robot));
    assert_eq!(leader.complete(), Some(0.0), "the survivors already stand on their slots");
}

fn scan_with_return_ahead(range: f64) -> LaserScan {
    let beams = 72;
    let mut ranges = vec![f64::INFINITY; beams];
    ranges[0] = range; // bearing 0: straight ahead
    LaserScan {
        angle_min_rad: 0.0,
        angle_increment_rad: std::f64::consts::TAU / beams as f64,
        range_min_m: 0.12,
        range_max_m: 3.5,
        ranges_m: ranges,
        stamp_s: 0.0,
    }
}

#[test]
fn a_follower_stops_for_its_own_lidar_and_holds_its_slot() {
    let mut driver = SlotDriver::new(0.105, 0.05, 0.05);
    let pose = Pose2::new(0.0, 0.0, 0.0);
    let still = Vec2::new(0.0, 0.0);
    let goal = Some(Vec2::new(2.0, 0.0));
    let free = driver.command(pose, still, goal, &[], Some(&scan_with_return_ahead(3.0)));
    assert!((free.command.vx - 0.22).abs() < 1e-9 && !free.scan_stop, "{free:?}");
    // Something 13 cm from the sensor, 2.5 cm from the body: no forward motion.
    let blocked = driver.command(pose, still, goal, &[], Some(&scan_with_return_ahead(0.13)));
    assert_eq!(blocked.command.vx, 0.0);
    assert!(blocked.scan_stop);
    assert_eq!(blocked.closest_ahead_m, Some(0.13));
    // Within the slow-down band: slower, not stopped.
    let slowed = driver.command(pose, still, goal, &[], Some(&scan_with_return_ahead(0.255)));
    assert!(slowed.command.vx > 0.0 && slowed.command.vx < 0.22, "{slowed:?}");
    // Arrival within half the tolerance; held until pushed past the whole tolerance.
    let there = driver.command(Pose2::new(1.98, 0.0, 0.0), still, goal, &[], None);
    assert!(there.arrived && there.command.vx == 0.0);
    assert!(driver.command(Pose2::new(1.96, 0.0, 0.0), still, goal, &[], None).arrived);
    assert!(!driver.command(Pose2::new(1.94, 0.0, 0.0), still, goal, &[], None).arrived);
    assert_eq!(follower_node_name("robot_2"), "formation_follower_robot_2");
}

/// A scan of `beams` rays from `angle_min_deg`, evenly around the robot, all reading `fill`.
fn scan(beams: usize, angle_min_deg: f64, fill: f64) -> LaserScan {
    LaserScan {
        angle_min_rad: angle_min_deg.to_radians(),
        angle_increment_rad: std::f64::consts::TAU / beams as f64,
        range_min_m: 0.12,
        range_max_m: 3.5,
        ranges_m: vec![fill; beams],
        stamp_s: 0.0,
    }
}

#[test]
fn the_policys_observation_from_odometry_and_scan_is_the_training_envs() {
    use ferrobot_env::Env as _;
    use ferrobot_fleet::formation::{POLICY_SPEED_SCALE, policy_observation};
    let mut env = ferrobot_swarm::FormationEnv::new(ferrobot_swarm::FormationEnvConfig::default()).unwrap();
    for seed in 0..10 {
        let (mut obs, _) = env.reset(Some(seed));
        for _ in 0..20 {
            let (view, ranges) = env.follower_view();
            // A 40-ray scan 9° apart whose front 20 rays are the env's beams; the rear ones
            // (0.3 m, as if a robot stood behind) are not in the observation.
            let mut s = scan(40, -175.5, 0.3);
            s.ranges_m[10..30].copy_from_slice(&ranges);
            let pose = Pose2::new(view.position.0, view.position.1, view.yaw);
            let odometry = Command::new(view.v * POLICY_SPEED_SCALE, view.w * POLICY_SPEED_SCALE);
            let goal = Vec2::new(view.goal.0, view.goal.1);
            let mine = policy_observation(pose, odometry, goal, Some(&s), view.half_side_m);
            assert_eq!(mine.len(), obs.len());
            // Distance, bearing and beams bit for bit; the speeds through the scale's rounding.
            assert_eq!(mine[..2], obs[..2], "seed {seed}");
            assert_eq!(mine[4..], obs[4..], "seed {seed}");
            assert!((mine[2] - obs[2]).abs() < 1e-6 && (mine[3] - obs[3]).abs() < 1e-6, "{mine:?} {obs:?}");
            let step = env.step(&ferrobot_swarm::heading_policy(&obs));
            if step.done() {
                break;
            }
            obs = step.obs;
        }
    }
}

#[test]
fn a_turtlebot_scan_is_downsampled_to_the_policys_twenty_beams() {
    use ferrobot_fleet::formation::policy_beams;
    // The world's 72 rays, 5° apart from straight ahead, nothing in range.
    let mut s = scan(72, 0.0, f64::INFINITY);
    s.ranges_m[2] = 1.0; // 10°: the beam at 13.5° (index 11)
    s.ranges_m[70] = 0.05; // −10°, closer than the sensor's minimum: no reading
    s.ranges_m[36] = 0.4; // straight behind: outside the front half
    s.ranges_m[16] = 5.0; // 80°, past the LiDAR's range: capped (beam 18 at 76.5°)
    s.ranges_m[17] = 2.0; // 85°: the beam at 85.5° (index 19)
    let beams = policy_beams(&s);
    let mut expected = [3.5; 20];
    expected[11] = 1.0;
    expected[19] = 2.0;
    assert_eq!(beams, expected);
    // Two rays in one beam's sector: the nearer one.
    s.ranges_m[3] = 0.7; // 15°: also beam 11
    assert_eq!(policy_beams(&s)[11], 0.7);
}

#[test]
fn the_policys_action_keeps_its_curvature_at_turtlebot_speeds() {
    use ferrobot_fleet::formation::policy_command;
    let pi = std::f64::consts::PI;
    let fast = policy_command(&[0.5, std::f32::consts::PI]);
    assert!((fast.vx - 0.22).abs() < 1e-12 && (fast.omega - 0.44 * pi).abs() < 1e-6, "{fast:?}");
    // Out of range: the env's clamp first (v ≥ 0.2, |ω| ≤ π), then the scale.
    let slow = policy_command(&[0.0, -9.0]);
    assert!((slow.vx - 0.088).abs() < 1e-12 && (slow.omega + 0.44 * pi).abs() < 1e-12, "{slow:?}");
    let curve = policy_command(&[0.3, 1.2]);
    assert!((curve.omega / curve.vx - 1.2 / 0.3).abs() < 1e-6, "the policy's turning radius: {curve:?}");
    assert!(fast.omega.abs() <= 1.8 && fast.vx <= 0.22, "inside the Burger's limits");
}

#[test]
fn the_policy_driver_arrives_holds_and_obeys_the_lidar_veto() {
    use ferrobot_fleet::formation::PolicyDriver;
    let config = ferrobot_swarm::FormationTrainConfig {
        hidden: vec![8],
        batch_size: 16,
        episode_steps: 100,
        ..ferrobot_swarm::FormationTrainConfig::new(ferrobot_swarm::FormationAlgorithm::Ddpg, 600, 3)
    };
    let (policy, _) = ferrobot_swarm::train_formation_policy(&config).unwrap();
    let saved = ferrobot_swarm::SavedFormationPolicy {
        policy,
        algorithm: "ddpg".into(),
        steps: 600,
        seed: 3,
        half_side_m: config.env.half_side_m,
    };
    let mut driver = PolicyDriver::new(&saved, 0.105, 0.05, 0.05);
    let none = (Vec2::new(0.0, 0.0), &[][..]);
    let pose = Pose2::new(0.0, 0.0, 0.0);
    let goal = Some(Vec2::new(2.0, 0.0));
    let free = driver.command(pose, Command::STOP, goal, Some(&scan_with_return_ahead(3.0)), none);
    // The policy never stops while it drives: at least 0.2 m/s in its units.
    assert!(free.command.vx >= 0.088 - 1e-12 && free.command.vx <= 0.22 + 1e-12, "{free:?}");
    assert!(!free.arrived && !free.scan_stop);
    let blocked = driver.command(pose, Command::STOP, goal, Some(&scan_with_return_ahead(0.13)), none);
    assert_eq!(blocked.command.vx, 0.0);
    assert!(blocked.scan_stop);
    // The slot driver's arrival rule: within half the tolerance, held until past it.
    let there = driver.command(Pose2::new(1.98, 0.0, 0.0), Command::STOP, goal, None, none);
    assert!(there.arrived && there.command == Command::STOP, "{there:?}");
    assert!(driver.command(Pose2::new(1.96, 0.0, 0.0), Command::STOP, goal, None, none).arrived);
    assert!(!driver.command(Pose2::new(1.94, 0.0, 0.0), Command::STOP, goal, None, none).arrived);
    // No slot: stand still.
    assert_eq!(driver.command(pose, Command::STOP, None, None, none).command, Command::STOP);
    // Handed over within 0.1 m: the slot driver's command (it turns toward the slot behind).
    driver.handover_m = 0.1;
    let near = driver.command(Pose2::new(2.08, 0.0, 0.0), Command::STOP, goal, None, none);
    let mut slot = SlotDriver::new(0.105, 0.05, 0.05);
    assert_eq!(near.command, slot.command(Pose2::new(2.08, 0.0, 0.0), Vec2::new(0.0, 0.0), goal, &[], None).command);
    assert!(near.command.vx <= 0.0, "the policy would drive on at ≥ 0.088 m/s: {near:?}");
}

#[test]
fn the_slot_driver_brakes_late_and_turns_at_the_burgers_rate() {
    let mut driver = SlotDriver::new(0.105, 0.05, 0.05);
    let still = Vec2::new(0.0, 0.0);
    let at = |x: f64| Pose2::new(x, 0.0, 0.0);
    let goal = Some(Vec2::new(1.0, 0.0));
    // 10 cm out it still drives at full speed (a 0.5 m/s² stop needs 4.8 cm from 0.22 m/s)…
    assert!((driver.command(at(0.9), still, goal, &[], None).command.vx - 0.22).abs() < 1e-9);
    // …and 3 cm out as fast as that stop allows: √(2 · 0.5 · 0.03).
    let near = driver.command(at(0.97), still, goal, &[], None).command.vx;
    assert!((near - 0.03f64.sqrt()).abs() < 1e-9, "{near}");
    // A slot behind it: it turns in place at the Burger's 2.84 rad/s.
    let behind = driver.command(at(2.0), still, goal, &[], None).command;
    assert!(behind.vx == 0.0 && (behind.omega.abs() - 2.84).abs() < 1e-9, "{behind:?}");
}
