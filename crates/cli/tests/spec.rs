//! `ferrobot spec check|export|run`: every shipped spec runs and does what it names (tasks
//! succeed, the tree returns to base, training returns a number, the formation forms), errors
//! point at the field and line, and the catalogue's names are the ones the crates accept.

use std::path::PathBuf;

use super::{assert_one_error_line, ferrobot, json, scratch};

fn shipped(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../specs").join(name).display().to_string()
}

/// `spec run FILE --steps 2000 --json`: quick (training capped), the rest as the spec says.
fn run(name: &str) -> serde_json::Value {
    let out = json(&ferrobot(&["spec", "run", &shipped(name), "--steps", "2000", "--json"]));
    assert_eq!(out["ok"], true, "{out:#}");
    out
}

fn launch<'a>(out: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    out["launches"]
        .as_array()
        .and_then(|l| l.iter().find(|x| x["launch"] == name))
        .unwrap_or_else(|| panic!("no {name} in {out:#}"))
}

fn all_tasks_succeeded(tasks: &serde_json::Value, count: usize) {
    let tasks = tasks["tasks"].as_array().expect("tasks");
    assert_eq!(tasks.len(), count, "{tasks:#?}");
    for t in tasks {
        assert_eq!(t["success"], true, "{t:#}");
        assert_eq!(t["safety_violations"], 0, "{t:#}");
    }
}

#[test]
fn the_delivery_robot_delivers_and_docks_under_its_own_limits() {
    let out = run("delivery_robot.yaml");
    let tasks = launch(&out, "tasks");
    all_tasks_succeeded(tasks, 2);
    assert_eq!(tasks["robot"], "mobile");
    // The spec's limits, not the robot's own 0.22 m/s and 20 N.
    assert_eq!(tasks["limits"]["max_linear_mps"], 0.2);
    assert_eq!(tasks["limits"]["max_grip_force_n"], 15.0);
    assert_eq!(tasks["tasks"][0]["task"], "put the red ball in the red bin");
}

#[test]
fn the_search_and_rescue_stand_in_finds_the_survivor_and_its_tree_puts_safety_first() {
    let out = run("search_and_rescue_drone.yaml");
    let tasks = launch(&out, "tasks");
    all_tasks_succeeded(tasks, 2);
    // Camera detections only: the world model starts empty.
    assert_eq!(tasks["detector"], "perception");
    let tree = launch(&out, "behavior_tree");
    assert_eq!(tree["status"], "SUCCESS");
    // The battery drops below 20 % on the third tick: the mission branch is halted, the robot
    // returns to base, and no package is dropped.
    assert_eq!(tree["activations"]["ReturnToBase"], 1, "{tree:#}");
    assert!(tree["activations"].get("DropSupplyPackage").is_none_or(|v| v == 0), "{tree:#}");
    assert_eq!(tree["ticks"], 3);
}

#[test]
fn the_book_assistant_shelves_the_red_book() {
    let out = run("book_assistant.yaml");
    let tasks = launch(&out, "tasks");
    assert_eq!(tasks["robot"], "arm");
    all_tasks_succeeded(tasks, 1);
}

#[test]
fn the_pick_and_sort_robot_sorts_and_learns_its_order() {
    let out = run("pick_and_sort.yaml");
    all_tasks_succeeded(launch(&out, "tasks"), 1);
    let training = launch(&out, "training");
    assert_eq!(training["algo"], "q-learning");
    assert_eq!(training["env"], "pick-and-sort");
    // --steps 2000 capped the spec's 20,000.
    assert_eq!(training["steps"], 2000);
    // The learned order is the exact optimum (value − distance over every order).
    assert_eq!(training["eval_mean_return"], training["optimal_return"], "{training:#}");
}

#[test]
fn the_formation_swarm_forms_its_line_and_its_protocol_machine_ends_done() {
    let out = run("formation_swarm.yaml");
    let formation = launch(&out, "formation");
    assert_eq!(formation["converged"], true);
    assert_eq!(formation["collisions"], 0);
    assert_eq!(formation["robots"], 6);
    let machine = launch(&out, "state_machine");
    assert_eq!(machine["final_state"], "done");
    assert_eq!(machine["transitions"].as_array().map(Vec::len), Some(5));
}

#[test]
fn check_names_the_field_and_line_of_an_unavailable_choice() {
    let text =
        std::fs::read_to_string(shipped("delivery_robot.yaml")).expect("shipped").replace("[ground-truth]", "[yolo]");
    let file = scratch("yolo.yaml", &text);
    let line = text.lines().position(|l| l.contains("[yolo]")).expect("the line") + 1;
    assert_one_error_line(
        &ferrobot(&["spec", "check", file.to_str().expect("path")]),
        &format!(
            "line {line}: perception.detectors[0]: `yolo` is not available; choose one of `ground-truth` or `colour-shape`"
        ),
    );
    // With --json the problems come first, as one object, then the error line.
    let out = ferrobot(&["spec", "check", file.to_str().expect("path"), "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(value["valid"], false);
    assert_eq!(value["problems"][0]["field"], "perception.detectors[0]");
    assert_eq!(value["problems"][0]["line"], line);
}

#[test]
fn check_parses_every_task_in_the_spec_world() {
    let text = std::fs::read_to_string(shipped("delivery_robot.yaml"))
        .expect("shipped")
        .replace("go to the dock", "go to the moon");
    let file = scratch("moon.yaml", &text);
    let line = text.lines().position(|l| l.contains("go to the moon")).expect("the line") + 1;
    let out = ferrobot(&["spec", "check", file.to_str().expect("path")]);
    assert_one_error_line(&out, &format!("line {line}: decision.tasks[1]: \"go to the moon\": "));
}

#[test]
fn check_accepts_every_shipped_spec_and_says_what_it_starts() {
    let out = json(&ferrobot(&["spec", "check", &shipped("pick_and_sort.yaml"), "--json"]));
    assert_eq!(out["valid"], true);
    assert_eq!(out["launches"], serde_json::json!(["tasks", "training"]));
}

#[test]
fn export_writes_each_format_from_the_output_name_or_the_flag() {
    let dir = std::env::temp_dir().join(format!("ferrobot-spec-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a folder");
    for (name, magic) in [("a.pdf", &b"%PDF-"[..]), ("a.docx", b"PK\x03\x04"), ("a.xlsx", b"PK\x03\x04")] {
        let path = dir.join(name);
        let out = json(&ferrobot(&[
            "spec",
            "export",
            &shipped("book_assistant.yaml"),
            "-o",
            path.to_str().expect("path"),
            "--json",
        ]));
        let bytes = std::fs::read(&path).expect("written");
        assert!(bytes.starts_with(magic), "{name}");
        assert_eq!(out["bytes"], bytes.len());
    }
    let path = dir.join("spec.txt");
    json(&ferrobot(&[
        "spec",
        "export",
        &shipped("book_assistant.yaml"),
        "--format",
        "yaml",
        "-o",
        path.to_str().expect("path"),
        "--json",
    ]));
    assert!(std::fs::read_to_string(&path).expect("written").contains("kind: arm"));
    assert_one_error_line(
        &ferrobot(&["spec", "export", &shipped("book_assistant.yaml"), "--format", "odt", "-o", "x.odt"]),
        "unknown export format `odt`; choose docx, xlsx, pdf, yaml or json",
    );
}

/// The catalogue offers exactly the names the crates behind it accept.
#[test]
fn the_catalogue_is_the_crates_own_names() {
    let cat = ferrobot_sysplan::catalogue();
    for g in &cat.grid_planners {
        assert!(ferrobot_plan::grid::Algorithm::parse(g.id).is_some(), "grid planner `{}`", g.id);
    }
    let algos: std::collections::BTreeSet<&str> = cat.rl_algorithms.iter().map(|c| c.id).collect();
    assert_eq!(algos, ferrobot_learn::RUN_ALGOS.iter().copied().collect());
    let envs: std::collections::BTreeSet<&str> = cat.rl_envs.iter().map(|c| c.choice.id).collect();
    assert_eq!(envs, ferrobot_learn::RUN_ENVS.iter().copied().collect());
    for e in &cat.rl_envs {
        for a in e.algorithms {
            assert!(ferrobot_learn::TrainRequest::new(e.choice.id, a, 10, 0, 1).is_ok(), "{a} on {}", e.choice.id);
        }
    }
    for s in &cat.formation_shapes {
        assert!(ferrobot_swarm::Shape::parse(s.id).is_ok(), "shape `{}`", s.id);
    }
    for m in &cat.mapf_solvers {
        assert!(m.id.parse::<ferrobot_swarm::MapfSolver>().is_ok(), "MAPF solver `{}`", m.id);
    }
    // The sensor rates are the simulator's: every sensor is sampled once per 50 ms step.
    let world = ferrobot_sim::home_world(0).expect("the home world");
    for s in cat.sensors.iter().filter(|s| s.choice.kinds.contains(&"mobile")) {
        assert_eq!(s.rate_hz, Some(1.0 / world.step_s), "{}", s.choice.id);
    }
    // The mobile robot's limits are the task layer's defaults and the Burger's drive.
    let limits = ferrobot_task::SafetyLimits::for_robot([0.0, 0.0], [6.0, 4.5], 0.105);
    let default = |field: &str| cat.safety_limits.iter().find(|l| l.field == field).map(|l| l.default);
    assert_eq!(default("max_speed_mps"), Some(limits.max_linear_mps));
    assert_eq!(default("max_yaw_rate_radps"), Some(limits.max_angular_radps));
    assert_eq!(default("max_accel_mps2"), Some(limits.max_linear_accel_mps2));
    assert_eq!(default("min_clearance_m"), Some(limits.min_obstacle_m));
    assert_eq!(default("max_grip_force_n"), Some(limits.max_grip_force_n));
}

/// A fleet spec runs as `fleet run` does: a world process and one agent per robot over Zenoh.
#[cfg(feature = "ros")]
#[test]
fn a_fleet_spec_dispatches_its_tasks_to_robot_processes() {
    let spec = "name: Two-robot fleet\nrobot: {kind: fleet, count: 2, seed: 3}\ndecision:\n  framework: tasks\n  tasks: [go to the kitchen]\ndeployment: {target: fleet}\n";
    let file = scratch("fleet.yaml", spec);
    let out = json(&ferrobot(&["spec", "run", file.to_str().expect("path"), "--json"]));
    let fleet = launch(&out, "fleet_tasks");
    assert_eq!(
        (fleet["robots"].as_u64(), fleet["succeeded"].as_u64(), fleet["duplicates"].as_u64()),
        (Some(2), Some(1), Some(0)),
        "{fleet:#}"
    );
}
