//! Nodes, topics and the graph over a real Zenoh router on loopback.

use std::time::Duration;

use ferrobot_ros::msgs::geometry_msgs::{Twist, Vector3};
use ferrobot_ros::msgs::nav_msgs::{MapMetaData, OccupancyGrid};
use ferrobot_ros::msgs::std_msgs::{Header, StringMessage};
use ferrobot_ros::wire::{self, Attachment, EntityKind, Qos};
use ferrobot_ros::{Context, ContextOptions, Message, Router};
use zenoh::Wait;

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

fn router_and_options() -> (Router, ContextOptions) {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let router = Router::start(std::slice::from_ref(&endpoint), None).unwrap();
    let options = ContextOptions { domain: 7, connect: vec![endpoint], ..ContextOptions::default() };
    (router, options)
}

const WAIT: Duration = Duration::from_secs(5);

/// Waits until `ready` holds (discovery takes a few round trips).
fn eventually(mut ready: impl FnMut() -> bool) -> bool {
    let deadline = std::time::Instant::now() + WAIT;
    while std::time::Instant::now() < deadline {
        if ready() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

#[test]
fn a_twist_crosses_two_sessions_with_rmw_zenohs_attachment_and_the_graph_shows_both_ends() {
    let (_router, options) = router_and_options();
    let robot = Context::open(&options).unwrap();
    let teleop = Context::open(&options).unwrap();
    let robot_node = robot.node("/", "burger").unwrap();
    let teleop_node = teleop.node("/", "teleop").unwrap();
    let sub = robot_node.subscription::<Twist>("cmd_vel", Qos::reliable(10)).unwrap();
    let publisher = teleop_node.publisher::<Twist>("/cmd_vel", Qos::reliable(10)).unwrap();
    let twist =
        Twist { linear: Vector3 { x: 0.2, ..Vector3::default() }, angular: Vector3 { z: 0.4, ..Vector3::default() } };
    let mut got = None;
    assert!(eventually(|| {
        publisher.publish(&twist).unwrap();
        got = sub.recv_timeout(Duration::from_millis(50));
        got.is_some()
    }));
    let got = got.unwrap();
    assert_eq!(got.message, twist);
    assert_eq!(got.attachment.gid, publisher.gid());
    assert!(got.attachment.sequence >= 1);
    assert!(got.received_ns >= got.attachment.source_timestamp_ns);

    let graph = robot.graph(Duration::from_secs(2)).unwrap();
    let nodes: Vec<String> = graph.iter().filter(|e| e.kind == EntityKind::Node).map(|e| e.node_fqn()).collect();
    assert_eq!(nodes, ["/burger", "/teleop"]);
    let pubs: Vec<_> = graph
        .iter()
        .filter(|e| e.kind == EntityKind::Publisher)
        .map(|e| (e.node_fqn(), e.topic.clone().unwrap().0, e.ros_type_name().unwrap()))
        .collect();
    assert_eq!(pubs, [("/teleop".to_string(), "/cmd_vel".to_string(), "geometry_msgs/msg/Twist".to_string())]);
    // The publisher's GID is the XXH3 of its own token, as a real rmw_zenoh peer computes it.
    let token_gids: Vec<[u8; 16]> = graph
        .iter()
        .filter(|e| e.kind == EntityKind::Publisher)
        .map(|e| {
            let (topic, dds, hash, qos) = e.topic.clone().unwrap();
            wire::gid(&wire::liveliness_token(&wire::TokenParts {
                domain: e.domain,
                zid: &e.zid,
                node_id: e.node_id,
                entity_id: e.entity_id,
                kind: e.kind,
                enclave: &e.enclave,
                namespace: &e.namespace,
                node: &e.node,
                topic: Some(wire::TopicParts { name: &topic, type_name: &dds, type_hash: &hash, qos: qos.unwrap() }),
            }))
        })
        .collect();
    assert_eq!(token_gids, [publisher.gid()]);

    // A node that goes away leaves the graph.
    drop(publisher);
    drop(teleop_node);
    teleop.close().unwrap();
    assert!(eventually(|| { robot.graph(Duration::from_millis(500)).unwrap().iter().all(|e| e.node != "teleop") }));
}

#[test]
fn bad_samples_are_dropped_and_counted_by_kind() {
    let (_router, options) = router_and_options();
    let ctx = Context::open(&options).unwrap();
    let raw = Context::open(&options).unwrap();
    let node = ctx.node("/", "listener").unwrap();
    let sub = node.subscription_with_limit::<StringMessage>("chatter", Qos::reliable(10), 64).unwrap();
    let key = wire::data_key(7, "/chatter", &StringMessage::dds_type_name(), StringMessage::type_hash());
    let good = StringMessage { data: "hello".into() }.to_cdr();
    let attachment = Attachment { sequence: 1, source_timestamp_ns: wire::system_time_ns(), gid: [7; 16] }.encode();
    let session = raw.session();
    let put = |key: &str, payload: Vec<u8>, attachment: Option<Vec<u8>>| {
        let builder = session.put(key.to_string(), payload);
        match attachment {
            Some(a) => builder.attachment(a).wait().unwrap(),
            None => builder.wait().unwrap(),
        }
    };
    // Wait until the subscription is matched: a good sample arrives.
    assert!(eventually(|| {
        put(&key, good.clone(), Some(attachment.to_vec()));
        sub.recv_timeout(Duration::from_millis(50)).is_some()
    }));
    let before = sub.stats();
    put(&key, good.clone(), None);
    put(&key, good.clone(), Some(attachment[..20].to_vec()));
    put(&key, vec![0, 1, 0, 0, 200, 0, 0, 0, b'x'], Some(attachment.to_vec()));
    put(&key, StringMessage { data: "x".repeat(100) }.to_cdr(), Some(attachment.to_vec()));
    let other_hash = wire::data_key(7, "/chatter", &StringMessage::dds_type_name(), "RIHS01_00");
    put(&other_hash, good.clone(), Some(attachment.to_vec()));
    put(&key, good.clone(), Some(attachment.to_vec()));
    assert!(eventually(|| sub.stats().received >= before.received + 6));
    let stats = sub.stats();
    assert_eq!(stats.missing_attachment, 1);
    assert_eq!(stats.bad_attachment, 1);
    assert_eq!(stats.malformed, 1);
    assert_eq!(stats.oversized, 1);
    assert_eq!(stats.wrong_type_hash, 1);
    assert_eq!(stats.delivered, before.delivered + 1);
}

#[test]
fn a_latched_map_reaches_a_subscriber_that_joins_later() {
    let (_router, options) = router_and_options();
    let server = Context::open(&options).unwrap();
    let node = server.node("/", "map_server").unwrap();
    let map_pub = node.publisher::<OccupancyGrid>("map", Qos::latched(1)).unwrap();
    let map = OccupancyGrid {
        header: Header::at(0.0, "map"),
        info: MapMetaData { resolution: 0.05, width: 3, height: 2, ..MapMetaData::default() },
        data: vec![0, 100, -1, 0, 0, 100],
    };
    map_pub.publish(&OccupancyGrid { data: vec![0; 6], ..map.clone() }).unwrap();
    map_pub.publish(&map).unwrap();
    let late = Context::open(&options).unwrap();
    let late_node = late.node("/", "late").unwrap();
    let sub = late_node.subscription::<OccupancyGrid>("/map", Qos::latched(1)).unwrap();
    let got = sub.recv_timeout(WAIT).expect("the cached map arrives");
    assert_eq!(got.message, map, "only the newest map is kept (depth 1)");
    assert_eq!(got.attachment.sequence, 2);
}

#[test]
fn a_robot_that_never_answers_is_a_clear_timeout() {
    let (_router, options) = router_and_options();
    let context = Context::open(&options).unwrap();
    let mut robot_options = ferrobot_ros::RosRobotOptions::new("ghost", "/ghost");
    robot_options.connect_timeout = Duration::from_millis(300);
    let err = ferrobot_ros::RosRobot::connect(
        &context,
        robot_options,
        ferrobot_core::scene::SceneData::empty(
            ferrobot_core::shape::Vec2::new(0.0, 0.0),
            ferrobot_core::shape::Vec2::new(1.0, 1.0),
        ),
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "timed out after 0.3 s waiting for odometry on /ghost/odom (is the robot running, and connected to the same Zenoh router?)"
    );
}

#[test]
fn a_robot_node_and_a_ros_robot_drive_each_other_and_the_lost_robot_is_an_error() {
    use ferrobot_core::robot::Robot as _;
    let (_router, options) = router_and_options();
    let sim_side = Context::open(&options).unwrap();
    let robot_node =
        ferrobot_ros::RobotNode::new(&sim_side, "burger", "/burger", ferrobot_ros::Frames::with_prefix("burger"))
            .unwrap();
    let state = ferrobot_ros::RobotState {
        time_s: 0.0,
        pose: ferrobot_core::Pose2::new(1.0, 2.0, 0.5),
        odometry: ferrobot_core::Pose2::new(0.0, 0.0, 0.0),
        velocity: ferrobot_core::Command::STOP,
    };
    // Publish odometry until the task side has connected.
    let publishing = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
    let flag = publishing.clone();
    let node = std::sync::Arc::new(robot_node);
    let publisher = node.clone();
    let feeder = std::thread::spawn(move || {
        while flag.load(std::sync::atomic::Ordering::Relaxed) {
            publisher.publish_state(&state).unwrap();
            std::thread::sleep(Duration::from_millis(20));
        }
    });
    let task_side = Context::open(&options).unwrap();
    let mut robot = ferrobot_ros::RosRobot::connect(
        &task_side,
        ferrobot_ros::RosRobotOptions::new("burger", "/burger"),
        ferrobot_core::scene::SceneData::empty(
            ferrobot_core::shape::Vec2::new(0.0, 0.0),
            ferrobot_core::shape::Vec2::new(4.0, 4.0),
        ),
    )
    .unwrap();
    robot.step().unwrap();
    // map → odom (the drift) composed with the odometry gives the true pose.
    let pose = robot.pose();
    assert!((pose.x - 1.0).abs() < 1e-9 && (pose.y - 2.0).abs() < 1e-9 && (pose.theta - 0.5).abs() < 1e-9, "{pose:?}");
    robot.drive().unwrap().send_command(&ferrobot_core::Command::new(0.1, 0.2)).unwrap();
    robot.step().unwrap();
    assert!(eventually(|| node.take_cmd_vel().is_some_and(|(c, _)| (c.vx, c.omega) == (0.1, 0.2))));
    publishing.store(false, std::sync::atomic::Ordering::Relaxed);
    feeder.join().unwrap();
    let mut error = None;
    let start = std::time::Instant::now();
    while start.elapsed() < Duration::from_secs(3) {
        if let Err(e) = robot.step() {
            error = Some(e.to_string());
            break;
        }
    }
    let error = error.expect("a silent robot is an error within 3 s");
    assert!(error.contains("robot `burger` over ROS 2: no odometry on /burger/odom for 1."), "{error}");
}
