//! DQN on CartPole-v1 with a tiny budget: it must learn far beyond a random policy, and the same
//! seed must give the same network. (The 50 k-step zoo reproduction runs through the CLI.)

use ferrobot_learn::{CartPole, DqnConfig, evaluate_dqn, train_dqn};

fn tiny(seed: u64) -> DqnConfig {
    // Classic DQN pacing (an update every 4 steps, a slow target) learns fastest per step.
    DqnConfig {
        hidden: vec![64, 64],
        learning_rate: 1e-3,
        learning_starts: 500,
        train_freq: 4,
        gradient_steps: 2,
        target_update_interval: 250,
        exploration_fraction: 0.2,
        seed,
        ..DqnConfig::default()
    }
}

#[test]
fn dqn_learns_cartpole_on_a_tiny_budget() {
    let mut env = CartPole::make();
    let random: Vec<f64> = {
        // A policy that ignores the state: always push right.
        let mut returns = Vec::new();
        for episode in 0..20 {
            use ferrobot_learn::Env;
            env.reset(Some(episode));
            let mut total = 0.0;
            loop {
                let step = env.step(&1);
                total += step.reward;
                if step.done() {
                    break;
                }
            }
            returns.push(total);
        }
        returns
    };
    let blind = random.iter().sum::<f64>() / random.len() as f64;
    let agent = train_dqn(&mut env, &tiny(0), 6_000, |_, _| {}).unwrap();
    let returns = evaluate_dqn(&mut env, &agent, 20, 100);
    let mean = returns.iter().sum::<f64>() / returns.len() as f64;
    eprintln!("tiny DQN eval mean {mean} (blind policy {blind})");
    assert!(mean > 5.0 * blind, "eval mean {mean} vs blind {blind}");
}

#[test]
fn dqn_is_deterministic_per_seed() {
    let config = DqnConfig { gradient_steps: 4, ..tiny(3) };
    let a = train_dqn(&mut CartPole::make(), &config, 1_500, |_, _| {}).unwrap();
    let b = train_dqn(&mut CartPole::make(), &config, 1_500, |_, _| {}).unwrap();
    assert_eq!(a, b);
}
