//! omplapp's planar SE(2) rigid-body problems: COLLADA meshes, the validity rule, and solving.

use ferrobot_core::Pose2;
use ferrobot_plan::PlanError;
use ferrobot_plan::sampling::{OmplAppProblem, PlannerLimits, RrtConnect, shortcut};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/omplapp").join(name)
}

fn extents(triangles: &[[[f64; 2]; 3]]) -> ([f64; 2], [f64; 2]) {
    triangles.iter().flatten().fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), p| {
        ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])])
    })
}

#[test]
fn stored_solutions_are_valid_under_our_reading_of_the_meshes() {
    for name in ["Maze_planar", "RandomPolygons_planar"] {
        let problem = OmplAppProblem::load(&data(&format!("{name}.cfg"))).unwrap();
        let stored = OmplAppProblem::load_path(&data(&format!("{name}.path"))).unwrap();
        assert!(stored.len() > 70, "{name}");
        assert_eq!(stored[0], problem.start());
        assert!(problem.is_valid(&problem.start()) && problem.is_valid(&problem.goal()), "{name}");
        for (i, state) in stored.iter().enumerate() {
            assert!(problem.is_valid(state), "{name}: stored state {i} {state:?} is in collision");
        }
        assert_eq!(problem.bounds()[0], -55.0);
        assert_eq!(problem.time_limit_s(), Some(20.0));
        assert_eq!(problem.run_count(), Some(30));
    }
}

#[test]
fn meshes_read_with_their_transforms_and_up_axis() {
    let maze = OmplAppProblem::load(&data("Maze_planar.cfg")).unwrap();
    assert_eq!(maze.name(), "Maze");
    // The car is x ∈ [−1, 3] cm, z ∈ [−2, 2] cm in its file, scaled ×100 by its node, Z-up turned
    // Y-up (planar y = file z), then centred on its vertex mean (x: 1 m; y: −0.15 m).
    let (lo, hi) = extents(maze.robot_triangles());
    assert!((lo[0] + 2.0).abs() < 1e-9 && (hi[0] - 2.0).abs() < 1e-9, "{lo:?} {hi:?}");
    assert!((hi[1] - lo[1] - 4.0).abs() < 1e-9, "{lo:?} {hi:?}");
    // The world's footprint fills the ±55 m square of the bounds.
    let (lo, hi) = extents(maze.world_triangles());
    assert!((lo[0] + 55.0).abs() < 1e-6 && (hi[1] - 55.0).abs() < 1e-6, "{lo:?} {hi:?}");
}

#[test]
fn walls_and_bounds_make_poses_invalid() {
    let maze = OmplAppProblem::load(&data("Maze_planar.cfg")).unwrap();
    // The outer wall runs along the border; the robot there overlaps it.
    assert!(!maze.is_valid(&Pose2 { x: -53.0, y: 0.0, theta: 0.0 }));
    assert!(!maze.is_valid(&Pose2 { x: 60.0, y: 0.0, theta: 0.0 }));
    // The vertical wall hanging from the top edge near x = 11 m, and open floor beside it.
    assert!(!maze.is_valid(&Pose2 { x: 11.2, y: 30.0, theta: 0.0 }));
    assert!(maze.is_valid(&Pose2 { x: 18.0, y: 30.0, theta: 0.0 }));
    // The straight drive from start to goal is blocked; the planner has to go round.
    let problem = maze.problem().unwrap();
    assert!(!problem.motion_valid(&maze.start(), &maze.goal()));
    // A fair share of uniformly drawn poses collide, and a fair share do not.
    let mut valid = 0;
    for i in 0..40 {
        for j in 0..40 {
            let pose = Pose2 { x: -54.0 + 2.7 * i as f64, y: -54.0 + 2.7 * j as f64, theta: 0.3 };
            valid += usize::from(maze.is_valid(&pose));
        }
    }
    assert!(valid > 400 && valid < 1400, "{valid} of 1600 valid");
}

#[test]
fn rrt_connect_solves_both_problems_validly_and_reproducibly() {
    for name in ["Maze_planar", "RandomPolygons_planar"] {
        let app = OmplAppProblem::load(&data(&format!("{name}.cfg"))).unwrap();
        let problem = app.problem().unwrap();
        let solution = RrtConnect::default().solve(&problem, &PlannerLimits::iterations(200_000), 3).unwrap();
        assert!(problem.path_valid(&solution.path), "{name}");
        assert_eq!(solution.path.first(), Some(&app.start()));
        assert_eq!(solution.path.last(), Some(&app.goal()));
        let short = shortcut(&problem, &solution.path, 100, 3);
        assert!(problem.path_valid(&short) && problem.path_length(&short) <= solution.length + 1e-9);
        let again = RrtConnect::default().solve(&problem, &PlannerLimits::iterations(200_000), 3).unwrap();
        assert_eq!(again.path, solution.path);
    }
}

#[test]
fn bad_files_name_the_problem() {
    let dir = std::env::temp_dir().join(format!("ferrobot-omplapp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("broken.cfg");
    let numbers = "start.x = 1\nstart.y = 2\nstart.theta = 0\ngoal.x = 3\ngoal.y = 4\ngoal.theta = 0\n\
                   volume.min.x = -5\nvolume.max.x = 5\nvolume.min.y = -5\nvolume.max.y = 5\n";
    std::fs::write(&cfg, "[problem]\nrobot = car.dae\nworld = w.dae\nstart.x = 1\n").unwrap();
    let error = OmplAppProblem::load(&cfg).unwrap_err().to_string();
    assert!(error.contains("missing `start.y`"), "{error}");
    std::fs::write(&cfg, "[problem]\nrobot = car.dae\nworld = w.dae\nstart.x = one\n").unwrap();
    let error = OmplAppProblem::load(&cfg).unwrap_err().to_string();
    assert!(error.contains(":4:") && error.contains("not a finite number"), "{error}");
    std::fs::write(&cfg, format!("[problem]\nrobot = car.dae\nworld = w.dae\n{numbers}")).unwrap();
    let error = OmplAppProblem::load(&cfg).unwrap_err();
    assert!(matches!(error, PlanError::Io { .. }) && error.to_string().contains("car.dae"), "{error}");
    std::fs::copy(data("car2_planar_robot.dae"), dir.join("car.dae")).unwrap();
    std::fs::write(dir.join("w.dae"), "<COLLADA><library_visual_scenes>").unwrap();
    let error = OmplAppProblem::load(&cfg).unwrap_err().to_string();
    assert!(error.contains("w.dae") && error.contains("not XML"), "{error}");
    // The car against itself as the world: valid files, and the start overlaps the "world".
    std::fs::copy(data("car2_planar_robot.dae"), dir.join("w.dae")).unwrap();
    let app = OmplAppProblem::load(&cfg).unwrap();
    assert!(!app.is_valid(&app.start()));
    assert!(app.is_valid(&Pose2 { x: 4.5, y: -4.5, theta: 0.0 }));
    let error = app.problem().unwrap_err().to_string();
    assert!(error.contains("start state") && error.contains("in collision"), "{error}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Issue 17: the collision index bucketed the world by the robot's size, so a world mesh 1e9 m
/// wide asked for ~1e19 buckets and aborted. The index now has at most 1024 buckets a side.
#[test]
fn issue_17_huge_world_mesh_does_not_abort() {
    let dir = std::env::temp_dir().join(format!("ferrobot-omplapp-huge-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(data("car2_planar_robot.dae"), dir.join("car.dae")).unwrap();
    let world = std::fs::read_to_string(data("car2_planar_robot.dae")).unwrap();
    assert!(world.contains("<matrix>"));
    let world = world.replacen("<matrix>", "<scale>1e9 1e9 1e9</scale><matrix>", 1);
    std::fs::write(dir.join("w.dae"), world).unwrap();
    let cfg = dir.join("huge.cfg");
    std::fs::write(
        &cfg,
        "[problem]\nrobot = car.dae\nworld = w.dae\nstart.x = 1\nstart.y = 2\nstart.theta = 0\n\
         goal.x = 3\ngoal.y = 4\ngoal.theta = 0\nvolume.min.x = -5e10\nvolume.max.x = 5e10\n\
         volume.min.y = -5e10\nvolume.max.y = 5e10\n",
    )
    .unwrap();
    let app = OmplAppProblem::load(&cfg).unwrap();
    // The scaled car covers the origin; far outside it the robot is free.
    assert!(!app.is_valid(&Pose2 { x: 0.0, y: 0.0, theta: 0.0 }));
    assert!(app.is_valid(&Pose2 { x: 4.0e10, y: 4.0e10, theta: 0.0 }));
    std::fs::remove_dir_all(&dir).unwrap();
}
