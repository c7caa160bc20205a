//! The navigation task keeps Gymnasium's contract; stepping its vector env in parallel matches
//! stepping it serially.

use ferrobot_env::{Env, VecEnv};
use ferrobot_sim::NavigationEnv;

#[test]
fn navigation_env_spaces_resets_and_termination() {
    let mut env = NavigationEnv::cluttered_room();
    let (obs, _) = env.reset(Some(5));
    assert_eq!(obs.len(), 26);
    assert!(env.observation_space().contains_box(&obs), "{obs:?}");
    let goal = env.goal();
    let (again, _) = env.reset(Some(5));
    assert_eq!(obs, again, "same seed, same first observation");
    assert_eq!(goal, env.goal());
    // Full speed straight ahead ends the episode: a wall or obstacle, or the goal by luck.
    let mut done = false;
    for _ in 0..1000 {
        let step = env.step(&vec![1.0, 0.0]);
        assert!(env.observation_space().contains_box(&step.obs));
        if step.terminated {
            assert!(step.info["collision"] == 1.0 || step.info["reached"] == 1.0);
            done = true;
            break;
        }
    }
    assert!(done);
}

#[test]
fn turning_towards_the_goal_earns_progress_reward() {
    let mut env = NavigationEnv::cluttered_room();
    let (mut obs, _) = env.reset(Some(11));
    let mut total = 0.0;
    for _ in 0..300 {
        // A proportional policy on the observed goal bearing (last element, divided by π).
        let bearing = obs[obs.len() - 1];
        let step = env.step(&vec![if bearing.abs() < 0.2 { 0.0 } else { -1.0 }, (3.0 * bearing).clamp(-1.0, 1.0)]);
        total += step.reward;
        obs = step.obs;
        if step.terminated {
            break;
        }
    }
    assert!(total > 0.0, "return {total}");
}

#[test]
fn parallel_stepping_equals_serial_stepping() {
    let n = 4;
    let mut serial = VecEnv::new((0..n).map(|_| NavigationEnv::cluttered_room()).collect());
    let mut parallel = VecEnv::new((0..n).map(|_| NavigationEnv::cluttered_room()).collect());
    assert_eq!(serial.reset(Some(9)), parallel.par_reset(Some(9)));
    for t in 0..60 {
        let actions: Vec<Vec<f32>> = (0..n).map(|i| vec![0.5, ((t + i) % 5) as f32 / 2.0 - 1.0]).collect();
        let a = serial.step(&actions);
        let b = parallel.par_step(&actions);
        assert_eq!(a, b, "step {t}");
    }
}
