//! Training runs write a checkpoint that evaluates to the same figures, a CSV and a PNG.

use ferrobot_learn::{
    Algorithm, CheckpointInfo, RUN_ALGOS, Tensor, TensorData, TrainRequest, evaluate_run, from_safetensors,
    to_safetensors, train_run,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ferrobot_learn_{name}_{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    dir
}

#[test]
fn gridworld_run_reaches_the_optimum_and_reloads() {
    let dir = scratch("grid");
    let request = TrainRequest::new("gridworld", "q-learning", 60_000, 0, 100).unwrap();
    let summary = train_run(&request, &dir, &ferrobot_learn::NoProgress).unwrap();
    assert_eq!(summary.eval_mean_return, -10.0);
    assert_eq!(summary.eval_std_return, 0.0);
    assert_eq!(summary.extra["optimal_return"], serde_json::json!(-10.0));
    let csv = std::fs::read_to_string(dir.join("curve.csv")).unwrap();
    assert!(csv.starts_with("episode,step,return,return_mean_100\n"));
    let png = std::fs::read(dir.join("curve.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let reloaded = evaluate_run(&dir, 100).unwrap();
    assert_eq!(reloaded.eval_mean_return, summary.eval_mean_return);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn pick_and_sort_run_reports_the_node_sequence() {
    let dir = scratch("sort");
    let request = TrainRequest::new("pick-and-sort", "q-learning", 20_000, 1, 100).unwrap();
    let summary = train_run(&request, &dir, &ferrobot_learn::NoProgress).unwrap();
    assert_eq!(summary.extra["action_sequence"], summary.extra["optimal_order"]);
    assert_eq!(summary.eval_mean_return, summary.extra["optimal_return"].as_f64().unwrap());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn same_seed_same_checkpoint_bytes() {
    let (a, b) = (scratch("det_a"), scratch("det_b"));
    let request = TrainRequest::new("gridworld", "sarsa", 5_000, 4, 1).unwrap();
    train_run(&request, &a, &ferrobot_learn::NoProgress).unwrap();
    train_run(&request, &b, &ferrobot_learn::NoProgress).unwrap();
    for file in ["checkpoint.safetensors", "curve.csv", "curve.png"] {
        assert_eq!(std::fs::read(a.join(file)).unwrap(), std::fs::read(b.join(file)).unwrap(), "{file}");
    }
    std::fs::remove_dir_all(&a).ok();
    std::fs::remove_dir_all(&b).ok();
}

#[test]
fn unknown_names_are_errors_not_panics() {
    let error = TrainRequest::new("gridworld", "ppo2", 10, 0, 1).unwrap_err();
    let known = "q-learning, sarsa, dqn, double-dqn, ppo, td3, ddpg, sac, reinforce";
    assert_eq!(error.to_string(), format!("invalid parameter `algo`: `ppo2` is not one of {known}"));
    assert!(evaluate_run(Path::new("/nonexistent/ferrobot"), 1).is_err());
}

#[test]
fn a_checkpoint_for_another_task_is_an_error() {
    let dir = scratch("mismatch");
    let request = TrainRequest::new("gridworld", "q-learning", 100, 0, 1).unwrap();
    train_run(&request, &dir, &ferrobot_learn::NoProgress).unwrap();
    let info = std::fs::read_to_string(dir.join("checkpoint.json")).unwrap();
    std::fs::write(dir.join("checkpoint.json"), info.replace("\"gridworld\"", "\"pick-and-sort\"")).unwrap();
    let error = evaluate_run(&dir, 1).unwrap_err();
    assert!(error.to_string().contains("tensor `q` is 25×4; pick-and-sort needs (160, 4)"), "{error}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn safetensors_round_trip() {
    let tensors = BTreeMap::from([
        ("w".to_string(), Tensor { shape: vec![2, 3], data: TensorData::F32(vec![1.0, -2.0, 3.5, 0.0, 1e-8, 7.0]) }),
        ("q".to_string(), Tensor { shape: vec![1], data: TensorData::F64(vec![std::f64::consts::PI]) }),
    ]);
    let metadata = BTreeMap::from([("env".to_string(), "CartPole-v1".to_string())]);
    let bytes = to_safetensors(&tensors, &metadata);
    let header_len = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    assert_eq!((8 + header_len) % 8, 0, "data is 8-byte aligned");
    let (back, meta) = from_safetensors(&bytes, Path::new("x.safetensors")).unwrap();
    assert_eq!(back, tensors);
    assert_eq!(meta, metadata);
    assert!(from_safetensors(&bytes[..5], Path::new("x.safetensors")).is_err());
}

#[test]
fn algorithms_are_variants_named_as_the_cli_names_them() {
    for name in RUN_ALGOS {
        let algorithm = Algorithm::defaults(name, "CartPole-v1", 100, 7).unwrap();
        assert_eq!(algorithm.name(), *name);
        assert_eq!(algorithm.seed(), 7);
    }
    let Algorithm::Dqn(double) = Algorithm::defaults("double-dqn", "CartPole-v1", 100, 0).unwrap() else { panic!() };
    assert!(double.double);
    let Algorithm::Ddpg(ddpg) = Algorithm::defaults("ddpg", "Pendulum-v1", 100, 0).unwrap() else { panic!() };
    assert!(!ddpg.twin_critics && ddpg.policy_delay == 1);
    // The tabular settings follow the task and the budget.
    let Algorithm::QLearning(grid) = Algorithm::defaults("q-learning", "gridworld", 1234, 0).unwrap() else { panic!() };
    assert_eq!(grid.total_steps, 1234);
}

#[test]
fn checkpoint_json_keeps_its_layout_and_names_the_algorithm() {
    let dir = scratch("layout");
    train_run(&TrainRequest::new("gridworld", "sarsa", 2_000, 2, 1).unwrap(), &dir, &ferrobot_learn::NoProgress)
        .unwrap();
    let text = std::fs::read_to_string(dir.join("checkpoint.json")).unwrap();
    assert!(text.starts_with("{\n  \"request\": {\n    \"env\": \"gridworld\",\n    \"algo\": \"sarsa\","), "{text}");
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    let keys: Vec<&str> = value.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(keys, ["dqn", "max_episode_steps", "ppo", "reinforce", "request", "sac", "tabular", "td3"]);
    assert_eq!(value["request"]["algo"], "sarsa");
    assert!(value["tabular"]["alpha"].is_object() && value["dqn"].is_null());
    let info: CheckpointInfo = serde_json::from_str(&text).unwrap();
    assert!(matches!(info.request.algorithm, Algorithm::Sarsa(ref c) if c.total_steps == 2_000));
    // A file whose algorithm lacks its hyperparameters, or is unknown, is an error naming both.
    let without = text.replace("\"algo\": \"sarsa\"", "\"algo\": \"ppo\"");
    std::fs::write(dir.join("checkpoint.json"), &without).unwrap();
    let error = evaluate_run(&dir, 1).unwrap_err().to_string();
    assert!(error.contains("checkpoint.json:") && error.contains("no `ppo` hyperparameters"), "{error}");
    let unknown = text.replace("\"algo\": \"sarsa\"", "\"algo\": \"ppo2\"");
    std::fs::write(dir.join("checkpoint.json"), &unknown).unwrap();
    let error = evaluate_run(&dir, 1).unwrap_err().to_string();
    assert!(error.contains("algo `ppo2` is not one of q-learning, sarsa,"), "{error}");
    std::fs::remove_dir_all(&dir).ok();
}
