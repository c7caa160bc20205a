//! Flocking: alignment emerges from random headings; limits hold; same seed, same flock.

use ferrobot_swarm::{Flock, FlockParams, run_flock};

#[test]
fn alignment_emerges_and_speed_stays_limited() {
    let params = FlockParams { arena_m: 40.0, ..FlockParams::default() };
    let mut flock = Flock::new(params, 200, 1).unwrap();
    let before = flock.polarization();
    for _ in 0..600 {
        flock.step();
    }
    assert!(before < 0.2, "random headings start unaligned: {before}");
    assert!(flock.polarization() > 0.6, "polarization {}", flock.polarization());
    assert!(flock.mean_speed() <= params.max_speed_mps + 1e-9);
    let (x, y) = flock.positions();
    assert!(x.iter().chain(y).all(|&v| (0.0..=40.0).contains(&v)), "everyone stays in the arena");
}

#[test]
fn same_seed_same_flock() {
    let mut a = run_flock(300, 50, 9).unwrap();
    let mut b = run_flock(300, 50, 9).unwrap();
    a.ms_per_step = 0.0;
    b.ms_per_step = 0.0;
    assert_eq!(a, b);
    assert!(run_flock(0, 1, 0).is_err());
}
