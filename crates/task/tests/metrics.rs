//! Metrics: percentiles, aggregates, the JSONL line, the world model's source.

use ferrobot_task::{ModelSource, TaskMetrics, WorldModel, aggregate, percentile};

#[test]
fn percentiles_are_nearest_rank() {
    let v: Vec<f64> = (1..=20).map(f64::from).collect();
    assert_eq!(percentile(&v, 95.0), 19.0);
    assert_eq!(percentile(&v, 50.0), 10.0);
    assert_eq!(percentile(&v, 100.0), 20.0);
    assert_eq!(percentile(&[], 95.0), 0.0);
    assert_eq!(percentile(&[3.0], 95.0), 3.0);
}

#[test]
fn aggregates_count_parse_failures_as_not_completed() {
    let mut a = TaskMetrics::parse_failure("frobnicate", 0, "unknown word");
    let mut tasks = vec![a.clone()];
    a.parsed = true;
    a.success = true;
    a.sim_time_s = 10.0;
    tasks.push(a.clone());
    a.sim_time_s = 30.0;
    tasks.push(a);
    let g = aggregate(&tasks);
    assert_eq!((g.runs, g.completed, g.parse_failures), (3, 2, 1));
    assert!((g.completion_rate - 2.0 / 3.0).abs() < 1e-12);
    assert_eq!(g.mean_task_s, 20.0);
    assert_eq!(g.p95_task_s, 30.0);
    let line = tasks[0].to_json_line();
    assert!(!line.contains('\n') && line.contains("\"parsed\":false"), "{line}");
}

#[test]
fn the_world_model_is_ground_truth_and_says_so() {
    let world = crate::default_world(0).unwrap();
    let model = WorldModel::from_robot(&ferrobot_sim::SimulatedRobot::new(world.clone(), 0).unwrap(), [0.9, 0.9, 0.0]);
    assert_eq!(model.source, ModelSource::GroundTruth);
    assert_eq!(model.objects.len(), world.objects.len());
    assert!(model.objects.iter().any(|o| o.name == "crate" && !o.graspable));
    assert!(model.fixtures.iter().any(|f| f == "wall") && model.fixtures.iter().any(|f| f == "crate"));
    for place in ["dock", "shelf", "kitchen", "door"] {
        assert!(model.places.iter().any(|p| p.name == place), "{place}");
    }
    assert_eq!(model.bins.len(), 4);
    let session = crate::session(world);
    let report = serde_json::to_value(session.model()).unwrap();
    assert_eq!(report["source"], "ground_truth");
    let err = ferrobot_sim::SimulatedRobot::new(crate::default_world(0).unwrap(), 3).unwrap_err();
    assert_eq!(err.to_string(), "no robot `3` in this world");
}
