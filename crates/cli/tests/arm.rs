//! `ferrobot arm calibrate`: one JSON object with every error and its aim; the file it writes
//! loads; the same seed writes the same bytes.

use super::{assert_one_error_line, ferrobot, json};

#[test]
fn calibrate_meets_the_aims_and_writes_a_file_that_loads() {
    let dir = std::env::temp_dir().join(format!("ferrobot-cli-arm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (first, second) = (dir.join("a.json"), dir.join("b.json"));
    let report = json(&ferrobot(&["arm", "calibrate", "--seed", "3", "--out", first.to_str().unwrap(), "--json"]));
    assert_eq!(report["views"], 15);
    assert!(report["camera"]["rms_px"].as_f64().unwrap() <= report["camera"]["aim_rms_px"].as_f64().unwrap());
    assert!(report["hand_eye"]["translation_error_mm"].as_f64().unwrap() <= 2.0);
    assert!(report["hand_eye"]["rotation_error_deg"].as_f64().unwrap() <= 0.2);
    assert!(report["ft"]["force_bias_error_n"].as_f64().unwrap() <= 0.05);
    assert_eq!(report["all_aims_met"], true);
    let loaded = ferrobot_calib::CalibrationFile::load(&first).unwrap();
    assert!((loaded.camera.fx - 600.0).abs() < 3.0);
    json(&ferrobot(&["arm", "calibrate", "--seed", "3", "--out", second.to_str().unwrap(), "--json"]));
    assert_eq!(std::fs::read(&first).unwrap(), std::fs::read(&second).unwrap());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn calibrate_refuses_too_few_views_in_one_line() {
    assert_one_error_line(
        &ferrobot(&["arm", "calibrate", "--views", "2", "--json"]),
        "--views: Zhang's method needs at least 3 views, got 2",
    );
}

/// `ferrobot serve --robot arm`: the task server and its API on the 3-D arm world — a typed
/// pick-and-shelve task runs through the same parser, session and behavior tree as on the
/// mobile robot, the arm's own skills doing the physics; driving is refused with a sentence.
#[cfg(all(feature = "server", feature = "ros"))]
#[test]
fn serve_runs_plain_language_tasks_on_the_arm_world() {
    use super::serve_fleet::{get, start, until};
    use super::server::http;
    use std::time::Duration;

    // `--world bookshelf` is the bundled arm world (the same as `--robot arm`).
    let (_server, addr) = start(&["--world", "bookshelf", "--speed", "100"]);
    let world = get(addr, "/api/v1/world");
    let zones: Vec<&str> = world["bins"].as_array().unwrap().iter().filter_map(|b| b["name"].as_str()).collect();
    assert_eq!(zones, ["table", "top shelf"], "{world}");
    // Its solids for the dashboard's 3-D view: one per object among the fixtures and links.
    let bodies = world["scene3d"]["bodies"].as_array().expect("scene3d");
    let objects = bodies.iter().filter(|b| b["role"] == "object").count();
    assert_eq!(objects, world["objects"].as_array().unwrap().len(), "{bodies:?}");
    let run = |command: &str| {
        let (status, task) =
            http(addr, "POST", "/api/v1/tasks", Some(&format!(r#"{{"command": "{command}"}}"#))).unwrap();
        assert_eq!(status, 201, "{task}");
        let id = task["id"].as_i64().unwrap();
        until(Duration::from_secs(120), "the task to end", || {
            let task = get(addr, &format!("/api/v1/tasks/{id}"));
            (!matches!(task["status"].as_str(), Some("queued" | "running"))).then_some(task)
        })
    };
    let task = run("pick up the red book, then put it on the top shelf");
    assert_eq!(task["status"], "succeeded", "{task}");
    assert_eq!(task["report"]["safety_violations"], 0, "{task}");
    let task = run("go to (0.5, 0.2)");
    assert_eq!(task["status"], "failed", "{task}");
    assert_eq!(task["failure_reason"], "robot `ur5` has no drive base: it cannot go to (0.5, 0.2)", "{task}");
}

/// `--world bookshelf` with a robot other than the arm is refused with one line.
#[cfg(feature = "server")]
#[test]
fn serve_refuses_the_bookshelf_for_another_robot() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_ferrobot"))
        .args(["serve", "--world", "bookshelf", "--robot", "ros2:/", "--db", "sqlite::memory:"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--world bookshelf is the 3-D arm world: it goes with --robot arm (or leave --robot out)"),
        "{stderr}"
    );
}

/// Issue 23's request on the arm: the library's search picks the book whose title answers
/// "about swarms", the arm puts it on the top shelf; a subject no book here has is refused
/// with the titles that are here and the catalogue's own answer.
#[test]
fn arm_run_finds_the_book_about_swarms_and_shelves_it() {
    let out = ferrobot(&["arm", "run", "find the book about swarms and put it on the top shelf", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let run = json(&out);
    assert_eq!(run["done"], true, "{run}");
    assert_eq!(run["safety_violations"], 0);
    let steps = run["steps"].as_array().unwrap();
    assert!(steps[0]["detail"].as_str().unwrap().contains("'Swarm Intelligence'"), "{run}");
    assert!(steps[1]["detail"].as_str().unwrap().ends_with("on the top shelf at x = 0.07 m"), "{run}");
    let out = ferrobot(&["arm", "run", "find the book about cooking", "--json"]);
    assert!(!out.status.success());
    let run: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let detail = run["steps"][0]["detail"].as_str().unwrap();
    assert!(
        detail.starts_with("I can't see a book about cooking: the books here are 'Swarm Intelligence'"),
        "{detail}"
    );
}

/// `--read-spines`: the titles come from the wrist camera's pictures read by Tesseract and
/// snapped to the catalogue, not from the world's labels; the same request still finds the book.
#[test]
fn arm_run_reads_the_titles_off_the_spines() {
    if !tesseract_present() {
        return;
    }
    let out =
        ferrobot(&["arm", "run", "find the book about swarms and put it on the top shelf", "--read-spines", "--json"]);
    let run = json(&out);
    assert_eq!(run["done"], true, "{run}");
    let spines = run["spines"].as_array().unwrap();
    assert_eq!(spines.len(), 8, "{run}");
    let mut read = 0;
    for s in spines {
        let label = s["label"].as_str().unwrap();
        if let Some(title) = s["title"].as_str() {
            // Never another book's title: the catalogue's title is the label, or the label and a subtitle.
            assert!(title.starts_with(label), "{s}");
            read += 1;
        }
    }
    assert!(read >= 6, "{read} of 8 spines read: {run}");
    assert_eq!(spines[0]["title"], "Swarm Intelligence", "{run}");
    // A book whose spine did not read is still found by colour, and the answer says so.
    let unread = spines.iter().find(|s| s["title"].is_null()).expect("the blue book is hidden from the camera");
    let colour = unread["object"].as_str().unwrap();
    let run = json(&ferrobot(&["arm", "run", &format!("find the {colour}"), "--read-spines", "--json"]));
    let detail = run["steps"][0]["detail"].as_str().unwrap();
    assert!(detail.starts_with(&format!("found the {colour} (its spine could not be read")), "{detail}");
}

/// `arm spines`: a library of random catalogue titles on the bookshelf's books, read back by the
/// wrist camera; the counts add up and most spines read as the title they carry.
#[test]
fn arm_spines_reads_a_random_library() {
    if !tesseract_present() {
        return;
    }
    let report = json(&ferrobot(&["arm", "spines", "--libraries", "1", "--seed", "3", "--json"]));
    assert_eq!(report["books"], 8, "{report}");
    let count = |k: &str| report[k].as_u64().unwrap();
    assert_eq!(count("right") + count("wrong") + count("unread"), 8, "{report}");
    assert!(count("right") >= 6, "{report}");
    let spines = report["worlds"][0]["spines"].as_array().unwrap();
    // The titles are the catalogue's, not the bundled world's labels.
    assert!(spines.iter().any(|s| s["label"] != "Swarm Intelligence" && s["object"] == "red book"), "{report}");
    let again = json(&ferrobot(&["arm", "spines", "--libraries", "1", "--seed", "3", "--json"]));
    assert_eq!(again["worlds"], report["worlds"], "the same seed reads the same");
    let out = ferrobot(&["arm", "spines", "--libraries", "0"]);
    assert_one_error_line(&out, "--libraries: must be 1–100, got 0");
}

/// Tesseract runs here, or (unless CI requires it with `FERROBOT_REQUIRE_TESSERACT=1`) the test
/// says why it skips.
fn tesseract_present() -> bool {
    let found = std::process::Command::new("tesseract").arg("--version").output().is_ok();
    if !found && std::env::var("FERROBOT_REQUIRE_TESSERACT").as_deref() != Ok("1") {
        eprintln!("skipped: no tesseract");
        return false;
    }
    true
}
