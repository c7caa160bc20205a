//! Checkpointed REINFORCE runs resume bit for bit: training 2N steps in one go, training N and
//! resuming to 2N, and stopping at N and resuming all end with the same bytes.

use ferrobot_learn::{LrSchedule, NoProgress, TrainOptions, TrainRequest, evaluate_run, train_run, train_run_with};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ferrobot_learn_resume_{name}_{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    dir
}

fn request(env: &str, steps: usize) -> TrainRequest {
    TrainRequest::new(env, "reinforce", steps, 3, 5).unwrap()
}

/// Every file a resumable run writes.
pub(super) const FILES: [&str; 6] = [
    "checkpoint.safetensors",
    "checkpoint.json",
    "train_state.safetensors",
    "train_state.json",
    "curve.csv",
    "curve.png",
];

/// The two run folders hold byte-identical outputs.
pub(super) fn assert_same_files(a: &Path, b: &Path) {
    for file in FILES {
        let (x, y) = (std::fs::read(a.join(file)).unwrap(), std::fs::read(b.join(file)).unwrap());
        assert!(x == y, "{file} differs between {} and {}", a.display(), b.display());
    }
}

/// Options that continue the run saved in `from`.
pub(super) fn resume(from: &Path) -> TrainOptions {
    TrainOptions { resume: Some(from.to_path_buf()), ..TrainOptions::default() }
}

#[test]
fn train_2n_equals_train_n_plus_resume_n() {
    for env in ["CartPole-v1", "two-link-reach"] {
        let n = 1_500;
        let (whole, half, resumed, marked) = (scratch("whole"), scratch("half"), scratch("resumed"), scratch("marked"));
        let full = train_run(&request(env, 2 * n), &whole, &NoProgress).unwrap();
        let first = train_run(&request(env, n), &half, &NoProgress).unwrap();
        assert!(first.extra["trained_steps"].as_u64().unwrap() >= n as u64);
        let second = train_run_with(&request(env, 2 * n), &resume(&half), &resumed, &NoProgress).unwrap();
        assert_eq!(second.extra["resumed_at_step"], first.extra["trained_steps"]);
        assert_eq!(second.eval_mean_return, full.eval_mean_return);
        assert_same_files(&whole, &resumed);
        // The saved generator position matters: moved on, the resumed run samples other actions.
        let state = std::fs::read_to_string(half.join("train_state.json")).unwrap();
        let value: serde_json::Value = serde_json::from_str(&state).unwrap();
        let position: u128 = value["rng_word_pos"].as_str().unwrap().parse().unwrap();
        let moved = state.replace(&format!("\"{position}\""), &format!("\"{}\"", position + 16));
        std::fs::write(half.join("train_state.json"), moved).unwrap();
        let tampered = scratch("tampered");
        train_run_with(&request(env, 2 * n), &resume(&half), &tampered, &NoProgress).unwrap();
        assert_ne!(
            std::fs::read(whole.join("checkpoint.safetensors")).unwrap(),
            std::fs::read(tampered.join("checkpoint.safetensors")).unwrap()
        );
        std::fs::remove_dir_all(tampered).ok();
        // Writing checkpoints along the way changes nothing.
        let options = TrainOptions { checkpoint_every: Some(500), ..TrainOptions::default() };
        train_run_with(&request(env, 2 * n), &options, &marked, &NoProgress).unwrap();
        assert_same_files(&whole, &marked);
        for dir in [whole, half, resumed, marked] {
            std::fs::remove_dir_all(dir).ok();
        }
    }
}

#[test]
fn an_interrupted_run_with_a_decaying_schedule_resumes_exactly() {
    let (whole, stopped) = (scratch("cos_whole"), scratch("cos_stopped"));
    let cosine = TrainOptions { lr_schedule: Some(LrSchedule::Cosine), ..TrainOptions::default() };
    train_run_with(&request("CartPole-v1", 3_000), &cosine, &whole, &NoProgress).unwrap();
    let interrupted = TrainOptions { stop_after: Some(1_000), ..cosine.clone() };
    let partial = train_run_with(&request("CartPole-v1", 3_000), &interrupted, &stopped, &NoProgress).unwrap();
    assert!(partial.extra["trained_steps"].as_u64().unwrap() < 3_000);
    // Resume in place: the same folder is read, then overwritten.
    train_run_with(&request("CartPole-v1", 3_000), &resume(&stopped), &stopped, &NoProgress).unwrap();
    assert_same_files(&whole, &stopped);
    let info = std::fs::read_to_string(whole.join("checkpoint.json")).unwrap();
    assert!(info.contains("\"lr_schedule\": \"cosine\""), "{info}");
    // And a constant schedule gives other weights.
    let constant = scratch("constant");
    train_run(&request("CartPole-v1", 3_000), &constant, &NoProgress).unwrap();
    assert_ne!(
        std::fs::read(whole.join("checkpoint.safetensors")).unwrap(),
        std::fs::read(constant.join("checkpoint.safetensors")).unwrap()
    );
    for dir in [whole, stopped, constant] {
        std::fs::remove_dir_all(dir).ok();
    }
}

#[test]
fn reinforce_checkpoints_evaluate_and_report_the_reach_figures() {
    let dir = scratch("eval");
    let summary = train_run(&request("two-link-reach", 2_000), &dir, &NoProgress).unwrap();
    for key in ["final_distance_mean_m", "ik_distance_mean_m", "final_within_2cm"] {
        assert!(summary.extra[key].is_number(), "{key}");
    }
    let reloaded = evaluate_run(&dir, 7).unwrap();
    assert_eq!(reloaded.eval_episodes, 7);
    assert!(reloaded.eval_mean_return < 0.0 && reloaded.extra["final_distance_mean_m"].is_number());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn resuming_the_wrong_run_or_algorithm_is_an_error() {
    let dir = scratch("wrong");
    train_run(&request("CartPole-v1", 600), &dir, &NoProgress).unwrap();
    let error =
        train_run_with(&request("two-link-reach", 1_000), &resume(&dir), &scratch("x"), &NoProgress).unwrap_err();
    assert!(error.to_string().contains("cannot resume it as two-link-reach reinforce"), "{error}");
    let tabular = TrainRequest::new("gridworld", "q-learning", 100, 3, 5).unwrap();
    let options = TrainOptions { checkpoint_every: Some(10), ..TrainOptions::default() };
    let error = train_run_with(&tabular, &options, &scratch("y"), &NoProgress).unwrap_err();
    assert!(error.to_string().contains("implemented for the deep algorithms, not q-learning"), "{error}");
    let missing = train_run_with(&request("CartPole-v1", 100), &resume(Path::new("/nonexistent/x")), &dir, &NoProgress);
    assert!(missing.is_err());
    std::fs::remove_dir_all(&dir).ok();
}
