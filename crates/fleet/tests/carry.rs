//! The carry world holds the beam on two robots' true poses: drive one end alone and the beam
//! falls, with the reason, over a real Zenoh router on loopback.

use std::time::{Duration, Instant};

use ferrobot_fleet::carry::{Beam, CARRY_WORLD_YAML, WorldOptions, run_carry_world};
use ferrobot_ros::msgs::geometry_msgs::{Twist, Vector3};
use ferrobot_ros::wire::Qos;
use ferrobot_ros::{Context, ContextOptions, Router};

#[test]
fn one_end_driven_alone_pulls_the_beam_off_and_the_world_says_why() {
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let _router = Router::start(std::slice::from_ref(&endpoint), None).unwrap();
    let options = ContextOptions { domain: 9, connect: vec![endpoint], client: true, ..ContextOptions::default() };
    let scenario = ferrobot_sim::parse_scenario(CARRY_WORLD_YAML, std::path::Path::new("worlds/carry.yaml")).unwrap();
    let world = ferrobot_sim::World::new(scenario, 0).unwrap();
    let world_context = Context::open(&options).unwrap();
    let world_thread = std::thread::spawn(move || {
        let options =
            WorldOptions { leader: 0, follower: 1, beam: Beam::LONG, cmd_timeout_s: 0.5, duration_s: Some(3.0) };
        run_carry_world(&world_context, world, options)
    });
    // robot_0 backs towards robot_1 at 0.2 m/s; robot_1 stands still.
    let teleop = Context::open(&options).unwrap();
    let node = teleop.node("/", "teleop").unwrap();
    let cmd_vel = node.publisher::<Twist>("/robot_0/cmd_vel", Qos::reliable(10)).unwrap();
    let back = Twist { linear: Vector3 { x: -0.2, ..Vector3::default() }, ..Twist::default() };
    let started = Instant::now();
    while started.elapsed() < Duration::from_millis(2500) {
        cmd_vel.publish(&back).unwrap();
        std::thread::sleep(Duration::from_millis(50));
    }
    let state = world_thread.join().unwrap().unwrap();
    assert!(!state.held, "{state:?}");
    let why = state.dropped.clone().unwrap();
    assert!(
        why.starts_with("the beam fell: its holding points are 1.4")
            && why.ends_with(" m apart (it needs 1.50 ± 0.05 m)"),
        "{why}"
    );
    // While it was held the ends stayed within the tolerance; now they are past it.
    assert!(state.max_spacing_error_m <= 0.05, "{state:?}");
    assert!(state.reading.spacing_error_m < -0.05, "{state:?}");
    assert_eq!(state.collisions, 0);
}
