//! PPO on CartPole-v1 with a tiny budget: it must learn far beyond a blind policy. (The
//! 100 k-step zoo reproduction runs through the CLI.)

use ferrobot_learn::{CartPole, PpoConfig, evaluate_ppo, train_ppo};

#[test]
fn ppo_learns_cartpole_on_a_tiny_budget() {
    // Always pushing one way lasts about 9 steps.
    let blind = 9.3;
    let config = PpoConfig { n_epochs: 10, ..PpoConfig::default() };
    let agent = train_ppo(CartPole::make, &config, 16_384, |_, _| {}).unwrap();
    let returns = evaluate_ppo(&mut CartPole::make(), &agent, 20, 100);
    let mean = returns.iter().sum::<f64>() / returns.len() as f64;
    eprintln!("tiny PPO eval mean {mean}");
    assert!(mean > 5.0 * blind, "eval mean {mean}");
}

#[test]
fn ppo_is_deterministic_per_seed() {
    let config = PpoConfig { n_epochs: 2, seed: 9, ..PpoConfig::default() };
    let a = train_ppo(CartPole::make, &config, 1_024, |_, _| {}).unwrap();
    let b = train_ppo(CartPole::make, &config, 1_024, |_, _| {}).unwrap();
    assert_eq!(a, b);
}
