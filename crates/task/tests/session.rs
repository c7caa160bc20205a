//! The Session API the server and the CLI use: parse before anything moves, run, context.

use ferrobot_task::{NoObserver, RunOptions};

#[test]
fn parse_then_run_keeps_the_context_for_it_and_there() {
    let mut s = crate::session(crate::default_world(3).unwrap());
    let spec = s.parse("pick up the red ball").expect("understood");
    let report = s.run("pick up the red ball", &spec, &RunOptions::default(), &mut NoObserver);
    assert!(report.success, "{:?}", report.failure_reason);
    assert_eq!(s.model().robot.holding.as_deref(), Some("red_ball"));
    let report = s.execute("put it in the red bin", &RunOptions::default(), &mut NoObserver).expect("understood");
    assert!(report.success, "{:?}", report.failure_reason);
    let model = s.model();
    let ball = model.objects.iter().find(|o| o.name == "red_ball").unwrap();
    assert_eq!(ball.in_bin.as_deref(), Some("red_bin"));
    assert_eq!(model.robot.holding, None);
}

#[test]
fn unsupported_and_ambiguous_commands_get_an_answer_and_nothing_moves() {
    let mut s = crate::session(crate::default_world(3).unwrap());
    let before = crate::world(&s).robots[0].pose;
    for bad in [
        "",
        "frobnicate the ball",
        "pick up the cube",
        "lift the wall",
        "put it there",
        "pick up the crate",
        "go to narnia",
        "!!!",
    ] {
        match s.parse(bad) {
            Err(c) => assert!(!c.error.is_empty(), "{bad:?}"),
            Ok(spec) => {
                // Understood as language but not doable: the run says why.
                let report = s.run(bad, &spec, &RunOptions::default(), &mut NoObserver);
                assert!(!report.success && report.failure_reason.is_some(), "{bad:?}: {report:?}");
            }
        }
    }
    assert_eq!(crate::world(&s).robots[0].pose, before);
}

#[test]
fn the_estop_handle_blocks_runs_until_reset() {
    let mut s = crate::session(crate::default_world(3).unwrap());
    s.estop().press();
    let report = s.execute("go to the kitchen", &RunOptions::default(), &mut NoObserver).unwrap();
    assert_eq!(report.failure_reason.as_deref(), Some("emergency stop"));
    s.estop().reset();
    let report = s.execute("wait 1 second", &RunOptions::default(), &mut NoObserver).unwrap();
    assert!(report.success);
    let t = crate::world(&s).time_s();
    s.step_idle().expect("idle step");
    assert!(crate::world(&s).time_s() > t);
}

#[test]
fn a_which_one_question_is_answered_by_a_bare_reply() {
    let mut s = crate::session(crate::default_world(3).unwrap());
    let question = s.parse("pick up the cube").unwrap_err();
    assert_eq!(question.kind, ferrobot_task::ClarificationKind::Ambiguous, "{question:?}");
    let reply = question.suggestions.first().expect("the choices are offered").clone();
    let spec = s.parse(&reply).unwrap_or_else(|c| panic!("{reply:?} should finish the question: {c:?}"));
    let report = s.run(&reply, &spec, &RunOptions::default(), &mut NoObserver);
    assert!(report.success, "{:?}", report.failure_reason);
    assert!(s.model().robot.holding.as_deref().is_some_and(|h| h.contains("cube")));
}

#[test]
fn observers_hear_of_every_planned_path() {
    #[derive(Default)]
    struct Paths(Vec<Vec<[f64; 2]>>);
    impl ferrobot_task::Observer for Paths {
        fn on_path(&mut self, path: &[[f64; 2]]) {
            self.0.push(path.to_vec());
        }
    }
    let mut s = crate::session(crate::default_world(3).unwrap());
    let mut paths = Paths::default();
    let report = s.execute("go to the kitchen", &RunOptions::default(), &mut paths).expect("understood");
    assert!(report.success, "{:?}", report.failure_reason);
    let last = paths.0.last().expect("a path was planned");
    let kitchen = s.model().places.iter().find(|p| p.name == "kitchen").unwrap().position;
    let end = last.last().unwrap();
    assert!(last.len() >= 2 && (end[0] - kitchen[0]).hypot(end[1] - kitchen[1]) < 0.5, "{last:?} vs {kitchen:?}");
}
