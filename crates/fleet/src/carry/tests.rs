use super::*;

fn carry_world() -> World {
    let scenario = ferrobot_sim::parse_scenario(CARRY_WORLD_YAML, std::path::Path::new("worlds/carry.yaml")).unwrap();
    World::new(scenario, 0).unwrap()
}

use ferrobot_sim::World;

#[test]
fn the_beam_falls_when_its_ends_stray_past_5_cm_or_the_headings_part() {
    let beam = Beam::LONG;
    let held = beam.check(Pose2::new(1.5, 0.0, 0.1), Pose2::new(0.0, 0.0, 0.0)).unwrap();
    assert!((held.spacing_error_m - 0.0).abs() < 1e-12);
    assert!((held.heading_difference_rad - 0.1).abs() < 1e-12);
    // 4.9 cm long holds, 5.1 cm falls; short as long.
    assert!(beam.check(Pose2::new(1.549, 0.0, 0.0), Pose2::new(0.0, 0.0, 0.0)).is_ok());
    assert_eq!(
        beam.check(Pose2::new(1.551, 0.0, 0.0), Pose2::new(0.0, 0.0, 0.0)),
        Err("the beam fell: its holding points are 1.551 m apart (it needs 1.50 ± 0.05 m)".to_string())
    );
    assert_eq!(
        beam.check(Pose2::new(0.0, 1.44, 0.0), Pose2::new(0.0, 0.0, 0.0)),
        Err("the beam fell: its holding points are 1.440 m apart (it needs 1.50 ± 0.05 m)".to_string())
    );
    assert_eq!(
        beam.check(Pose2::new(1.5, 0.0, 0.3), Pose2::new(0.0, 0.0, 0.0)),
        Err("the beam fell: the carriers' headings differ by 0.300 rad (at most 0.26 rad)".to_string())
    );
    // Headings compare round the circle: 3.1 and -3.1 rad are 0.083 rad apart.
    assert!(beam.check(Pose2::new(1.5, 0.0, 3.1), Pose2::new(0.0, 0.0, -3.1)).is_ok());
}

#[test]
fn a_pair_motion_turns_then_travels_along_the_beam_then_turns() {
    let space = PairSpace::new(Vec2::new(0.0, 0.0), Vec2::new(10.0, 10.0), 1.5);
    let a = Pose2::new(1.0, 1.0, 0.0);
    let b = Pose2::new(2.0, 2.0, 0.0);
    let m = PairSpace::motion(&a, &b);
    assert!((m.first - FRAC_PI_2 / 2.0).abs() < 1e-12 && (m.last + FRAC_PI_2 / 2.0).abs() < 1e-12, "{m:?}");
    assert!((m.distance - 2f64.sqrt()).abs() < 1e-12);
    // Halfway (by distance) the pair is on the line, facing along it.
    let mid = space.interpolate(&a, &b, 0.5);
    assert!((mid.theta - FRAC_PI_2 / 2.0).abs() < 1e-9 && (mid.x - mid.y).abs() < 1e-9, "{mid:?}");
    // Backward when that turns less: straight back, no turning.
    let m = PairSpace::motion(&a, &Pose2::new(0.0, 1.0, 0.0));
    assert_eq!((m.first, m.last), (0.0, 0.0));
    assert!((m.distance + 1.0).abs() < 1e-12);
    // Sideways when that turns less: across the beam, robots facing across.
    let m = PairSpace::motion(&a, &Pose2::new(1.0, 2.0, 0.0));
    assert_eq!((m.first, m.last, m.across), (0.0, 0.0, true));
    assert!((m.distance - 1.0).abs() < 1e-12);
    let side = space.interpolate(&a, &Pose2::new(1.0, 2.0, 0.0), 0.25);
    assert!((side.x - 1.0).abs() < 1e-12 && (side.y - 1.25).abs() < 1e-12 && side.theta == 0.0, "{side:?}");
    // A part of a motion is the same motion: the states of a → mid are states of a → b.
    for k in 1..10 {
        let p = space.interpolate(&a, &mid, k as f64 / 10.0);
        let q = space.interpolate(&a, &b, 0.5 * k as f64 / 10.0);
        assert!(
            (p.x - q.x).abs() < 1e-9 && (p.y - q.y).abs() < 1e-9 && normalize_angle(p.theta - q.theta).abs() < 1e-9
        );
    }
}

#[test]
fn the_pair_plans_through_the_door_lengthwise_and_every_piece_is_drivable() {
    let world = carry_world();
    let beam = Beam::LONG;
    let radius = world.robots[0].spec.radius_m;
    let (a, b) = (world.robots[0].pose, world.robots[1].pose);
    let start = Pose2::new(0.5 * (a.x + b.x), 0.5 * (a.y + b.y), (a.y - b.y).atan2(a.x - b.x));
    let kitchen = Vec2::new(3.3, 1.2);
    let path = plan_pair(&world, &beam, radius, start, kitchen, 0).unwrap();
    let end = path.last().unwrap();
    assert!((end.x - kitchen.x).abs() < 1e-9 && (end.y - kitchen.y).abs() < 1e-9);
    // Every state along the path (each 1 cm) is clear; where the beam's centre is in the door
    // the beam lies along the passage (east-west).
    let space = PairSpace::new(world.bounds.min, world.bounds.max, beam.length_m);
    let mut through = 0;
    for w in path.windows(2) {
        let n = (space.distance(&w[0], &w[1]) / 0.01).ceil() as usize;
        for k in 0..=n {
            let p = space.interpolate(&w[0], &w[1], k as f64 / n.max(1) as f64);
            assert!(pair_is_free(&world, &beam, &p, radius), "{p:?} touches a wall");
            if (p.x - 2.3).abs() < 0.06 {
                through += 1;
                let along = normalize_angle(2.0 * p.theta).abs() / 2.0;
                assert!(along < 0.2, "the beam crosses the door at axis {:.3} rad", p.theta);
            }
        }
    }
    assert!(through > 0, "the path goes through the door");
    // The timed plan: both ends stay a beam length apart, face the same way, and move only
    // along their heading (what a differential drive can do).
    let limits = PairLimits::default();
    let t = PairTrajectory::new(&path, a.theta, &limits).unwrap();
    assert!(t.kinds().contains(&PieceKind::Translate) && t.kinds().contains(&PieceKind::Swivel), "{:?}", t.kinds());
    let steps = (t.duration_s() / 0.05).ceil() as usize;
    for k in 0..=steps {
        let r = t.sample(k as f64 * 0.05);
        let (lead, follow) = (r.end(&beam, 1.0), r.end(&beam, -1.0));
        let spacing = (lead.pose.x - follow.pose.x).hypot(lead.pose.y - follow.pose.y);
        assert!((spacing - beam.length_m).abs() < 1e-9);
        assert_eq!(lead.pose.theta, follow.pose.theta);
        for e in [lead, follow] {
            let lateral = -e.velocity.x * e.pose.theta.sin() + e.velocity.y * e.pose.theta.cos();
            assert!(lateral.abs() < 1e-9, "sideways {lateral} m/s at {:.2} s", k as f64 * 0.05);
            assert!(e.forward.abs() <= 0.22 && e.turn.abs() <= 2.84);
        }
    }
    let last = t.sample(t.duration_s() + 1.0);
    assert!(last.centre.distance(kitchen) < 1e-3 && normalize_angle(last.axis - end.theta).abs() < 1e-3, "{last:?}");
    assert!(t.length_m() >= kitchen.distance(Vec2::new(start.x, start.y)) - 1e-9);
}

#[test]
fn a_goal_with_no_room_for_the_beam_is_refused() {
    let world = carry_world();
    let start = Pose2::new(1.3, 1.6, 0.0);
    let err = plan_pair(&world, &Beam::LONG, 0.105, start, Vec2::new(2.3, 0.3), 0).unwrap_err();
    assert_eq!(
        err.to_string(),
        "carry: the beam does not fit at (2.30, 0.30) at any heading: no room for two robots 1.5 m apart"
    );
}

#[test]
fn carry_tasks_are_parsed_with_the_task_layers_places() {
    let world = carry_world();
    let task = parse_carry("Carry the long beam to the kitchen.", &world).unwrap();
    assert_eq!(task.destination, "the kitchen");
    assert_eq!(task.goal, Vec2::new(3.3, 1.2));
    assert_eq!(parse_carry("please carry the beam to (3.6, 1.3)", &world).unwrap().goal, Vec2::new(3.6, 1.3));
    for (text, message) in [
        (
            "go to the kitchen",
            "task 0 (\"go to the kitchen\"): a carry task starts with `carry`, e.g. \"carry the long beam to the kitchen\"",
        ),
        (
            "carry the sofa to the kitchen",
            "task 0 (\"carry the sofa to the kitchen\"): the only thing to carry here is the long beam, not `the sofa`",
        ),
        ("carry the long beam", "task 0 (\"carry the long beam\"): say where to: \"carry the long beam to PLACE\""),
    ] {
        assert_eq!(parse_carry(text, &world).unwrap_err().to_string(), message);
    }
    // An unknown place: the task layer's own answer, naming it.
    let err = parse_carry("carry the long beam to the garage", &world).unwrap_err().to_string();
    assert!(err.starts_with("task 0 (\"carry the long beam to the garage\"): ") && err.contains("garage"), "{err}");
}
