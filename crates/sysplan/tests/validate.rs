//! Validation: the shipped specs are valid, and each kind of mistake gets a sentence naming the
//! field, its line, and what would be right.

use ferrobot_sysplan::{Format, SysplanError, catalogue, launches, read_spec, validate};

const DELIVERY: &str = "\
name: Delivery robot
robot:
  kind: mobile
  sensors:
    - {kind: lidar, rate_hz: 20}
perception:
  detectors: [ground-truth]
decision:
  framework: tasks
  tasks:
    - go to the kitchen
";

fn problems(text: &str) -> Vec<(String, usize, String)> {
    match read_spec(text, Format::Yaml, "spec.yaml") {
        Err(SysplanError::Invalid { problems, .. }) => {
            problems.into_iter().map(|p| (p.field, p.line, p.message)).collect()
        }
        Ok(_) => Vec::new(),
        Err(other) => panic!("expected problems, got {other}"),
    }
}

#[test]
fn every_shipped_spec_is_valid_and_starts_something() {
    let specs = crate::shipped_specs();
    let names: Vec<String> =
        specs.iter().map(|p| p.file_stem().unwrap_or_default().to_string_lossy().into_owned()).collect();
    assert_eq!(
        names,
        ["book_assistant", "delivery_robot", "formation_swarm", "pick_and_sort", "search_and_rescue_drone"]
    );
    for path in &specs {
        let spec = crate::read(path);
        assert!(!launches(&spec).is_empty(), "{} starts nothing", path.display());
    }
}

#[test]
fn a_good_spec_has_no_problems() {
    assert!(problems(DELIVERY).is_empty());
}

#[test]
fn an_unknown_detector_names_the_field_the_line_and_the_choices() {
    let text = DELIVERY.replace("[ground-truth]", "[yolo]");
    assert_eq!(
        problems(&text),
        [(
            "perception.detectors[0]".to_string(),
            7,
            "`yolo` is not available; choose one of `ground-truth` or `colour-shape`".to_string()
        )]
    );
}

#[test]
fn a_typo_gets_a_did_you_mean() {
    let text = DELIVERY.replace("kind: lidar", "kind: lidr");
    let p = problems(&text);
    assert_eq!(p.len(), 1);
    assert_eq!((p[0].0.as_str(), p[0].1), ("robot.sensors[0].kind", 5));
    assert!(p[0].2.ends_with("(did you mean `lidar`?)"), "{}", p[0].2);
}

#[test]
fn a_choice_in_the_build_but_not_in_a_run_says_which_command_runs_it() {
    let text = format!("{DELIVERY}planning:\n  grid: jps\n");
    assert_eq!(
        problems(&text),
        [(
            "planning.grid".to_string(),
            13,
            "`jps` is in this build (ferrobot-plan grid (`ferrobot plan grid --algo jps`)), but `ferrobot spec run` does not start it; choose one of `astar`".to_string()
        )]
    );
}

#[test]
fn a_choice_for_another_robot_kind_is_refused() {
    let text = format!("{DELIVERY}planning:\n  sampling: rrt-connect\n");
    let p = problems(&text);
    assert_eq!(p[0].0, "planning.sampling");
    assert_eq!(p[0].2, "`rrt-connect` is for arm robots, not `mobile`; choose one of (none)");
}

#[test]
fn a_rate_the_robot_does_not_run_at_is_refused() {
    let text = DELIVERY.replace("rate_hz: 20", "rate_hz: 40");
    assert_eq!(
        problems(&text),
        [(
            "robot.sensors[0].rate_hz".to_string(),
            5,
            "the 2-D LiDAR (360 beams, 3.5 m) runs at 20 Hz in this build; 40 Hz is not available".to_string()
        )]
    );
}

#[test]
fn limits_outside_the_robot_are_refused_with_the_range() {
    let text = format!("{DELIVERY}safety:\n  max_speed_mps: 1.5\n");
    assert_eq!(
        problems(&text),
        [(
            "safety.max_speed_mps".to_string(),
            13,
            "1.5 is outside 0.02–0.22 (largest forward speed (m/s))".to_string()
        )]
    );
}

#[test]
fn learning_pairs_an_algorithm_with_an_env_it_trains_on() {
    let text = format!("{DELIVERY}learning:\n  algorithm: dqn\n  env: Pendulum-v1\n  steps: 100\n");
    assert_eq!(
        problems(&text),
        [(
            "learning.algorithm".to_string(),
            13,
            "`dqn` does not train on `Pendulum-v1`; choose one of `td3`, `ddpg` or `sac`".to_string()
        )]
    );
}

#[test]
fn every_problem_is_reported_at_once() {
    let text = DELIVERY.replace("[ground-truth]", "[yolo]").replace("tasks:\n    - go to the kitchen\n", "");
    let fields: Vec<String> = problems(&text).into_iter().map(|p| p.0).collect();
    assert_eq!(fields, ["perception.detectors[0]", "decision.tasks"]);
}

#[test]
fn an_unknown_field_is_a_parse_error_with_its_line() {
    let text = DELIVERY.replace("detectors:", "detektors:");
    match read_spec(&text, Format::Yaml, "spec.yaml") {
        Err(SysplanError::Parse { line, field, message, .. }) => {
            assert_eq!((line, field.as_str()), (7, "perception"));
            assert!(message.starts_with("unknown field `detektors`, expected"), "{message}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn json_reads_the_same_spec() {
    let yaml = read_spec(DELIVERY, Format::Yaml, "a").expect("valid");
    let json = serde_json::to_string(&yaml).expect("serializes");
    assert_eq!(read_spec(&json, Format::Json, "b").expect("valid"), yaml);
}

#[test]
fn a_swarm_needs_its_shape_and_has_no_tasks() {
    let text =
        "name: s\nrobot: {kind: swarm, count: 4}\ndecision: {framework: leader-follower, tasks: [go to the kitchen]}\n";
    let fields: Vec<String> = problems(text).into_iter().map(|p| p.0).collect();
    assert_eq!(fields, ["decision.tasks", "swarm"]);
}

#[test]
fn the_catalogue_offers_only_ids_validation_accepts() {
    // Every choice marked as started by `spec run` passes validation in a spec of its kind.
    let cat = catalogue();
    for det in cat.detectors.iter().filter(|c| c.in_spec_run && c.applies_to("mobile")) {
        let text = DELIVERY.replace("[ground-truth]", &format!("[{}]", det.id));
        assert!(problems(&text).is_empty(), "{}", det.id);
    }
    for algo in &cat.rl_algorithms {
        let env = cat.rl_envs.iter().find(|e| e.algorithms.contains(&algo.id)).expect("an env for every algorithm");
        let spec = format!("{DELIVERY}learning:\n  algorithm: {}\n  env: {}\n  steps: 10\n", algo.id, env.choice.id);
        assert!(problems(&spec).is_empty(), "{}", algo.id);
    }
    let spec = read_spec(DELIVERY, Format::Yaml, "a").expect("valid");
    assert!(validate(&spec).is_empty());
}
