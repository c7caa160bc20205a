//! Transition logs (JSONL, console, memory), replay and per-node statistics.

use super::common::harness;
use ferrobot_bt::NodeStatus::{Failure, Idle, Running, Success};
use ferrobot_bt::{ConsoleLogger, JsonlLogger, StatisticsLogger, parse_jsonl, replay};
use std::sync::{Arc, Mutex};

#[derive(Clone, Default)]
struct Buffer(Arc<Mutex<Vec<u8>>>);

impl std::io::Write for Buffer {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Buffer {
    fn text(&self) -> String {
        String::from_utf8(self.0.lock().unwrap().clone()).unwrap()
    }
}

#[test]
fn jsonl_log_round_trips_and_matches_the_recorder() {
    let mut h = harness(
        r#"<Sequence name="root"><A/><B/></Sequence>"#,
        &[("A", r#"[{"running_ticks": 1}]"#), ("B", r#"["FAILURE"]"#)],
    );
    let buffer = Buffer::default();
    h.tree.add_logger(Box::new(JsonlLogger::new(buffer.clone())));
    h.advance_ms(500);
    h.tick();
    h.advance_ms(500);
    h.tick();
    let parsed = parse_jsonl(&buffer.text()).unwrap();
    assert_eq!(parsed, h.transitions());
    let first = &parsed[0];
    assert_eq!((first.time_s, first.path.as_str(), first.from, first.to), (0.5, "root", Idle, Running));
    assert_eq!(
        buffer.text().lines().next().unwrap(),
        r#"{"time_s":0.5,"uid":0,"path":"root","name":"root","id":"Sequence","from":"IDLE","to":"RUNNING"}"#
    );
}

#[test]
fn replay_reconstructs_statuses_at_any_point() {
    let mut h = harness(
        r#"<Sequence name="root"><A/><B/></Sequence>"#,
        &[("A", r#"[{"running_ticks": 1}]"#), ("B", r#"["SUCCESS"]"#)],
    );
    h.tick();
    let after_first_tick = h.transitions().len();
    h.tick();
    let log = h.transitions();
    let state = replay(&log, after_first_tick);
    assert_eq!(state.get(&0), Some(&Running));
    assert_eq!(state.get(&1), Some(&Running));
    assert_eq!(state.get(&2), None, "B had not been ticked yet");
    let end = replay(&log, log.len());
    assert!(end.values().all(|s| *s == Idle), "everything is reset at the end: {end:?}");
}

#[test]
fn jsonl_parse_errors_name_the_line() {
    let error = parse_jsonl("\n{not json}\n").unwrap_err().to_string();
    assert!(error.starts_with("<jsonl>:2:"), "{error}");
}

#[test]
fn statistics_count_ticks_results_and_halts() {
    let mut h = harness(
        r#"<ReactiveSequence><Check/><Work/></ReactiveSequence>"#,
        &[("Check", r#"["SUCCESS", "SUCCESS", "FAILURE"]"#), ("Work", r#"[{"running_ticks": 9}]"#)],
    );
    let stats = StatisticsLogger::new();
    h.tree.add_logger(Box::new(stats.clone()));
    assert_eq!(h.ticks(3), [Running, Running, Failure]);
    let all = stats.statistics();
    let check = all.iter().find(|s| s.path.ends_with("Check")).unwrap();
    let work = all.iter().find(|s| s.path.ends_with("Work")).unwrap();
    assert_eq!((check.ticks, check.successes, check.failures), (3, 2, 1));
    assert_eq!((work.ticks, work.running, work.halts), (2, 2, 1));
    assert!(work.tick_time_s >= 0.0);
}

#[test]
fn console_logger_prints_one_line_per_transition() {
    let mut h = harness("<A/>", &[("A", r#"["SUCCESS"]"#)]);
    let buffer = Buffer::default();
    h.tree.add_logger(Box::new(ConsoleLogger::new(buffer.clone())));
    assert_eq!(h.tick(), Success);
    let text = buffer.text();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2, "{text}");
    assert!(lines[0].starts_with("[    0.000 s] A") && lines[0].ends_with("IDLE -> SUCCESS"), "{text}");
}

#[test]
fn runs_are_deterministic() {
    let run = || {
        let mut h = harness(
            r#"<Parallel success_count="2"><A/><B/><C/></Parallel>"#,
            &[
                ("A", r#"[{"running_ticks": 2}]"#),
                ("B", r#"["FAILURE", "SUCCESS"]"#),
                ("C", r#"[{"running_ticks": 1}]"#),
            ],
        );
        h.tree.tick_while_running(std::time::Duration::from_millis(10)).unwrap();
        h.log.to_jsonl()
    };
    assert_eq!(run(), run());
}
