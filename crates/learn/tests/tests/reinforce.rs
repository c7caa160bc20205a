//! REINFORCE on CartPole-v1 with a bounded budget and a fixed seed: the learned greedy policy
//! balances the pole, with and without the learned baseline, and the run is deterministic.

use ferrobot_learn::{CartPole, ReinforceConfig, evaluate_reinforce, train_reinforce};

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

#[test]
fn reinforce_with_a_baseline_solves_cartpole_in_50k_steps() {
    let config = ReinforceConfig { baseline: true, seed: 0, ..ReinforceConfig::default() };
    let mut episodes = 0;
    let agent = train_reinforce(&mut CartPole::make(), &config, 50_000, |_, _| episodes += 1).unwrap();
    let returns = evaluate_reinforce(&mut CartPole::make(), &agent, 20, 100);
    eprintln!("REINFORCE+baseline 50k: eval mean {} after {episodes} episodes", mean(&returns));
    // Gymnasium's "solved" threshold for CartPole-v1.
    assert!(mean(&returns) >= 475.0, "eval mean {}", mean(&returns));
    assert!(agent.baseline.is_some() && agent.log_std.is_empty());
}

#[test]
fn reinforce_without_a_baseline_learns_too() {
    // Always pushing one way lasts about 9 steps.
    let config = ReinforceConfig { baseline: false, seed: 1, ..ReinforceConfig::default() };
    let agent = train_reinforce(&mut CartPole::make(), &config, 30_000, |_, _| {}).unwrap();
    let returns = evaluate_reinforce(&mut CartPole::make(), &agent, 20, 100);
    assert!(mean(&returns) >= 10.0 * 9.3, "eval mean {}", mean(&returns));
    assert!(agent.baseline.is_none());
}

#[test]
fn reinforce_is_deterministic_per_seed() {
    let config = ReinforceConfig { seed: 7, ..ReinforceConfig::default() };
    let run = || {
        let mut curve = Vec::new();
        let agent = train_reinforce(&mut CartPole::make(), &config, 3_000, |s, r| curve.push((s, r))).unwrap();
        (agent, curve)
    };
    assert_eq!(run(), run());
    let other = ReinforceConfig { seed: 8, ..config.clone() };
    let agent = train_reinforce(&mut CartPole::make(), &other, 3_000, |_, _| {}).unwrap();
    assert_ne!(agent, run().0);
}

#[test]
fn bad_settings_are_errors() {
    for config in [
        ReinforceConfig { episodes_per_update: 0, ..ReinforceConfig::default() },
        ReinforceConfig { learning_rate: 0.0, ..ReinforceConfig::default() },
        ReinforceConfig { baseline_learning_rate: f32::NAN, ..ReinforceConfig::default() },
    ] {
        let error = train_reinforce(&mut CartPole::make(), &config, 100, |_, _| {}).unwrap_err();
        assert!(error.to_string().starts_with("invalid parameter `reinforce`"), "{error}");
    }
}

#[test]
fn a_squashed_small_gain_gaussian_starts_near_zero_and_stays_in_bounds() {
    use ferrobot_learn::{Env, ReinforceTrainer, TwoLinkReach};
    let config = ReinforceConfig {
        squash_mean: true,
        mean_init_gain: 0.01,
        hidden: vec![16, 16],
        episodes_per_update: 2,
        seed: 5,
        ..ReinforceConfig::default()
    };
    let mut env = TwoLinkReach::make();
    let mut trainer = ReinforceTrainer::new(&env, &config).unwrap();
    let fresh = trainer.agent();
    assert!(fresh.actor.has_tanh_output());
    // The mean layer's bias starts at 0 and its weights at 1 % of the usual scale.
    let parameters = fresh.actor.parameters();
    let (_, weight, bias) = parameters.last().unwrap();
    assert!(bias.iter().all(|b| *b == 0.0) && weight.iter().all(|w| w.abs() <= 0.01));
    for seed in 0..20 {
        let (obs, _) = env.reset(Some(seed));
        assert!(fresh.act::<Vec<f32>>(&obs).iter().all(|a| a.abs() < 0.02));
    }
    // A categorical head ignores both settings.
    let cartpole = ReinforceTrainer::new(&CartPole::make(), &config).unwrap();
    assert!(!cartpole.agent().actor.has_tanh_output());
    // Training keeps the tanh on the mean (it is part of the network, not of the init).
    for _ in 0..10 {
        trainer.update(&mut env, 1_000, |_, _| {}).unwrap();
    }
    assert!(trainer.agent().actor.has_tanh_output() && trainer.agent().log_std.len() == 2);
}
