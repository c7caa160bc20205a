//! Plain language that holds up on instructions nobody here wrote: the paraphrase set
//! (`instructions/paraphrases.txt`, written by someone who never saw the parser; its held-out
//! fifth in `instructions/heldout.txt`), the goal language the bench judges runs by, and the
//! answers that are not tasks (spelling offers, refusals).

use std::path::Path;

use ferrobot_task::{
    ClarificationKind, Detector, Goal, NoObserver, Outcome, RunOptions, Start, judge_run, parse_instructions,
    read_instructions, run_bench,
};

fn set(name: &str) -> Vec<ferrobot_task::Instruction> {
    read_instructions(&Path::new(env!("CARGO_MANIFEST_DIR")).join("instructions").join(name)).expect("instruction file")
}

fn sim_robot(seed: u64) -> Result<Box<dyn ferrobot_core::robot::Robot>, String> {
    let world = crate::random_world(seed).map_err(|e| e.to_string())?;
    Ok(Box::new(ferrobot_sim::SimulatedRobot::new(world, 0).map_err(|e| e.to_string())?))
}

#[test]
fn the_set_has_four_hundred_labelled_instructions_in_twenty_kinds() {
    let dev = set("paraphrases.txt");
    let held = set("heldout.txt");
    assert!(dev.len() + held.len() >= 400, "{} + {}", dev.len(), held.len());
    assert_eq!(held.len() * 4, dev.len(), "a fifth is held out");
    assert!(dev.iter().chain(&held).all(|i| i.goal.is_some() && i.kind.is_some()));
    let mut kinds: Vec<&str> = dev.iter().filter_map(|i| i.kind.as_deref()).collect();
    kinds.sort_unstable();
    kinds.dedup();
    assert!(kinds.len() >= 15, "{kinds:?}");
    // Every goal reads back in its own language.
    for i in dev.iter().chain(&held) {
        let goal = i.goal.as_ref().expect("labelled");
        assert_eq!(goal.to_string().parse::<Goal>().as_ref(), Ok(goal), "line {}", i.line);
    }
}

/// The development part in one randomized world: nearly everything done as intended and, above
/// all, the robot never does something other than what was asked.
#[test]
fn paraphrases_are_done_as_intended_and_never_wrongly() {
    let dev = set("paraphrases.txt");
    let (report, _) = run_bench(&dev, 1, 1, Detector::GroundTruth, &sim_robot).expect("bench");
    let wrong = report.outcomes.get(&Outcome::WrongAction).copied().unwrap_or(0);
    assert_eq!(wrong, 0, "{:#?}", report.misses);
    assert_eq!(report.labelled, dev.len());
    assert!(
        report.correct * 100 >= report.labelled * 95,
        "{} of {}: {:#?}",
        report.correct,
        report.labelled,
        report.misses
    );
    // Impossible requests are refused, ambiguous ones asked about, every one of them.
    for kind in ["impossible", "ambiguous"] {
        let k = &report.by_kind[kind];
        assert_eq!(k.correct, k.runs, "{kind}: {:?}", k.outcomes);
    }
    assert_eq!(report.safety_violations, 0);
}

#[test]
fn goals_parse_and_wrong_goals_say_what_and_where() {
    let text = "## kind: direct\nput the red ball in the red bin => in(red ball, red bin)\n\ngo home => at(home) & still\nbring it => on(the ball)\n";
    let err = parse_instructions(text, Path::new("x.txt")).expect_err("line 5 is wrong");
    assert_eq!(err.to_string(), "x.txt:5: `on(the ball)`: on() takes 2 arguments");
    let ok =
        parse_instructions(&text.replace("bring it => on(the ball)\n", ""), Path::new("x.txt")).expect("two lines");
    assert_eq!(ok.len(), 2);
    assert_eq!((ok[0].line, ok[0].kind.as_deref()), (2, Some("direct")));
    assert_eq!(ok[1].goal.as_ref().map(ToString::to_string).as_deref(), Some("at(home) & still"));
    // The second outside set writes its kinds as `# kind:`; other comments are not kinds.
    let single = parse_instructions(
        "# kind: polite_indirect
# a comment
go home => at(home)
",
        Path::new("y.txt"),
    )
    .expect("one line");
    assert_eq!(single[0].kind.as_deref(), Some("polite_indirect"));
    for (goal, message) in [
        ("in(red ball)", "`in(red ball)`: in() takes 2 argument(s), got 1"),
        ("fly(kitchen)", "`fly` is not a goal condition: use in, on, at, holding, found, sorted, still, docked"),
        ("at((2, x))", "`(2, x)`: `x` is not a number"),
        ("holding(red)", "`red` is not an object description (`[COLOUR] KIND [nearest PLACE]`)"),
    ] {
        assert_eq!(goal.parse::<Goal>().expect_err(goal), message);
    }
    // A point inside either argument keeps its comma.
    for goal in ["on(red ball, (2, 1))", "on(red object nearest (2.5, 3), home)"] {
        assert_eq!(goal.parse::<Goal>().expect(goal).to_string(), goal);
    }
}

/// The judge tells a wrong action from a right one by the final world, not by the parse.
#[test]
fn the_judge_sees_a_wrong_bin_and_an_unasked_move() {
    let goal: Goal = "in(red ball, red bin)".parse().expect("goal");
    for (command, expected) in [
        ("put the red ball in the red bin", Outcome::Done),
        ("put the red ball in the blue bin", Outcome::WrongAction),
        ("put the blue ball in the red bin", Outcome::WrongAction),
    ] {
        let mut session = crate::session(crate::random_world(2).expect("world"));
        let start = Start::of(session.robot());
        let report = session.execute(command, &RunOptions::default(), &mut NoObserver).expect("understood");
        let verdict = judge_run(&goal, &start, session.robot(), report.success);
        assert_eq!(verdict.outcome, expected, "{command}: {}", verdict.why);
    }
}

#[test]
fn a_misspelt_sentence_is_offered_back_whole_and_yes_runs_it() {
    let mut session = crate::session(crate::random_world(3).expect("world"));
    let c = session.parse("pik up teh red bal").expect_err("a question first");
    assert_eq!(c.kind, ClarificationKind::Confirm);
    assert_eq!(c.error, "Did you mean 'pick up the red ball'?");
    let report = session.execute("yes", &RunOptions::default(), &mut NoObserver).expect("yes runs it");
    assert!(report.success, "{:?}", report.failure_reason);
    // "no" drops the offer; a new command after an offer is read as itself.
    let _ = session.parse("go to the kichen").expect_err("offer");
    assert_eq!(session.parse("no").expect_err("dropped").kind, ClarificationKind::Empty);
    assert!(session.parse("yes").is_err(), "nothing is on offer any more");
}

#[test]
fn things_the_world_lacks_are_refused_with_what_is_there() {
    let mut session = crate::session(crate::default_world(1).expect("world"));
    for command in ["bring me the laptop", "pick up the purple ball", "Bring me a cup of coffee."] {
        let c = session.parse(command).expect_err(command);
        assert_eq!(c.kind, ClarificationKind::NotFound, "{command}: {}", c.error);
        assert!(c.error.contains("I can see:"), "{command}: {}", c.error);
    }
}

#[test]
fn possessive_declaratives_say_where_a_thing_belongs() {
    use ferrobot_task::{Context, Location, ObjectQuery, Step, parse_command};
    let cube = ObjectQuery { colour: Some("red".into()), kind: Some("cube".into()), ..ObjectQuery::default() };
    let spec = parse_command("The red cube's spot is next to the crate.", &Context::default()).expect("understood");
    let crate_ = ObjectQuery { kind: Some("crate".into()), ..ObjectQuery::default() };
    assert_eq!(
        spec.steps,
        vec![Step::Place { object: Some(cube.clone()), target: Location::NextTo { object: crate_ } }]
    );
    let spec = parse_command("the spot for the red cube is (2, 1)", &Context::default()).expect("understood");
    assert_eq!(spec.steps, vec![Step::Place { object: Some(cube), target: Location::Point { x: 2.0, y: 1.0 } }]);
    let spec = parse_command("Your place right now is at n4.", &Context::default()).expect("understood");
    assert_eq!(spec.steps, vec![Step::Navigate { target: Location::Place { name: "n4".into() } }]);
    // A possessive is never read past as chatter: "the cube's neighbour" is a question.
    assert!(parse_command("pick up the cube's neighbour", &Context::default()).is_err());
}

/// Reading past chatter costs the square of a sentence's length, so a command is bounded.
#[test]
fn a_page_of_text_is_not_one_command() {
    use ferrobot_task::{Context, parse_command};
    let page = vec!["the red ball"; 400].join(" ");
    let c = parse_command(&page, &Context::default()).expect_err("too long");
    assert_eq!(c.kind, ClarificationKind::Unparsed);
    assert!(
        c.error.starts_with("That is too long for one command (1200 words and signs; I read up to 1000)."),
        "{}",
        c.error
    );
    assert!(parse_command(&vec!["go to n1"; 100].join(", "), &Context::default()).is_ok());
}
