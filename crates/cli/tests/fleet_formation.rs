//! `ferrobot fleet formation`: the thesis's formation across processes (a leader process and
//! one process per follower over ROS 2 / Zenoh) completes without collisions, and completes
//! with the others when a follower's process is killed.

use super::{assert_one_error_line, ferrobot, json};

#[test]
fn four_robots_form_a_line_across_processes() {
    let report = json(&ferrobot(&["fleet", "formation", "--robots", "4", "--shape", "line", "--json"]));
    assert_eq!(report["converged"], true, "{report}");
    assert_eq!(report["collisions"], 0, "{report}");
    assert_eq!(report["robots"], 4);
    assert_eq!(report["followers"], 3);
    assert_eq!(report["epochs"], 1, "nobody was lost, so one plan: {report}");
    assert!(report["formation_error_m"].as_f64().unwrap() <= 0.05, "{report}");
    assert_eq!(report["lost"].as_array().unwrap().len(), 0);
    // The in-process run on the same start positions is there to compare against.
    assert_eq!(report["in_process"]["converged"], true, "{report}");
    assert!(report["time_ratio"].as_f64().unwrap() > 0.0);
}

#[test]
fn a_killed_follower_is_dropped_and_the_others_complete_the_shape() {
    let report =
        json(&ferrobot(&["fleet", "formation", "--robots", "4", "--shape", "line", "--kill", "robot_2@2", "--json"]));
    assert_eq!(report["kills"][0]["robot"], "robot_2", "{report}");
    assert_eq!(report["lost"][0]["robot"], "robot_2", "{report}");
    assert!(report["lost"][0]["epoch"].as_u64().unwrap() >= 2, "slots reassigned in a new epoch: {report}");
    assert_eq!(report["converged"], true, "{report}");
    assert_eq!(report["followers"], 2, "{report}");
    assert_eq!(report["collisions"], 0, "{report}");
    assert!(report["formation_error_m"].as_f64().unwrap() <= 0.05, "{report}");
}

#[test]
fn formation_flags_are_checked_before_anything_starts() {
    assert_one_error_line(
        &ferrobot(&["fleet", "formation", "--robots", "4", "--kill", "robot_0@2"]),
        "--kill robot_0@2: no follower `robot_0` (followers are robot_1 … robot_3)",
    );
    assert_one_error_line(
        &ferrobot(&["fleet", "formation", "--robots", "1"]),
        "--robots 1: a formation needs a leader and at least one follower",
    );
    assert_one_error_line(&ferrobot(&["fleet", "formation", "--shape", "cirle"]), "did you mean `circle`?");
}
