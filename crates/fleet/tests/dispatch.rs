//! The dispatcher: exactly-once hand-out, re-queue on loss, matching by cost, direct requests.

use std::sync::Arc;

use ferrobot_core::Vec2;
use ferrobot_core::scene::SceneData;
use ferrobot_fleet::protocol::{AgentState, AgentStatus, AttemptId, AttemptResult};
use ferrobot_fleet::{Dispatcher, Floor, Policy, TaskState};

fn room() -> Arc<Floor> {
    Arc::new(Floor::new(&SceneData::empty(Vec2::new(0.0, 0.0), Vec2::new(6.0, 4.0)), 0.105))
}

fn status(robot: &str, x: f64, y: f64, running: Option<AttemptId>) -> AgentStatus {
    AgentStatus {
        robot: robot.into(),
        stamp_s: 0.0,
        pose: [x, y, 0.0],
        velocity: [0.0, 0.0],
        radius_m: 0.105,
        state: if running.is_some() { AgentState::Busy } else { AgentState::Idle },
        running,
        finished: None,
        claim: None,
        goal: None,
        done: 0,
        path: Vec::new(),
    }
}

fn result(robot: &str, id: AttemptId, success: bool) -> AttemptResult {
    AttemptResult {
        robot: robot.into(),
        id,
        success,
        reason: (!success).then(|| "blocked".into()),
        duration_s: 1.0,
        distance_m: 1.0,
        safety_violations: 0,
        report: None,
    }
}

#[test]
fn each_task_goes_to_the_robot_near_it_and_is_sent_again_until_acknowledged() {
    let mut d = Dispatcher::new(room(), Policy::Hungarian);
    d.on_status(0.0, status("a", 0.5, 2.0, None));
    d.on_status(0.0, status("b", 5.5, 2.0, None));
    d.submit(0.0, "east", None, vec![Vec2::new(5.0, 2.0)]);
    d.submit(0.0, "west", None, vec![Vec2::new(1.0, 2.0)]);
    let sent = d.tick(0.0, 100.0);
    assert_eq!(sent.len(), 2);
    let to = |task: u32| sent.iter().find(|a| a.id.task == task).map(|a| a.robot.clone());
    assert_eq!(to(0).as_deref(), Some("b"));
    assert_eq!(to(1).as_deref(), Some("a"));
    assert!(sent.iter().all(|a| a.id.attempt == 1 && (a.start_by_s - 103.0).abs() < 1e-9));
    // Nothing new within the resend period; the same attempts again after it.
    assert!(d.tick(0.1, 100.1).is_empty());
    let again = d.tick(0.6, 100.6);
    assert_eq!(again.len(), 2);
    assert!(again.iter().all(|a| a.id.attempt == 1));
    // Acknowledged: no more resends.
    d.on_status(0.7, status("b", 5.5, 2.0, Some(AttemptId { task: 0, attempt: 1 })));
    d.on_status(0.7, status("a", 0.5, 2.0, Some(AttemptId { task: 1, attempt: 1 })));
    assert!(d.tick(1.5, 101.5).is_empty());
    assert_eq!(d.tasks()[0].state, TaskState::Running);
    assert_eq!(d.tasks()[0].attempts[0].started_s, Some(0.7));
}

#[test]
fn greedy_gives_the_oldest_task_to_its_nearest_robot_even_when_that_costs_more() {
    // Robot a is near both tasks, b far from both: greedy gives task 0 to a, and b drives far
    // for task 1; Hungarian sees that a is nearer task 1 by more and swaps.
    let tasks = [Vec2::new(2.0, 2.0), Vec2::new(1.0, 2.0)];
    let robots = [("a", 1.5), ("b", 5.5)];
    let assign = |policy| {
        let mut d = Dispatcher::new(room(), policy);
        for (name, x) in robots {
            d.on_status(0.0, status(name, x, 2.0, None));
        }
        for (i, t) in tasks.iter().enumerate() {
            d.submit(0.0, &format!("task {i}"), None, vec![*t]);
        }
        let mut sent = d.tick(0.0, 0.0);
        sent.sort_by_key(|a| a.id.task);
        sent.into_iter().map(|a| a.robot).collect::<Vec<_>>()
    };
    assert_eq!(assign(Policy::Greedy), ["a", "b"]);
    // Hungarian: a→0 + b→1 costs 0.5 + 4.5 = 5.0 m; a→1 + b→0 costs 0.5 + 3.5 = 4.0 m.
    assert_eq!(assign(Policy::Hungarian), ["b", "a"]);
}

#[test]
fn a_lost_robots_task_goes_to_another_robot_as_a_new_attempt_and_is_never_run_twice() {
    let mut d = Dispatcher::new(room(), Policy::Hungarian);
    d.robot_joined(0.0, "a");
    d.on_status(0.0, status("a", 1.0, 2.0, None));
    d.submit(0.0, "go", None, vec![Vec2::new(1.5, 2.0)]);
    let first = d.tick(0.0, 0.0);
    assert_eq!(first[0].robot, "a");
    let id1 = first[0].id;
    d.on_status(0.2, status("a", 1.0, 2.0, Some(id1)));
    d.robot_joined(0.3, "b");
    d.on_status(0.3, status("b", 5.0, 2.0, None));
    d.robot_lost(1.0, "a", "its liveliness token vanished");
    assert_eq!(d.tasks()[0].state, TaskState::Queued);
    assert_eq!(d.tasks()[0].attempts[0].outcome.as_deref(), Some("robot a lost: its liveliness token vanished"));
    let second = d.tick(1.0, 1.0);
    assert_eq!((second[0].robot.as_str(), second[0].id.attempt), ("b", 2));
    d.on_status(1.2, status("b", 5.0, 2.0, Some(second[0].id)));
    d.on_result(5.0, &result("b", second[0].id, true));
    assert_eq!(d.tasks()[0].state, TaskState::Succeeded);
    assert_eq!(d.duplicates(), 0);
    // A zombie a reporting its old attempt done is a task run twice: counted, not hidden.
    d.on_result(6.0, &result("a", id1, true));
    assert_eq!(d.duplicates(), 1);
    let kinds: Vec<&str> = d.events().iter().map(|e| e.kind).collect();
    assert_eq!(
        kinds,
        [
            "robot_joined",
            "assigned",
            "started",
            "robot_joined",
            "robot_lost",
            "requeued",
            "assigned",
            "started",
            "succeeded",
            "duplicate"
        ]
    );
}

#[test]
fn an_attempt_not_started_by_its_deadline_is_given_up_and_handed_out_again() {
    let mut d = Dispatcher::new(room(), Policy::Hungarian);
    d.on_status(0.0, status("a", 1.0, 2.0, None));
    d.submit(0.0, "go", None, vec![Vec2::new(2.0, 2.0)]);
    let first = d.tick(0.0, 10.0);
    assert_eq!(first.len(), 1);
    // No acknowledgement: resent until the deadline (13 s), then given up a second later.
    assert!(d.tick(3.5, 13.5).is_empty(), "past its deadline an attempt is not sent again");
    let retry = d.tick(4.1, 14.1);
    assert_eq!(retry.len(), 1, "attempt 2 to the same (only) robot");
    assert_eq!(retry[0].id.attempt, 2);
    assert_eq!(d.tasks()[0].attempts[0].outcome.as_deref(), Some("robot a did not start it within 3 s"));
}

#[test]
fn a_task_fails_for_good_after_three_failed_attempts() {
    let mut d = Dispatcher::new(room(), Policy::Hungarian);
    d.on_status(0.0, status("a", 1.0, 2.0, None));
    d.submit(0.0, "go", None, vec![Vec2::new(2.0, 2.0)]);
    for attempt in 1..=3 {
        let sent = d.tick(attempt as f64, attempt as f64);
        assert_eq!(sent.len(), 1);
        assert_eq!(sent[0].id.attempt, attempt);
        d.on_status(attempt as f64, status("a", 1.0, 2.0, Some(sent[0].id)));
        d.on_result(attempt as f64, &result("a", sent[0].id, false));
        d.on_status(attempt as f64, status("a", 1.0, 2.0, None));
    }
    assert_eq!(d.tasks()[0].state, TaskState::Failed);
    assert!(d.settled());
    assert!(d.tick(10.0, 10.0).is_empty());
}

#[test]
fn a_direct_request_waits_for_its_robot() {
    let mut d = Dispatcher::new(room(), Policy::Hungarian);
    d.on_status(0.0, status("a", 1.0, 2.0, Some(AttemptId { task: 99, attempt: 1 })));
    d.on_status(0.0, status("b", 1.2, 2.0, None));
    d.submit_for(0.0, "for a", None, vec![Vec2::new(1.0, 2.5)], Some("a"));
    d.submit(0.0, "anyone", None, vec![Vec2::new(5.0, 2.0)]);
    let sent = d.tick(0.0, 0.0);
    assert_eq!(sent.len(), 1, "b takes the open task; the one for a waits");
    assert_eq!((sent[0].robot.as_str(), sent[0].id.task), ("b", 1));
    d.on_status(1.0, status("a", 1.0, 2.0, None));
    let sent = d.tick(1.0, 1.0);
    let for_a = sent.iter().find(|x| x.id.task == 0).expect("the direct request goes out once a is free");
    assert_eq!(for_a.robot, "a");
}

#[test]
fn a_restarted_agent_that_reports_idle_has_lost_its_attempt() {
    let mut d = Dispatcher::new(room(), Policy::Hungarian);
    d.on_status(0.0, status("a", 1.0, 2.0, None));
    d.submit(0.0, "go", None, vec![Vec2::new(2.0, 2.0)]);
    let sent = d.tick(0.0, 0.0);
    d.on_status(0.5, status("a", 1.0, 2.0, Some(sent[0].id)));
    d.on_status(2.0, status("a", 1.0, 2.0, None));
    assert_eq!(d.tasks()[0].state, TaskState::Queued);
    assert_eq!(d.tasks()[0].attempts[0].outcome.as_deref(), Some("robot a reported idle without finishing it"));
}

#[test]
fn attempts_cut_short_by_lost_robots_do_not_use_up_the_task() {
    let mut d = Dispatcher::new(room(), Policy::Hungarian);
    d.submit(0.0, "go", None, vec![Vec2::new(2.0, 2.0)]);
    for k in 0..5 {
        let name = format!("r{k}");
        d.robot_joined(k as f64, &name);
        d.on_status(k as f64, status(&name, 1.0, 2.0, None));
        let sent = d.tick(k as f64, k as f64);
        assert_eq!(sent.len(), 1, "attempt {} goes out", k + 1);
        d.on_status(k as f64, status(&name, 1.0, 2.0, Some(sent[0].id)));
        d.robot_lost(k as f64 + 0.5, &name, "gone");
        assert_eq!(d.tasks()[0].state, TaskState::Queued, "five lost robots, still queued");
    }
    assert!(d.tasks()[0].attempts.iter().all(|a| a.robot_lost));
}

#[test]
fn a_cancelled_task_never_starts_or_stops_where_it_runs_and_a_late_result_changes_nothing() {
    let mut d = Dispatcher::new(room(), Policy::Hungarian);
    d.on_status(0.0, status("a", 1.0, 2.0, None));
    d.submit(0.0, "running one", None, vec![Vec2::new(1.5, 2.0)]);
    d.submit(0.0, "queued one", None, vec![Vec2::new(2.5, 2.0)]);
    let sent = d.tick(0.0, 0.0);
    assert_eq!((sent.len(), sent[0].id.task), (1, 0), "one robot, one task handed out");
    let running = sent[0].id;
    d.on_status(0.2, status("a", 1.0, 2.0, Some(running)));
    // The queued task: called off before any robot had it; nobody is to be told.
    assert_eq!(d.cancel(0.3, 1, "by a client"), None);
    assert_eq!(d.tasks()[1].state, TaskState::Cancelled);
    assert!(d.tasks()[1].attempts.is_empty());
    // The running one: its robot is to be told, the attempt ends now with the reason.
    assert_eq!(d.cancel(0.4, 0, "by a client"), Some(("a".to_string(), running)));
    assert_eq!(d.tasks()[0].state, TaskState::Cancelled);
    assert_eq!(d.tasks()[0].attempts[0].outcome.as_deref(), Some("cancelled: by a client"));
    assert!(d.settled(), "both tasks have ended");
    // A second cancel, or the robot's late success, changes nothing and is no duplicate.
    assert_eq!(d.cancel(0.5, 0, "again"), None);
    d.on_result(1.0, &result("a", running, true));
    assert_eq!((d.tasks()[0].state, d.duplicates()), (TaskState::Cancelled, 0));
    // While the robot still reports the attempt it gets nothing new; once idle it does.
    d.submit(1.1, "next", None, vec![Vec2::new(1.5, 2.0)]);
    assert!(d.tick(1.2, 1.2).is_empty(), "the robot has not stopped yet");
    d.on_status(1.3, status("a", 1.0, 2.0, None));
    let next = d.tick(1.4, 1.4);
    assert_eq!((next.len(), next[0].id.task), (1, 2));
    let kinds: Vec<&str> = d.events().iter().filter(|e| e.kind == "cancelled").map(|e| e.what.as_str()).collect();
    assert_eq!(kinds, ["task 1 cancelled: by a client", "task 0 cancelled: by a client"]);
}

#[test]
fn a_task_failed_with_the_fleet_stays_failed_when_its_robot_reports_it_started() {
    let mut d = Dispatcher::new(room(), Policy::Hungarian);
    d.on_status(0.0, status("a", 0.5, 2.0, None));
    d.submit(0.0, "east", None, vec![Vec2::new(5.0, 2.0)]);
    let sent = d.tick(0.0, 100.0);
    assert_eq!(sent.len(), 1);
    // The world dies while the assignment is on its way; the robot then says it began it,
    // and later that it failed (its odometry stopped).
    d.fail_all(0.1, "the world process is gone");
    d.on_status(0.2, status("a", 0.5, 2.0, Some(sent[0].id)));
    assert_eq!(d.tasks()[0].state, TaskState::Failed);
    d.on_result(0.3, &result("a", sent[0].id, false));
    assert_eq!(d.tasks()[0].state, TaskState::Failed);
    assert_eq!(d.tasks()[0].attempts[0].outcome.as_deref(), Some("the world process is gone"));
    assert!(d.settled());
}
