//! `ferrobot arm …`: the 3-D arm world and the arm's sensors.
//!
//! `arm run "…"` parses a command with the task layer's parser and runs its pick and place
//! steps with the arm world's skills; `arm bench` is the capstone's table (`ferrobot bench
//! arm-tasks`); `arm check` prints the physics against closed form; `arm world` steps a world
//! and prints its trajectory hash. `arm calibrate` runs the three calibrations of `ferrobot-calib` on synthetic data with known
//! truth, the stations reached by a UR5: each station's flange pose goes through the arm's
//! closed-form IK and back through FK, as a robot reports it.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Subcommand;
use ferrobot_calib::nalgebra::{Isometry3, Point2};
use ferrobot_calib::{SyntheticReport, SyntheticRig, SyntheticSettings, run_synthetic};
use ferrobot_core::seeded_stream;
use ferrobot_kin::{Chain, UrKinematics};
use serde::Serialize;
use serde_json::json;

/// The UR5 of issue 21's world (kinematics only; the world will bring the full model).
const UR5_URDF: &str = include_str!("../../kin/tests/data/ur5_kinematic.urdf");

/// Arm commands.
#[derive(Subcommand, Debug)]
pub enum ArmCommand {
    /// Calibrate the wrist camera (Zhang), its hand-eye transform (AX = XB, Park–Martin + LM) and
    /// the wrist F/T sensor (bias and payload) on seeded synthetic data with known truth: board
    /// images rendered and their corners detected, UR5 flange poses from FK. Reports every error
    /// against the aims and writes the calibration file.
    Calibrate {
        /// Seed of the stations, the image noise and the F/T readings.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Gaussian noise added to every rendered pixel (σ, grey levels of 0–255).
        #[arg(long, default_value_t = 2.0)]
        noise_px: f64,
        /// Stations (board images).
        #[arg(long, default_value_t = 15)]
        views: usize,
        /// Output: the calibration file (JSON) to write.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write the images (PGM), the detected corners and the poses to this folder, for
        /// `crates/calib/bench/opencv_compare.py`.
        #[arg(long)]
        dump: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Run a typed command in the 3-D arm world ("pick up the red book, then put it on the top
    /// shelf"): the task layer's parser, then the arm's skills on the physics, under the arm's
    /// safety monitor. Prints each step's outcome, the simulated time and the audit.
    Run {
        /// The command, in English.
        command: String,
        /// Scenario YAML of the arm world (default: the bundled bookshelf).
        #[arg(long)]
        world: Option<PathBuf>,
        /// Seed of the world's randomization.
        #[arg(long, default_value_t = 7)]
        seed: u64,
        /// Take the books' titles from the wrist camera's pictures of their spines (Tesseract 5,
        /// snapped to the catalogue) instead of the world's labels.
        #[arg(long)]
        read_spines: bool,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// The capstone's table on the physics: grasp success per object category, motion-planning
    /// success on random valid poses, single-book pick-and-place time, recovery from faults,
    /// safety violations, physics speed with 40 books.
    Bench {
        /// A small run (4 grasps per category, 20 poses, 3 pick-and-places, 2 runs per fault).
        #[arg(long)]
        quick: bool,
        /// Seed every random draw comes from.
        #[arg(long, default_value_t = 7)]
        seed: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// The arm world's physics against closed form: a block's contact force at rest, the slip
    /// angle on a tilted plane, a pendulum's period, the grip's friction limit.
    Check {
        /// Seed of the worlds used.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// The bookshelf's spines read by the wrist camera (Tesseract 5, snapped to the catalogue) in
    /// worlds whose books carry random catalogue titles: right, wrong and unread.
    Spines {
        /// How many libraries (worlds with differently titled books).
        #[arg(long, default_value_t = 5)]
        libraries: usize,
        /// Seed of the first library; the rest count up from it.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Step an arm world with the arm holding still and print its trajectory hash (the same
    /// seed gives the same hash), bodies and speed; optionally its cameras' images.
    World {
        /// Scenario YAML of the arm world (default: the bundled bookshelf).
        #[arg(long)]
        world: Option<PathBuf>,
        /// Seed of the world's randomization.
        #[arg(long, default_value_t = 7)]
        seed: u64,
        /// Seconds of simulated time.
        #[arg(long, default_value_t = 2.0)]
        seconds: f64,
        /// Write the overhead and the wrist camera's last frame, each as a PNG (RGB, and depth in
        /// 16-bit millimetres), into this folder.
        #[arg(long)]
        png: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

/// Runs an arm command.
pub fn run(command: ArmCommand) -> anyhow::Result<()> {
    match command {
        ArmCommand::Calibrate { seed, noise_px, views, out, dump, json } => {
            calibrate(seed, noise_px, views, out.as_deref(), dump.as_deref(), json)
        }
        ArmCommand::Run { command, world, seed, read_spines, json } => {
            crate::arm_world::run_command(&command, world.as_deref(), seed, read_spines, json)
        }
        ArmCommand::Bench { quick, seed, json } => crate::arm_world::bench(quick, seed, json),
        ArmCommand::Check { seed, json } => crate::arm_world::check(seed, json),
        ArmCommand::Spines { libraries, seed, json } => crate::arm_world::spines(libraries, seed, json),
        ArmCommand::World { world, seed, seconds, png, json } => {
            crate::arm_world::world(world.as_deref(), seed, seconds, png.as_deref(), json)
        }
    }
}

#[derive(Serialize)]
struct CalibrateOutput<'a> {
    seed: u64,
    robot: &'static str,
    #[serde(flatten)]
    report: &'a SyntheticReport,
    calibration_file: Option<String>,
    dump: Option<String>,
}

/// A typical "looking down at the table" configuration: IK picks the branch nearest it.
const REFERENCE_JOINTS: [f64; 6] = [0.0, -1.9, 1.9, -1.57, -1.57, 0.0];

fn calibrate(
    seed: u64,
    noise_px: f64,
    views: usize,
    out: Option<&Path>,
    dump: Option<&Path>,
    json: bool,
) -> anyhow::Result<()> {
    anyhow::ensure!(views >= 3, "--views: Zhang's method needs at least 3 views, got {views}");
    anyhow::ensure!(
        noise_px.is_finite() && noise_px >= 0.0,
        "--noise-px: must be a finite σ ≥ 0 (grey levels), got {noise_px}"
    );
    let chain = Chain::from_urdf_str(UR5_URDF, "ur5_kinematic.urdf", Some("ee_link"))?;
    let arm = UrKinematics::from_chain(&chain)?;
    // Draw twice the stations and keep the first `views` the arm reaches.
    let mut rig = SyntheticRig::new(2 * views, &mut seeded_stream(seed, 0))?;
    let mut flanges = Vec::with_capacity(views);
    let mut reached = Vec::with_capacity(views);
    for (index, station) in rig.stations.iter().enumerate() {
        if reached.len() == views {
            break;
        }
        let solutions = arm.solve(&station.base_from_flange);
        let nearest = solutions.iter().min_by(|a, b| {
            let distance =
                |q: &[f64; 6]| q.iter().zip(REFERENCE_JOINTS).map(|(x, r)| (x - r).abs()).fold(0.0, f64::max);
            distance(&a.joints).total_cmp(&distance(&b.joints))
        });
        if let Some(solution) = nearest {
            flanges.push(arm.fk(&solution.joints));
            reached.push(index);
        }
    }
    anyhow::ensure!(
        reached.len() == views,
        "only {} of {} drawn stations are within the UR5's reach; ask for fewer --views",
        reached.len(),
        rig.stations.len()
    );
    rig.stations = reached.iter().map(|&k| rig.stations[k]).collect();
    rig.set_flange_poses(&flanges)?;
    let settings = SyntheticSettings { noise_px, ..SyntheticSettings::default() };
    let run = run_synthetic(&rig, &settings, &mut seeded_stream(seed, 1))?;
    if let Some(path) = out {
        run.file.save(path)?;
    }
    if let Some(folder) = dump {
        write_dump(folder, &rig, &run)?;
    }
    let output = CalibrateOutput {
        seed,
        robot: "UR5: flange poses from FK of the closed-form IK of each station",
        report: &run.report,
        calibration_file: out.map(|p| p.display().to_string()),
        dump: dump.map(|p| p.display().to_string()),
    };
    if json {
        outln!("{}", serde_json::to_string(&output)?);
    } else {
        let r = &run.report;
        outln!("views: {} (noise σ {} grey levels)", r.views, r.noise_px);
        outln!(
            "camera: RMS reprojection {:.4} px (aim ≤ {}), fx {:+.4} %, fy {:+.4} %, cx {:+.3} px, cy {:+.3} px, corners {:.4} px RMS from the truth",
            r.camera.rms_px,
            r.camera.aim_rms_px,
            r.camera.fx_error_relative * 100.0,
            r.camera.fy_error_relative * 100.0,
            r.camera.cx_error_px,
            r.camera.cy_error_px,
            r.camera.detection_rms_px
        );
        outln!(
            "hand-eye: {:.3} mm, {:.4}° (aims ≤ {} mm, ≤ {}°); Park–Martin alone {:.3} mm, {:.4}°",
            r.hand_eye.translation_error_mm,
            r.hand_eye.rotation_error_deg,
            r.hand_eye.aim_translation_mm,
            r.hand_eye.aim_rotation_deg,
            r.hand_eye.park_martin_translation_error_mm,
            r.hand_eye.park_martin_rotation_error_deg
        );
        outln!(
            "F/T: force bias {:.4} N (aim ≤ {} N), torque bias {:.5} N·m, mass {:+.4} kg, centre of mass {:.3} mm",
            r.ft.force_bias_error_n,
            r.ft.aim_force_bias_n,
            r.ft.torque_bias_error_nm,
            r.ft.mass_error_kg,
            r.ft.com_error_mm
        );
        outln!("all aims met: {}", r.all_aims_met);
        if let Some(path) = out {
            outln!("calibration file: {}", path.display());
        }
    }
    Ok(())
}

fn pose_json(pose: &Isometry3<f64>) -> serde_json::Value {
    let r = pose.rotation.to_rotation_matrix().into_inner();
    let rows: Vec<[f64; 3]> = (0..3).map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]).collect();
    let t = pose.translation.vector;
    json!({ "rotation": rows, "translation_m": [t.x, t.y, t.z] })
}

fn points_json(points: &[Point2<f64>]) -> Vec<[f64; 2]> {
    points.iter().map(|p| [p.x, p.y]).collect()
}

/// The images and everything OpenCV needs to repeat the calibrations on the same data.
fn write_dump(folder: &Path, rig: &SyntheticRig, run: &ferrobot_calib::SyntheticRun) -> anyhow::Result<()> {
    std::fs::create_dir_all(folder).with_context(|| format!("creating {}", folder.display()))?;
    let mut image_files = Vec::new();
    for (k, image) in run.images.iter().enumerate() {
        let name = format!("view_{k:02}.pgm");
        let path = folder.join(&name);
        std::fs::write(&path, image.to_pgm()).with_context(|| format!("writing {}", path.display()))?;
        image_files.push(name);
    }
    let data = json!({
        "image_size": [rig.intrinsics.width_px, rig.intrinsics.height_px],
        "board": rig.board,
        "object_points": rig.board.object_points().iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>(),
        "images": image_files,
        "corners": run.corners.iter().map(|v| points_json(v)).collect::<Vec<_>>(),
        "true_corners": rig.projected_corners().iter().map(|v| points_json(v)).collect::<Vec<_>>(),
        "base_from_flange": rig.stations.iter().map(|s| pose_json(&s.base_from_flange)).collect::<Vec<_>>(),
        "camera_from_board": run.camera.camera_from_board.iter().map(pose_json).collect::<Vec<_>>(),
        "truth": {
            "intrinsics": rig.intrinsics,
            "flange_from_camera": pose_json(&rig.flange_from_camera),
        },
        "ours": {
            "intrinsics": run.camera.intrinsics,
            "rms_px": run.camera.rms_px,
            "flange_from_camera": pose_json(&run.hand_eye.flange_from_camera),
            "park_martin": pose_json(&run.hand_eye.park_martin),
        },
    });
    let path = folder.join("calibration_data.json");
    std::fs::write(&path, serde_json::to_string_pretty(&data)? + "\n")
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
