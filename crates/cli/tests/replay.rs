//! `ferrobot task run --record` and `ferrobot replay`: the summary, `--check` re-running a
//! recording to the same bytes (and naming the first message when it does not), and clear lines
//! for recordings it cannot read or re-run.

use std::io::Cursor;

use super::{assert_one_error_line, ferrobot, json, scratch};
use ferrobot_record::{Outcome, Recorder, RunInfo};
use ferrobot_task::{RunOptions, Session};

#[test]
fn a_recorded_task_is_summarized_and_its_check_re_runs_it_to_the_same_bytes() {
    let file = scratch("kitchen.mcap", "");
    let path = file.to_str().unwrap();
    let report = json(&ferrobot(&["task", "run", "go to the kitchen", "--seed", "2", "--record", path, "--json"]));
    assert_eq!(report["success"], true, "{report}");
    let summary = json(&ferrobot(&["replay", path, "--json"]));
    assert_eq!(summary["profile"], "ros2");
    assert_eq!(summary["metadata"]["ferrobot"]["command"], "go to the kitchen");
    assert_eq!(summary["metadata"]["ferrobot"]["seed"], "2");
    assert_eq!(summary["metadata"]["ferrobot.outcome"]["status"], "succeeded");
    let topics: Vec<&str> =
        summary["channels"].as_array().unwrap().iter().map(|c| c["topic"].as_str().unwrap()).collect();
    assert_eq!(topics[..5], ["/tf", "/odom", "/scan", "/map", "/plan"]);
    let duration = summary["duration_s"].as_f64().unwrap();
    assert!((duration - report["sim_time_s"].as_f64().unwrap()).abs() < 0.051, "{summary}");
    assert_eq!(summary["bytes"], std::fs::metadata(&file).unwrap().len());
    // Played back (far faster than real time): one line a message, in order.
    let played = ferrobot(&["replay", path, "--speed", "1000000"]);
    assert!(played.status.success(), "{}", String::from_utf8_lossy(&played.stderr));
    let lines = String::from_utf8(played.stdout).unwrap();
    assert_eq!(lines.lines().count() as u64, summary["messages"].as_u64().unwrap());
    assert!(lines.lines().next().unwrap().contains("/task/status #1 {"), "{lines}");
    let check = json(&ferrobot(&["replay", path, "--check"]));
    assert_eq!(check["identical"], true, "{check}");
    assert!(check["first_difference"].is_null());
}

/// A recording whose metadata says seed 5 of a run made on seed 6's world: the check re-runs
/// seed 5 and finds the first message that is not the same.
#[test]
fn a_check_that_differs_says_where_and_exits_2() {
    let world = ferrobot_sim::home_world(6).unwrap();
    let mut session = Session::new(Box::new(ferrobot_sim::SimulatedRobot::new(world, 0).unwrap()));
    let spec = session.parse("go to the kitchen").unwrap();
    let info = RunInfo {
        source: "task run".into(),
        seed: 5,
        command: "go to the kitchen".into(),
        spec: Some(serde_json::to_value(&spec).unwrap()),
        time_limit_s: 300.0,
        detector: "ground_truth".into(),
        ..RunInfo::default()
    };
    let options = RunOptions { seed: 5, ..RunOptions::default() };
    let mut recorder = Recorder::new(Cursor::new(Vec::new()), &info, session.robot()).unwrap();
    let report = session.run(&info.command, &spec, &options, &mut recorder);
    let bytes = recorder.finish(session.robot(), &Outcome::of(&report, "succeeded")).unwrap().into_inner();
    let file = scratch("mislabelled.mcap", "");
    std::fs::write(&file, bytes).unwrap();
    let out = ferrobot(&["replay", file.to_str().unwrap(), "--check"]);
    assert_eq!(out.status.code(), Some(2));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("one JSON object");
    assert_eq!(v["identical"], false);
    assert_eq!(v["first_difference"]["what"], "message", "{v}");
    assert!(v["first_difference"]["recorded"]["topic"].is_string(), "{v}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("the re-run recorded different bytes"));
}

#[test]
fn replay_says_why_it_cannot_read_or_re_run_a_recording() {
    let file = scratch("cut.mcap", "");
    let path = file.to_str().unwrap();
    assert!(ferrobot(&["task", "run", "wait 1 second", "--record", path, "--json"]).status.success());
    let bytes = std::fs::read(&file).unwrap();
    std::fs::write(&file, &bytes[..bytes.len() / 2]).unwrap();
    assert_one_error_line(&ferrobot(&["replay", path]), "cut.mcap: ");
    assert_one_error_line(&ferrobot(&["replay", path]), "is the file truncated or not an MCAP recording?");
    let foreign = scratch("foreign.mcap", "this is not a recording, only some text that is long enough");
    assert_one_error_line(
        &ferrobot(&["replay", foreign.to_str().unwrap(), "--json"]),
        "not an MCAP file: it does not start and end with the MCAP magic bytes",
    );
    // A server's recording ran on a world earlier tasks had changed: --check says so.
    let world = ferrobot_sim::home_world(0).unwrap();
    let robot = ferrobot_sim::SimulatedRobot::new(world, 0).unwrap();
    let info = RunInfo { source: "serve".into(), command: "stop".into(), task_id: Some(7), ..RunInfo::default() };
    let recorder = Recorder::new(Cursor::new(Vec::new()), &info, &robot).unwrap();
    let served = scratch("task-7.mcap", "");
    std::fs::write(&served, recorder.finish(&robot, &Outcome::default()).unwrap().into_inner()).unwrap();
    assert_one_error_line(
        &ferrobot(&["replay", served.to_str().unwrap(), "--check"]),
        "recorded by `ferrobot serve` (task 7), on a world that earlier tasks and idle steps had already changed",
    );
    assert_one_error_line(
        &ferrobot(&["replay", served.to_str().unwrap(), "--speed", "0"]),
        "--speed must be a positive factor, got 0",
    );
}

#[test]
fn bench_tasks_records_every_run_without_changing_its_report() {
    let list = scratch("two.txt", "go to the kitchen => at(kitchen)\nput the red ball in the red bin\n");
    let dir = scratch("bench-recordings", "");
    let _ = std::fs::remove_file(&dir);
    let args = ["bench", "tasks", "--instructions", list.to_str().unwrap(), "--worlds", "2", "--seed", "3", "--json"];
    let plain = ferrobot(&args);
    assert!(plain.status.success(), "{}", String::from_utf8_lossy(&plain.stderr));
    let recorded = ferrobot(&[&args[..], &["--record", dir.to_str().unwrap()]].concat());
    assert!(recorded.status.success(), "{}", String::from_utf8_lossy(&recorded.stderr));
    assert_eq!(plain.stdout, recorded.stdout, "recording changes nothing in the report");
    let mut files: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    files.sort();
    assert_eq!(files, ["w0-001.mcap", "w0-002.mcap", "w1-001.mcap", "w1-002.mcap"]);
    let summary = json(&ferrobot(&["replay", dir.join("w1-002.mcap").to_str().unwrap(), "--json"]));
    assert_eq!(summary["metadata"]["ferrobot"]["command"], "put the red ball in the red bin");
    assert_eq!(summary["metadata"]["ferrobot"]["seed"], "4", "world 1 of seed 3");
    assert_eq!(summary["metadata"]["ferrobot"]["source"], "bench tasks");
    assert_eq!(summary["metadata"]["ferrobot.outcome"]["status"], "succeeded");
}

#[test]
fn replay_to_foxglove_waits_for_a_client_and_says_when_none_came() {
    let file = scratch("wait.mcap", "");
    let path = file.to_str().unwrap();
    assert!(ferrobot(&["task", "run", "wait 1 second", "--record", path, "--json"]).status.success());
    let out = ferrobot(&["replay", path, "--foxglove", "127.0.0.1:0", "--timeout", "0.2"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    // The address it served on, then the one error line.
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 2, "{stderr}");
    assert!(lines[0].starts_with("ferrobot replay: Foxglove WebSocket on ws://127.0.0.1:"), "{stderr}");
    assert!(
        lines[1].contains("no Foxglove client subscribed to the recording's channels within 0.2 s (--timeout)"),
        "{stderr}"
    );
}
