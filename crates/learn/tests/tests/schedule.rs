//! Learning-rate schedules are selectable per algorithm: each deep agent follows the one its
//! config names (a decaying schedule changes the weights, the constant one reproduces the
//! unscheduled run), and runs record it.

use ferrobot_learn::{
    CartPole, DqnConfig, LrSchedule, Pendulum, PpoConfig, SacConfig, Td3Config, TrainOptions, TrainRequest, train_dqn,
    train_ppo, train_run_with, train_sac, train_td3,
};

const SCHEDULES: [LrSchedule; 3] = [LrSchedule::Constant, LrSchedule::Linear, LrSchedule::Cosine];

#[test]
fn every_deep_agent_follows_its_schedule() {
    let dqn = |lr_schedule| {
        let config = DqnConfig {
            learning_starts: 100,
            train_freq: 50,
            gradient_steps: 5,
            hidden: vec![16],
            lr_schedule,
            ..DqnConfig::default()
        };
        train_dqn(&mut CartPole::make(), &config, 600, |_, _| {}).unwrap()
    };
    let td3 = |lr_schedule| {
        let config =
            Td3Config { learning_starts: 100, batch_size: 16, hidden: vec![16], lr_schedule, ..Td3Config::default() };
        train_td3(&mut Pendulum::make(), &config, 300, |_, _| {}).unwrap()
    };
    let sac = |lr_schedule| {
        let config =
            SacConfig { learning_starts: 100, batch_size: 16, hidden: vec![16], lr_schedule, ..SacConfig::default() };
        train_sac(&mut Pendulum::make(), &config, 300, |_, _| {}).unwrap()
    };
    let ppo = |lr_schedule| {
        let config = PpoConfig { n_epochs: 2, lr_schedule, ..PpoConfig::default() };
        train_ppo(CartPole::make, &config, 1_024, |_, _| {}).unwrap()
    };
    // Pairwise different weights: the schedule reaches the optimizer.
    for (i, a) in SCHEDULES.iter().enumerate() {
        for b in &SCHEDULES[i + 1..] {
            assert_ne!(dqn(*a), dqn(*b), "dqn {a:?} vs {b:?}");
            assert_ne!(td3(*a), td3(*b), "td3 {a:?} vs {b:?}");
            assert_ne!(sac(*a), sac(*b), "sac {a:?} vs {b:?}");
            assert_ne!(ppo(*a), ppo(*b), "ppo {a:?} vs {b:?}");
        }
    }
    // The defaults: constant for the off-policy agents, linear for PPO (the zoo's lin_1e-3).
    assert_eq!(DqnConfig::default().lr_schedule, LrSchedule::Constant);
    assert_eq!(PpoConfig::default().lr_schedule, LrSchedule::Linear);
    assert_eq!(ppo(LrSchedule::Linear), ppo(PpoConfig::default().lr_schedule));
}

#[test]
fn runs_record_the_schedule_and_tabular_runs_refuse_one() {
    let dir = std::env::temp_dir().join(format!("ferrobot_learn_schedule_{}", std::process::id()));
    let request = TrainRequest::new("CartPole-v1", "ppo", 512, 0, 1).unwrap();
    let options = TrainOptions { lr_schedule: Some(LrSchedule::Cosine), ..TrainOptions::default() };
    train_run_with(&request, &options, &dir, &ferrobot_learn::NoProgress).unwrap();
    let info = std::fs::read_to_string(dir.join("checkpoint.json")).unwrap();
    assert!(info.contains("\"lr_schedule\": \"cosine\""), "{info}");
    let tabular = TrainRequest::new("gridworld", "q-learning", 512, 0, 1).unwrap();
    let error = train_run_with(&tabular, &options, &dir, &ferrobot_learn::NoProgress).unwrap_err();
    assert!(error.to_string().contains("q-learning is tabular"), "{error}");
    std::fs::remove_dir_all(&dir).ok();
}
