//! The `ferrobot` binary's contract: JSON shapes, exit code 2 with one clear line on bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

fn ferrobot(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ferrobot")).args(args).output().expect("the binary runs")
}

fn scratch(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ferrobot-cli-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn json(output: &Output) -> serde_json::Value {
    assert!(output.status.success(), "stderr: {}", String::from_utf8_lossy(&output.stderr));
    let stdout = String::from_utf8(output.stdout.clone()).unwrap();
    assert_eq!(stdout.lines().count(), 1, "exactly one JSON object on stdout: {stdout}");
    serde_json::from_str(&stdout).unwrap()
}

/// `ferrobot plan grid --map M --scen S [--algo A] --json`.
fn plan_grid(map: &Path, scen: &Path, algo: Option<&str>) -> Output {
    let mut args = vec!["plan", "grid", "--map", map.to_str().unwrap(), "--scen", scen.to_str().unwrap()];
    if let Some(algo) = algo {
        args.extend(["--algo", algo]);
    }
    args.push("--json");
    ferrobot(&args)
}

/// A failing command exits 2 and prints exactly one line, which must contain `expected`.
fn assert_one_error_line(output: &Output, expected: &str) {
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
    assert!(stderr.contains(expected), "`{stderr}` should contain `{expected}`");
    assert!(output.stdout.is_empty());
}

#[test]
fn map_info_reports_the_contract_fields() {
    let map = data("arena.map");
    let info = json(&ferrobot(&["map", "info", map.to_str().unwrap(), "--json"]));
    assert_eq!(info["width"], 49);
    assert_eq!(info["height"], 49);
    assert_eq!(info["free_cells"], 2054);
    assert_eq!(info["format"], "movingai");
}

#[test]
fn plan_grid_is_optimal_on_every_arena_scenario_for_each_exact_planner() {
    let (map, scen) = (data("arena.map"), data("arena.map.scen"));
    for algo in ["astar", "dijkstra", "jps", "dstar-lite"] {
        let report = json(&plan_grid(&map, &scen, Some(algo)));
        assert_eq!(report["scenarios"], 160, "{algo}");
        assert_eq!(report["solved"], 160, "{algo}");
        assert_eq!(report["optimal"], 160, "{algo}");
        assert!(report["max_abs_error"].as_f64().unwrap() <= 1e-4, "{algo}");
        assert!(report["expansions"].as_u64().unwrap() > 0);
        assert!(report["total_ms"].as_f64().is_some());
    }
    let theta = json(&plan_grid(&map, &scen, Some("theta-star")));
    assert_eq!(theta["optimal"], 160);
}

#[test]
fn malformed_maps_give_one_line_and_exit_code_2() {
    let truncated = scratch("truncated.map", "type octile\nheight 3\nwidth 2\nmap\n..\n");
    assert_one_error_line(
        &ferrobot(&["map", "info", truncated.to_str().unwrap(), "--json"]),
        "truncated.map:6: expected row 2 of 3",
    );
    let wrong_size = scratch("wide.map", "type octile\nheight 1\nwidth 2\nmap\n...\n");
    assert_one_error_line(
        &ferrobot(&["map", "info", wrong_size.to_str().unwrap()]),
        "wide.map:5: expected row 1 of 1 with 2 cells",
    );
    let letter = scratch("letter.map", "type octile\nheight 1\nwidth 2\nmap\n.q\n");
    assert_one_error_line(&ferrobot(&["map", "info", letter.to_str().unwrap()]), "letter.map:5:2: unknown terrain `q`");
    let missing = ferrobot(&["map", "info", "/nonexistent/x.map"]);
    assert_one_error_line(&missing, "/nonexistent/x.map");
    // The operating system's reason is said once, not repeated by the error chain.
    assert_eq!(String::from_utf8_lossy(&missing.stderr).matches("os error").count(), 1);
}

#[test]
fn malformed_scenarios_give_one_line_and_exit_code_2() {
    let map = scratch("small.map", "type octile\nheight 2\nwidth 3\nmap\n.@.\n...\n");
    let wall = scratch("wall.scen", "version 1\n0\tsmall.map\t3\t2\t1\t0\t2\t1\t1.4142\n");
    let out = plan_grid(&map, &wall, None);
    assert_one_error_line(&out, "wall.scen:2: start (1, 0) is on a blocked cell `@`");
    let size = scratch("size.scen", "version 1\n0\tsmall.map\t4\t2\t0\t0\t2\t1\t2.4142\n");
    let out = plan_grid(&map, &size, None);
    assert_one_error_line(&out, "size.scen:2: scenario is for a 4×2 map but the map is 3×2");
    let short = scratch("short.scen", "version 1\n0\tsmall.map\t3\t2\t0\t0\n");
    let out = plan_grid(&map, &short, None);
    assert_one_error_line(&out, "short.scen:2: expected 9 fields");
    let out = plan_grid(&map, &short, Some("bfs"));
    assert_one_error_line(&out, "unknown algorithm `bfs`");
}

#[test]
fn map_render_and_demo_write_pngs() {
    let out = std::env::temp_dir().join(format!("ferrobot-render-{}.png", std::process::id()));
    let (map, scen) = (data("arena.map"), data("arena.map.scen"));
    let status = ferrobot(&[
        "map",
        "render",
        map.to_str().unwrap(),
        "--scen",
        scen.to_str().unwrap(),
        "--index",
        "159",
        "--algo",
        "jps",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let image = image::open(&out).unwrap().to_rgb8();
    assert!(image.width() >= 49 * 4);
    // The drawn path is red somewhere on the picture.
    assert!(image.pixels().any(|p| p.0 == [220, 30, 30]));
    let demo_png = std::env::temp_dir().join(format!("ferrobot-demo-{}.png", std::process::id()));
    let demo = json(&ferrobot(&["demo", "grid", "-o", demo_png.to_str().unwrap(), "--json"]));
    assert!((demo["length"].as_f64().unwrap() - demo["optimal_length"].as_f64().unwrap()).abs() <= 1e-3);
    assert!(demo_png.exists());
}

#[test]
fn bench_aliases_reach_the_area_benchmarks() {
    let out = ferrobot(&["bench", "orca", "--help"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("agent"));
}

/// Issue 16: `ferrobot bench` lists every benchmark, each reachable as `ferrobot bench <name>`.
#[test]
fn bench_lists_every_benchmark_and_each_name_runs() {
    let names = [
        "grid",
        "replan",
        "render",
        "sample",
        "arm",
        "arm-tasks",
        "bt",
        "sim",
        "orca",
        "rl",
        "perception",
        "tasks",
        "server",
        "ros",
        "fleet",
        "speech",
        "gestures",
        "book-search",
        "spines",
    ];
    let listing = json(&ferrobot(&["bench", "list", "--json"]));
    let listed: Vec<&str> =
        listing["benchmarks"].as_array().unwrap().iter().map(|b| b["name"].as_str().unwrap()).collect();
    assert_eq!(listed, names);
    for b in listing["benchmarks"].as_array().unwrap() {
        let name = b["name"].as_str().unwrap();
        assert_eq!(b["command"], format!("ferrobot bench {name}"));
        assert!(b["description"].as_str().unwrap().len() > 20, "{b}");
        // Each one parses its own flags: its help names the command it runs.
        let help = ferrobot(&["bench", name, "--help"]);
        assert!(help.status.success(), "bench {name} --help: {}", String::from_utf8_lossy(&help.stderr));
        let usage = match b["area_command"].as_str() {
            Some(area) => format!("Usage: {area}"),
            None => format!("Usage: ferrobot bench {name}"),
        };
        assert!(String::from_utf8_lossy(&help.stdout).contains(&usage), "bench {name} --help lacks `{usage}`");
    }
    assert_eq!(listing["benchmarks"][8]["area_command"], "ferrobot swarm bench");
    // `ferrobot bench` alone and `ferrobot bench --help` show the same catalogue for people.
    let bare = ferrobot(&["bench"]);
    assert!(bare.status.success());
    let bare = String::from_utf8(bare.stdout).unwrap();
    assert_eq!(bare.lines().count(), 1 + names.len(), "{bare}");
    let help = String::from_utf8(ferrobot(&["bench", "--help"]).stdout).unwrap();
    for name in names {
        let line = bare.lines().find(|l| l.trim_start().starts_with(&format!("{name} "))).unwrap();
        assert!(help.contains(line), "bench --help lacks `{line}`");
    }
}
#[test]
fn a_closed_stdout_pipe_ends_the_program_quietly() {
    // The reader goes away before the result is written, as with `ferrobot … --json | head -c 0`.
    let map = data("arena.map");
    let mut child = Command::new(env!("CARGO_BIN_EXE_ferrobot"))
        .args(["plan", "grid", "--map", map.to_str().unwrap(), "--scen"])
        .arg(data("arena.map.scen"))
        .arg("--json")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    drop(child.stdout.take());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(output.status.code(), Some(0), "{stderr}");
}

mod arm;
mod docs;
mod exit_codes;
mod flags;
#[cfg(feature = "ros")]
mod fleet;
#[cfg(feature = "ros")]
mod fleet_carry;
#[cfg(feature = "ros")]
mod fleet_formation;
mod gesture;
mod ml;
mod ompl_log;
mod replay;
#[cfg(all(feature = "ros", feature = "server"))]
mod ros;
#[cfg(all(feature = "ros", feature = "server"))]
mod serve_fleet;
#[cfg(feature = "server")]
mod server;
mod spec;
mod task;
mod voice;

/// `kin cspace-prm` writes its picture with `-o/--output` as every other picture command does;
/// `--out`, the spelling the README used, still works.
#[test]
fn cspace_prm_takes_output_like_the_other_picture_commands() {
    let dir = std::env::temp_dir().join(format!("ferrobot-cspace-prm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for flag in ["-o", "--output", "--out"] {
        let png = dir.join(format!("prm{flag}.png"));
        let args = ["kin", "cspace-prm", "--nodes", "60", "--cells", "40", "--seed", "1", flag, png.to_str().unwrap()];
        let v = json(&ferrobot(&[&args[..], &["--json"]].concat()));
        assert_eq!(v["png"], png.to_str().unwrap());
        assert!(image::open(&png).is_ok(), "{flag}: no PNG");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `kin cspace` draws the map with titled axes (θ1, θ2 in rad) around it, not bare cells.
#[test]
fn kin_cspace_png_has_room_for_its_axis_titles() {
    let png = std::env::temp_dir().join(format!("ferrobot-cspace-{}.png", std::process::id()));
    let obstacles = Path::new(env!("CARGO_MANIFEST_DIR")).join("../kin/tests/data/three_rects.json");
    let args = ["kin", "cspace", "--links", "1.0,0.8", "--obstacles", obstacles.to_str().unwrap(), "--cells", "90"];
    let v = json(&ferrobot(&[&args[..], &["-o", png.to_str().unwrap(), "--json"]].concat()));
    assert_eq!(v["cells_per_axis"], 90);
    let image = image::open(&png).unwrap().to_rgb8();
    // 90 cells drawn 4 px each, with margins for the ticks and titles on the left and below.
    assert!(image.width() > 360 + 40 && image.height() > 360 + 40, "{:?}", image.dimensions());
    std::fs::remove_file(&png).unwrap();
}
