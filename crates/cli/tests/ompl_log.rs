//! `ferrobot plan sample … --ompl-log FILE.log`: OMPL's benchmark log next to the JSON.

use super::{ferrobot, json, scratch};
use std::path::Path;

#[test]
fn plan_sample_writes_an_ompl_benchmark_log() {
    let env1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("../plan/tests/data/ompl/env1.txt");
    let log = scratch("env1_rrtconnect.log", "");
    let (env1, log_arg) = (env1.to_str().unwrap(), log.to_str().unwrap());
    let base = ["plan", "sample", "--problem", env1, "--runs", "3", "--time-limit", "1", "--seed", "1", "--json"];
    let without = json(&ferrobot(&base));
    assert!(without.get("ompl_log").is_none(), "{without}");
    let mut args = base.to_vec();
    args.extend(["--ompl-log", log_arg]);
    let with = json(&ferrobot(&args));
    assert_eq!(with["ompl_log"], log_arg);
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.starts_with("OMPL version 1.5.2\nExperiment env1\n0 experiment properties\nRunning on "), "{text}");
    assert!(text.contains("\n1 is the random seed\n1 seconds per run\n0 MB per run\n3 runs per planner\n"), "{text}");
    assert!(text.contains("\n1 planners\nferrobot_RRTConnect\n0 common properties\n"), "{text}");
    let runs: Vec<&str> = text.split("\n3 runs\n").nth(1).unwrap().lines().collect();
    assert_eq!(runs.len(), 4, "three runs and the closing `.`: {text}");
    assert_eq!(runs[3], ".");
    let solved = with["solved"].as_u64().unwrap() as usize;
    // Solved runs fill all 7 properties; each line is `v; ` × 7.
    assert_eq!(runs[..3].iter().filter(|l| l.split("; ").filter(|v| !v.is_empty()).count() == 7).count(), solved);
}
