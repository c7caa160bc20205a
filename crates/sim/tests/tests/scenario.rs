//! Scenario errors name the file, line, column and field; shipped scenarios load.

use super::shipped;
use ferrobot_sim::{DriveModel, load_scenario, load_world};
use std::path::PathBuf;

/// Writes `text` to a scratch file named after the test and loads it as a world.
fn error_of(test: &str, text: &str) -> String {
    let path: PathBuf = std::env::temp_dir().join(format!("ferrobot_sim_{test}_{}.yaml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let message = load_world(&path, 0).map(|_| ()).unwrap_err().to_string();
    let _ = std::fs::remove_file(&path);
    message.replace(&path.display().to_string(), "S")
}

const HEAD: &str = "bounds: {min: [0, 0], max: [4, 3]}\n";

#[test]
fn type_errors_come_from_serde_with_field_and_line() {
    let e = error_of("pose", &format!("{HEAD}robots:\n  - name: a\n    pose: [1, 1]\n"));
    assert_eq!(e, "S:4:11: robots[0].pose: invalid length 2, expected an array of length 3");
    let e = error_of("typo", &format!("{HEAD}robots:\n  - name: a\n    pose: [1, 1, 0]\n    lidr: {{beams: 3}}\n"));
    assert!(e.starts_with("S:5:5: robots[0]: unknown field `lidr`, expected one of"), "{e}");
}

#[test]
fn range_errors_point_at_the_offending_line() {
    let e = error_of(
        "beams",
        &format!("{HEAD}robots:\n  - name: a\n    pose: [1, 1, 0]\n    lidar:\n      range_max: 3.5\n      beams: 0\n"),
    );
    assert_eq!(e, "S:7:7: robots[0].lidar.beams: must be at least 1");
    let e = error_of("radius", &format!("{HEAD}obstacles:\n  - shape: circle\n    center: [1, 1]\n    radius: -0.2\n"));
    assert_eq!(e, "S:5:5: obstacles[0].radius: must be a positive number, found -0.2");
    let e = error_of(
        "colour",
        &format!(
            "{HEAD}objects:\n  - {{name: x, type: ball, colour: red, shape: circle, center: [1, 1], radius: 0.03, mass: 0.1, graspable: true}}\n  - {{name: y, type: ball, colour: mauve, shape: circle, center: [2, 1], radius: 0.03, mass: 0.1, graspable: true}}\n"
        ),
    );
    assert!(
        e.starts_with("S:4:27: objects[1].colour: unknown colour `mauve`: use [r, g, b] or one of red, green"),
        "{e}"
    );
    let e = error_of(
        "circle_size",
        &format!("{HEAD}obstacles:\n  - {{shape: circle, center: [1, 1], radius: 0.2, size: [1, 1]}}\n"),
    );
    assert_eq!(e, "S:3:50: obstacles[0].size: a circle has no `size`");
}

#[test]
fn cross_references_are_checked() {
    let graph = "line_graph:\n  nodes:\n    - {name: a, position: [1, 1]}\n    - {name: b, position: [2, 1]}\n    - {name: c, position: [2, 2]}\n  edges:\n    - [a, b]\n";
    let e = error_of("edge", &format!("{HEAD}{graph}    - [b, d]\n"));
    assert_eq!(e, "S:9:5: line_graph.edges[1]: unknown node `d`");
    let e = error_of(
        "route",
        &format!("{HEAD}{graph}    - [b, c]\nrobots:\n  - name: r\n    pose: [1, 1, 0]\n    line_route: [a, c]\n"),
    );
    assert_eq!(e, "S:13:5: robots[0].line_route: no floor line joins `a` and `c` (entries 0 and 1)");
}

#[test]
fn world_errors_are_located_too() {
    let e = error_of(
        "overlap",
        &format!(
            "{HEAD}obstacles:\n  - {{shape: box, center: [2, 2], size: [1, 1]}}\nrobots:\n  - name: a\n    pose: [1, 1, 0]\n  - name: b\n    pose: [2, 2, 0]\n"
        ),
    );
    assert_eq!(e, "S:8:5: robots[1].pose: robot `b` at (2, 2) starts overlapping obstacle 0");
    let e = error_of("map", &format!("{HEAD}map: {{path: no_such_map.map}}\n"));
    assert!(e.starts_with("S:2: map: ") && e.contains("no_such_map.map"), "{e}");
}

#[test]
fn shipped_scenarios_load_with_their_robots() {
    let s = load_scenario(shipped("pick_and_sort.yaml")).unwrap();
    assert_eq!(s.robots[0].drive, DriveModel::TURTLEBOT3_BURGER);
    assert_eq!(s.line_graph.nodes.len(), 9);
    assert_eq!(s.line_graph.edges.len(), 12);
    assert_eq!(s.objects.len(), 5);
    assert_eq!(s.bins.len(), 2);
    let graph = s.line_graph.to_graph();
    assert_eq!(graph.node_count(), 9);
    let w = load_scenario(shipped("warehouse.yaml")).unwrap();
    let map = w.map.as_ref().unwrap();
    assert_eq!((map.width(), map.height(), map.resolution()), (80, 50, 0.1));
    let o = load_scenario(shipped("open_field.yaml")).unwrap();
    assert_eq!(o.robots.len(), 16);
    assert!(o.randomization.latency_steps.is_some());
}

#[test]
fn the_format_reference_in_the_scenarios_readme_parses() {
    let readme = std::fs::read_to_string(shipped("README.md")).unwrap();
    let start = readme.find("```yaml\n").unwrap() + 8;
    let end = start + readme[start..].find("```").unwrap();
    // The reference names a map file that is not shipped; everything else must load as written.
    let text: String =
        readme[start..end].lines().filter(|l| !l.starts_with("map:")).map(|l| format!("{l}\n")).collect();
    let scenario = ferrobot_sim::parse_scenario(&text, std::path::Path::new("README.md")).unwrap();
    assert_eq!(scenario.robots[0].lidar.unwrap().beams, 360);
    ferrobot_sim::World::new(scenario, 0).unwrap();
}

/// Issue 17: `latency_steps: [0, 18446744073709551615]` overflowed the randomized draw (a panic
/// in debug builds); latencies are now checked against a stated limit.
#[test]
fn issue_17_latency_steps_beyond_the_limit_are_refused() {
    let e = error_of("latency_range", &format!("{HEAD}randomization:\n  latency_steps: [0, 18446744073709551615]\n"));
    assert_eq!(e, "S:3:3: randomization.latency_steps: 18446744073709551615 steps is more than the 100000 supported");
    let e = error_of(
        "latency_drive",
        &format!("{HEAD}robots:\n  - name: a\n    pose: [1, 1, 0]\n    drive:\n      latency_steps: 100001\n"),
    );
    assert_eq!(e, "S:6:7: robots[0].drive.latency_steps: 100001 steps is more than the 100000 supported");
}

/// Issue 17 (found by the seeded mutation test): `bounds.max` of 1.8e19 m made the world cut its
/// boundary walls into ~1e20 half-metre pieces (a capacity-overflow panic; 1e9 m asked for
/// 9.6 GB). Every coordinate and size now has a stated limit.
#[test]
fn issue_17_huge_coordinates_are_refused_before_the_walls_are_cut() {
    let e = error_of("huge_bounds", "bounds: {min: [0, 0], max: [4.2, 18446744073709551616.2]}\n");
    assert_eq!(e, "S:1:23: bounds.max: 18446744073709552000 is more than the 10000 supported (m)");
    let e = error_of("huge_box", &format!("{HEAD}obstacles:\n  - {{shape: box, center: [1, 1], size: [1e9, 1]}}\n"));
    assert_eq!(e, "S:3:34: obstacles[0].size: 1000000000 is more than the 10000 supported (m)");
}
