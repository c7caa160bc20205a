//! The server on the 3-D arm world: `/api/v1/world` describes its solids (`scene3d`), state
//! frames carry their poses with the joints and the wrist wrench, a pick streams `motion` frames
//! while it runs inside one call of the robot, and the e-stop stops that motion.

use std::sync::Arc;

use serde_json::{Value, json};

use crate::common::{TOKEN, config, sqlite_url};
use crate::socket::{WsClient, listen};

async fn arm_server() -> ferrobot_server::Server {
    let robot: ferrobot_server::RobotFactory = Box::new(|| {
        let robot = ferrobot_sim3d::ArmRobot::bookshelf(1).map_err(|e| e.to_string())?;
        Ok(Box::new(robot) as Box<dyn ferrobot_core::robot::Robot>)
    });
    let factory = ferrobot_server::SessionExecutor::factory(robot);
    // Paced at twice real time: a pick's 160-odd motion frames arrive over about 2.7 s, so a
    // stop's effect is measured in frames, not in how fast this test reads.
    ferrobot_server::Server::start(config(&sqlite_url(), 2.0), factory, Arc::new(ferrobot_server::SessionParser::new()))
        .await
        .expect("server starts")
}

async fn post(base: &str, path: &str, body: Value) -> Value {
    reqwest::Client::new()
        .post(format!("{base}{path}"))
        .bearer_auth(TOKEN)
        .json(&body)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_arm_world_streams_its_solids_and_a_picks_motion_and_the_estop_stops_it() {
    let server = arm_server().await;
    let live = listen(&server).await;
    let world: Value = reqwest::get(format!("{}/api/v1/world", live.base)).await.unwrap().json().await.unwrap();
    let bodies = world["scene3d"]["bodies"].as_array().expect("scene3d bodies").clone();
    let red = world["objects"].as_array().unwrap().iter().position(|o| o["name"] == "red book").unwrap();
    let red_body = bodies.iter().position(|b| b["object"] == red).expect("a body for the red book");
    assert_eq!(bodies[red_body]["role"], "object");
    assert_eq!(bodies[red_body]["shape"]["type"], "box");
    // Its title, for the spine the dashboard prints it on (−x: the book lies on the table).
    assert_eq!(bodies[red_body]["label"], "Swarm Intelligence");
    assert_eq!(bodies[red_body]["spine_face"], "-x");
    assert!(bodies.iter().any(|b| b["name"] == "table" && b["role"] == "fixture"), "{bodies:?}");
    // The cameras: listed, served as 320 × 240 PNGs, an unknown one named with the known ones.
    let cameras: Value = reqwest::get(format!("{}/api/v1/cameras", live.base)).await.unwrap().json().await.unwrap();
    assert_eq!(
        cameras,
        json!({"cameras": [
            {"name": "overhead", "url": "/api/v1/cameras/overhead.png"},
            {"name": "wrist", "url": "/api/v1/cameras/wrist.png"},
        ]})
    );
    let png = |name: &'static str| {
        let base = live.base.clone();
        async move {
            let res = reqwest::get(format!("{base}/api/v1/cameras/{name}")).await.unwrap();
            assert_eq!(res.status(), 200, "{name}");
            assert_eq!(res.headers()["content-type"], "image/png");
            res.bytes().await.unwrap().to_vec()
        }
    };
    let wrist_before = png("wrist.png").await;
    assert_eq!(&wrist_before[..8], b"\x89PNG\r\n\x1a\n");
    // IHDR: width and height, big-endian, at bytes 16..24.
    assert_eq!(&wrist_before[16..24], &[0, 0, 1, 64, 0, 0, 0, 240]);
    let missing = reqwest::get(format!("{}/api/v1/cameras/side.png", live.base)).await.unwrap();
    assert_eq!(missing.status(), 404);
    let body: Value = missing.json().await.unwrap();
    assert_eq!(body["error"]["message"], "no camera image `side.png` (this robot's: overhead.png, wrist.png)");
    let mut ws = WsClient::connect(live.addr, "/api/v1/ws").await;
    let state = ws.until(50, |f| f["type"] == "state").await;
    let poses = state["poses3d"].as_array().expect("poses3d in state frames");
    assert_eq!(poses.len(), bodies.len());
    assert!(poses.iter().all(|p| p.as_array().is_some_and(|p| p.len() == 7)), "{state}");
    let start_z = poses[red_body][2].as_f64().unwrap();
    assert_eq!(state["joints"]["names"].as_array().unwrap().len(), 7, "{state}");
    assert_eq!(state["wrench"]["frame"], "tool0");

    // The pick runs inside one call of the robot: its motion reaches the socket as it happens.
    let task = post(&live.base, "/api/v1/tasks", json!({"command": "pick up the red book"})).await;
    let id = task["id"].clone();
    let mut motion = Vec::new();
    loop {
        let f = ws.until(5000, |f| f["type"] == "motion" || (f["type"] == "task" && f["task"]["id"] == id)).await;
        if f["type"] == "motion" {
            motion.push(f);
        } else if f["task"]["status"] == "succeeded" || f["task"]["status"] == "failed" {
            assert_eq!(f["task"]["status"], "succeeded", "{f}");
            break;
        }
    }
    assert!(motion.len() >= 60, "{} motion frames", motion.len());
    let t: Vec<f64> = motion.iter().map(|f| f["t_s"].as_f64().unwrap()).collect();
    assert!(t.windows(2).all(|w| w[1] > w[0]), "motion frames in time order");
    let top = motion.iter().map(|f| f["poses3d"][red_body][2].as_f64().unwrap()).fold(f64::MIN, f64::max);
    assert!(top - start_z > 0.05, "the book rose {} m in the frames", top - start_z);
    // Asked for during the pick, the wrist camera's image moved with the arm.
    assert_ne!(png("wrist.png").await, wrist_before, "the wrist camera's image after the pick");

    // The e-stop pressed while the arm moves the book to the shelf stops the motion: the task
    // fails, and no motion frame comes after the stop.
    let task = post(&live.base, "/api/v1/tasks", json!({"command": "put it on the top shelf"})).await;
    let id = task["id"].clone();
    ws.until(5000, |f| f["type"] == "motion").await;
    let pressed = post(&live.base, "/api/v1/estop", json!({"engaged": true})).await;
    assert_eq!(pressed["engaged"], true, "{pressed}");
    let done = ws
        .until(5000, |f| {
            f["type"] == "task"
                && f["task"]["id"] == id
                && !matches!(f["task"]["status"].as_str(), Some("queued" | "running"))
        })
        .await;
    assert_eq!(done["task"]["status"], "failed", "{done}");
    let stopped_at = server_time(&mut ws).await;
    let after = tokio::time::timeout(std::time::Duration::from_millis(1500), async {
        loop {
            let f = ws.next_json().await;
            if f["type"] == "motion" {
                return f;
            }
        }
    })
    .await;
    assert!(after.is_err(), "a motion frame after the e-stop: {after:?} (stopped at {stopped_at} s)");

    // Released, the same command runs again; a cancel while the arm moves stops it the same way.
    let released = post(&live.base, "/api/v1/estop", json!({"engaged": false})).await;
    assert_eq!(released["engaged"], false, "{released}");
    let task = post(&live.base, "/api/v1/tasks", json!({"command": "put it on the top shelf"})).await;
    let id = task["id"].clone();
    ws.until(5000, |f| f["type"] == "motion").await;
    let cancel = post(&live.base, &format!("/api/v1/tasks/{id}/cancel"), json!({})).await;
    assert!(cancel.is_object(), "{cancel}");
    // A whole place is 150-odd frames; the cancel cuts it within a few (those sent while the
    // request travelled: 60 is a second of them).
    let mut frames_after = 0;
    let done = loop {
        let f = ws.next_json().await;
        if f["type"] == "motion" {
            frames_after += 1;
        } else if f["type"] == "task"
            && f["task"]["id"] == id
            && !matches!(f["task"]["status"].as_str(), Some("queued" | "running"))
        {
            break f;
        }
    };
    assert_eq!(done["task"]["status"], "cancelled", "{done}");
    assert!(frames_after < 60, "{frames_after} motion frames after the cancel");
    live.close().await;
    server.shutdown().await;
}

/// The robot's time in the next state frame.
async fn server_time(ws: &mut WsClient) -> f64 {
    ws.until(200, |f| f["type"] == "state").await["t_s"].as_f64().unwrap_or(f64::NAN)
}
