//! `ferrobot ros …` and `ferrobot sim ros`: ROS 2 on the wire through Zenoh (rmw_zenoh's
//! layout), a router, the graph as `ros2 node list`/`ros2 topic list` show it, simulated robots
//! as ROS 2 nodes, and the wire's benchmark.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use clap::{Args, Subcommand};
use ferrobot_ros::wire::EntityKind;
use ferrobot_ros::{Context, ContextOptions, Frames, RobotNode, RobotState, Router};
use ferrobot_task::RobotState as SafetyState;
use ferrobot_task::{EStop, SafetyLimits, SafetyMonitor};
use serde::Serialize;

use crate::output::emit;

/// Where the ROS 2 network is.
#[derive(Args, Debug, Clone)]
pub struct ZenohArgs {
    /// Zenoh endpoint(s) to connect to: the router rmw_zenoh uses (repeatable).
    #[arg(long = "connect", value_name = "ENDPOINT", default_value = ferrobot_ros::wire::DEFAULT_ROUTER_ENDPOINT)]
    pub connect: Vec<String>,
    /// ROS domain id (else ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    pub domain: Option<u32>,
    /// A standard Zenoh JSON5 configuration file (TLS, user/password, ACL); replaces --connect.
    #[arg(long = "zenoh-config", value_name = "FILE")]
    pub zenoh_config: Option<PathBuf>,
}

impl ZenohArgs {
    /// The context options these flags say.
    pub fn options(&self) -> ContextOptions {
        let defaults = ContextOptions::default();
        ContextOptions {
            domain: self.domain.unwrap_or(defaults.domain),
            connect: self.connect.clone(),
            listen: defaults.listen,
            config_file: self.zenoh_config.clone(),
            client: false,
        }
    }

    /// Opens a session, with the endpoint in the error.
    pub fn open(&self) -> anyhow::Result<Context> {
        Context::open(&self.options())
            .with_context(|| format!("opening a Zenoh session to {}", self.connect.join(", ")))
    }
}

/// ROS 2 commands.
#[derive(Subcommand, Debug)]
pub enum RosCommand {
    /// Run a Zenoh router for rmw_zenoh nodes (what `ros2 run rmw_zenoh_cpp rmw_zenohd` runs),
    /// until Ctrl-C.
    Router {
        /// Endpoint(s) to listen on (loopback only by default).
        #[arg(long = "listen", value_name = "ENDPOINT", default_value = "tcp/127.0.0.1:7447")]
        listen: Vec<String>,
        /// A standard Zenoh JSON5 configuration file (TLS, user/password, ACL); replaces --listen.
        #[arg(long = "zenoh-config", value_name = "FILE")]
        zenoh_config: Option<PathBuf>,
    },
    /// The ROS 2 graph from the liveliness tokens: nodes and topics, as `ros2 node list` and
    /// `ros2 topic list -t` show them.
    Graph {
        #[command(flatten)]
        zenoh: ZenohArgs,
        /// Give up waiting for answers after this many seconds.
        #[arg(long, default_value_t = 1.0)]
        timeout: f64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// The wire's benchmark: 10 robots' scans, odometry and tf through a router (lost messages,
    /// latency percentiles), and Twist throughput against raw Zenoh put/subscribe.
    Bench(crate::ros_bench::RosBenchArgs),
}

/// Runs a `ferrobot ros` command.
pub fn run(command: RosCommand) -> anyhow::Result<()> {
    match command {
        RosCommand::Router { listen, zenoh_config } => {
            let router = Router::start(&listen, zenoh_config.as_deref()).context("starting the Zenoh router")?;
            eprintln!(
                "ferrobot ros router: Zenoh router {} listening on {} (Ctrl-C stops it)",
                router.zid(),
                if zenoh_config.is_some() { "the config file's endpoints".to_string() } else { listen.join(", ") }
            );
            loop {
                std::thread::park();
            }
        }
        RosCommand::Graph { zenoh, timeout, json } => graph(&zenoh, timeout, json),
        RosCommand::Bench(args) => crate::ros_bench::run(args),
    }
}

#[derive(Serialize)]
struct GraphReport {
    nodes: Vec<String>,
    topics: Vec<TopicReport>,
}

#[derive(Serialize)]
struct TopicReport {
    name: String,
    #[serde(rename = "type")]
    type_name: String,
    publishers: usize,
    subscribers: usize,
}

fn graph(zenoh: &ZenohArgs, timeout: f64, json: bool) -> anyhow::Result<()> {
    anyhow::ensure!(timeout.is_finite() && timeout > 0.0, "--timeout must be positive, got {timeout}");
    let context = zenoh.open()?;
    // Discovery needs a moment after the session opens.
    std::thread::sleep(Duration::from_millis(300));
    let entities = context.graph(Duration::from_secs_f64(timeout))?;
    let mut nodes: Vec<String> = entities
        .iter()
        .filter(|e| e.kind == EntityKind::Node && e.zid != context.zid())
        .map(|e| e.node_fqn())
        .collect();
    nodes.sort();
    nodes.dedup();
    let mut topics: std::collections::BTreeMap<(String, String), (usize, usize)> = Default::default();
    for e in &entities {
        if let (Some((topic, ..)), Some(ty)) = (&e.topic, e.ros_type_name()) {
            let entry = topics.entry((topic.clone(), ty)).or_default();
            match e.kind {
                EntityKind::Publisher => entry.0 += 1,
                EntityKind::Subscription => entry.1 += 1,
                _ => {}
            }
        }
    }
    let report = GraphReport {
        nodes,
        topics: topics
            .into_iter()
            .map(|((name, type_name), (publishers, subscribers))| TopicReport {
                name,
                type_name,
                publishers,
                subscribers,
            })
            .collect(),
    };
    if json {
        return emit(true, &report);
    }
    let r = &report;
    {
        let mut text = String::from("nodes:\n");
        for n in &r.nodes {
            text.push_str(&format!("  {n}\n"));
        }
        text.push_str("topics:\n");
        for t in &r.topics {
            text.push_str(&format!("  {} [{}] ({} pub, {} sub)\n", t.name, t.type_name, t.publishers, t.subscribers));
        }
        outln!("{}", text.trim_end());
    }
    Ok(())
}

/// `ferrobot sim ros`: the world's robots as ROS 2 nodes.
#[derive(Args, Debug)]
pub struct SimRosArgs {
    /// Scenario YAML (default: the built-in home world with the robot `burger`).
    #[arg(long)]
    world: Option<PathBuf>,
    /// Seed of the world.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Exactly this many robots, named robot_0 …: the world's own first, then copies of its
    /// first robot on free floor (seeded), as `ferrobot fleet run` starts its world.
    #[arg(long)]
    robots: Option<usize>,
    /// Simulated seconds per wall-clock second.
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// Stop after this many simulated seconds (default: run until killed).
    #[arg(long)]
    duration: Option<f64>,
    /// Put every robot's topics under `/<name>` even when the world has one robot.
    #[arg(long)]
    namespaced: bool,
    /// Also run a Zenoh router in this process, listening on the first --connect endpoint (for
    /// a machine with no `zenohd`/`ferrobot ros router` running).
    #[arg(long)]
    with_router: bool,
    /// A `cmd_vel` older than this is dropped and the robot stops (s), as a teleop watchdog does.
    #[arg(long, default_value_t = 0.5)]
    cmd_timeout: f64,
    #[command(flatten)]
    zenoh: ZenohArgs,
    /// Also stream every robot's topics live over the Foxglove WebSocket protocol on this
    /// address (e.g. 127.0.0.1:8765; open it in Foxglove or Lichtblick).
    #[arg(long, value_name = "ADDR")]
    foxglove: Option<std::net::SocketAddr>,
    /// At the end (with --duration), print one JSON object: poses, odometry and the last scan
    /// published, counts.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct SimRosReport {
    steps: u64,
    sim_time_s: f64,
    trajectory_hash: String,
    robots: Vec<SimRosRobot>,
}

#[derive(Serialize)]
struct SimRosRobot {
    name: String,
    node: String,
    topic_namespace: String,
    pose: [f64; 3],
    /// The last odometry published: `[x, y, yaw]` in the odom frame, and its stamp.
    odometry: [f64; 3],
    odometry_stamp_s: f64,
    /// The last scan published: its stamp and ranges (m, `null` = no return).
    scan_stamp_s: Option<f64>,
    scan_ranges_m: Vec<Option<f32>>,
    cmd_vel_received: u64,
    cmd_vel_dropped: u64,
    safety_interventions: u64,
    published_scans: u64,
    published_odometry: u64,
}

/// Streams robot `i`'s state at this step to Foxglove under its topic namespace (messages are
/// built only for channels someone subscribes to).
#[allow(clippy::too_many_arguments)]
fn live(
    fox: &ferrobot_ros::FoxgloveServer,
    namespace: &str,
    frames: &Frames,
    world: &ferrobot_sim::World,
    i: usize,
    step: u64,
    scan_every: u64,
    image_every: u64,
    step_s: f64,
    grid: &ferrobot_ros::msgs::nav_msgs::OccupancyGrid,
) -> anyhow::Result<()> {
    let topic = |t: &str| if namespace == "/" { format!("/{t}") } else { format!("{namespace}/{t}") };
    let now = ferrobot_ros::wire::system_time_ns().max(0) as u64;
    let robot = &world.robots[i];
    let state =
        RobotState { time_s: world.time_s(), pose: robot.pose, odometry: robot.odometry, velocity: robot.velocity };
    let (odom_topic, tf_topic, scan_topic, map_topic) = (topic("odom"), topic("tf"), topic("scan"), topic("map"));
    fox.log(&odom_topic, &ferrobot_ros::bridge::odometry_message(&state, frames), now)?;
    // Foxglove has no tf_static: the LiDAR's mount rides along on tf.
    let mut tf = ferrobot_ros::bridge::tf_message(&state, frames);
    tf.transforms.push(ferrobot_ros::bridge::transform_stamped(
        state.time_s,
        &frames.base,
        &frames.laser,
        ferrobot_core::Pose2::default(),
    ));
    fox.log(&tf_topic, &tf, now)?;
    if step % scan_every == 0
        && let Some(scan) = world.laser_scan(i)
    {
        fox.log(
            &scan_topic,
            &ferrobot_ros::bridge::scan_message(&scan, &frames.laser, scan_every as f64 * step_s),
            now,
        )?;
    }
    // Foxglove has no latched topics: the map again every 2 s (and at once for a new client).
    if step == 1 || step % ((2.0 / step_s).round() as u64).max(1) == 0 {
        fox.log(&map_topic, grid, now)?;
    }
    // The arm's joints every step, as the node publishes them.
    if let Some(arm) = &robot.arm {
        let joints_topic = topic("joint_states");
        if step == 1 {
            fox.advertise::<ferrobot_ros::msgs::sensor_msgs::JointState>(&joints_topic)?;
        }
        if fox.wanted(&joints_topic) {
            let joints = ferrobot_ros::msgs::sensor_msgs::JointState {
                header: ferrobot_ros::msgs::std_msgs::Header::at(state.time_s, &frames.base),
                name: vec!["shoulder_joint".into(), "elbow_joint".into(), "gripper_joint".into()],
                position: vec![arm.joints[0], arm.joints[1], arm.gripper_width_m],
                velocity: Vec::new(),
                effort: Vec::new(),
            };
            fox.log(&joints_topic, &joints, now)?;
        }
    }
    // Camera images at 5 Hz, rendered only while someone watches (a frame costs a render).
    if robot.spec.camera.is_some() {
        let image_topic = topic("camera/image_raw");
        if step == 1 {
            fox.advertise::<ferrobot_ros::msgs::sensor_msgs::Image>(&image_topic)?;
        }
        if step % image_every == 0
            && fox.wanted(&image_topic)
            && let Some(image) = ferrobot_sim::capture_camera(world, i)
        {
            fox.log(&image_topic, &ferrobot_ros::bridge::image_message(&image, &frames.camera), now)?;
        }
    }
    Ok(())
}

/// Carries out one manipulator command in the world with robot `robot`'s arm.
fn manipulate(
    world: &mut ferrobot_sim::World,
    robot: usize,
    command: Result<ferrobot_ros::manipulator::ManipulatorCommand, String>,
) -> ferrobot_ros::manipulator::ManipulatorResult {
    use ferrobot_ros::manipulator::{ManipulatorAction, ManipulatorResult};
    let command = match command {
        Ok(c) => c,
        Err(reason) => {
            return ManipulatorResult { id: 0, ok: false, error: Some(reason), ..ManipulatorResult::default() };
        }
    };
    let outcome = match &command.action {
        ManipulatorAction::Pick { object } => {
            world.object_index(object).and_then(|o| world.pick(robot, o)).map(|()| None)
        }
        ManipulatorAction::Place { at } => world.place(robot, ferrobot_sim::Vec2::new(at[0], at[1])),
    };
    let holding = world.robots[robot].arm.and_then(|a| a.held).map(|o| world.objects[o].name.clone());
    match outcome {
        Ok(bin) => ManipulatorResult {
            id: command.id,
            ok: true,
            holding,
            placed_in: bin.map(|b| world.bins[b].name.clone()),
            error: None,
            out_of_reach_m: None,
        },
        Err(e) => ManipulatorResult {
            id: command.id,
            ok: false,
            holding,
            placed_in: None,
            out_of_reach_m: match &e {
                ferrobot_sim::SimError::Grasp(ferrobot_sim::GraspFailure::OutOfReach { distance_m, .. }) => {
                    Some(*distance_m)
                }
                _ => None,
            },
            error: Some(e.to_string()),
        },
    }
}

/// The objects as robot `robot` sees them.
fn object_states(world: &ferrobot_sim::World, robot: usize) -> Vec<ferrobot_ros::manipulator::ObjectState> {
    world
        .objects
        .iter()
        .map(|o| ferrobot_ros::manipulator::ObjectState {
            name: o.name.clone(),
            pose: [o.pose.x, o.pose.y, o.pose.theta],
            held: o.held_by == Some(robot),
        })
        .collect()
}

/// Runs the world with every robot on ROS 2.
pub fn sim_ros(args: SimRosArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.speed.is_finite() && args.speed > 0.0, "--speed must be positive, got {}", args.speed);
    if let Some(d) = args.duration {
        anyhow::ensure!(d.is_finite() && d >= 0.0, "--duration must be a number of seconds ≥ 0, got {d}");
    }
    let mut world = match (&args.world, args.robots) {
        (Some(path), None) => ferrobot_sim::load_world(path, args.seed)?,
        (None, None) => ferrobot_sim::home_world(args.seed)?,
        (path, Some(count)) => {
            let scenario = match path {
                Some(path) => ferrobot_sim::load_scenario(path)?,
                None => ferrobot_sim::parse_scenario(
                    ferrobot_sim::HOME_WORLD_YAML,
                    std::path::Path::new("worlds/home.yaml"),
                )?,
            };
            let scenario = ferrobot_fleet::world::with_robots(scenario, count, args.seed)?;
            ferrobot_sim::World::new(scenario, args.seed)?
        }
    };
    let _router = if args.with_router {
        let endpoint = args.zenoh.connect.first().cloned().unwrap_or_default();
        Some(Router::start(std::slice::from_ref(&endpoint), None).context("starting the in-process router")?)
    } else {
        None
    };
    let context = args.zenoh.open()?;
    let count = world.robots.len();
    anyhow::ensure!(count > 0, "the world has no robot to put on ROS 2");
    let namespaced = args.namespaced || count > 1;
    let mut nodes = Vec::with_capacity(count);
    let mut names = Vec::with_capacity(count);
    for (i, robot) in world.robots.iter().enumerate() {
        let name = if robot.spec.name.is_empty() { format!("robot_{i}") } else { robot.spec.name.clone() };
        ferrobot_ros::wire::validate_node_name(&name).with_context(|| format!("robot {i}'s name as a ROS 2 node"))?;
        let (namespace, prefix) =
            if namespaced { (format!("/{name}"), name.clone()) } else { ("/".to_string(), String::new()) };
        nodes.push((RobotNode::new(&context, &name, &namespace, Frames::with_prefix(&prefix))?, namespace));
        names.push(name);
    }
    let grid = ferrobot_ros::bridge::scene_occupancy(&world, 0.05, 0.0);
    for (node, _) in &nodes {
        node.publish_map(&grid)?;
    }
    let foxglove = match args.foxglove {
        Some(addr) => {
            let server = ferrobot_ros::FoxgloveServer::start(addr, "ferrobot sim ros")?;
            eprintln!("ferrobot sim ros: Foxglove WebSocket on ws://{}:{}", addr.ip(), server.port());
            Some(server)
        }
        None => None,
    };
    let bounds = world.bounds;
    let mut monitors: Vec<SafetyMonitor> = world
        .robots
        .iter()
        .map(|r| {
            SafetyMonitor::new(
                SafetyLimits::for_robot([bounds.min.x, bounds.min.y], [bounds.max.x, bounds.max.y], r.spec.radius_m),
                EStop::default(),
            )
        })
        .collect();
    let step_s = world.step_s;
    // TurtleBot3's LDS-01 turns at 5 Hz and its odometry comes at the control rate: scans at 10 Hz
    // (every step when the step is longer), odometry and tf every step, images at 5 Hz.
    let scan_every = ((0.1 / step_s).round() as u64).max(1);
    let image_every = ((0.2 / step_s).round() as u64).max(1);
    let cmd_timeout_ns = (args.cmd_timeout * 1e9) as i64;
    let mut last_cmd: Vec<Option<(ferrobot_core::Command, i64)>> = vec![None; count];
    let mut received = vec![0u64; count];
    let mut interventions = vec![0u64; count];
    let mut scans = vec![0u64; count];
    let mut odoms = vec![0u64; count];
    let mut last_scan: Vec<Option<ferrobot_core::hardware::LaserScan>> = vec![None; count];
    let mut last_odom = vec![(ferrobot_core::Pose2::default(), 0.0); count];
    eprintln!(
        "ferrobot sim ros: {} as ROS 2 node{} {} on domain {} (Ctrl-C stops)",
        world.name,
        if count > 1 { "s" } else { "" },
        names.iter().map(|n| format!("/{n}")).collect::<Vec<_>>().join(", "),
        context.domain()
    );
    let start = Instant::now();
    let steps_total = args.duration.map(|d| (d / step_s).round() as u64);
    let mut step = 0u64;
    while steps_total.is_none_or(|total| step < total) {
        let now_ns = ferrobot_ros::wire::system_time_ns();
        for i in 0..count {
            let (node, _) = &nodes[i];
            if let Some(cmd) = node.take_cmd_vel() {
                received[i] += 1;
                last_cmd[i] = Some(cmd);
            }
            let requested = match last_cmd[i] {
                Some((command, at)) if now_ns - at <= cmd_timeout_ns => command,
                _ => ferrobot_core::Command::STOP,
            };
            let robot = &world.robots[i];
            let angle_min = robot.spec.lidar.as_ref().map_or(0.0, |l| l.angle_min_rad());
            let increment = robot.spec.lidar.as_ref().map_or(0.0, |l| l.angle_increment_rad());
            let state = SafetyState {
                pose: robot.pose,
                scan: &robot.scan,
                angle_min_rad: angle_min,
                angle_increment_rad: increment,
            };
            let (command, made) = monitors[i].filter(requested, &state, step_s);
            interventions[i] += made.len() as u64;
            world.set_command(i, command);
        }
        world.step();
        step += 1;
        let t = world.time_s();
        for i in 0..count {
            let (node, _) = &nodes[i];
            let robot = &world.robots[i];
            node.publish_state(&RobotState {
                time_s: t,
                pose: robot.pose,
                odometry: robot.odometry,
                velocity: robot.velocity,
            })?;
            odoms[i] += 1;
            last_odom[i] = (robot.odometry, t);
            if step % scan_every == 0
                && let Some(scan) = world.laser_scan(i)
            {
                node.publish_scan(&scan, scan_every as f64 * step_s)?;
                scans[i] += 1;
                last_scan[i] = Some(scan);
            }
            if let Some(arm) = &robot.arm {
                let joints = ["shoulder_joint".to_string(), "elbow_joint".to_string(), "gripper_joint".to_string()];
                node.publish_joints(t, &joints, &[arm.joints[0], arm.joints[1], arm.gripper_width_m])?;
            }
            if let Some(fox) = &foxglove {
                live(fox, &nodes[i].1, nodes[i].0.frames(), &world, i, step, scan_every, image_every, step_s, &grid)?;
            }
            let mut manipulated = false;
            for command in node.take_manipulator_commands() {
                let result = manipulate(&mut world, i, command);
                node.publish_manipulator_result(&result)?;
                manipulated = true;
            }
            if manipulated || step % image_every == 0 {
                node.publish_objects(&object_states(&world, i))?;
            }
            let robot = &world.robots[i];
            if step % image_every == 0
                && robot.spec.camera.is_some()
                && let Some(image) = ferrobot_sim::capture_camera(&world, i)
            {
                node.publish_image(&image)?;
            }
        }
        // Pace to the wall clock: simulated time / speed.
        let due = Duration::from_secs_f64(t / args.speed);
        if let Some(wait) = due.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
    }
    let report = SimRosReport {
        steps: step,
        sim_time_s: world.time_s(),
        trajectory_hash: format!("{:016x}", world.trajectory_hash()),
        robots: (0..count)
            .map(|i| {
                let r = &world.robots[i];
                let (node, namespace) = &nodes[i];
                let stats = node.cmd_vel_stats();
                SimRosRobot {
                    name: names[i].clone(),
                    node: node.node().fqn(),
                    topic_namespace: namespace.clone(),
                    pose: [r.pose.x, r.pose.y, r.pose.theta],
                    odometry: [last_odom[i].0.x, last_odom[i].0.y, last_odom[i].0.theta],
                    odometry_stamp_s: last_odom[i].1,
                    scan_stamp_s: last_scan[i].as_ref().map(|s| s.stamp_s),
                    scan_ranges_m: last_scan[i]
                        .as_ref()
                        .map(|s| {
                            ferrobot_ros::bridge::scan_message(s, "", 0.0)
                                .ranges
                                .iter()
                                .map(|&r| r.is_finite().then_some(r))
                                .collect()
                        })
                        .unwrap_or_default(),
                    cmd_vel_received: received[i],
                    cmd_vel_dropped: stats.dropped(),
                    safety_interventions: interventions[i],
                    published_scans: scans[i],
                    published_odometry: odoms[i],
                }
            })
            .collect(),
    };
    // Let the last samples leave before the session closes.
    std::thread::sleep(Duration::from_millis(200));
    if args.json {
        return emit(true, &report);
    }
    let r = &report;
    let text = r.robots
            .iter()
            .map(|x| {
                format!(
                    "{} at ({:.3}, {:.3}, {:.3}) after {:.2} s: {} scans and {} odometry published, {} cmd_vel received, {} safety interventions",
                    x.node, x.pose[0], x.pose[1], x.pose[2], r.sim_time_s, x.published_scans, x.published_odometry, x.cmd_vel_received, x.safety_interventions
                )
            })
            .collect::<Vec<_>>()
            .join("\n");
    outln!("{text}");
    Ok(())
}

#[cfg(feature = "server")]
/// The server's robot for `--robot ros2:NAMESPACE`: connects when the server's worker starts;
/// `world` (default: the home world) gives the places, bins and things the robot knows of.
pub fn ros_robot_factory(
    namespace: &str,
    zenoh: &ZenohArgs,
    world: Option<PathBuf>,
    seed: u64,
) -> anyhow::Result<ferrobot_server::RobotFactory> {
    let namespace =
        ferrobot_ros::wire::normalize_namespace(namespace).with_context(|| format!("--robot ros2:{namespace}"))?;
    let prior = match &world {
        Some(path) => ferrobot_sim::load_world(path, seed)?,
        None => ferrobot_sim::home_world(seed)?,
    };
    let name = match namespace.rsplit('/').next() {
        Some(last) if !last.is_empty() => last.to_string(),
        _ => prior
            .robots
            .first()
            .map(|r| r.spec.name.clone())
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| "robot".into()),
    };
    let scene = ferrobot_core::scene::SceneData {
        name: prior.name.clone(),
        bounds: prior.bounds,
        walls: true,
        map: prior.map.clone(),
        obstacles: prior.obstacles.clone(),
        objects: prior.objects.clone(),
        bins: prior.bins.clone(),
        line_graph: prior.line_graph.clone(),
        robots: Vec::new(),
    };
    let radius = prior.robots.first().map_or(0.105, |r| r.spec.radius_m);
    // The arm the robot has, from its description in the world file (its driver answers
    // `manipulator/command`).
    let manipulator = if prior.robots.first().is_some_and(|r| r.spec.arm.is_some()) {
        let mut robot = ferrobot_sim::SimulatedRobot::new(prior.clone(), 0)?;
        ferrobot_core::robot::Robot::manipulator(&mut robot).map(|m| m.spec())
    } else {
        None
    };
    let step_s = prior.step_s;
    let zenoh = zenoh.clone();
    eprintln!(
        "ferrobot serve: tasks run on `{name}` over ROS 2 (topics under {namespace}, Zenoh {})",
        zenoh.connect.join(", ")
    );
    Ok(Box::new(move || {
        let context = zenoh.open().map_err(|e| format!("{e:#}"))?;
        let mut options = ferrobot_ros::RosRobotOptions::new(&name, &namespace);
        options.radius_m = radius;
        options.step_s = step_s;
        options.manipulator = manipulator;
        let robot = ferrobot_ros::RosRobot::connect(&context, options, scene).map_err(|e| e.to_string())?;
        Ok(Box::new(robot) as Box<dyn ferrobot_core::robot::Robot>)
    }))
}
