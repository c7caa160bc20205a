//! `ferrobot fleet run`: robots as separate processes on ROS 2 / Zenoh — tasks dispatched,
//! a robot killed with SIGKILL noticed and its task handed on, a one-robot corridor taken in
//! turn, a dead world ending the run with its reason.

use std::path::Path;

use super::{ferrobot, json};

fn corridor() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fleet/worlds/corridor.yaml").display().to_string()
}

#[test]
fn two_robots_meeting_in_a_one_robot_corridor_take_it_in_turn_and_both_finish() {
    let world = corridor();
    let report = json(&ferrobot(&[
        "fleet",
        "run",
        "--world",
        &world,
        "--robots",
        "2",
        "--task-for",
        "robot_0=go to (4.5, 1.5)",
        "--task-for",
        "robot_1=go to (0.5, 1.5)",
        "--timeout",
        "240",
        "--json",
    ]));
    assert_eq!(report["succeeded"], 2, "{report}");
    assert_eq!(report["attempts"], 2, "no attempt failed: {report}");
    assert_eq!(report["collisions"], 0, "{report}");
    assert!(report["holds"].as_u64().unwrap() >= 1, "one of them waited outside: {report}");
    // Each ran its own task.
    for (task, robot) in [(0, "robot_0"), (1, "robot_1")] {
        assert_eq!(report["task_history"][task]["attempts"][0]["robot"], robot, "{report}");
    }
}

#[test]
fn a_killed_robots_task_goes_to_another_robot_once_and_the_restarted_agent_rejoins() {
    let report = json(&ferrobot(&[
        "fleet",
        "run",
        "--robots",
        "4",
        "--task",
        "go to (5.4, 4.0)",
        "--task",
        "go to (1.5, 4.1)",
        "--task",
        "go to (4.8, 0.6)",
        "--kill",
        "busy@2.5",
        "--restart-after",
        "1",
        "--timeout",
        "240",
        "--json",
    ]));
    assert_eq!(report["succeeded"], 3, "{report}");
    assert_eq!(report["duplicates"], 0, "{report}");
    assert_eq!(report["attempts"], 4, "one task needed a second attempt: {report}");
    let failover = &report["failovers"][0];
    let killed = failover["robot"].as_str().unwrap();
    let task = failover["task"].as_u64().expect("the killed robot held a task") as usize;
    assert!(failover["redispatched_s"].is_number(), "{report}");
    let attempts = report["task_history"][task]["attempts"].as_array().unwrap();
    assert_eq!(attempts.len(), 2, "{report}");
    assert_eq!(attempts[0]["robot"], killed);
    assert_eq!(attempts[0]["outcome"], format!("robot {killed} lost: its liveliness token vanished (process gone)"));
    assert_ne!(attempts[1]["robot"], killed, "another robot took it: {report}");
    assert_eq!(attempts[1]["outcome"], "succeeded");
    // The restarted agent joined again.
    let joins = report["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] == "robot_joined" && e["robot"] == killed)
        .count();
    assert_eq!(joins, 2, "{report}");
}

#[test]
fn a_world_process_that_dies_ends_the_fleets_tasks_as_failed_with_the_reason() {
    let report = json(&ferrobot(&[
        "fleet",
        "run",
        "--robots",
        "2",
        "--task",
        "go to (5.4, 4.0)",
        "--task",
        "go to (1.5, 4.1)",
        "--kill-world-at",
        "2",
        "--timeout",
        "120",
        "--json",
    ]));
    assert_eq!(report["failed"], 2, "{report}");
    let reason = report["aborted"].as_str().expect("the run says why it stopped");
    assert!(reason.starts_with("the world process is gone"), "{reason}");
    for task in report["task_history"].as_array().unwrap() {
        assert_eq!(task["state"], "failed");
    }
}

#[test]
fn fleet_run_refuses_what_it_cannot_do_with_one_line() {
    for (args, message) in [
        (
            vec!["--kill", "robot_9@3"],
            "error: --kill robot_9@3: no robot `robot_9` (robots are robot_0, robot_1, or `busy`)",
        ),
        (vec!["--kill", "robot_1"], "error: --kill robot_1: expected ROBOT@SECONDS, e.g. robot_1@20"),
        (
            vec!["--task-for", "robot_5=go home"],
            "error: --task-for 1 (\"robot_5=go home\"): no robot `robot_5` (robots are robot_0 … robot_1)",
        ),
        (vec!["--policy", "fastest"], "unknown dispatch policy `fastest` (choose hungarian or greedy)"),
    ] {
        let mut all = vec!["fleet", "run", "--robots", "2"];
        all.extend(args);
        let out = ferrobot(&all);
        assert_eq!(out.status.code(), Some(2), "{all:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(message), "{all:?}: {stderr}");
    }
}
