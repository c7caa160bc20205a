//! The C++ OMPL baseline's Rust side (`bench::ompl`): the embedded driver, the seed it is
//! given and the `.se2` problem text it reads. Building and running it needs libompl-dev and
//! is exercised by `ferrobot bench sample`.

use ferrobot_plan::bench::ompl::{DRIVER_SOURCE, export_se2, ompl_seed};
use ferrobot_plan::sampling::OmplAppProblem;
use std::path::Path;

#[test]
fn the_driver_source_is_embedded_whole() {
    assert!(DRIVER_SOURCE.starts_with("// ferrobot's OMPL baseline driver"), "{}", &DRIVER_SOURCE[..80]);
    assert!(DRIVER_SOURCE.contains("int main("));
    assert!(DRIVER_SOURCE.trim_end().ends_with('}'));
}

#[test]
fn ompl_never_gets_seed_zero() {
    assert_eq!(ompl_seed(0), 1);
    assert_eq!(ompl_seed(41), 42);
    // u64::MAX + 1 wraps to 0, which OMPL would refuse.
    assert_eq!(ompl_seed(u64::MAX), 1);
}

#[test]
fn the_se2_export_lists_bounds_endpoints_and_every_triangle() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/omplapp/Maze_planar.cfg");
    let app = OmplAppProblem::load(&path).unwrap();
    let file = export_se2(&app).unwrap();
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::remove_file(&file).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let [x0, x1, y0, y1] = app.bounds();
    assert_eq!(lines[0], format!("bounds {x0:?} {x1:?} {y0:?} {y1:?}"));
    assert!(lines[1].starts_with("start ") && lines[2].starts_with("goal "), "{}", &text[..200]);
    let robot = app.robot_triangles().len();
    let world = app.world_triangles().len();
    assert_eq!(lines[3], format!("robot {robot}"));
    assert_eq!(lines[4 + robot], format!("world {world}"));
    assert_eq!(lines.len(), 5 + robot + world);
    assert!(lines[4..4 + robot].iter().all(|l| l.split(' ').count() == 6));
}
