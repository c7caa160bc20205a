//! Recordings of real runs: read back through the mcap crate, same seed → same bytes, a cut or
//! corrupt file is a sentence, and an outside reader (Python's mcap + mcap-ros2-support) decodes
//! every message of a pick-and-place and agrees with the run's report.

use std::io::Cursor;
use std::path::Path;
use std::process::{Command, Stdio};

use ferrobot_record::{Outcome, RecordError, Recorder, RunInfo, first_difference, read_recording, topics};
use ferrobot_ros::Message;
use ferrobot_ros::msgs::nav_msgs::{OccupancyGrid, Odometry, Path as RosPath};
use ferrobot_ros::msgs::sensor_msgs::LaserScan;
use ferrobot_ros::msgs::tf2_msgs::TfMessage;
use ferrobot_task::{RunOptions, Session, TaskEvent, TaskReport};

const PICK: &str = "put the red ball in the red bin";

/// Runs `command` in the default world with `seed`, recorded: the file's bytes, the report and
/// the robot's pose at the end.
fn recorded_run(command: &str, seed: u64) -> (Vec<u8>, TaskReport, ferrobot_core::Pose2) {
    let world = ferrobot_sim::home_world(seed).expect("the default world loads");
    let robot = ferrobot_sim::SimulatedRobot::new(world, 0).expect("robot 0");
    let mut session = Session::new(Box::new(robot));
    let spec = session.parse(command).expect("the command is understood");
    let options = RunOptions { seed, ..RunOptions::default() };
    let info = RunInfo {
        source: "task run".into(),
        seed,
        command: command.into(),
        spec: Some(serde_json::to_value(&spec).expect("spec as JSON")),
        time_limit_s: options.time_limit_s,
        detector: "ground_truth".into(),
        ..RunInfo::default()
    };
    let mut recorder = Recorder::new(Cursor::new(Vec::new()), &info, session.robot()).expect("recording starts");
    let report = session.run(command, &spec, &options, &mut recorder);
    let status = if report.success { "succeeded" } else { "failed" };
    let bytes =
        recorder.finish(session.robot(), &Outcome::of(&report, status)).expect("recording finishes").into_inner();
    (bytes, report, session.robot().pose())
}

#[test]
fn a_pick_and_place_reads_back_through_the_mcap_crate_with_every_message_decoding() {
    let (bytes, report, pose) = recorded_run(PICK, 0);
    assert!(report.success, "the pick-and-place succeeds: {:?}", report.failure_reason);
    let recording = read_recording(&bytes).expect("the recording reads back");
    assert_eq!(recording.profile, "ros2");
    let layout: Vec<(&str, &str, &str)> =
        recording.channels.iter().map(|c| (c.topic.as_str(), c.schema.as_str(), c.message_encoding.as_str())).collect();
    assert_eq!(
        layout,
        [
            ("/tf", "tf2_msgs/msg/TFMessage", "cdr"),
            ("/odom", "nav_msgs/msg/Odometry", "cdr"),
            ("/scan", "sensor_msgs/msg/LaserScan", "cdr"),
            ("/map", "nav_msgs/msg/OccupancyGrid", "cdr"),
            ("/plan", "nav_msgs/msg/Path", "cdr"),
            ("/task/status", "ferrobot.TaskStatus", "json"),
            ("/bt/transitions", "ferrobot.Transition", "json"),
            ("/safety/interventions", "ferrobot.Intervention", "json"),
            ("/task/events", "ferrobot.TaskEvent", "json"),
            ("/objects", "ferrobot.Objects", "json"),
        ]
    );
    assert_eq!(recording.schemas["nav_msgs/msg/Odometry"], Odometry::definition());
    // Every CDR message decodes as its schema says, and every JSON message parses.
    for m in &recording.messages {
        let ok = match m.topic.as_str() {
            topics::TF => TfMessage::from_cdr(&m.data).is_ok(),
            topics::ODOM => Odometry::from_cdr(&m.data).is_ok(),
            topics::SCAN => LaserScan::from_cdr(&m.data).is_ok(),
            topics::MAP => OccupancyGrid::from_cdr(&m.data).is_ok(),
            topics::PLAN => RosPath::from_cdr(&m.data).is_ok(),
            _ => serde_json::from_slice::<serde_json::Value>(&m.data).is_ok(),
        };
        assert!(ok, "message {} on {} decodes", m.sequence, m.topic);
    }
    // One tf and one odometry per step; the last odometry is where the robot stopped.
    let step_s = ferrobot_sim::home_world(0).expect("world").step_s;
    let steps = (report.sim_time_s / step_s).round() as u64;
    assert!(
        recording.count(topics::ODOM).abs_diff(steps) <= 1,
        "{} odometry for {steps} steps",
        recording.count(topics::ODOM)
    );
    assert_eq!(recording.count(topics::TF), recording.count(topics::ODOM));
    let last = Odometry::from_cdr(&recording.on(topics::ODOM).last().expect("odometry").data).expect("decodes");
    assert!((last.pose.pose.position.x - pose.x).abs() < 1e-12 && (last.pose.pose.position.y - pose.y).abs() < 1e-12);
    let transitions = report.events.iter().filter(|e| matches!(e, TaskEvent::Transition { .. })).count();
    assert_eq!(recording.count(topics::TRANSITIONS), transitions as u64);
    assert_eq!(recording.count(topics::MAP), 1);
    assert!(recording.count(topics::PLAN) >= 1 && recording.count(topics::SCAN) >= 1);
    let status: Vec<serde_json::Value> =
        recording.on(topics::STATUS).map(|m| serde_json::from_slice(&m.data).expect("JSON")).collect();
    assert_eq!(status.len(), 2);
    assert_eq!((status[0]["status"].as_str(), status[1]["status"].as_str()), (Some("running"), Some("succeeded")));
    assert_eq!(recording.metadata["ferrobot"]["command"], PICK);
    assert_eq!(recording.metadata["ferrobot.outcome"]["success"], "true");
    // Log times are simulated time since the start: the last message is at the task's end.
    assert!((recording.duration_ns() as f64 * 1e-9 - report.sim_time_s).abs() < 0.051);
}

#[test]
fn the_same_seed_records_the_same_bytes_and_another_seed_does_not() {
    let (a, _, _) = recorded_run(PICK, 3);
    let (b, _, _) = recorded_run(PICK, 3);
    assert!(a == b, "two runs with seed 3 recorded {} and {} bytes that differ", a.len(), b.len());
    let (c, _, _) = recorded_run(PICK, 4);
    let (ra, rc) = (read_recording(&a).expect("reads"), read_recording(&c).expect("reads"));
    let difference = first_difference(&ra, &rc).expect("seeds 3 and 4 differ");
    assert_eq!(first_difference(&ra, &read_recording(&b).expect("reads")), None);
    assert!(difference["what"] == "message" || difference["what"] == "metadata", "{difference}");
}

#[test]
fn a_cut_corrupt_or_foreign_file_is_an_error_that_says_so() {
    let (bytes, _, _) = recorded_run("go to the kitchen", 0);
    assert!(read_recording(&bytes).is_ok());
    // Cut anywhere: never a panic, always a read error.
    for cut in [0, 5, 8, 100, bytes.len() / 2, bytes.len() - 9, bytes.len() - 1] {
        match read_recording(&bytes[..cut]) {
            Err(RecordError::Read { reason, .. }) => assert!(!reason.is_empty()),
            other => panic!("cut at {cut}: {other:?}"),
        }
    }
    let half = read_recording(&bytes[..bytes.len() / 2]).expect_err("half a file");
    assert!(half.to_string().contains("is the file truncated or not an MCAP recording?"), "{half}");
    let foreign = read_recording(b"{\"not\": \"mcap\"} and some more bytes to be long enough").expect_err("JSON");
    assert_eq!(
        foreign.to_string(),
        "not an MCAP file: it does not start and end with the MCAP magic bytes (at record 0; is the file truncated or not an MCAP recording?)"
    );
    // A flipped byte inside a chunk fails its CRC.
    let mut flipped = bytes.clone();
    let middle = flipped.len() / 3;
    flipped[middle] ^= 0xff;
    assert!(matches!(read_recording(&flipped), Err(RecordError::Read { .. })));
}

/// Whether python3 has the outside reader's packages. CI installs them and sets
/// FERROBOT_REQUIRE_MCAP_PEER=1, so there a missing package fails the test instead of skipping it.
fn peer_available() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import mcap, mcap_ros2"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok && std::env::var("FERROBOT_REQUIRE_MCAP_PEER").is_ok_and(|v| v == "1") {
        panic!(
            "FERROBOT_REQUIRE_MCAP_PEER=1 but python3 cannot import mcap and mcap_ros2 (pip install mcap mcap-ros2-support)"
        );
    }
    ok
}

#[test]
fn python_mcap_decodes_every_message_of_a_pick_and_place_and_agrees_with_the_report() {
    if !peer_available() {
        eprintln!("skipped: python3 lacks mcap/mcap-ros2-support (CI installs them and requires this test)");
        return;
    }
    let (bytes, report, pose) = recorded_run(PICK, 0);
    let dir = std::env::temp_dir().join(format!("ferrobot-record-peer-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (file, report_file) = (dir.join("pick.mcap"), dir.join("report.json"));
    std::fs::write(&file, &bytes).expect("write the recording");
    let mut json = serde_json::to_value(&report).expect("report as JSON");
    json["final_pose"] = serde_json::json!({"x": pose.x, "y": pose.y, "theta": pose.theta});
    std::fs::write(&report_file, json.to_string()).expect("write the report");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peer/read_mcap.py");
    let output = Command::new("python3").arg(&script).arg(&file).arg(&report_file).output().expect("python3 runs");
    let _ = std::fs::remove_dir_all(&dir);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "the Python reader failed: {stderr}");
    let summary: serde_json::Value = serde_json::from_slice(&output.stdout).expect("the reader prints one JSON object");
    let decoded = summary["decoded"].as_u64().expect("decoded count");
    assert_eq!(decoded, read_recording(&bytes).expect("reads").messages.len() as u64);
    assert_eq!(summary["status"], "succeeded");
    assert_eq!(summary["red_ball_bin"], "red_bin");
}

#[test]
fn an_arm_task_records_its_joint_states_and_the_wrist_wrench() {
    use ferrobot_ros::msgs::geometry_msgs::WrenchStamped;
    use ferrobot_ros::msgs::sensor_msgs::JointState;
    let robot = ferrobot_sim3d::ArmRobot::bookshelf(7).expect("the bundled arm world loads");
    let mut session = Session::new(Box::new(robot));
    let command = "pick up the red book";
    let spec = session.parse(command).expect("the command is understood");
    let info = RunInfo { source: "task run".into(), command: command.into(), ..RunInfo::default() };
    let mut recorder = Recorder::new(Cursor::new(Vec::new()), &info, session.robot()).expect("recording starts");
    let report = session.run(command, &spec, &RunOptions::default(), &mut recorder);
    assert!(report.success, "the pick succeeds: {:?}", report.failure_reason);
    let bytes = recorder.finish(session.robot(), &Outcome::of(&report, "succeeded")).expect("finishes").into_inner();
    let recording = read_recording(&bytes).expect("reads back");
    let topics: Vec<&str> = recording.channels.iter().map(|c| c.topic.as_str()).collect();
    assert_eq!(&topics[10..], [topics::JOINT_STATES, topics::WRENCH], "the arm's channels follow the ten");
    let joints: Vec<JointState> =
        recording.on(topics::JOINT_STATES).map(|m| JointState::from_cdr(&m.data).expect("decodes")).collect();
    let names: Vec<&str> = joints[0].name.iter().map(String::as_str).collect();
    assert_eq!(
        names,
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint",
            "gripper_joint"
        ]
    );
    assert!(joints.iter().all(|j| j.position.len() == 7 && j.velocity.len() == 7 && j.effort.len() == 7));
    // At each step the task layer sees, at most 50 Hz, and through the pick, which runs its
    // physics inside one call, 30 per simulated second from its motion frames: the arm is seen
    // moving, not only at the ends of the call. Stamps never go back.
    assert!(
        joints.len() as f64 >= 0.9 * 30.0 * report.sim_time_s,
        "{} joint states in {} s",
        joints.len(),
        report.sim_time_s
    );
    assert!(joints.len() as f64 <= report.sim_time_s / 0.02 + 2.0);
    let stamps: Vec<f64> = joints.iter().map(|j| j.header.stamp.as_secs_f64()).collect();
    assert!(stamps.windows(2).all(|w| w[1] >= w[0]), "{stamps:?}");
    let (first, last) = (&joints[0].position, &joints[joints.len() - 1].position);
    assert!(first.iter().zip(last).any(|(a, b)| (a - b).abs() > 0.01), "{first:?} → {last:?}");
    let wrenches: Vec<WrenchStamped> =
        recording.on(topics::WRENCH).map(|m| WrenchStamped::from_cdr(&m.data).expect("decodes")).collect();
    assert_eq!(wrenches.len(), joints.len());
    assert_eq!(wrenches[0].header.frame_id, "tool0");
    // The gripper's own weight at least: the sensor reads a force.
    let w = &wrenches[0].wrench.force;
    assert!((w.x * w.x + w.y * w.y + w.z * w.z).sqrt() > 0.1, "{w:?}");
}
