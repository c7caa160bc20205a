//! The thesis's formation environment: spaces, determinism, LiDAR geometry, rewards, and the
//! per-robot policy harness against assignment + ORCA.

use ferrobot_learn::{Env, Space};
use ferrobot_swarm::{
    FORMATION_OBS_DIM, FormationConfig, FormationEnv, FormationEnvConfig, Shape, SwarmError, analytic_formation_report,
    heading_policy, run_formation_with_policy,
};

fn rollout(seed: u64, steps: usize) -> Vec<(Vec<f32>, f64, bool)> {
    let mut env = FormationEnv::new(FormationEnvConfig::default()).unwrap();
    let (obs, _) = env.reset(Some(seed));
    let mut out = vec![(obs, 0.0, false)];
    for k in 0..steps {
        let action = vec![0.2 + 0.3 * ((k % 7) as f32 / 7.0), ((k % 5) as f32 - 2.0) * 0.7];
        let step = env.step(&action);
        let done = step.done();
        out.push((step.obs, step.reward, done));
        if done {
            break;
        }
    }
    out
}

#[test]
fn spaces_are_the_thesis_ranges_and_observations_stay_inside() {
    let env = FormationEnv::new(FormationEnvConfig::default()).unwrap();
    let Space::Box { low, high, .. } = env.action_space() else { panic!("a box") };
    assert_eq!(low, vec![0.2, -std::f32::consts::PI]);
    assert_eq!(high, vec![0.5, std::f32::consts::PI]);
    let space = env.observation_space();
    assert_eq!(space.flat_dim(), FORMATION_OBS_DIM);
    for seed in 0..20 {
        for (obs, _, _) in rollout(seed, 200) {
            assert!(space.contains_box(&obs), "seed {seed}: {obs:?}");
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_episode() {
    assert_eq!(rollout(5, 300), rollout(5, 300));
    assert_ne!(rollout(5, 50), rollout(6, 50));
}

#[test]
fn driving_into_a_wall_ends_the_episode_with_the_crash_penalty() {
    let config = FormationEnvConfig { max_others: 0, ..FormationEnvConfig::default() };
    let mut env = FormationEnv::new(config).unwrap();
    env.reset(Some(1));
    // Full speed, never turning: the robot reaches a wall (or the goal) within 8 m / 0.5 m/s.
    let mut last = None;
    for _ in 0..200 {
        let step = env.step(&vec![0.5, 0.0]);
        if step.done() {
            last = Some(step);
            break;
        }
    }
    let last = last.expect("the episode ended");
    assert!(last.terminated);
    if last.info["crash"] > 0.5 {
        assert!(last.reward <= -500.0);
    } else {
        assert!(last.info["arrived"] > 0.5);
    }
}

#[test]
fn the_heading_controller_reaches_goals_in_the_env() {
    let config = FormationEnvConfig { max_others: 0, curriculum_steps: 1, ..FormationEnvConfig::default() };
    let mut env = FormationEnv::new(config).unwrap();
    let mut arrived = 0;
    for seed in 0..20 {
        let (mut obs, _) = env.reset(Some(seed));
        for _ in 0..400 {
            let step = env.step(&heading_policy(&obs));
            if step.done() {
                arrived += usize::from(step.info["arrived"] > 0.5);
                break;
            }
            obs = step.obs;
        }
    }
    assert!(arrived >= 18, "{arrived}/20");
}

#[test]
fn the_policy_harness_forms_shapes_with_an_analytic_policy() {
    for shape in [Shape::Line, Shape::Circle, Shape::Square, Shape::Triangle] {
        let mut config = FormationConfig::new(shape.clone(), 6, 2);
        config.tolerance_m = 0.1;
        let report = run_formation_with_policy(&config, &heading_policy).unwrap();
        assert_eq!(report.arrived, 5, "{shape:?}: {report:?}");
        assert!(report.formation_error_m <= 0.1);
        let orca = analytic_formation_report(&config).unwrap();
        assert!(orca.converged && orca.collisions == 0 && orca.formation_error_m <= 0.1, "{orca:?}");
        assert!(orca.time_to_form_s > 0.0);
    }
    let one = FormationConfig::new(Shape::Line, 1, 0);
    assert!(matches!(run_formation_with_policy(&one, &heading_policy), Err(SwarmError::Parameter { .. })));
}

#[test]
fn a_short_training_run_is_deterministic() {
    // The thesis's set-up with tiny networks, so the test stays fast.
    let train = || {
        let config = ferrobot_learn::Td3Config {
            hidden: vec![16, 16],
            batch_size: 16,
            ..ferrobot_swarm::formation_agent_config(600, 3, false)
        };
        let mut env = ferrobot_learn::TimeLimit::new(FormationEnv::new(FormationEnvConfig::default()).unwrap(), 100);
        let mut returns = Vec::new();
        let agent = ferrobot_learn::train_td3(&mut env, &config, 600, |_, r| returns.push(r)).unwrap();
        (agent, returns)
    };
    let ((a, ra), (b, rb)) = (train(), train());
    assert_eq!(ra, rb);
    assert!(!ra.is_empty());
    let obs = vec![0.5f32; FORMATION_OBS_DIM];
    assert_eq!(a.act(&obs), b.act(&obs));
    let action = a.act(&obs);
    assert!((0.2..=0.5).contains(&action[0]) && action[1].abs() <= std::f32::consts::PI);
}
