//! `ferrobot fleet carry`: two robot processes carry the long beam through the door on ROS 2 /
//! Zenoh, the world process holding the beam to ±5 cm; a carrier killed mid-way stops both
//! with the liveliness reason; bad words are refused before anything starts.

use super::{assert_one_error_line, ferrobot, json};

#[test]
fn two_robots_carry_the_long_beam_through_the_door_to_the_kitchen() {
    let report = json(&ferrobot(&["fleet", "carry", "--task", "carry the long beam to the kitchen", "--json"]));
    assert_eq!(report["done"], true, "{report}");
    assert_eq!(report["reason"], "the beam is at the kitchen", "{report}");
    assert_eq!(report["beam_held"], true, "{report}");
    assert!(report["beam_dropped"].is_null(), "{report}");
    assert!(report["max_spacing_error_m"].as_f64().unwrap() <= 0.05, "{report}");
    assert!(
        report["max_heading_difference_rad"].as_f64().unwrap() <= report["heading_tolerance_rad"].as_f64().unwrap()
    );
    assert_eq!(report["collisions"], 0, "{report}");
    // The beam's centre went from the living room (1.3, 1.6) to the kitchen (3.3, 1.2) and is
    // there now, in the world's true poses.
    assert!(report["path_length_m"].as_f64().unwrap() >= 2.03, "{report}");
    let pose = &report["beam_pose"];
    let off = (pose[0].as_f64().unwrap() - 3.3).hypot(pose[1].as_f64().unwrap() - 1.2);
    assert!(off < 0.05, "the beam's centre is {off:.3} m from the kitchen: {report}");
    for carrier in report["carriers"].as_array().unwrap() {
        assert_eq!(carrier["phase"], "done", "{report}");
    }
}

#[test]
fn a_carrier_killed_mid_way_stops_both_and_the_task_fails_with_the_liveliness_reason() {
    let report = json(&ferrobot(&["fleet", "carry", "--kill", "robot_1@2", "--json"]));
    assert_eq!(report["done"], false, "{report}");
    assert_eq!(report["kills"][0]["robot"], "robot_1", "{report}");
    assert!(report["kills"][0]["stopped_after_s"].is_number(), "{report}");
    assert_eq!(report["reason"], "carry: robot_1 lost: its liveliness token vanished", "{report}");
    // The leader stopped and said why.
    let leader = report["carriers"].as_array().unwrap().iter().find(|c| c["robot"] == "robot_0").cloned();
    let leader = leader.expect("the leader's last state");
    assert_eq!(leader["phase"], "failed", "{report}");
    assert_eq!(leader["reason"], "carry: robot_1 lost: its liveliness token vanished", "{report}");
}

#[test]
fn carry_refuses_bad_words_before_anything_starts() {
    assert_one_error_line(
        &ferrobot(&["fleet", "carry", "--task", "carry the sofa to the kitchen"]),
        "--task: task 0 (\"carry the sofa to the kitchen\"): the only thing to carry here is the long beam, not `the sofa`",
    );
    assert_one_error_line(
        &ferrobot(&["fleet", "carry", "--task", "go to the kitchen"]),
        "a carry task starts with `carry`, e.g. \"carry the long beam to the kitchen\"",
    );
    assert_one_error_line(
        &ferrobot(&["fleet", "carry", "--kill", "robot_7@2"]),
        "--kill robot_7@2: no carrier `robot_7` (the carriers are robot_0 and robot_1)",
    );
}
