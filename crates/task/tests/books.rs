//! Books named by what they are about, their author or their title (issue 23): the parser reads
//! "the book about swarms", "the book by Asimov", "the book called Dune"; the resolver ranks the
//! world's books through the library's search; questions are answered from the titles seen and
//! the catalogue.

use ferrobot_task::{ClarificationKind, Context, NoObserver, ObjectQuery, RunOptions, Session, Step, parse_command};

fn book(about: &str) -> ObjectQuery {
    ObjectQuery { kind: Some("book".into()), about: Some(about.into()), ..ObjectQuery::default() }
}

fn first_object(command: &str) -> ObjectQuery {
    let spec = parse_command(command, &Context::default()).unwrap_or_else(|c| panic!("{command}: {}", c.error));
    match spec.steps.into_iter().next() {
        Some(Step::Pick { object } | Step::Find { object } | Step::Bring { object, .. }) => object,
        Some(Step::Place { object: Some(object), .. }) => object,
        other => panic!("{command}: {other:?}"),
    }
}

#[test]
fn the_parser_reads_what_a_book_is_about_by_and_called_and_leaves_places_alone() {
    assert_eq!(first_object("find the book about swarms"), book("swarms"));
    assert_eq!(first_object("pick up the book by Asimov"), book("asimov"));
    assert_eq!(first_object("grab the book called the left hand of darkness"), book("the left hand of darkness"));
    assert_eq!(first_object("bring me the book written by ursula le guin"), book("ursula le guin"));
    assert_eq!(first_object("pick up the book on reinforcement learning"), book("reinforcement learning"));
    // "on the table", "by the window": places, not what the book is about.
    assert_eq!(first_object("pick up the book on the table").about, None);
    let spec = parse_command("find the book about swarms and put it on the top shelf", &Context::default()).unwrap();
    assert_eq!(spec.steps.len(), 2, "{spec:?}");
    assert_eq!(spec.steps[0], Step::Find { object: book("swarms") });
    assert!(matches!(&spec.steps[1], Step::Place { .. }), "{spec:?}");
    let spec = parse_command("put the book about planning on the top shelf", &Context::default()).unwrap();
    assert!(
        matches!(&spec.steps[0], Step::Place { object: Some(q), .. } if q.about.as_deref() == Some("planning")),
        "{spec:?}"
    );
}

/// Needs the sentence model (CI installs it; elsewhere the test says why it skips): the
/// keyword ranking alone orders these books differently.
fn model_present() -> bool {
    ferrobot_books::model_or_skip().unwrap().is_some()
}

fn session() -> Session {
    Session::new(Box::new(ferrobot_sim3d::ArmRobot::bookshelf(7).expect("the bundled arm world loads")))
}

#[test]
fn questions_about_books_are_answered_from_the_titles_here_and_the_catalogue() {
    if !model_present() {
        return;
    }
    let session = session();
    let planning = session.ask("which books are about planning?").expect("a question");
    assert!(planning.contains("'Planning Algorithms' (the blue book)"), "{planning}");
    let le_guin = session.ask("is there a book by Le Guin?").expect("a question");
    assert!(le_guin.starts_with("No. None of the books here is about le guin"), "{le_guin}");
    assert!(le_guin.contains("Ursula K. Le Guin"), "the catalogue's answer: {le_guin}");
    let swarms = session.ask("is there a book about swarms?").expect("a question");
    assert!(swarms.starts_with("Yes."), "{swarms}");
}

#[test]
fn find_the_book_about_swarms_and_put_it_on_the_top_shelf() {
    if !model_present() {
        return;
    }
    assert_the_red_book_ends_on_the_top_shelf("find the book about swarms and put it on the top shelf");
}

/// Runs `command` on the bundled arm world; it succeeds without a safety violation and the red
/// book (Swarm Intelligence) ends on the top shelf.
fn assert_the_red_book_ends_on_the_top_shelf(command: &str) {
    let mut session = session();
    let spec = session.parse(command).unwrap_or_else(|c| panic!("{}", c.error));
    let report = session.run(command, &spec, &RunOptions::default(), &mut NoObserver);
    assert!(report.success, "{command}: {:?}: {:#?}", report.failure_reason, report.events);
    assert_eq!(report.safety_violations, 0);
    let scene = session.robot().scene();
    let red = scene.objects().iter().position(|o| o.colour_name.as_deref() == Some("red")).expect("the red book");
    assert_eq!(scene.bin_of(red).map(|b| scene.bins()[b].name.as_str()), Some("top shelf"), "{command}");
}

#[test]
fn a_book_that_is_not_here_gets_the_titles_that_are_and_the_catalogues_answer() {
    if !model_present() {
        return;
    }
    let session = session();
    let model = session.model();
    let plan = |command: &str| {
        let spec = parse_command(command, &Context::default()).expect("parses");
        ferrobot_task::resolve(&spec, &model, &mut Context::default())
    };
    let plan = plan("pick up the book about cooking").expect_err("no cookbook on these shelves");
    assert_eq!(plan.kind, ClarificationKind::NotFound);
    assert!(
        plan.error.starts_with("I can't see a book about cooking: the books here are 'Swarm Intelligence'"),
        "{}",
        plan.error
    );
    assert!(plan.error.contains("the catalogue's best match is"), "{}", plan.error);
    // A type word no object has, in a world of titled books, is what the book is about.
    let spec = parse_command("pick up the Asimov", &Context::default()).expect("parses");
    let plan = ferrobot_task::resolve(&spec, &model, &mut Context::default()).expect_err("no Asimov here");
    assert!(plan.error.starts_with("I can't see a book about asimov"), "{}", plan.error);
}

/// The capstone's own words: "the shelf" on the arm world, where the one shelf to put things
/// on is the top board (a drop zone named "top shelf").
#[test]
fn find_the_red_book_and_move_it_to_the_shelf() {
    assert_the_red_book_ends_on_the_top_shelf("find the red book and move it to the shelf");
}
