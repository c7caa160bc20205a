//! LiDAR ranges equal analytic distances in hand-built worlds.

use super::room_with_robot;
use ferrobot_core::Pose2;
use ferrobot_sim::{LidarSpec, Obstacle, Shape, Vec2, World, cluttered_world};

fn wide_lidar(beams: usize) -> LidarSpec {
    LidarSpec { beams, range_min_m: 0.0, range_max_m: 50.0, ..LidarSpec::LDS01 }
}

#[test]
fn walls_at_known_distances_including_the_corners() {
    // Room x ∈ [-2, 3], y ∈ [-1.5, 2.5]; the robot at the origin facing +x.
    let world =
        World::new(room_with_robot(-2.0, -1.5, 3.0, 2.5, Pose2::new(0.0, 0.0, 0.0), wide_lidar(360)), 0).unwrap();
    let scan = world.laser_scan(0).unwrap();
    assert_eq!(scan.ranges_m.len(), 360);
    for (k, &range) in scan.ranges_m.iter().enumerate() {
        let a = scan.angle_of(k);
        let (s, c) = a.sin_cos();
        let tx = if c > 0.0 {
            3.0 / c
        } else if c < 0.0 {
            -2.0 / c
        } else {
            f64::INFINITY
        };
        let ty = if s > 0.0 {
            2.5 / s
        } else if s < 0.0 {
            -1.5 / s
        } else {
            f64::INFINITY
        };
        let expected = tx.min(ty);
        assert!((range - expected).abs() < 1e-9, "beam {k}: {range} vs {expected}");
    }
    // Straight ahead, left, behind and right are exact to the last bit.
    assert_eq!(scan.ranges_m[0], 3.0);
    assert_eq!(scan.ranges_m[180], 2.0);
}

#[test]
fn walls_stay_exact_for_a_turned_robot() {
    let heading = 0.7;
    let world =
        World::new(room_with_robot(-2.0, -1.5, 3.0, 2.5, Pose2::new(0.0, 0.0, heading), wide_lidar(720)), 0).unwrap();
    let scan = world.laser_scan(0).unwrap();
    for (k, &range) in scan.ranges_m.iter().enumerate() {
        let (s, c) = (heading + scan.angle_of(k)).sin_cos();
        let tx = if c > 0.0 { 3.0 / c } else { -2.0 / c };
        let ty = if s > 0.0 { 2.5 / s } else { -1.5 / s };
        assert!((range - tx.min(ty)).abs() < 1e-9, "beam {k}");
    }
}

#[test]
fn circle_ranges_follow_the_quadratic() {
    let mut s = room_with_robot(-10.0, -10.0, 10.0, 10.0, Pose2::new(0.0, 0.0, 0.0), wide_lidar(3600));
    s.obstacles.push(Obstacle {
        name: None,
        shape: Shape::Circle { radius: 0.5 },
        pose: Pose2::new(2.0, 0.0, 0.0),
        colour: [0, 0, 0],
    });
    let world = World::new(s, 0).unwrap();
    let scan = world.laser_scan(0).unwrap();
    assert_eq!(scan.ranges_m[0], 1.5);
    let mut checked = 0;
    for (k, &range) in scan.ranges_m.iter().enumerate() {
        let a = scan.angle_of(k);
        let disc = 0.25 - 4.0 * a.sin().powi(2);
        if a.cos() > 0.0 && disc >= 0.0 {
            let expected = 2.0 * a.cos() - disc.sqrt();
            assert!((range - expected).abs() < 1e-9, "beam {k}: {range} vs {expected}");
            checked += 1;
        }
    }
    assert!(checked > 100, "only {checked} beams hit the circle");
}

#[test]
fn box_corner_is_hit_where_the_slabs_meet() {
    let mut s = room_with_robot(-10.0, -10.0, 10.0, 10.0, Pose2::new(0.0, 0.0, 0.0), wide_lidar(360));
    s.obstacles.push(Obstacle {
        name: None,
        shape: Shape::Box { width: 1.0, height: 1.0 },
        pose: Pose2::new(1.5, 1.5, 0.0),
        colour: [0, 0, 0],
    });
    let world = World::new(s, 0).unwrap();
    let scan = world.laser_scan(0).unwrap();
    assert!((scan.ranges_m[45] - 2f64.sqrt()).abs() < 1e-9, "{}", scan.ranges_m[45]);
    for k in 30..=60 {
        let (s, c) = scan.angle_of(k).sin_cos();
        let expected = (1.0 / c).max(1.0 / s);
        assert!((scan.ranges_m[k] - expected).abs() < 1e-9, "beam {k}");
    }
}

#[test]
fn partial_field_of_view_and_range_limits() {
    // The seed's 20 front beams: 20 beams over 180°, range 3.5 m; the wall at x = 4 is out of range.
    let lidar =
        LidarSpec { beams: 20, fov_rad: std::f64::consts::PI, range_min_m: 0.12, range_max_m: 3.5, ..LidarSpec::LDS01 };
    let mut s = room_with_robot(-1.0, -1.0, 4.0, 1.0, Pose2::new(0.0, 0.0, 0.0), lidar);
    s.walls = true;
    let world = World::new(s, 0).unwrap();
    let scan = world.laser_scan(0).unwrap();
    assert_eq!(scan.angle_min_rad, -std::f64::consts::FRAC_PI_2);
    assert!((scan.angle_of(19) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert!((scan.ranges_m[0] - 1.0).abs() < 1e-9, "right wall at 1 m");
    assert!((scan.ranges_m[19] - 1.0).abs() < 1e-9, "left wall at 1 m");
    // Beams near the front would hit x = 4 only beyond 3.5 m: no return.
    assert!(scan.ranges_m[9].is_infinite() && scan.ranges_m[10].is_infinite());
}

#[test]
fn swept_scans_equal_single_ray_casts() {
    let world = cluttered_world(8, 360, 4);
    for (i, r) in world.robots.iter().enumerate() {
        let lidar = r.spec.lidar.unwrap();
        let me = Some(ferrobot_sim::Owner::new(ferrobot_sim::Owner::ROBOT, i));
        for (k, &range) in r.scan.iter().enumerate() {
            let angle = r.pose.theta + lidar.angle_min_rad() + lidar.angle_increment_rad() * k as f64;
            let single = world.cast_ray(Vec2::new(r.pose.x, r.pose.y), angle, lidar.range_max_m, me);
            match single {
                None => assert!(range.is_infinite(), "robot {i} beam {k}: {range}"),
                Some(h) => {
                    let expected = h.distance_m.clamp(lidar.range_min_m, lidar.range_max_m);
                    assert!((range - expected).abs() < 1e-9, "robot {i} beam {k}: {range} vs {expected}");
                }
            }
        }
    }
}

#[test]
fn other_robots_and_objects_are_seen_but_not_oneself() {
    let mut s = room_with_robot(-10.0, -10.0, 10.0, 10.0, Pose2::new(0.0, 0.0, 0.0), wide_lidar(4));
    let mut other = ferrobot_sim::RobotSpec::turtlebot3_burger("other", Pose2::new(1.0, 0.0, 0.0));
    other.lidar = None;
    s.robots.push(other);
    let world = World::new(s, 0).unwrap();
    let scan = world.laser_scan(0).unwrap();
    assert!((scan.ranges_m[0] - (1.0 - 0.105)).abs() < 1e-9);
    assert!((scan.ranges_m[2] - 10.0).abs() < 1e-9, "behind: the wall, not the robot's own body");
}

#[test]
fn benchmark_scans_match_brute_force_for_swept_and_per_beam_casts() {
    for beams in [40, 360] {
        let report = ferrobot_sim::run_benchmark(4, beams, 5, 3);
        assert_eq!(report.verified_beams, 4 * beams);
        assert_eq!(report.mismatched_beams, 0, "{beams} beams");
    }
}
