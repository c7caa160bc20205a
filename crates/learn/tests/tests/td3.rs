//! TD3 on Pendulum-v1 with a tiny budget: it must swing far better than doing nothing. (The
//! 20 k-step zoo reproduction runs through the CLI.)

use ferrobot_learn::{Env, Pendulum, Td3Config, evaluate_td3, train_td3};

#[test]
fn td3_improves_on_pendulum_with_a_tiny_budget() {
    let mut env = Pendulum::make();
    // Zero torque: the pendulum hangs and pays for it, about -1200 per episode.
    let idle: f64 = (0..10)
        .map(|episode| {
            env.reset(Some(100 + episode));
            let mut total = 0.0;
            loop {
                let step = env.step(&vec![0.0]);
                total += step.reward;
                if step.done() {
                    break total;
                }
            }
        })
        .sum::<f64>()
        / 10.0;
    let config = Td3Config { hidden: vec![64, 64], batch_size: 64, learning_starts: 500, ..Td3Config::default() };
    let agent = train_td3(&mut env, &config, 5_000, |_, _| {}).unwrap();
    let returns = evaluate_td3(&mut env, &agent, 10, 100);
    let mean = returns.iter().sum::<f64>() / returns.len() as f64;
    eprintln!("tiny TD3 eval mean {mean} (idle {idle})");
    assert!(mean > idle + 300.0, "eval mean {mean} vs idle {idle}");
    assert!(returns.iter().all(|r| r.is_finite()));
}

#[test]
fn td3_actions_stay_in_bounds_and_are_deterministic() {
    let config = Td3Config { hidden: vec![16], batch_size: 16, learning_starts: 100, seed: 5, ..Td3Config::default() };
    let a = train_td3(&mut Pendulum::make(), &config, 400, |_, _| {}).unwrap();
    let b = train_td3(&mut Pendulum::make(), &config, 400, |_, _| {}).unwrap();
    assert_eq!(a, b);
    for obs in [[1.0, 0.0, 8.0], [-1.0, 0.0, -8.0], [0.0, 1.0, 0.0]] {
        let action = a.act(&obs);
        assert!(action[0].abs() <= 2.0);
    }
}

#[test]
fn ddpg_with_ornstein_uhlenbeck_noise_improves_on_pendulum() {
    use ferrobot_learn::ActionNoise;
    let mut env = Pendulum::make();
    let config = Td3Config {
        hidden: vec![64, 64],
        batch_size: 64,
        learning_starts: 500,
        ..Td3Config::ddpg(ActionNoise::ornstein_uhlenbeck(0.5))
    };
    assert!(!config.twin_critics && config.policy_delay == 1);
    let agent = train_td3(&mut env, &config, 5_000, |_, _| {}).unwrap();
    let returns = evaluate_td3(&mut env, &agent, 10, 100);
    let mean = returns.iter().sum::<f64>() / returns.len() as f64;
    eprintln!("tiny DDPG eval mean {mean}");
    assert!(mean > -950.0, "eval mean {mean}");
}
