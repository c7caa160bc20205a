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

/// Safetensors bytes of F32 zero tensors `(name, shape)` with `metadata` (a JSON object).
fn safetensors(tensors: &[(&str, &[usize])], metadata: &str) -> Vec<u8> {
    let mut header = format!("{{\"__metadata__\":{metadata}");
    let mut offset = 0;
    for (name, shape) in tensors {
        let bytes = 4 * shape.iter().product::<usize>();
        let dims = shape.iter().map(usize::to_string).collect::<Vec<_>>().join(",");
        header.push_str(&format!(
            ",\"{name}\":{{\"dtype\":\"F32\",\"shape\":[{dims}],\"data_offsets\":[{offset},{}]}}",
            offset + bytes
        ));
        offset += bytes;
    }
    header.push('}');
    let mut out = (header.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(header.as_bytes());
    out.resize(out.len() + offset, 0);
    out
}

#[test]
fn a_bad_policy_file_is_one_error_line_naming_it_before_anything_starts() {
    let dir = std::env::temp_dir().join(format!("ferrobot-cli-formation-policy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run = |path: &std::path::Path| {
        ferrobot(&["fleet", "formation", "--controller", "policy", "--policy-file", path.to_str().unwrap()])
    };
    let missing = dir.join("missing.safetensors");
    assert_one_error_line(&run(&missing), &format!("--policy-file {}: No such file or directory", missing.display()));
    let corrupt = dir.join("corrupt.safetensors");
    std::fs::write(&corrupt, b"not a policy").unwrap();
    assert_one_error_line(
        &run(&corrupt),
        &format!("--policy-file {}: not a safetensors file: header length", corrupt.display()),
    );
    // A DDPG policy file whose actor reads 10 values, not the 24 of the LiDAR observation.
    let metadata = r#"{"format":"ferrobot-formation-policy/1","algorithm":"ddpg","steps":"1000","seed":"0","half_side_m":"4","action_low":"0.2,-3.1415927","action_high":"0.5,3.1415927"}"#;
    let wrong = dir.join("wrong.safetensors");
    let tensors: [(&str, &[usize]); 4] =
        [("actor.0.weight", &[8, 10]), ("actor.0.bias", &[8]), ("actor.2.weight", &[2, 8]), ("actor.2.bias", &[2])];
    std::fs::write(&wrong, safetensors(&tensors, metadata)).unwrap();
    assert_one_error_line(
        &run(&wrong),
        &format!(
            "--policy-file {}: the actor has layer sizes [10, 8, 2]; a ddpg formation policy maps 24 observations to 2 outputs",
            wrong.display()
        ),
    );
    // The controller and the file go together.
    assert_one_error_line(
        &ferrobot(&["fleet", "formation", "--controller", "policy"]),
        "--controller policy needs --policy-file FILE",
    );
    assert_one_error_line(
        &ferrobot(&["fleet", "formation", "--policy-file", wrong.to_str().unwrap()]),
        "--policy-file is for --controller policy (the controller is orca)",
    );
    assert_one_error_line(
        &ferrobot(&["fleet", "formation", "--controller", "rl"]),
        "--controller rl: expected orca or policy",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
