//! OMPL benchmark log writer: exact layout of OMPL 1.5.2's `saveResultsToStream`.

use ferrobot_plan::PlanError;
use ferrobot_plan::sampling::{BenchmarkLog, LogPlanner, LogRun, RunStatus, ompl_timestamp_utc};
use std::collections::BTreeMap;

fn two_runs() -> BenchmarkLog {
    let solved = LogRun::new()
        .real("time", 0.25)
        .boolean("solved", true)
        .status(RunStatus::ExactSolution)
        .integer("graph states", 42)
        .real("solution length", 21.5)
        .real("simplification time", 0.001)
        .real("simplified solution length", 20.0);
    // An unsolved run has no path properties: their slots stay empty, as in OMPL's logs.
    let unsolved = LogRun::new()
        .real("time", 1.0)
        .boolean("solved", false)
        .status(RunStatus::Timeout)
        .integer("graph states", 900);
    BenchmarkLog {
        version: "1.5.2".into(),
        experiment: "env1".into(),
        host: "testhost".into(),
        start_time: ompl_timestamp_utc(1_797_167_436),
        setup: "ferrobot plan sample\nresolution 0.016".into(),
        cpu_info: None,
        seed: 7,
        time_limit_s: 1.0,
        memory_limit_mb: 4096.0,
        run_count: 2,
        total_time_s: 1.5,
        planners: vec![LogPlanner {
            name: "geometric_RRTConnect".into(),
            common: BTreeMap::from([("range".to_string(), "0".to_string())]),
            runs: vec![solved, unsolved],
        }],
    }
}

#[test]
fn golden_layout_of_two_runs() {
    let text = two_runs().to_log_string().unwrap();
    let expected = "\
OMPL version 1.5.2
Experiment env1
0 experiment properties
Running on testhost
Starting at 2026-12-13 13:10:36
<<<|
ferrobot plan sample
resolution 0.016
|>>>
7 is the random seed
1 seconds per run
4096 MB per run
2 runs per planner
1.5 seconds spent to collect the data
1 enum type
status|Unknown status|Invalid start|Invalid goal|Unrecognized goal type|Timeout|Approximate solution|Exact solution|Crash|Unknown status
1 planners
geometric_RRTConnect
1 common properties
range = 0
7 properties for each run
graph states INTEGER
simplification time REAL
simplified solution length REAL
solution length REAL
solved BOOLEAN
status ENUM
time REAL
2 runs
42; 0.001; 20; 21.5; 1; 6; 0.25; 
900; ; ; ; 0; 4; 1; 
.
";
    assert_eq!(text, expected);
}

#[test]
fn cpu_block_is_written_when_given() {
    let mut log = two_runs();
    log.cpu_info = Some("Model name: test cpu".into());
    let text = log.to_log_string().unwrap();
    assert!(text.contains("|>>>\n<<<|\nModel name: test cpu\n|>>>\n7 is the random seed\n"));
}

#[test]
fn same_input_same_bytes() {
    assert_eq!(two_runs().to_log_string().unwrap(), two_runs().to_log_string().unwrap());
}

#[test]
fn fields_that_would_break_the_format_are_refused() {
    let mut log = two_runs();
    log.host = "two words".into();
    assert!(matches!(log.to_log_string(), Err(PlanError::InvalidParameter { field: "host", .. })));
    let mut log = two_runs();
    log.planners[0].name = "a\nb".into();
    assert!(matches!(log.to_log_string(), Err(PlanError::InvalidParameter { field: "planner name", .. })));
    let mut log = two_runs();
    log.setup = "x\n|>>> early end".into();
    assert!(matches!(log.to_log_string(), Err(PlanError::InvalidParameter { field: "setup", .. })));
    let mut log = two_runs();
    log.planners.clear();
    assert!(matches!(log.to_log_string(), Err(PlanError::InvalidParameter { field: "planners", .. })));
    let mut log = two_runs();
    log.total_time_s = f64::NAN;
    assert!(matches!(log.to_log_string(), Err(PlanError::InvalidParameter { field: "total_time_s", .. })));
}

#[test]
fn non_finite_reals_are_written_as_the_script_reads_them() {
    let run = LogRun::new().real("a", f64::INFINITY).real("b", f64::NAN);
    let values: Vec<_> = run.properties().collect();
    assert_eq!(values, vec![("a REAL", "inf"), ("b REAL", "nan")]);
}
