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

#[test]
fn the_actor_learns_at_its_own_rate() {
    use ferrobot_learn::ActionNoise;
    use ferrobot_nn::Mlp;
    use rand::SeedableRng;
    let base = Td3Config {
        hidden: vec![16],
        batch_size: 16,
        learning_starts: 100,
        seed: 5,
        ..Td3Config::ddpg(ActionNoise::Gaussian { std: 0.1 })
    };
    let train =
        |config: &Td3Config| train_td3(&mut Pendulum::make(), config, 400, |_, _| {}).unwrap().actor.parameters();
    // The actor is the first network drawn from the seed.
    let initial = Mlp::new(&[3, 16, 1], &mut rand_chacha::ChaCha8Rng::seed_from_u64(5)).parameters();
    let shared = train(&base);
    assert_ne!(shared, initial, "the actor must have moved at the shared rate");
    // Its own rate equal to the shared one changes nothing, bit for bit.
    assert_eq!(train(&Td3Config { actor_learning_rate: Some(base.learning_rate), ..base.clone() }), shared);
    // Rate 0 for the actor while the critic learns: the actor stays as drawn.
    assert_eq!(train(&Td3Config { actor_learning_rate: Some(0.0), ..base.clone() }), initial);
    assert_ne!(train(&Td3Config { actor_learning_rate: Some(1e-4), ..base.clone() }), shared);
}

#[test]
fn the_critic_penalty_changes_training_and_defaults_serialize_as_before() {
    let base = Td3Config { hidden: vec![16], batch_size: 16, learning_starts: 100, seed: 5, ..Td3Config::default() };
    let train =
        |config: &Td3Config| train_td3(&mut Pendulum::make(), config, 400, |_, _| {}).unwrap().actor.parameters();
    assert_ne!(train(&Td3Config { critic_weight_decay: 1e-2, ..base.clone() }), train(&base));
    // Configs saved before these fields existed read back as they were run, and a config that
    // does not use them writes the same JSON as then.
    let json = serde_json::to_string(&base).unwrap();
    assert!(!json.contains("actor_learning_rate") && !json.contains("critic_weight_decay"), "{json}");
    let back: Td3Config = serde_json::from_str(&json).unwrap();
    assert_eq!((back.actor_learning_rate, back.critic_weight_decay), (None, 0.0));
    assert_eq!(back, base);
}
