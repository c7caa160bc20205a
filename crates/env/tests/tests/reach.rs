//! The two-link reaching arm: kinematics, dynamics invariants, the elbow's limit, the reward and
//! the seeded reset.

use ferrobot_env::{Env, Space, TwoLinkReach};
use std::f64::consts::FRAC_PI_2;

fn close(a: f64, b: f64, tolerance: f64) -> bool {
    (a - b).abs() <= tolerance
}

#[test]
fn forward_kinematics_and_ik_distance() {
    let [x, y] = TwoLinkReach::fingertip_at(0.0, 0.0);
    assert!(close(x, 0.21, 1e-15) && close(y, 0.0, 1e-15));
    let [x, y] = TwoLinkReach::fingertip_at(FRAC_PI_2, 0.0);
    assert!(close(x, 0.0, 1e-15) && close(y, 0.21, 1e-15));
    // Elbow folded back: 0.1 − 0.11 along x.
    let [x, y] = TwoLinkReach::fingertip_at(0.0, std::f64::consts::PI);
    assert!(close(x, -0.01, 1e-15) && close(y, 0.0, 1e-15));
    assert_eq!(TwoLinkReach::ik_distance([0.15, 0.05]), 0.0);
    assert!(close(TwoLinkReach::ik_distance([0.3, 0.0]), 0.09, 1e-15));
    assert!(close(TwoLinkReach::ik_distance([0.0, 0.004]), 0.006, 1e-15));
}

#[test]
fn zero_torque_at_rest_stays_at_rest() {
    let mut env = TwoLinkReach::new();
    env.set_state([0.3, -0.7, 0.0, 0.0], [0.1, 0.1]);
    for _ in 0..100 {
        env.step(&vec![0.0, 0.0]);
    }
    assert_eq!(env.state(), [0.3, -0.7, 0.0, 0.0]);
}

#[test]
fn without_damping_energy_is_nearly_conserved_and_with_it_decays() {
    let mut free = TwoLinkReach::new().with_damping(0.0);
    free.set_state([0.0, 0.5, 2.0, -1.0], [0.1, 0.0]);
    let start = free.kinetic_energy();
    // 2 s: the elbow swings from 0.5 to about −1.5 rad, clear of its stop.
    for _ in 0..100 {
        free.step(&vec![0.0, 0.0]);
        assert!(free.state()[1].abs() < 3.0, "stays clear of the elbow stop");
        let drift = (free.kinetic_energy() - start).abs() / start;
        assert!(drift < 1e-3, "energy drift {drift}");
    }
    let mut damped = TwoLinkReach::new();
    damped.set_state([0.0, 0.5, 2.0, -3.0], [0.1, 0.0]);
    let mut previous = damped.kinetic_energy();
    for _ in 0..50 {
        damped.step(&vec![0.0, 0.0]);
        let energy = damped.kinetic_energy();
        assert!(energy < previous, "damping removes energy every step");
        previous = energy;
    }
}

#[test]
fn torque_accelerates_the_joint_it_drives() {
    let mut env = TwoLinkReach::new();
    env.set_state([0.0, 0.0, 0.0, 0.0], [0.1, 0.0]);
    env.step(&vec![1.0, 0.0]);
    let [_, _, w1, w2] = env.state();
    // Shoulder torque spins the shoulder forward; inertial coupling pushes the elbow back.
    assert!(w1 > 0.0 && w2 < 0.0, "{w1} {w2}");
    // Actions are clipped to [-1, 1]: 5 acts as 1.
    let mut a = TwoLinkReach::new();
    let mut b = TwoLinkReach::new();
    a.step(&vec![5.0, -5.0]);
    b.step(&vec![1.0, -1.0]);
    assert_eq!(a.state(), b.state());
}

#[test]
fn the_elbow_stops_at_its_limit() {
    let mut env = TwoLinkReach::new();
    env.set_state([0.0, 0.0, 0.0, 0.0], [0.1, 0.0]);
    for _ in 0..200 {
        env.step(&vec![0.0, 1.0]);
        assert!(env.state()[1] <= 3.0);
    }
    assert_eq!(env.state()[1], 3.0);
    assert!(env.state()[3] <= 0.0, "no velocity into the stop");
    for _ in 0..200 {
        env.step(&vec![0.0, -1.0]);
        assert!(env.state()[1] >= -3.0);
    }
    assert_eq!(env.state()[1], -3.0);
}

#[test]
fn observation_and_reward_follow_reacher() {
    let mut env = TwoLinkReach::make();
    let (obs, _) = env.reset(Some(3));
    assert_eq!(obs.len(), 10);
    assert_eq!(env.observation_space().flat_dim(), 10);
    assert_eq!(env.action_space(), Space::box1(vec![-1.0; 2], vec![1.0; 2]));
    let step = env.step(&vec![0.5, -0.25]);
    let arm = env.inner();
    let [q1, q2, w1, w2] = arm.state();
    let [tx, ty] = arm.target();
    let [fx, fy] = arm.fingertip();
    let expected = [q1.cos(), q2.cos(), q1.sin(), q2.sin(), tx, ty, w1, w2, fx - tx, fy - ty];
    for (o, e) in step.obs.iter().zip(expected) {
        assert_eq!(*o, e as f32);
    }
    let distance = (fx - tx).hypot(fy - ty);
    assert!(close(step.reward, -distance - (0.25 + 0.0625), 1e-12));
    assert_eq!(step.info["distance"], distance);
    assert!(!step.terminated && !step.truncated);
    for _ in 1..49 {
        assert!(!env.step(&vec![0.0, 0.0]).done());
    }
    let last = env.step(&vec![0.0, 0.0]);
    assert!(last.truncated && !last.terminated, "50-step limit");
}

#[test]
fn resets_are_seeded_and_targets_lie_in_the_disc() {
    let mut a = TwoLinkReach::new();
    let mut b = TwoLinkReach::new();
    assert_eq!(a.reset(Some(11)).0, b.reset(Some(11)).0);
    assert_eq!(a.reset(None).0, b.reset(None).0, "None continues the same stream");
    assert_ne!(a.reset(Some(12)).0, b.reset(Some(13)).0);
    for seed in 0..500 {
        a.reset(Some(seed));
        let [tx, ty] = a.target();
        assert!(tx.hypot(ty) < 0.2);
        let [q1, q2, w1, w2] = a.state();
        assert!(q1.abs() <= 0.1 && q2.abs() <= 0.1 && w1.abs() <= 0.005 && w2.abs() <= 0.005);
    }
}
