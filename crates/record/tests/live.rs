//! The live stream as a client sees it, through a WebSocket client written here from RFC 6455
//! (no library of ours on the other side): the server accepts the protocol under both names,
//! advertises the recording's channels with their schemas, and sends a subscribed channel's
//! messages as the robot steps — odometry that decodes to the robot's pose, the task's status.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::sync::Arc;
use std::time::Duration;

use ferrobot_core::robot::Robot;
use ferrobot_record::{FoxgloveServer, LiveStream};
use ferrobot_ros::Message;
use ferrobot_ros::msgs::nav_msgs::Odometry;
use serde_json::{Value, json};

/// A WebSocket frame as the server sent it: text or binary payload.
enum Frame {
    Text(String),
    Binary(Vec<u8>),
}

/// A bare WebSocket client: the upgrade handshake offering `protocol`, masked text frames out,
/// unmasked frames in.
struct Client {
    stream: TcpStream,
    /// The subprotocol the server answered with.
    protocol: String,
}

impl Client {
    fn connect(port: u16, protocol: &str) -> Client {
        let mut stream = TcpStream::connect(("127.0.0.1", port)).expect("connects");
        stream.set_read_timeout(Some(Duration::from_secs(10))).expect("timeout");
        let request = format!(
            "GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
             Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\
             Sec-WebSocket-Protocol: {protocol}\r\n\r\n"
        );
        stream.write_all(request.as_bytes()).expect("handshake sent");
        let mut head = Vec::new();
        let mut byte = [0u8; 1];
        while !head.ends_with(b"\r\n\r\n") {
            stream.read_exact(&mut byte).expect("handshake answer");
            head.push(byte[0]);
        }
        let head = String::from_utf8(head).expect("UTF-8");
        assert!(head.starts_with("HTTP/1.1 101"), "upgrade refused: {head}");
        let protocol = head
            .lines()
            .find_map(|l| l.split_once(':').filter(|(k, _)| k.eq_ignore_ascii_case("sec-websocket-protocol")))
            .map(|(_, v)| v.trim().to_string())
            .unwrap_or_default();
        Client { stream, protocol }
    }

    fn send_text(&mut self, text: &str) {
        let payload = text.as_bytes();
        let mut frame = vec![0x81u8];
        assert!(payload.len() < 126, "short frames only");
        frame.push(0x80 | payload.len() as u8);
        let mask = [1u8, 2, 3, 4];
        frame.extend_from_slice(&mask);
        frame.extend(payload.iter().enumerate().map(|(i, b)| b ^ mask[i % 4]));
        self.stream.write_all(&frame).expect("frame sent");
    }

    fn read_frame(&mut self) -> Frame {
        let mut head = [0u8; 2];
        self.stream.read_exact(&mut head).expect("frame head");
        let len = match head[1] & 0x7f {
            126 => {
                let mut b = [0u8; 2];
                self.stream.read_exact(&mut b).expect("length");
                u16::from_be_bytes(b) as usize
            }
            127 => {
                let mut b = [0u8; 8];
                self.stream.read_exact(&mut b).expect("length");
                u64::from_be_bytes(b) as usize
            }
            n => n as usize,
        };
        let mut payload = vec![0u8; len];
        self.stream.read_exact(&mut payload).expect("payload");
        match head[0] & 0x0f {
            1 => Frame::Text(String::from_utf8(payload).expect("UTF-8 text")),
            2 => Frame::Binary(payload),
            other => panic!("unexpected opcode {other}"),
        }
    }

    /// Reads frames until the advertisement of every channel in `topics`; returns their ids.
    fn advertised(&mut self, topics: &[&str]) -> Vec<(String, u64, Value)> {
        let mut found = Vec::new();
        while found.len() < topics.len() {
            if let Frame::Text(text) = self.read_frame() {
                let message: Value = serde_json::from_str(&text).expect("JSON");
                if message["op"] == "advertise" {
                    for channel in message["channels"].as_array().expect("channels") {
                        let topic = channel["topic"].as_str().unwrap_or_default().to_string();
                        if topics.contains(&topic.as_str()) {
                            found.push((topic, channel["id"].as_u64().expect("id"), channel.clone()));
                        }
                    }
                }
            }
        }
        found
    }
}

fn home_robot() -> ferrobot_sim::SimulatedRobot {
    ferrobot_sim::SimulatedRobot::new(ferrobot_sim::home_world(0).expect("world"), 0).expect("robot")
}

#[test]
fn both_names_of_the_protocol_are_accepted_and_answered_with_the_one_offered() {
    let server = FoxgloveServer::start("127.0.0.1:0".parse().expect("addr"), "test").expect("starts");
    for name in ["foxglove.websocket.v1", "foxglove.sdk.v1"] {
        let client = Client::connect(server.port(), name);
        assert_eq!(client.protocol, name);
    }
}

#[test]
fn a_subscribed_channel_streams_odometry_of_the_robot_and_the_task_status() {
    let server = Arc::new(FoxgloveServer::start("127.0.0.1:0".parse().expect("addr"), "test").expect("starts"));
    let mut robot = home_robot();
    let mut live = LiveStream::new(server.clone(), "/", &robot).expect("channels advertised");
    // The first name of the protocol, as Lichtblick offers it.
    let mut client = Client::connect(server.port(), "foxglove.websocket.v1");
    let channels = client.advertised(&["/odom", "/task/status", "/scan", "/objects"]);
    for (topic, _, channel) in &channels {
        let expected = match topic.as_str() {
            "/odom" => ("cdr", "nav_msgs/msg/Odometry", "ros2msg"),
            "/scan" => ("cdr", "sensor_msgs/msg/LaserScan", "ros2msg"),
            "/task/status" => ("json", "ferrobot.TaskStatus", "jsonschema"),
            _ => ("json", "ferrobot.Objects", "jsonschema"),
        };
        assert_eq!(
            (channel["encoding"].as_str(), channel["schemaName"].as_str(), channel["schemaEncoding"].as_str()),
            (Some(expected.0), Some(expected.1), Some(expected.2)),
            "{topic}"
        );
    }
    let id = |t: &str| channels.iter().find(|c| c.0 == t).map(|c| c.1).expect("advertised");
    let subscribe = json!({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": id("/odom")}, {"id": 2, "channelId": id("/task/status")}]});
    client.send_text(&subscribe.to_string());
    // Wait for the subscriptions to land (the server tells no one), then step and stream.
    for _ in 0..200 {
        if server.wanted("/odom") && server.wanted("/task/status") {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(server.wanted("/odom") && !server.wanted("/scan"), "only what was subscribed is wanted");
    live.status(&json!({"status": "running", "command": "stay", "task_id": 7}));
    robot.drive().expect("a drive").send_velocity(&ferrobot_core::Twist2::new(0.2, 0.1)).expect("commanded");
    for _ in 0..5 {
        robot.step().expect("steps");
        live.step(&robot);
    }
    let (mut odometry, mut status) = (Vec::new(), Vec::new());
    while odometry.len() < 5 || status.is_empty() {
        let Frame::Binary(data) = client.read_frame() else { continue };
        // messageData: opcode 1, subscription id (u32 LE), log time (u64 LE, ns), payload.
        assert_eq!(data[0], 1);
        let subscription = u32::from_le_bytes(data[1..5].try_into().expect("4 bytes"));
        let payload = &data[13..];
        match subscription {
            1 => odometry.push(Odometry::from_cdr(payload).expect("the odometry decodes")),
            2 => status.push(serde_json::from_slice::<Value>(payload).expect("JSON")),
            other => panic!("subscription {other} was never made"),
        }
    }
    let last = odometry.last().expect("odometry");
    let pose = robot.pose();
    assert!((last.pose.pose.position.x - pose.x).abs() < 1e-12 && (last.pose.pose.position.y - pose.y).abs() < 1e-12);
    assert_eq!(last.header.frame_id, "odom");
    assert_eq!((status[0]["status"].as_str(), status[0]["task_id"].as_i64()), (Some("running"), Some(7)));
    assert!(live.error().is_none());
}
