//! ROS 2 across processes: an outside peer (Python `eclipse-zenoh` + `rosbags`, nothing of
//! ours) checks `ferrobot sim ros`, and `ferrobot serve --robot ros2:/` drives a robot that lives
//! in another process, failing the task cleanly when that process dies.

use std::io::{BufRead as _, BufReader};
use std::net::SocketAddr;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

use super::server::{TOKEN, http};

fn free_endpoint() -> String {
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    format!("tcp/127.0.0.1:{port}")
}

/// Kills the children when the test ends, passing or not.
struct Children(Vec<Child>);

impl Drop for Children {
    fn drop(&mut self) {
        for child in &mut self.0 {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_ferrobot"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs")
}

/// Whether python3 has the outside peer's packages. CI installs them (`.ci/services`) and sets
/// FERROBOT_REQUIRE_ROS_PEER=1, so there a missing package fails the test instead of skipping it.
fn peer_available() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import zenoh, rosbags"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok && std::env::var("FERROBOT_REQUIRE_ROS_PEER").is_ok_and(|v| v == "1") {
        panic!(
            "FERROBOT_REQUIRE_ROS_PEER=1 but python3 cannot import zenoh and rosbags (pip install eclipse-zenoh rosbags)"
        );
    }
    ok
}

#[test]
fn an_outside_ros2_peer_lists_decodes_and_drives_sim_ros() {
    if !peer_available() {
        eprintln!("skipped: python3 lacks eclipse-zenoh/rosbags (CI installs them and requires this test)");
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ros/tests/peer/ros_peer.py");
    let output =
        Command::new("python3").arg(&script).arg(env!("CARGO_BIN_EXE_ferrobot")).output().expect("python3 runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "the peer failed: {stderr}");
    let report: Value = serde_json::from_str(String::from_utf8_lossy(&output.stdout).trim()).unwrap();
    assert_eq!(report["nodes"], serde_json::json!(["/burger"]));
    assert!(report["scans_decoded"].as_u64().unwrap() > 10, "{report}");
    assert!(report["moved_m"].as_f64().unwrap() > 0.1, "{report}");
}

fn submit(addr: SocketAddr, command: &str) -> i64 {
    let (status, task) =
        http(addr, "POST", "/api/v1/tasks", Some(&serde_json::json!({ "command": command }).to_string())).unwrap();
    assert_eq!(status, 201, "{task}");
    task["id"].as_i64().unwrap()
}

/// Polls task `id` until `done` says so (or panics after `limit`).
fn wait_for(addr: SocketAddr, id: i64, limit: Duration, done: impl Fn(&Value) -> bool) -> Value {
    let start = Instant::now();
    loop {
        let (_, task) = http(addr, "GET", &format!("/api/v1/tasks/{id}"), None).unwrap();
        if done(&task) {
            return task;
        }
        assert!(start.elapsed() < limit, "task {id} after {limit:?}: {task}");
        std::thread::sleep(Duration::from_millis(250));
    }
}

#[test]
fn serve_drives_a_ros2_robot_in_another_process_and_fails_the_task_when_the_robot_dies() {
    let endpoint = free_endpoint();
    let mut children = Children(Vec::new());
    children.0.push(spawn(&["ros", "router", "--listen", &endpoint]));
    std::thread::sleep(Duration::from_millis(300));
    // The robot: the simulator's home world, only reachable over ROS 2.
    children.0.push(spawn(&["sim", "ros", "--connect", &endpoint, "--speed", "2"]));
    let mut server = Command::new(env!("CARGO_BIN_EXE_ferrobot"))
        .args(["serve", "--robot", "ros2:/", "--connect", &endpoint, "--addr", "127.0.0.1:0"])
        .args(["--db", "sqlite::memory:", "--token", TOKEN])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = server.stderr.take().unwrap();
    children.0.push(server);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut tx = Some(tx);
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(rest) = line.split("listening on http://").nth(1)
                && let Some(tx) = tx.take()
            {
                let _ = tx.send(rest.trim().to_string());
            }
        }
    });
    let addr: SocketAddr = rx.recv_timeout(Duration::from_secs(60)).expect("the server starts").parse().unwrap();

    // A task over the wire: the executor's commands go out on cmd_vel, odometry and tf come back.
    let id = submit(addr, "go to the kitchen");
    let task = wait_for(addr, id, Duration::from_secs(180), |t| {
        !matches!(t["status"].as_str(), Some("queued") | Some("running"))
    });
    assert_eq!(task["status"], "succeeded", "{task}");

    // Pick and place over the wire: the arm answers `manipulator/command`, and the robot's own
    // `objects` topic then shows the ball in the bin.
    let id = submit(addr, "put the red ball in the red bin");
    let task = wait_for(addr, id, Duration::from_secs(180), |t| {
        !matches!(t["status"].as_str(), Some("queued") | Some("running"))
    });
    assert_eq!(task["status"], "succeeded", "{task}");
    let context = ferrobot_ros::Context::open(&ferrobot_ros::ContextOptions {
        connect: vec![endpoint.clone()],
        ..ferrobot_ros::ContextOptions::default()
    })
    .unwrap();
    let node = context.node("/", "checker").unwrap();
    let objects = node
        .subscription::<ferrobot_ros::msgs::std_msgs::StringMessage>("/objects", ferrobot_ros::wire::Qos::reliable(1))
        .unwrap();
    let seen = objects.recv_timeout(Duration::from_secs(10)).expect("the robot publishes its objects");
    let states: Vec<ferrobot_ros::manipulator::ObjectState> = serde_json::from_str(&seen.message.data).unwrap();
    let ball = states.iter().find(|o| o.name == "red_ball").unwrap();
    // red_bin: centre (0.45, 0.35), 0.5 m × 0.4 m (crates/sim/worlds/home.yaml).
    assert!(
        (ball.pose[0] - 0.45).abs() <= 0.25 && (ball.pose[1] - 0.35).abs() <= 0.2 && !ball.held,
        "the red ball is in the red bin in the robot's own world: {ball:?}"
    );

    // The robot's process dies in the middle of the next task: the task fails, saying why.
    let id = submit(addr, "go to the dock");
    wait_for(addr, id, Duration::from_secs(60), |t| t["status"] == "running");
    std::thread::sleep(Duration::from_secs(2));
    let mut robot = children.0.remove(1);
    robot.kill().unwrap();
    robot.wait().unwrap();
    let task = wait_for(addr, id, Duration::from_secs(30), |t| t["status"] != "running");
    assert_eq!(task["status"], "failed", "{task}");
    let reason = task["failure_reason"].as_str().unwrap_or_default();
    assert!(reason.contains("no odometry on /odom"), "{reason}");

    // The server is still healthy, and takes (and fails, cleanly) another task.
    let (status, _) = http(addr, "GET", "/api/v1/tasks", None).unwrap();
    assert_eq!(status, 200);
    let id = submit(addr, "go to the door");
    let task = wait_for(addr, id, Duration::from_secs(30), |t| {
        !matches!(t["status"].as_str(), Some("queued") | Some("running"))
    });
    assert_eq!(task["status"], "failed", "{task}");
}
