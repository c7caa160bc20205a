//! `ferrobot task …` and `ferrobot bench tasks`.

use super::{ferrobot, json, scratch};

#[test]
fn task_run_prints_the_contract_fields() {
    let out = ferrobot(&["task", "run", "put the red ball in the red bin", "--seed", "1", "--json"]);
    let v = json(&out);
    for key in [
        "command",
        "parsed",
        "success",
        "failure_reason",
        "sim_time_s",
        "retries",
        "safety_violations",
        "safety_interventions",
    ] {
        assert!(v.get(key).is_some(), "{key} missing: {v}");
    }
    assert_eq!(v["success"], true, "{v}");
    assert_eq!(v["safety_violations"], 0);
    assert_eq!(v["parsed"]["steps"][0]["action"], "place");
}

#[test]
fn task_run_with_faults_shows_the_recoveries_and_logs_jsonl() {
    let log = scratch("task_run.jsonl", "");
    let out = ferrobot(&[
        "task",
        "run",
        "bring me the blue ball",
        "--fault",
        "grasp-fail:2",
        "--fault",
        "detector-miss:1",
        "--log",
        log.to_str().unwrap(),
        "--json",
    ]);
    let v = json(&out);
    assert_eq!(v["success"], true, "{v}");
    let kinds: Vec<&str> = v["recoveries"].as_array().unwrap().iter().map(|r| r["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["other_viewpoint", "regrasp_other_angle", "regrasp_other_angle"]);
    assert_eq!(v["retries"], 3);
    let text = std::fs::read_to_string(&log).unwrap();
    let last: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(last["metrics"]["retries"], 3);
    assert!(text.lines().all(|l| serde_json::from_str::<serde_json::Value>(l).is_ok()));
}

#[test]
fn task_parse_gives_the_spec_or_an_answer_with_suggestions() {
    let v = json(&ferrobot(&["task", "parse", "go to the kitchen", "--json"]));
    assert_eq!(v["steps"][0]["action"], "navigate");
    let v = json(&ferrobot(&["task", "parse", "frobnicate the ball", "--json"]));
    assert!(v["error"].as_str().unwrap().contains("frobnicate"), "{v}");
    assert!(v["suggestions"].is_array());
}

#[test]
fn a_bad_fault_is_an_error() {
    let out = ferrobot(&["task", "run", "stop", "--fault", "gremlins", "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.starts_with("error:") && stderr.contains("gremlins"), "{stderr}");
}

#[test]
fn the_shell_answers_piped_lines() {
    use std::io::Write;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_ferrobot"))
        .args(["task", "shell", "--speak"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(b"go to the dock\nfrobnicate\nquit\n").unwrap();
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(out.status.success());
    assert!(lines[1].starts_with("Done: go to the dock"), "{stdout}");
    assert!(lines[2].contains("frobnicate"), "{stdout}");
    assert_eq!(lines[3], "Bye.");
}

#[test]
fn bench_tasks_runs_every_instruction_in_every_world() {
    let list = scratch("instructions.txt", "# two\nput the blue ball in the blue bin\ngo to the kitchen\n");
    let args = ["bench", "tasks", "--instructions", list.to_str().unwrap(), "--worlds", "2", "--seed", "3", "--json"];
    let v = json(&ferrobot(&args));
    for key in [
        "instructions",
        "runs",
        "completed",
        "completion_rate",
        "safety_violations",
        "mean_task_s",
        "p95_task_s",
        "parse_failures",
    ] {
        assert!(v.get(key).is_some(), "{key} missing: {v}");
    }
    assert_eq!(v["instructions"], 2);
    assert_eq!(v["runs"], 4);
    assert_eq!(v["safety_violations"], 0);
    let again = json(&ferrobot(&args));
    assert_eq!(v, again, "deterministic for a seed");
}

#[test]
fn task_run_with_the_perception_model_finds_the_blue_cube() {
    let out = ferrobot(&["task", "run", "find the blue cube", "--detector", "perception", "--seed", "1", "--json"]);
    let v = json(&out);
    assert_eq!(v["success"], true, "{v}");
    assert_eq!(v["model_source"], "perception", "{v}");
    assert_eq!(v["safety_violations"], 0);
}

/// Issue 17: one exit-code convention. `task run` still prints its report, then exits 2 with one
/// error line when the command was not understood or the task failed (as `client submit`).
#[test]
fn task_run_exits_2_after_the_report_when_not_understood_or_failed() {
    let out = ferrobot(&["task", "run", "frobnicate the ball", "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let stdout = String::from_utf8(out.stdout.clone()).unwrap();
    assert_eq!(stdout.lines().count(), 1, "{stdout}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["success"], false);
    assert!(v["parsed"].is_null());
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "error: not understood: I don't know the word 'frobnicate'; I can: pick up, put, bring, go, find, sort, \
         follow the line, stop, wait, come back, charge.\n"
    );

    let out = ferrobot(&["task", "run", "go to the kitchen", "--fault", "planner-fail:50", "--seed", "1", "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let stdout = String::from_utf8(out.stdout.clone()).unwrap();
    assert_eq!(stdout.lines().count(), 1, "{stdout}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["success"], false);
    let reason = v["failure_reason"].as_str().unwrap();
    assert!(reason.starts_with("the planner gave up on a path from"), "{reason}");
    assert_eq!(String::from_utf8_lossy(&out.stderr), format!("error: task failed: {reason}\n"));

    // Without --json the same: the report for people, then the error line, exit 2.
    let out = ferrobot(&["task", "run", "frobnicate the ball"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stdout).contains("success: false"));
    assert_eq!(String::from_utf8_lossy(&out.stderr).lines().count(), 1);
}
