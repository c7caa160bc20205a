//! SAC on Pendulum-v1 with a tiny budget: it must swing far better than doing nothing. (The
//! 20 k-step zoo reproduction runs through the CLI.)

use ferrobot_learn::{Pendulum, SacConfig, evaluate_sac, train_sac};

#[test]
fn sac_improves_on_pendulum_with_a_tiny_budget() {
    let mut env = Pendulum::make();
    let config = SacConfig { hidden: vec![64, 64], batch_size: 64, ..SacConfig::default() };
    let agent = train_sac(&mut env, &config, 5_000, |_, _| {}).unwrap();
    let returns = evaluate_sac(&mut env, &agent, 10, 100);
    let mean = returns.iter().sum::<f64>() / returns.len() as f64;
    eprintln!("tiny SAC eval mean {mean}");
    // Hanging idle costs about -1200 per episode on these seeds.
    assert!(mean > -900.0, "eval mean {mean}");
    for obs in [[1.0, 0.0, 8.0], [-1.0, 0.0, -8.0]] {
        assert!(agent.act(&obs)[0].abs() <= 2.0);
    }
}

#[test]
fn sac_is_deterministic_per_seed() {
    let config = SacConfig { hidden: vec![16], batch_size: 16, learning_starts: 50, seed: 2, ..SacConfig::default() };
    let a = train_sac(&mut Pendulum::make(), &config, 300, |_, _| {}).unwrap();
    let b = train_sac(&mut Pendulum::make(), &config, 300, |_, _| {}).unwrap();
    assert_eq!(a, b);
}
