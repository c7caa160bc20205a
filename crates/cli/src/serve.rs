//! `ferrobot serve`: the task server with its dashboard, API and durable queue.

use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::Context;
use ferrobot_server::{InterruptPolicy, ReadAccess, ServeOptions, ServerConfig, serve_blocking};

/// Serve the dashboard and the task API (`/api/v1`), running tasks in the simulator.
#[derive(clap::Args, Debug)]
pub struct ServeCommand {
    /// Address to listen on (loopback by default; port 0 picks a free port). Off loopback, reads
    /// (tasks, world, WebSocket) need the token as POSTs do, unless --public-read.
    #[arg(long, default_value = "127.0.0.1:8080")]
    addr: SocketAddr,
    /// Database URL: `sqlite://FILE` (created if absent, unless `?mode=ro` or `?mode=rw`) or `postgres://user:pass@host/db`.
    #[arg(long, default_value = "sqlite://ferrobot.db")]
    db: String,
    /// Scenario YAML for the world (default: the simulator's built-in default world,
    /// crates/sim/worlds/home.yaml); `bookshelf` is the 3-D arm world (a UR5 at a table and a
    /// bookcase, shown in 3-D on the dashboard).
    #[arg(long)]
    world: Option<PathBuf>,
    /// Seed of the world.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Bearer token for POSTs (else FERROBOT_TOKEN, else one generated on first start and stored in the database).
    #[arg(long)]
    token: Option<String>,
    /// Simulated seconds per wall-clock second while a task runs.
    #[arg(long, default_value_t = 4.0)]
    speed: f64,
    /// Allow browser calls from this origin (CORS is off by default).
    #[arg(long)]
    cors: Option<String>,
    /// Tasks left running by a previous process: `requeue` (mark interrupted, queue a copy) or `fail` (mark interrupted only).
    #[arg(long, default_value = "requeue", value_parser = ["requeue", "fail"])]
    on_interrupt: String,
    /// Largest request body (bytes).
    #[arg(long, default_value_t = 64 * 1024)]
    body_limit: usize,
    /// Let anyone who can reach the server read tasks, world and the WebSocket without the token
    /// (on a loopback address reads are open anyway).
    #[arg(long)]
    public_read: bool,
    /// The robot tasks run on: `sim` (the simulator, in this process), `arm` (the 3-D arm
    /// world: a UR5 with a gripper at a table and a bookcase, rapier physics; --world an arm
    /// world YAML, default the bundled bookshelf) or `ros2:NAMESPACE`, a
    /// robot reached over ROS 2 through Zenoh whose topics (`cmd_vel`, `odom`, `tf`, `scan`,
    /// `map`) live under NAMESPACE (`ros2:/` for a lone TurtleBot3, `ros2:burger` for
    /// `/burger/…`). With ros2, --world names the places and things the robot knows of.
    #[arg(long, default_value = "sim", value_name = "ROBOT")]
    robot: String,
    /// Record each task the server runs as an MCAP file (`DIR/task-<id>.mcap`, ROS 2 channels;
    /// GET /api/v1/tasks/{id}/recording downloads it). Default: `recordings/` beside the SQLite
    /// file (none for `sqlite::memory:`; `recordings/` here for PostgreSQL). `off` records nothing.
    #[arg(long, value_name = "DIR|off")]
    record: Option<PathBuf>,
    /// Recordings kept; the oldest tasks' are deleted first.
    #[arg(long, default_value_t = ferrobot_server::RecordingConfig::DEFAULT_KEEP, value_name = "N")]
    record_keep: usize,
    /// Run the tasks on a fleet of N robots instead of one: a world process and one agent
    /// process per robot (ROS 2 over Zenoh, as `fleet run` starts them); queued tasks are
    /// dispatched by cost (Hungarian), several at once, and the dashboard shows every robot
    /// with its task and its plan. The fleet runs in real time (--speed does not apply) and is
    /// not recorded (--record does not apply).
    #[arg(long, value_name = "N")]
    fleet: Option<usize>,
    /// Also stream the robot live over the Foxglove WebSocket protocol on this address (e.g.
    /// 127.0.0.1:8765; open it in Foxglove or Lichtblick): tf, odometry, scans, the map, planned
    /// paths, and the task layer's status, behavior-tree transitions, safety interventions and
    /// events, as each task's recording has them. With --fleet, the world process streams
    /// every robot.
    #[arg(long, value_name = "ADDR")]
    foxglove: Option<SocketAddr>,
    /// With --fleet: write each fleet process's log (stderr) into this directory.
    #[arg(long, value_name = "DIR")]
    logs: Option<PathBuf>,
    #[cfg(feature = "ros")]
    #[command(flatten)]
    zenoh: crate::ros::ZenohArgs,
}

/// Runs `ferrobot serve` until Ctrl-C.
pub fn run(mut command: ServeCommand) -> anyhow::Result<()> {
    // `--world bookshelf` (with no such file here) is the bundled arm world: the arm is the robot.
    if command.world.as_deref().is_some_and(|w| w.as_os_str() == "bookshelf" && !w.exists()) {
        command.world = None;
        if command.robot == "sim" {
            command.robot = "arm".into();
        }
        anyhow::ensure!(
            command.robot == "arm",
            "--world bookshelf is the 3-D arm world: it goes with --robot arm (or leave --robot out)"
        );
    }
    anyhow::ensure!(command.record_keep >= 1, "--record-keep must be at least 1 (use --record off to record nothing)");
    let recordings = match &command.record {
        Some(dir) if dir.as_os_str() == "off" => None,
        Some(dir) => Some(dir.clone()),
        None => ferrobot_server::RecordingConfig::default_dir(&command.db),
    };
    let world_yaml = match &command.world {
        Some(path) => Some(std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?),
        None => None,
    };
    let recordings = recordings.map(|dir| ferrobot_server::RecordingConfig {
        dir,
        keep: command.record_keep,
        world: command.world.as_ref().map(|p| p.display().to_string()).unwrap_or_default(),
        world_yaml,
        seed: command.seed,
    });
    let token = command.token.or_else(|| std::env::var("FERROBOT_TOKEN").ok().filter(|t| !t.is_empty()));
    let options = ServeOptions {
        addr: command.addr,
        config: ServerConfig {
            database_url: command.db,
            token,
            speed: command.speed,
            cors_origin: command.cors,
            on_interrupt: if command.on_interrupt == "fail" { InterruptPolicy::Fail } else { InterruptPolicy::Requeue },
            body_limit: command.body_limit,
            read_access: ReadAccess::for_address(command.addr, command.public_read),
            recordings,
            foxglove: command.foxglove,
            alerts: ferrobot_server::AlertThresholds::default(),
        },
    };
    anyhow::ensure!(command.logs.is_none() || command.fleet.is_some(), "--logs goes with --fleet N");
    if let Some(address) = command.foxglove {
        eprintln!("ferrobot serve: Foxglove WebSocket on ws://{address} (open it in Foxglove or Lichtblick)");
    }
    if let Some(robots) = command.fleet {
        anyhow::ensure!(robots >= 1, "--fleet {robots}: a fleet needs at least one robot");
        anyhow::ensure!(
            command.robot == "sim",
            "--fleet and --robot {}: a fleet's robots are its own processes (leave --robot out)",
            command.robot
        );
        #[cfg(feature = "ros")]
        {
            let mut options = options;
            // A fleet's tasks run on robots in other processes: there is no robot here to record.
            options.config.recordings = None;
            // The fleet's robots are in the world process: it streams them.
            options.config.foxglove = None;
            let args = crate::fleet::FleetWorldArgs::new(command.world, robots, command.seed, command.foxglove);
            let logs = command.logs;
            // Check the world here, where the error reaches the user as one line.
            args.world()?;
            let fleet: ferrobot_server::FleetFactory = Box::new(move || {
                crate::serve_fleet::ServeFleet::start(args, ferrobot_fleet::Policy::Hungarian, logs)
                    .map(|f| Box::new(f) as Box<dyn ferrobot_server::Fleet>)
                    .map_err(|e| format!("{e:#}"))
            });
            return ferrobot_server::serve_blocking_fleet(options, fleet).context("ferrobot serve --fleet");
        }
        #[cfg(not(feature = "ros"))]
        anyhow::bail!("--fleet {robots}: this ferrobot was built without the `ros` feature");
    }
    let (world, seed) = (command.world, command.seed);
    if let Some(namespace) = command.robot.strip_prefix("ros2:") {
        #[cfg(feature = "ros")]
        {
            let robot = crate::ros::ros_robot_factory(namespace, &command.zenoh, world, seed)?;
            return serve_blocking(options, robot).context("ferrobot serve");
        }
        #[cfg(not(feature = "ros"))]
        anyhow::bail!("--robot ros2:{namespace}: this ferrobot was built without the `ros` feature");
    }
    if command.robot == "arm" {
        // Check the world here, where the error reaches the user as one line.
        crate::arm_world::load(world.as_deref(), seed)?;
        let robot: ferrobot_server::RobotFactory = Box::new(move || {
            let world = crate::arm_world::load(world.as_deref(), seed).map_err(|e| format!("{e:#}"))?;
            let robot = ferrobot_sim3d::ArmRobot::new(world).map_err(|e| e.to_string())?;
            Ok(Box::new(robot) as Box<dyn ferrobot_core::robot::Robot>)
        });
        return serve_blocking(options, robot).context("ferrobot serve --robot arm");
    }
    anyhow::ensure!(
        command.robot == "sim",
        "--robot `{}`: expected `sim`, `arm` or `ros2:NAMESPACE` (e.g. `ros2:/` or `ros2:burger`)",
        command.robot
    );
    // The server drives whatever robot it is handed; `ferrobot serve` hands it the simulator's.
    let robot: ferrobot_server::RobotFactory = Box::new(move || {
        let world = match world {
            Some(path) => ferrobot_sim::load_world(&path, seed),
            None => ferrobot_sim::home_world(seed),
        }
        .map_err(|e| e.to_string())?;
        let robot = ferrobot_sim::SimulatedRobot::new(world, 0).map_err(|e| e.to_string())?;
        Ok(Box::new(robot) as Box<dyn ferrobot_core::robot::Robot>)
    });
    serve_blocking(options, robot).context("ferrobot serve")
}
