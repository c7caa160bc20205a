//! Issue 17's exit-code convention: a command that cannot do what was asked (bad input, unknown
//! algorithm, env or shape) exits 2 with exactly one line on stderr saying what and where, and
//! a bad file never takes the process down (no abort, exit 134).

use super::{ferrobot, scratch};
use std::process::Output;

/// Exit code 2, nothing on stdout, and stderr exactly `expected` (one line).
fn assert_exact_error(output: &Output, expected: &str) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "stderr: {stderr}");
    assert_eq!(stderr, format!("{expected}\n"));
    assert!(output.stdout.is_empty(), "stdout: {}", String::from_utf8_lossy(&output.stdout));
}

#[test]
fn issue_17_rl_train_names_the_unknown_algorithm_or_env() {
    let out = std::env::temp_dir().join(format!("ferrobot-cli-exit-rl-{}", std::process::id()));
    assert_exact_error(
        &ferrobot(&["rl", "train", "--algo", "bogus", "--env", "CartPole-v1", "--out", out.to_str().unwrap()]),
        "error: --algo: unknown algorithm `bogus`; known: q-learning, sarsa, dqn, double-dqn, ppo, td3, ddpg, sac, reinforce",
    );
    assert_exact_error(
        &ferrobot(&["rl", "train", "--algo", "ppo", "--env", "CartPole-v9", "--out", out.to_str().unwrap()]),
        "error: --env: unknown environment `CartPole-v9`; known: gridworld, pick-and-sort, CartPole-v1, Pendulum-v1, \
         MountainCarContinuous-v0, two-link-reach; did you mean `CartPole-v1`?",
    );
    assert!(!out.exists(), "a refused run must not create its output folder");
}

#[test]
fn issue_17_swarm_form_says_unknown_shape_not_no_such_file() {
    assert_exact_error(
        &ferrobot(&["swarm", "form", "--shape", "hexagon", "--json"]),
        "error: invalid shape: unknown shape `hexagon`; known: line, circle, square, triangle, polygon:K, or a \
         point-set file (.png or `x y` text); did you mean `polygon:6`?",
    );
    assert_exact_error(
        &ferrobot(&["swarm", "form", "--shape", "missing/star.txt", "--json"]),
        "error: invalid shape: `missing/star.txt`: no such point-set file (shapes: line, circle, square, triangle, \
         polygon:K, or an existing .png or `x y` text file)",
    );
}

#[test]
fn issue_17_swarm_gallery_checks_every_shape_before_simulating() {
    let gif = std::env::temp_dir().join(format!("ferrobot-cli-exit-gallery-{}.gif", std::process::id()));
    // Were `line` simulated first, stderr would start with "line: converged …".
    assert_exact_error(
        &ferrobot(&["swarm", "gallery", "--shapes", "line,cirle", "--gif", gif.to_str().unwrap(), "--json"]),
        "error: invalid shape: unknown shape `cirle`; known: line, circle, square, triangle, polygon:K, or a \
         point-set file (.png or `x y` text); did you mean `circle`?",
    );
    assert!(!gif.exists());
}

#[test]
fn issue_17_truncated_bt_xml_is_reported_where_it_breaks() {
    let path = scratch(
        "truncated.xml",
        "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"T\">\n    <Sequence>\n      <AlwaysSuccess/>\n",
    );
    assert_exact_error(
        &ferrobot(&["bt", "check", path.to_str().unwrap(), "--json"]),
        &format!(
            "error: {}:4: XML error: the file ends with <Sequence> (line 3) inside <BehaviorTree> (line 2) inside \
             <root> (line 1) still open; is it truncated?",
            path.display()
        ),
    );
}

#[test]
fn issue_17_an_unreadable_file_is_explained_once() {
    let path = scratch("latin1.yaml", "");
    std::fs::write(&path, b"name: caf\xe9\n").unwrap();
    assert_exact_error(
        &ferrobot(&["sim", "run", path.to_str().unwrap(), "--json"]),
        &format!("error: {}: stream did not contain valid UTF-8", path.display()),
    );
}

/// The abort issue 17 found: `discretization(cells): 4294967297 15` made `plan sample` allocate
/// 64 GB and die with exit 134.
#[test]
fn issue_17_huge_ompl_grid_header_exits_2_instead_of_aborting() {
    let path = scratch(
        "huge_env.txt",
        "discretization(cells): 4294967297 15\nstart(cells): 0 0\nend(cells): 1 1\nenvironment:\n0 0\n0 0\n",
    );
    assert_exact_error(
        &ferrobot(&["plan", "sample", "--problem", path.to_str().unwrap(), "--runs", "1", "--json"]),
        &format!(
            "error: {}:1: discretization(cells): 4294967297 x 15 is more than the limit of 67108864 cells",
            path.display()
        ),
    );
}

#[test]
fn issue_17_huge_movingai_header_exits_2_instead_of_aborting() {
    let path = scratch("huge.map", "type octile\nheight 65536\nwidth 65536\nmap\n..\n");
    assert_exact_error(
        &ferrobot(&["map", "info", path.to_str().unwrap(), "--json"]),
        &format!(
            "error: {}:4: height × width 65536×65536 cells is more than the limit of 67108864 cells",
            path.display()
        ),
    );
}
