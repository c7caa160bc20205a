//! Vector envs, time limits and wrappers keep Gymnasium's contract.

use ferrobot_env::{
    CartPole, Env, EpisodeStatistics, FrameStack, NormalizeObservation, NormalizeReward, Pendulum, Space, TimeLimit,
    VecEnv,
};

#[test]
fn time_limit_sets_truncated_only() {
    let mut env = Pendulum::make();
    env.reset(Some(0));
    let mut last = None;
    for _ in 0..200 {
        last = Some(env.step(&vec![0.0]));
    }
    let last = last.unwrap();
    assert!(last.truncated && !last.terminated);
    assert_eq!(env.elapsed_steps(), 200);
}

#[test]
fn same_seed_same_episode() {
    let mut a = CartPole::make();
    let mut b = CartPole::make();
    assert_eq!(a.reset(Some(5)).0, b.reset(Some(5)).0);
    assert_ne!(a.reset(Some(5)).0, a.reset(Some(6)).0);
    // reset(None) continues the stream: a second episode differs from the first.
    let first = a.reset(Some(5)).0;
    assert_ne!(a.reset(None).0, first);
}

#[test]
fn vector_env_resets_finished_envs_in_the_same_step() {
    let mut vec_env = VecEnv::from_fn(3, CartPole::make);
    let first = vec_env.reset(Some(10));
    let mut single = CartPole::make();
    assert_eq!(first[2], single.reset(Some(12)).0, "env i is seeded with seed + i");
    let mut ended = 0;
    for _ in 0..200 {
        let step = vec_env.step(&[1, 1, 1]);
        for i in 0..3 {
            let done = step.terminated[i] || step.truncated[i];
            assert_eq!(done, step.final_obs[i].is_some());
            if done {
                ended += 1;
                // The returned observation is a fresh episode's: near the origin.
                assert!(step.obs[i].iter().all(|v| v.abs() <= 0.05));
            }
        }
    }
    assert!(ended >= 3 * 5, "always pushing right ends an episode within ~10 steps");
}

#[test]
fn episode_statistics_report_return_and_length() {
    let mut env = EpisodeStatistics::new(CartPole::make());
    env.reset(Some(0));
    let mut steps = 0;
    loop {
        let step = env.step(&1);
        steps += 1;
        if step.done() {
            assert_eq!(step.info["episode_length"], steps as f64);
            assert_eq!(step.info["episode_return"], steps as f64);
            break;
        }
    }
    assert_eq!(env.lengths(), &[steps]);
}

#[test]
fn frame_stack_repeats_the_first_frame_then_shifts() {
    let mut env = FrameStack::new(CartPole::make(), 3);
    let (obs, _) = env.reset(Some(1));
    assert_eq!(obs.len(), 12);
    assert_eq!(obs[0..4], obs[8..12]);
    let step = env.step(&0);
    assert_eq!(step.obs[0..8], obs[4..12]);
    assert!(matches!(env.observation_space(), Space::Box { ref shape, .. } if shape == &vec![3, 4]));
}

#[test]
fn normalized_observations_approach_zero_mean_unit_variance() {
    let mut env = NormalizeObservation::new(TimeLimit::new(Pendulum::new(), 200));
    env.reset(Some(0));
    let mut sum = [0.0f64; 3];
    let mut count = 0.0;
    for t in 0..4000 {
        let step = env.step(&vec![if t % 50 < 25 { 2.0 } else { -2.0 }]);
        if t >= 2000 {
            for (s, v) in sum.iter_mut().zip(&step.obs) {
                *s += f64::from(*v);
            }
            count += 1.0;
        }
        if step.done() {
            env.reset(None);
        }
    }
    for s in sum {
        assert!((s / count).abs() < 0.5, "mean {}", s / count);
    }
    assert!(env.stats().var.iter().all(|v| *v > 0.0));
}

#[test]
fn normalized_rewards_keep_their_sign_and_shrink() {
    let mut env = NormalizeReward::new(Pendulum::make(), 0.99);
    env.reset(Some(0));
    for _ in 0..100 {
        let step = env.step(&vec![0.0]);
        assert!(step.reward <= 0.0);
    }
    assert!(env.stats().var[0] > 1.0);
}
