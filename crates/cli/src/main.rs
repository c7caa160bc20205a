//! `ferrobot`: the command line for every ferrobot capability.
//!
//! Shape: `ferrobot <area> <verb>`. Every command that computes a figure takes `--json` and then
//! prints exactly one JSON object on stdout; progress and logs go to stderr. Bad input exits with
//! code 2 and one clear error line.

/// `println!` for results: a closed pipe (`ferrobot … --json | head`) ends the program quietly
/// instead of panicking, and any other write failure is one error line with exit code 2.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::output::write_stdout_line(format_args!($($arg)*))
    };
}

mod arm;
mod arm_world;
mod bench;
mod books;
mod bt;
#[cfg(feature = "server")]
mod client;
mod demo;
#[cfg(feature = "ros")]
mod fleet;
#[cfg(feature = "ros")]
mod fleet_carry;
#[cfg(feature = "ros")]
mod fleet_formation;
mod gesture;
mod kin;
mod map;
mod ml;
mod output;
mod perceive;
mod plan;
mod replay;
mod rl;
#[cfg(feature = "ros")]
mod ros;
#[cfg(feature = "ros")]
mod ros_bench;
#[cfg(feature = "server")]
mod serve;
#[cfg(all(feature = "server", feature = "ros"))]
mod serve_fleet;
mod sim;
mod spec;
mod suggest;
mod swarm;
mod task;
mod voice;
// (module list: add `mod <area>;` above this line)

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

/// ferrobot: an autonomy stack for robots.
#[derive(Parser, Debug)]
#[command(name = "ferrobot", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Inspect and draw maps (MovingAI, ROS map_server, PNG, ASCII).
    #[command(subcommand)]
    Map(map::MapCommand),
    /// Plan paths: grid search over MovingAI scenarios.
    #[command(subcommand)]
    Plan(plan::PlanCommand),
    /// Benchmarks against the baselines users would otherwise pick; `ferrobot bench` lists them all.
    Bench(bench::BenchArgs),
    /// Demonstrations that produce a picture.
    #[command(subcommand)]
    Demo(demo::DemoCommand),
    /// Reinforcement learning: Gymnasium-exact envs, training, evaluation, throughput.
    #[command(subcommand)]
    Rl(rl::RlCommand),
    /// Kinematics: FK/IK of URDF arms (closed form for UR-style), C-space maps, accuracy checks.
    #[command(subcommand)]
    Kin(kin::KinCommand),
    /// Behavior trees: check and run BT.CPP v4 / Nav2 XML, benchmark against py_trees.
    #[command(subcommand)]
    Bt(bt::BtCommand),
    /// The 2-D robot simulator: run YAML scenarios, render GIFs, measure throughput.
    #[command(subcommand)]
    Sim(sim::SimCommand),
    /// Swarms and robot teams: ORCA, formations with a leader, flocking, multi-agent path finding.
    #[command(subcommand)]
    Swarm(swarm::SwarmCommand),
    /// Perception: colour-and-shape object detection in images, scored on simulator scenes.
    #[command(subcommand)]
    Perceive(perceive::PerceiveCommand),
    /// Plain-language tasks: parse English commands, run them as behavior trees in the
    /// simulator under a safety monitor, talk to the robot, benchmark instruction lists.
    #[command(subcommand)]
    Task(task::TaskCommand),
    /// Classic ML: terrain classification (random forest) and telemetry anomaly detection.
    #[command(subcommand)]
    Ml(ml::MlCommand),
    /// Serve the dashboard and the task API, running tasks in the simulator (SQLite or PostgreSQL).
    #[cfg(feature = "server")]
    Serve(serve::ServeCommand),
    /// Talk to a running `ferrobot serve`: submit tasks, load it (`bench server`).
    #[cfg(feature = "server")]
    #[command(subcommand)]
    Client(client::ClientCommand),
    /// ROS 2 over Zenoh, as rmw_zenoh puts it on the wire: a router, the graph, the benchmark.
    #[cfg(feature = "ros")]
    #[command(subcommand)]
    Ros(ros::RosCommand),
    /// A fleet across processes on ROS 2 / Zenoh: one process per robot agent, tasks dispatched
    /// by cost, a robot that dies noticed and its task handed on.
    #[cfg(feature = "ros")]
    #[command(subcommand)]
    Fleet(fleet_carry::FleetCommands),
    /// The arm's sensors: calibrate the wrist camera, its hand-eye transform and the F/T sensor.
    #[command(subcommand)]
    Arm(arm::ArmCommand),
    /// Task recordings (MCAP): summarize one, play it back at N×, or re-run its task and check
    /// that it records the same bytes (`--check`).
    Replay(replay::ReplayCommand),
    /// The AI System Planner's specs: check one against this build, export it (DOCX, XLSX, PDF,
    /// YAML, JSON), and run what it names.
    #[command(subcommand)]
    Spec(spec::SpecCommand),
    /// Speech: say a sentence with espeak-ng, recognize a recording or the microphone with
    /// PocketSphinx, and the speech benchmark (`ferrobot bench speech`).
    #[command(subcommand)]
    Voice(voice::VoiceCommand),
    /// The library of books: search the catalogue by meaning, check and export catalogues, and
    /// the search benchmark (`ferrobot bench book-search`).
    #[command(subcommand)]
    Books(books::BooksCommand),
    // (command list: add variants above this line)
}

fn main() {
    let mut args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    // Benchmarks owned by an area are reachable both as `ferrobot <area> bench` and as
    // `ferrobot bench <name>` (the names the issues and the README use).
    if args.len() >= 3
        && args[1] == "bench"
        && let Some(area) = bench::area_of(&args[2].to_string_lossy())
    {
        args[1] = area.into();
        args[2] = "bench".into();
    }
    // `ferrobot bench --help` shows the whole catalogue, not only the subcommands `bench` owns.
    let matches = Cli::command()
        .mut_subcommand("bench", |bench| bench.after_help(bench::catalogue_text()))
        .get_matches_from(args);
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(cli) => cli,
        Err(error) => error.exit(),
    };
    let result = match cli.command {
        Command::Map(command) => map::run(command),
        Command::Plan(command) => plan::run(command),
        Command::Bench(args) => bench::run(args),
        Command::Demo(command) => demo::run(command),
        Command::Rl(command) => rl::run(command),
        Command::Kin(command) => kin::run(command),
        Command::Bt(command) => bt::run(command),
        Command::Sim(command) => sim::run(command),
        Command::Swarm(command) => swarm::run(command),
        Command::Perceive(command) => perceive::run(command),
        Command::Task(command) => task::run(command),
        Command::Ml(command) => ml::run(command),
        #[cfg(feature = "server")]
        Command::Serve(command) => serve::run(command),
        #[cfg(feature = "server")]
        Command::Client(command) => client::run(command),
        #[cfg(feature = "ros")]
        Command::Ros(command) => ros::run(command),
        #[cfg(feature = "ros")]
        Command::Fleet(command) => fleet_carry::run(command),
        Command::Arm(command) => arm::run(command),
        Command::Replay(command) => replay::run(command),
        Command::Spec(command) => spec::run(command),
        Command::Voice(command) => voice::run(command),
        Command::Books(command) => books::run(command),
        // (dispatch: add arms above this line)
    };
    if let Err(error) = result {
        eprintln!("error: {}", one_line(&error));
        std::process::exit(2);
    }
}

/// One line, the whole cause chain: the user sees what and where without a backtrace. A cause
/// the message already ends with is not repeated (errors that print their source, such as
/// "x.yaml: stream did not contain valid UTF-8", would otherwise say it twice), and line breaks
/// inside a cause become one space.
fn one_line(error: &anyhow::Error) -> String {
    let mut line = error.to_string();
    for cause in error.chain().skip(1) {
        let cause = cause.to_string();
        if !line.ends_with(&cause) {
            line.push_str(": ");
            line.push_str(&cause);
        }
    }
    line.lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join(" ")
}
