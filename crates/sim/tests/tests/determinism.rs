//! Same seed → identical trajectory hash; different seeds differ.

use super::shipped;
use ferrobot_sim::{World, cluttered_world, load_world, step_worlds_parallel};

fn hash_of(name: &str, seed: u64, steps: u64) -> (u64, u64) {
    let mut world = load_world(shipped(name), seed).unwrap();
    world.run(steps);
    (world.trajectory_hash(), world.collisions())
}

#[test]
fn same_seed_same_hash_for_every_shipped_scenario() {
    for name in ["pick_and_sort.yaml", "warehouse.yaml", "open_field.yaml"] {
        let a = hash_of(name, 7, 400);
        let b = hash_of(name, 7, 400);
        assert_eq!(a, b, "{name}");
    }
}

#[test]
fn different_seeds_give_different_trajectories_when_there_is_noise() {
    // pick_and_sort has LiDAR, odometry and IMU noise but its follower uses the true pose, so
    // the open field (noisy LiDAR drives the wanderers, slip moves them) is the sensitive one.
    let a = hash_of("open_field.yaml", 1, 400).0;
    let b = hash_of("open_field.yaml", 2, 400).0;
    assert_ne!(a, b);
}

#[test]
fn parallel_stepping_equals_sequential_stepping() {
    let make = || (0..6).map(|k| cluttered_world(3, 90, k)).collect::<Vec<World>>();
    let mut parallel = make();
    let hashes = step_worlds_parallel(&mut parallel, 200);
    let sequential: Vec<u64> = make()
        .into_iter()
        .map(|mut w| {
            w.run(200);
            w.trajectory_hash()
        })
        .collect();
    assert_eq!(hashes, sequential);
    let distinct: std::collections::BTreeSet<u64> = hashes.iter().copied().collect();
    assert_eq!(distinct.len(), 6, "different worlds, different trajectories");
}

#[test]
fn slip_makes_odometry_drift_from_the_truth() {
    let mut world = load_world(shipped("open_field.yaml"), 3).unwrap();
    world.run(400);
    let drift: f64 = world.robots.iter().map(|r| r.pose.distance(&r.odometry)).fold(0.0, f64::max);
    assert!(drift > 1e-3, "odometry should drift under slip, max drift {drift} m");
}
