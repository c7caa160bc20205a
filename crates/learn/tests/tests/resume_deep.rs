//! Checkpointed DQN, PPO, TD3, DDPG and SAC runs resume bit for bit: stopping after k steps
//! (mid-episode, with a part-filled replay, OU noise and the env's generator in flight) and
//! resuming ends with the same bytes as a run that never stopped; so does writing checkpoints
//! along the way. A mismatched or corrupted train state is refused with an exact error.

use super::resume::{assert_same_files, resume};
use ferrobot_learn::{
    NoProgress, TrainOptions, TrainRequest, from_safetensors, to_safetensors, train_run, train_run_with,
};
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ferrobot_learn_resume_deep_{name}_{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    dir
}

fn request(env: &str, algo: &str, steps: usize) -> TrainRequest {
    TrainRequest::new(env, algo, steps, 5, 2).unwrap()
}

fn stop_after(k: usize) -> TrainOptions {
    TrainOptions { stop_after: Some(k), ..TrainOptions::default() }
}

/// Trains `steps` in one go, `k` then resumed in place, and with checkpoints every `every`;
/// all three folders must hold the same bytes, and training must have moved on after `k`.
fn stop_resume_equals_uninterrupted(env: &str, algo: &str, steps: usize, k: usize, every: usize) {
    let name = format!("{algo}_{}", env.split('-').next().unwrap_or(env));
    let (whole, stopped, marked) =
        (scratch(&format!("{name}_whole")), scratch(&format!("{name}_stopped")), scratch(&format!("{name}_marked")));
    let full = train_run(&request(env, algo, steps), &whole, &NoProgress).unwrap();
    let partial = train_run_with(&request(env, algo, steps), &stop_after(k), &stopped, &NoProgress).unwrap();
    let at = partial.extra["trained_steps"].as_u64().unwrap();
    assert!(at >= k as u64 && at < steps as u64, "{algo}: stopped at {at}");
    let weights_at_k = std::fs::read(stopped.join("checkpoint.safetensors")).unwrap();
    let resumed = train_run_with(&request(env, algo, steps), &resume(&stopped), &stopped, &NoProgress).unwrap();
    assert_eq!(resumed.extra["resumed_at_step"].as_u64(), Some(at), "{algo}");
    assert_eq!(resumed.extra["trained_steps"], full.extra["trained_steps"], "{algo}");
    assert_eq!(resumed.eval_mean_return, full.eval_mean_return, "{algo}");
    assert_same_files(&whole, &stopped);
    assert_ne!(weights_at_k, std::fs::read(whole.join("checkpoint.safetensors")).unwrap(), "{algo} did not train");
    let options = TrainOptions { checkpoint_every: Some(every), ..TrainOptions::default() };
    train_run_with(&request(env, algo, steps), &options, &marked, &NoProgress).unwrap();
    assert_same_files(&whole, &marked);
    for dir in [whole, stopped, marked] {
        std::fs::remove_dir_all(dir).ok();
    }
}

#[test]
fn dqn_resumes_bit_for_bit() {
    // Learning starts at 1 000 and trains every 256 steps: the stop falls between two updates.
    stop_resume_equals_uninterrupted("CartPole-v1", "dqn", 1_300, 1_100, 400);
}

#[test]
fn double_dqn_resumes_bit_for_bit() {
    stop_resume_equals_uninterrupted("CartPole-v1", "double-dqn", 1_100, 1_010, 700);
}

#[test]
fn ppo_resumes_bit_for_bit() {
    // Rollouts of 8 envs × 32 steps: the stop rounds up to the rollout that reaches it.
    stop_resume_equals_uninterrupted("CartPole-v1", "ppo", 1_024, 400, 300);
}

#[test]
fn td3_resumes_bit_for_bit() {
    // MountainCarContinuous: learning starts at 100, OU exploration noise, 999-step episodes (the
    // stop is mid-episode). The zoo's 400×300 networks make every step count: the unit tests
    // run longer budgets, across episode ends, on tiny networks.
    stop_resume_equals_uninterrupted("MountainCarContinuous-v0", "td3", 115, 107, 40);
}

#[test]
fn ddpg_resumes_bit_for_bit() {
    stop_resume_equals_uninterrupted("MountainCarContinuous-v0", "ddpg", 115, 105, 50);
}

#[test]
fn sac_resumes_bit_for_bit() {
    // Learning starts at 100; the stop is mid-episode.
    stop_resume_equals_uninterrupted("Pendulum-v1", "sac", 115, 106, 40);
}

#[test]
fn a_mismatched_or_corrupted_train_state_is_an_exact_error() {
    let dir = scratch("errors");
    let sac = request("Pendulum-v1", "sac", 115);
    train_run_with(&sac, &stop_after(105), &dir, &NoProgress).unwrap();
    let json_path = dir.join("checkpoint.json");
    let state_path = dir.join("train_state.json");
    let tensor_path = dir.join("train_state.safetensors");
    let message = |request: &TrainRequest| {
        train_run_with(request, &resume(&dir), &scratch("x"), &NoProgress).unwrap_err().to_string()
    };

    // Another algorithm or env than the checkpoint's.
    let td3 = request("Pendulum-v1", "td3", 115);
    let expected =
        format!("{}:1: the checkpoint is Pendulum-v1 sac; cannot resume it as Pendulum-v1 td3", json_path.display());
    assert_eq!(message(&td3), expected);
    let car = request("MountainCarContinuous-v0", "sac", 115);
    assert!(message(&car).ends_with("cannot resume it as MountainCarContinuous-v0 sac"));

    // A train state from another run next to the checkpoint.
    let good_state = std::fs::read_to_string(&state_path).unwrap();
    std::fs::write(&state_path, good_state.replace("\"algo\": \"sac\"", "\"algo\": \"td3\"")).unwrap();
    let expected =
        format!("{}:1: the train state is Pendulum-v1 td3; cannot resume it as Pendulum-v1 sac", state_path.display());
    assert_eq!(message(&sac), expected);

    // An env state that does not fit the env.
    let mut value: serde_json::Value = serde_json::from_str(&good_state).unwrap();
    value["env_state"].as_array_mut().unwrap().pop();
    std::fs::write(&state_path, serde_json::to_string(&value).unwrap()).unwrap();
    assert_eq!(message(&sac), format!("{}:1: `env_state` does not fit this environment", state_path.display()));
    std::fs::write(&state_path, &good_state).unwrap();

    // Issue 17: a replay capacity beyond the run's own buffer is refused before it is allocated
    // (10^15 transitions would abort).
    let mut value: serde_json::Value = serde_json::from_str(&good_state).unwrap();
    value["replay"][0] = serde_json::json!(1_000_000_000_000_000u64);
    std::fs::write(&state_path, serde_json::to_string(&value).unwrap()).unwrap();
    let expected = format!(
        "{}:1: `replay` capacity 1000000000000000 is more than the run's buffer of 115 transitions",
        state_path.display()
    );
    assert_eq!(message(&sac), expected);
    std::fs::write(&state_path, &good_state).unwrap();

    // A truncated tensor file, then one that lacks the replay's observations.
    let good_tensors = std::fs::read(&tensor_path).unwrap();
    std::fs::write(&tensor_path, &good_tensors[..4]).unwrap();
    assert_eq!(message(&sac), format!("{}:1: shorter than the 8-byte header length", tensor_path.display()));
    let (mut tensors, metadata) = from_safetensors(&good_tensors, &tensor_path).unwrap();
    tensors.remove("replay.obs");
    std::fs::write(&tensor_path, to_safetensors(&tensors, &metadata)).unwrap();
    assert_eq!(message(&sac), format!("{}:1: no F32 tensor `replay.obs`", tensor_path.display()));
    std::fs::write(&tensor_path, &good_tensors).unwrap();

    // Restored, it resumes.
    let resumed = train_run_with(&sac, &resume(&dir), &dir, &NoProgress).unwrap();
    assert_eq!(resumed.extra["resumed_at_step"].as_u64(), Some(105));
    std::fs::remove_dir_all(&dir).ok();
}
