//! The thesis's formation environment: spaces, determinism, LiDAR geometry, rewards, and the
//! per-robot policy harness against assignment + ORCA.

use ferrobot_env::{Env, Space};
use ferrobot_swarm::{
    FORMATION_OBS_DIM, FormationAlgorithm, FormationConfig, FormationEnv, FormationEnvConfig, FormationTrainConfig,
    Shape, SwarmError, analytic_formation_report, evaluate_formation_env, heading_policy, run_formation_with_policy,
    train_formation_policy,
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
fn arrival_ends_the_episode_with_the_bonus_and_the_thesis_reward_has_none() {
    for bonus in [0.0, 100.0] {
        let config = FormationEnvConfig {
            max_others: 0,
            curriculum_steps: 1,
            arrival_bonus: bonus,
            ..FormationEnvConfig::default()
        };
        let mut env = FormationEnv::new(config.clone()).unwrap();
        let mut arrivals = 0;
        for seed in 0..10 {
            let (mut obs, _) = env.reset(Some(seed));
            for _ in 0..400 {
                let step = env.step(&heading_policy(&obs));
                if step.done() {
                    if step.info["arrived"] > 0.5 {
                        arrivals += 1;
                        assert!(step.terminated && !step.truncated);
                        // The thesis's terms at the goal: −w (d + |angle| + near) with d ≤ 0.1 m.
                        let thesis = step.reward - bonus;
                        assert!(thesis <= 0.0 && thesis >= -config.step_weight * (0.1 + std::f64::consts::PI + 10.0));
                    }
                    break;
                }
                // No bonus before the goal.
                assert!(step.reward <= 0.0, "{}", step.reward);
                obs = step.obs;
            }
        }
        assert!(arrivals >= 8, "{arrivals}/10");
    }
}

#[test]
fn the_progress_term_adds_the_approach_speed() {
    let base = FormationEnvConfig { max_others: 0, ..FormationEnvConfig::default() };
    let shaped = FormationEnvConfig { progress_weight: 2.0, ..base.clone() };
    let (mut a, mut b) = (FormationEnv::new(base.clone()).unwrap(), FormationEnv::new(shaped).unwrap());
    a.reset(Some(4));
    b.reset(Some(4));
    let mut previous: Option<f64> = None;
    for k in 0..30 {
        let action = vec![0.4, 0.5 * ((k % 3) as f32 - 1.0)];
        let (sa, sb) = (a.step(&action), b.step(&action));
        assert_eq!(sa.obs, sb.obs);
        let distance = sa.info["distance_m"];
        if let Some(before) = previous {
            let expected = 2.0 * (before - distance) / base.time_step_s;
            assert!((sb.reward - sa.reward - expected).abs() < 1e-9, "step {k}");
        }
        previous = Some(distance);
        if sa.done() {
            break;
        }
    }
}

#[test]
fn the_curriculum_starts_near_and_zero_means_goals_anywhere() {
    let diagonal = 8.0 * std::f64::consts::SQRT_2;
    let first_goal_distance = |curriculum_steps: usize, seed: u64| {
        let config = FormationEnvConfig { curriculum_steps, ..FormationEnvConfig::default() };
        let mut env = FormationEnv::new(config).unwrap();
        let (obs, _) = env.reset(Some(seed));
        f64::from(obs[0]) * diagonal
    };
    let near: Vec<f64> = (0..30).map(|s| first_goal_distance(1_000_000, s)).collect();
    assert!(near.iter().all(|&d| d <= 1.0 + 1e-5), "{near:?}");
    let anywhere: Vec<f64> = (0..30).map(|s| first_goal_distance(0, s)).collect();
    assert!(anywhere.iter().filter(|&&d| d > 2.0).count() >= 10, "{anywhere:?}");
}

#[test]
fn reward_weights_must_be_finite_and_non_negative() {
    for config in [
        FormationEnvConfig { arrival_bonus: -1.0, ..FormationEnvConfig::default() },
        FormationEnvConfig { progress_weight: f64::NAN, ..FormationEnvConfig::default() },
        FormationEnvConfig { step_weight: f64::INFINITY, ..FormationEnvConfig::default() },
    ] {
        assert!(matches!(FormationEnv::new(config), Err(SwarmError::Parameter { .. })));
    }
    assert!(matches!(FormationAlgorithm::parse("ppo"), Err(SwarmError::Parameter { name: "algo", .. })));
    assert_eq!(FormationAlgorithm::parse("sac").unwrap(), FormationAlgorithm::Sac);
}

#[test]
fn the_env_evaluation_counts_outcomes_deterministically() {
    let config = FormationEnvConfig::default();
    let run = || evaluate_formation_env(&heading_policy, &config, 40, 7, 400).unwrap();
    let (a, b) = (run(), run());
    assert_eq!(a, b);
    assert_eq!(a.episodes, 40);
    assert!((a.success_rate + a.crash_rate + a.timeout_rate - 1.0).abs() < 1e-12);
    // The heading controller ignores the LiDAR, so robots in its way can stop it, but most
    // goals anywhere in the arena are reached.
    assert!(a.success_rate >= 0.6, "{a:?}");
    assert!(a.mean_time_to_goal_s > 0.0);
}

#[test]
fn a_short_training_run_is_deterministic() {
    // Tiny networks and budgets, so the test stays fast; every learner.
    for algorithm in [FormationAlgorithm::Ddpg, FormationAlgorithm::Td3, FormationAlgorithm::Sac] {
        let config = FormationTrainConfig {
            hidden: vec![16, 16],
            batch_size: 16,
            episode_steps: 100,
            ..FormationTrainConfig::new(algorithm, 600, 3)
        };
        let ((a, ra), (b, rb)) = (train_formation_policy(&config).unwrap(), train_formation_policy(&config).unwrap());
        assert_eq!(ra, rb);
        assert!(ra.episodes > 0);
        assert_eq!(ra.algorithm, algorithm.name());
        let obs = vec![0.5f32; FORMATION_OBS_DIM];
        assert_eq!(a.act(&obs), b.act(&obs));
        let action = a.act(&obs);
        assert!((0.2..=0.5).contains(&action[0]) && action[1].abs() <= std::f32::consts::PI, "{action:?}");
    }
    let bad = FormationTrainConfig { hidden: vec![], ..FormationTrainConfig::new(FormationAlgorithm::Td3, 600, 3) };
    assert!(matches!(train_formation_policy(&bad), Err(SwarmError::Parameter { name: "hidden", .. })));
}

#[test]
fn ddpg_uses_the_papers_actor_rate_and_critic_penalty_and_td3_ignores_them() {
    let config = FormationTrainConfig::new(FormationAlgorithm::Ddpg, 100_000, 0);
    // Lillicrap et al.: the actor at a tenth of the critic's rate, the critic's L2 penalty 1e-2
    // (here times the reward scale).
    assert!((config.ddpg.actor_learning_rate - config.learning_rate / 10.0).abs() < 1e-9);
    assert!((f64::from(config.ddpg.critic_weight_decay) - 1e-2 * config.reward_scale).abs() < 1e-9);
    let tiny = |algorithm, ddpg: Option<ferrobot_swarm::DdpgSettings>| {
        let base = FormationTrainConfig::new(algorithm, 600, 3);
        let config = FormationTrainConfig {
            hidden: vec![16, 16],
            batch_size: 16,
            episode_steps: 100,
            ddpg: ddpg.unwrap_or(base.ddpg.clone()),
            ..base
        };
        train_formation_policy(&config).unwrap().0.act(&[0.3f32; FORMATION_OBS_DIM])
    };
    let before = ferrobot_swarm::DdpgSettings {
        actor_learning_rate: config.learning_rate,
        critic_weight_decay: 0.0,
        ..config.ddpg.clone()
    };
    // The settings reach DDPG's learner…
    assert_ne!(tiny(FormationAlgorithm::Ddpg, None), tiny(FormationAlgorithm::Ddpg, Some(before.clone())));
    // …and not TD3's.
    assert_eq!(tiny(FormationAlgorithm::Td3, None), tiny(FormationAlgorithm::Td3, Some(before)));
}

/// A fresh directory under the system's temp dir for one test.
fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("ferrobot-swarm-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_env_builds_its_observation_with_the_public_function() {
    // What a follower process calls gives, from the env's own inputs, the env's vector.
    let mut env = FormationEnv::new(FormationEnvConfig::default()).unwrap();
    for seed in 0..20 {
        let (mut obs, _) = env.reset(Some(seed));
        for k in 0..30 {
            let (view, ranges) = env.follower_view();
            assert_eq!(ferrobot_swarm::formation_observation(&view, &ranges), obs, "seed {seed} step {k}");
            let step = env.step(&heading_policy(&obs));
            if step.done() {
                break;
            }
            obs = step.obs;
        }
    }
    // The action's clamp: the thesis's ranges, non-finite values to the slow straight default.
    let pi = std::f64::consts::PI;
    assert_eq!(ferrobot_swarm::formation_action(&[0.9, 7.0]), (0.5, pi));
    assert_eq!(ferrobot_swarm::formation_action(&[0.0, -7.0]), (0.2, -pi));
    assert_eq!(ferrobot_swarm::formation_action(&[f32::NAN, f32::NAN]), (0.2, 0.0));
    assert!((ferrobot_swarm::formation_beam_angle(0).to_degrees() + 85.5).abs() < 1e-9);
    assert!((ferrobot_swarm::formation_beam_angle(19).to_degrees() - 85.5).abs() < 1e-9);
}

#[test]
fn a_saved_policy_loads_back_acting_the_same() {
    let dir = temp_dir("policy-roundtrip");
    for algorithm in [FormationAlgorithm::Ddpg, FormationAlgorithm::Td3, FormationAlgorithm::Sac] {
        let config = FormationTrainConfig {
            hidden: vec![16, 16],
            batch_size: 16,
            episode_steps: 100,
            ..FormationTrainConfig::new(algorithm, 600, 3)
        };
        let (policy, _) = train_formation_policy(&config).unwrap();
        let path = dir.join(format!("{}.safetensors", algorithm.name()));
        policy.save(&path, &config).unwrap();
        let saved = ferrobot_swarm::FormationPolicy::load(&path).unwrap();
        // The same actions (a DDPG/TD3 actor's tanh output included) on varied observations.
        for k in 0..32u32 {
            let obs: Vec<f32> =
                (0..FORMATION_OBS_DIM as u32).map(|i| ((k * 31 + i * 17) % 101) as f32 / 100.0).collect();
            assert_eq!(saved.policy.act(&obs), policy.act(&obs), "{}", algorithm.name());
        }
        assert_eq!(saved.algorithm, algorithm.name());
        assert_eq!((saved.steps, saved.seed, saved.half_side_m), (600, 3, config.env.half_side_m));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_policy_file_is_an_error_naming_the_file_and_the_fault() {
    let dir = temp_dir("policy-errors");
    let config = FormationTrainConfig {
        hidden: vec![8],
        batch_size: 16,
        episode_steps: 100,
        ..FormationTrainConfig::new(FormationAlgorithm::Ddpg, 600, 3)
    };
    let (policy, _) = train_formation_policy(&config).unwrap();
    let good = dir.join("good.safetensors");
    policy.save(&good, &config).unwrap();
    let load = |path: &std::path::Path| ferrobot_swarm::FormationPolicy::load(path).unwrap_err().to_string();

    let missing = dir.join("missing.safetensors");
    let message = load(&missing);
    assert!(message.starts_with(&format!("{}: ", missing.display())) && message.contains("No such file"), "{message}");

    let corrupt = dir.join("corrupt.safetensors");
    std::fs::write(&corrupt, b"abc").unwrap();
    assert_eq!(
        load(&corrupt),
        format!("{}: not a safetensors file: shorter than the 8-byte header length", corrupt.display())
    );

    // A DDPG file whose actor takes 24 observations and acts 4 values (a SAC actor's shape).
    let bytes = std::fs::read(&good).unwrap();
    let wrong = dir.join("wrong.safetensors");
    let (mut tensors, metadata) = ferrobot_learn::from_safetensors(&bytes, &good).unwrap();
    let last = tensors.keys().filter(|k| k.ends_with(".weight")).max().unwrap().clone();
    let bias = last.replace(".weight", ".bias");
    let inputs = tensors[&last].shape[1];
    tensors.insert(
        last,
        ferrobot_learn::Tensor { shape: vec![4, inputs], data: ferrobot_learn::TensorData::F32(vec![0.0; 4 * inputs]) },
    );
    tensors
        .insert(bias, ferrobot_learn::Tensor { shape: vec![4], data: ferrobot_learn::TensorData::F32(vec![0.0; 4]) });
    std::fs::write(&wrong, ferrobot_learn::to_safetensors(&tensors, &metadata)).unwrap();
    assert_eq!(
        load(&wrong),
        format!(
            "{}: the actor has layer sizes [24, 8, 4]; a ddpg formation policy maps 24 observations to 2 outputs",
            wrong.display()
        )
    );

    // Some other safetensors file: no formation metadata.
    let other = dir.join("other.safetensors");
    std::fs::write(&other, ferrobot_learn::to_safetensors(&tensors, &Default::default())).unwrap();
    assert_eq!(load(&other), format!("{}: no `format` in its metadata: not a formation policy", other.display()));
    let _ = std::fs::remove_dir_all(&dir);
}
