//! Gymnasium 1.4 golden trajectories: every observation, reward, flag and state bit must match.

use ferrobot_env::check_golden_file;
use std::path::Path;

fn golden_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gym/classic_control_golden.txt")
}

#[test]
fn classic_control_matches_gymnasium_bit_for_bit() {
    let report = check_golden_file(&golden_path()).unwrap();
    assert_eq!(report.trajectories, 25);
    assert_eq!(report.steps, 7197);
    assert_eq!(report.mismatches, 0, "{:#?}", report.first_mismatches);
}

#[test]
fn seeded_resets_match_numpy_pcg64() {
    let report = check_golden_file(&golden_path()).unwrap();
    assert_eq!(report.reset_mismatches, 0);
}
