//! The bodies of ferrobot's parser fuzz targets: each takes any bytes and must return (an error
//! is fine) without panicking, hanging or allocating beyond the limits the readers state.
//!
//! `cargo +nightly fuzz run NAME` (in `fuzz/`) drives them with libFuzzer; on stable,
//! `tests/mutants.rs` drives every one over seeded mutants of the shipped input files (bit
//! flips, truncations, huge numbers spliced into headers) and replays the inputs that once broke
//! a reader, kept in `tests/data/regressions/NAME/`.
//!
//! ```
//! // A MovingAI header that once made the reader reserve 32 GiB: now an error.
//! ferrobot_fuzz_targets::movingai_map(b"type octile\nheight 65536\nwidth 65536\nmap\n..\n");
//! ```
#![deny(missing_docs)]

use std::path::{Path, PathBuf};

/// A fuzz target: a name (its cargo-fuzz binary and its regression folder) and its body.
pub type Target = (&'static str, fn(&[u8]));

/// Every target, by name.
pub const TARGETS: &[Target] = &[
    ("movingai_map", movingai_map),
    ("movingai_scen", movingai_scen),
    ("ros_map_yaml", ros_map_yaml),
    ("ros_map_image", ros_map_image),
    ("png_map", png_map),
    ("graph_csv", graph_csv),
    ("graph_json", graph_json),
    ("ompl_grid", ompl_grid),
    ("omplapp_cfg", omplapp_cfg),
    ("omplapp_mesh", omplapp_mesh),
    ("bt_xml", bt_xml),
    ("urdf", urdf),
    ("kin_obstacles", kin_obstacles),
    ("safetensors", safetensors),
    ("scenario", scenario),
    ("swarm_points", swarm_points),
    ("task_command", task_command),
    ("task_instructions", task_instructions),
    ("ros_message", ros_message),
    ("hand_frame", hand_frame),
];

/// The small robot mesh the omplapp targets pair with the fuzzed file (omplapp's car2).
const CAR_DAE: &str = include_str!("../../../crates/plan/tests/data/omplapp/car2_planar_robot.dae");

/// A map_server image for the YAML target: 4 × 1 text PGM.
const SMALL_PGM: &str = "P2\n4 1\n255\n0 100 205 254\n";

/// An omplapp problem for the mesh target (the fuzzed mesh is the world).
const CFG: &str = "[problem]\nrobot = robot.dae\nworld = world.dae\nstart.x = 1\nstart.y = 2\nstart.theta = 0\n\
                   goal.x = 3\ngoal.y = 4\ngoal.theta = 0\nvolume.min.x = -5\nvolume.max.x = 5\n\
                   volume.min.y = -5\nvolume.max.y = 5\n";

/// A scratch folder for readers that take paths, one per process and thread so tests and
/// fuzzer workers never share files.
fn scratch() -> PathBuf {
    let thread = format!("{:?}", std::thread::current().id()).replace(|c: char| !c.is_ascii_alphanumeric(), "");
    let dir = std::env::temp_dir().join(format!("ferrobot-fuzz-{}-{thread}", std::process::id()));
    // A failure here is the machine's, not the reader's: the target then reads nothing.
    let _ = std::fs::create_dir_all(&dir);
    dir
}

/// Writes `files` into the scratch folder and returns the path of the first.
fn write_files(files: &[(&str, &[u8])]) -> PathBuf {
    let dir = scratch();
    for (name, bytes) in files {
        let _ = std::fs::write(dir.join(name), bytes);
    }
    dir.join(files[0].0)
}

fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// MovingAI `.map` and ferrobot's ASCII grid.
pub fn movingai_map(data: &[u8]) {
    if let Some(text) = text(data) {
        let _ = ferrobot_core::movingai::parse_map(text, Path::new("fuzz.map"));
        let _ = ferrobot_core::GridMap::from_ascii(text);
    }
}

/// MovingAI `.map.scen` scenario lists.
pub fn movingai_scen(data: &[u8]) {
    if let Some(text) = text(data) {
        let _ = ferrobot_core::movingai::parse_scenarios(text, Path::new("fuzz.scen"));
    }
}

/// A ROS map_server YAML (naming a small valid PGM).
pub fn ros_map_yaml(data: &[u8]) {
    let yaml = write_files(&[("fuzz.yaml", data), ("small.pgm", SMALL_PGM.as_bytes())]);
    let _ = ferrobot_core::read_ros_map(yaml);
}

/// The image of a ROS map: PGM (P2/P5) or anything the `image` crate decodes.
pub fn ros_map_image(data: &[u8]) {
    let yaml = b"image: fuzz.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    let yaml = write_files(&[("image.yaml", yaml), ("fuzz.pgm", data)]);
    let _ = ferrobot_core::read_ros_map(yaml);
}

/// A PNG picture read as a map.
pub fn png_map(data: &[u8]) {
    let png = write_files(&[("fuzz.png", data)]);
    let _ = ferrobot_core::read_png(png);
}

/// A graph's CSV edge list.
pub fn graph_csv(data: &[u8]) {
    if let Some(text) = text(data) {
        let _ = ferrobot_core::Graph::parse_csv(text, Path::new("fuzz.csv"));
    }
}

/// A graph's JSON form.
pub fn graph_json(data: &[u8]) {
    if let Some(text) = text(data) {
        let _ = ferrobot_core::Graph::parse_json(text, Path::new("fuzz.json"));
    }
}

/// An OMPL grid problem (`env1.txt`), built into a planning problem when it parses.
pub fn ompl_grid(data: &[u8]) {
    if let Some(text) = text(data)
        && let Ok(env) = ferrobot_plan::sampling::OmplGridEnv::parse(text, Path::new("fuzz.txt"))
    {
        let _ = env.problem();
    }
}

/// An omplapp `.cfg` (robot and world: omplapp's car).
pub fn omplapp_cfg(data: &[u8]) {
    let car = CAR_DAE.as_bytes();
    let cfg = write_files(&[("fuzz.cfg", data), ("robot.dae", car), ("world.dae", car)]);
    let _ = ferrobot_plan::sampling::OmplAppProblem::load(&cfg);
}

/// An omplapp COLLADA world mesh (with a fixed `.cfg` and robot).
pub fn omplapp_mesh(data: &[u8]) {
    let cfg = write_files(&[("mesh.cfg", CFG.as_bytes()), ("robot.dae", CAR_DAE.as_bytes()), ("world.dae", data)]);
    if let Ok(problem) = ferrobot_plan::sampling::OmplAppProblem::load(&cfg) {
        let _ = problem.is_valid(&problem.start());
    }
}

/// BT.CPP XML, loaded and checked by a factory with the built-in nodes.
pub fn bt_xml(data: &[u8]) {
    if let Some(text) = text(data) {
        let mut factory = ferrobot_bt::BehaviorTreeFactory::new();
        if factory.register_behavior_tree_from_text(text).is_ok() {
            let _ = factory.check();
        }
    }
}

/// A URDF, read as the chain from its root to its only leaf.
pub fn urdf(data: &[u8]) {
    if let Some(text) = text(data) {
        let _ = ferrobot_kin::Chain::from_urdf_str(text, "fuzz.urdf", None);
    }
}

/// C-space obstacle rectangles (JSON).
pub fn kin_obstacles(data: &[u8]) {
    if let Some(text) = text(data) {
        let _ = ferrobot_kin::parse_obstacles(text, "fuzz.json");
    }
}

/// A safetensors checkpoint.
pub fn safetensors(data: &[u8]) {
    let _ = ferrobot_learn::from_safetensors(data, Path::new("fuzz.safetensors"));
}

/// A simulator scenario YAML, built into a world when it parses.
pub fn scenario(data: &[u8]) {
    if let Some(text) = text(data) {
        let path = scratch().join("fuzz.yaml");
        if let Ok(scenario) = ferrobot_sim::parse_scenario(text, &path) {
            let _ = ferrobot_sim::World::new(scenario, 1);
        }
    }
}

/// A swarm point-set text file (`x y` per line).
pub fn swarm_points(data: &[u8]) {
    let path = write_files(&[("points.txt", data)]);
    let _ = ferrobot_swarm::read_point_set(&path);
}

/// A plain-language task command: parsed alone, understood in the default world (grounding,
/// the whole-sentence spelling offer and "yes" to it), and read as a question.
pub fn task_command(data: &[u8]) {
    if let Some(text) = text(data) {
        let _ = ferrobot_task::parse_command(text, &ferrobot_task::Context::new());
        if let Some(model) = home_model() {
            let mut context = ferrobot_task::Context::new();
            let _ = ferrobot_task::understand(text, model, &mut context);
            let _ = ferrobot_task::understand("yes", model, &mut context);
            let _ = ferrobot_task::answer_question(text, model);
        }
    }
}

/// The default world's model, built once.
fn home_model() -> Option<&'static ferrobot_task::WorldModel> {
    static MODEL: std::sync::OnceLock<Option<ferrobot_task::WorldModel>> = std::sync::OnceLock::new();
    MODEL
        .get_or_init(|| {
            let world = ferrobot_sim::home_world(1).ok()?;
            let robot = ferrobot_sim::SimulatedRobot::new(world, 0).ok()?;
            Some(ferrobot_task::Session::new(Box::new(robot)).model())
        })
        .as_ref()
}

/// A labelled instruction list (`<instruction> => <goal>`, `## kind:` groups): the goal
/// language's reader.
pub fn task_instructions(data: &[u8]) {
    if let Some(text) = text(data) {
        let _ = ferrobot_task::parse_instructions(text, Path::new("instructions.txt"));
    }
}

/// A ROS 2 CDR payload, decoded as every message type ferrobot speaks (what a subscription does
/// with a peer's bytes), and an rmw_zenoh attachment and liveliness token read from the same
/// bytes: errors are fine, panics and huge allocations are not.
pub fn ros_message(data: &[u8]) {
    use ferrobot_ros::Message;
    use ferrobot_ros::msgs::{geometry_msgs, nav_msgs, sensor_msgs, std_msgs, tf2_msgs};
    let _ = sensor_msgs::LaserScan::from_cdr(data);
    let _ = sensor_msgs::Image::from_cdr(data);
    let _ = sensor_msgs::JointState::from_cdr(data);
    let _ = nav_msgs::Odometry::from_cdr(data);
    let _ = nav_msgs::OccupancyGrid::from_cdr(data);
    let _ = nav_msgs::Path::from_cdr(data);
    let _ = tf2_msgs::TfMessage::from_cdr(data);
    let _ = geometry_msgs::Twist::from_cdr(data);
    let _ = geometry_msgs::WrenchStamped::from_cdr(data);
    let _ = std_msgs::StringMessage::from_cdr(data);
    let _ = ferrobot_ros::wire::Attachment::decode(data);
    if let Some(text) = text(data) {
        let _ = ferrobot_ros::wire::parse_liveliness_token(text);
    }
    if let Ok(image) = sensor_msgs::Image::from_cdr(data) {
        let _ = ferrobot_ros::bridge::core_image(&image);
    }
    if let Ok(grid) = nav_msgs::OccupancyGrid::from_cdr(data) {
        let _ = ferrobot_ros::bridge::grid_map(&grid);
    }
}

/// A hand frame as the dashboard posts it (MediaPipe Hands' JS shape), then through a recogniser.
pub fn hand_frame(data: &[u8]) {
    if let Some(text) = text(data)
        && let Ok(frame) = ferrobot_gesture::HandFrame::from_json(text)
        && let Ok(mut recognizer) = ferrobot_gesture::Recognizer::new(ferrobot_gesture::RecognizerConfig::default())
    {
        let _ = recognizer.push(&frame);
        let _ = recognizer.push_none(frame.t());
    }
}
