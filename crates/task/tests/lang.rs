//! The command language: commands with their exact `TaskSpec`, the answers to commands that
//! can't be done, context across commands, and property tests that nothing panics.

use ferrobot_task::{
    BinInfo, ClarificationKind, Context, Location, ModelSource, ObjectInfo, ObjectQuery, PlaceInfo, PlaceKind,
    RobotInfo, Step, TaskSpec, WorldModel, parse_command, resolve, vocabulary,
};
use proptest::prelude::*;

fn spec(json: &str) -> TaskSpec {
    serde_json::from_str(json).unwrap_or_else(|e| panic!("bad expected spec {json}: {e}"))
}

fn check(cases: &[(&str, &str)]) {
    for (text, expected) in cases {
        match parse_command(text, &Context::default()) {
            Ok(got) => assert_eq!(got, spec(expected), "{text}"),
            Err(c) => panic!("{text}: {c}"),
        }
    }
}

const RED_BALL: &str = r#"{"colour":"red","kind":"ball"}"#;

#[test]
fn pick_synonyms() {
    let pick_red_ball = format!(r#"{{"steps":[{{"action":"pick","object":{RED_BALL}}}]}}"#);
    for text in [
        "pick up the red ball",
        "Pick the red ball up",
        "grab the red ball",
        "take the red ball",
        "lift the red ball",
        "lift up the red ball",
        "get the red ball",
        "grasp the red ball",
        "collect the red ball",
        "PICK UP THE RED BALL!!!",
        "please pick up the red ball",
        "could you pick up the red ball, please?",
        "can you kindly grab the red ball now",
        "robot, pick up the red ball",
        "the robot should pick up the red ball",
        "I want you to pick up the red ball",
        "I'd like you to take the red ball",
        "hey robot, would you lift the red ball for me? thank you",
        "pick up red ball",
    ] {
        check(&[(text, &pick_red_ball)]);
    }
}

#[test]
fn commands_and_their_specs() {
    check(&[
        // place / put / drop
        (
            "put the red ball in the red bin",
            r#"{"steps":[{"action":"place","object":{"colour":"red","kind":"ball"},"target":{"kind":"bin","colour":"red"}}]}"#,
        ),
        (
            "place the blue cube into the blue bin",
            r#"{"steps":[{"action":"place","object":{"colour":"blue","kind":"cube"},"target":{"kind":"bin","colour":"blue"}}]}"#,
        ),
        ("drop it in the bin", r#"{"steps":[{"action":"place","object":null,"target":{"kind":"bin"}}]}"#),
        (
            "drop off the book at n3",
            r#"{"steps":[{"action":"place","object":{"kind":"book"},"target":{"kind":"place","name":"n3"}}]}"#,
        ),
        (
            "set the cup down on the shelf",
            r#"{"steps":[{"action":"place","object":{"kind":"cup"},"target":{"kind":"place","name":"shelf"}}]}"#,
        ),
        (
            "put the bottle on shelf b",
            r#"{"steps":[{"action":"place","object":{"kind":"bottle"},"target":{"kind":"place","name":"shelf_b"}}]}"#,
        ),
        (
            "put the can on shelf 2",
            r#"{"steps":[{"action":"place","object":{"kind":"can"},"target":{"kind":"place","name":"shelf_2"}}]}"#,
        ),
        (
            "put all red objects in the red bin",
            r#"{"steps":[{"action":"place","object":{"colour":"red","selector":"all"},"target":{"kind":"bin","colour":"red"}}]}"#,
        ),
        (
            "put the red ball in its bin",
            r#"{"steps":[{"action":"place","object":{"colour":"red","kind":"ball"},"target":{"kind":"bin"}}]}"#,
        ),
        (
            "put the blue ball where it belongs",
            r#"{"steps":[{"action":"place","object":{"colour":"blue","kind":"ball"},"target":{"kind":"bin"}}]}"#,
        ),
        (
            "put the ball in the matching bin",
            r#"{"steps":[{"action":"place","object":{"kind":"ball"},"target":{"kind":"bin"}}]}"#,
        ),
        (
            "put the toys away",
            r#"{"steps":[{"action":"place","object":{"kind":"toy","selector":"all"},"target":{"kind":"bin"}}]}"#,
        ),
        (
            "put the ball into red_bin",
            r#"{"steps":[{"action":"place","object":{"kind":"ball"},"target":{"kind":"bin","name":"red_bin"}}]}"#,
        ),
        (
            "place the ball next to the blue box",
            r#"{"steps":[{"action":"place","object":{"kind":"ball"},"target":{"kind":"next_to","object":{"colour":"blue","kind":"box"}}}]}"#,
        ),
        (
            "put the mug beside the green bottle",
            r#"{"steps":[{"action":"place","object":{"kind":"mug"},"target":{"kind":"next_to","object":{"colour":"green","kind":"bottle"}}}]}"#,
        ),
        (
            "move the red ball to the red bin",
            r#"{"steps":[{"action":"place","object":{"colour":"red","kind":"ball"},"target":{"kind":"bin","colour":"red"}}]}"#,
        ),
        (
            "carry the book to the kitchen",
            r#"{"steps":[{"action":"place","object":{"kind":"book"},"target":{"kind":"place","name":"kitchen"}}]}"#,
        ),
        (
            "take the green cube to n4",
            r#"{"steps":[{"action":"place","object":{"colour":"green","kind":"cube"},"target":{"kind":"place","name":"n4"}}]}"#,
        ),
        (
            "return the book to the shelf",
            r#"{"steps":[{"action":"place","object":{"kind":"book"},"target":{"kind":"place","name":"shelf"}}]}"#,
        ),
        // bring / fetch
        (
            "bring me the blue ball",
            r#"{"steps":[{"action":"bring","object":{"colour":"blue","kind":"ball"},"target":{"kind":"home"}}]}"#,
        ),
        (
            "fetch the red ball",
            r#"{"steps":[{"action":"bring","object":{"colour":"red","kind":"ball"},"target":{"kind":"home"}}]}"#,
        ),
        ("bring the book here", r#"{"steps":[{"action":"bring","object":{"kind":"book"},"target":{"kind":"home"}}]}"#),
        (
            "bring the cup back to me",
            r#"{"steps":[{"action":"bring","object":{"kind":"cup"},"target":{"kind":"home"}}]}"#,
        ),
        (
            "get me the yellow dumbbell",
            r#"{"steps":[{"action":"bring","object":{"colour":"yellow","kind":"dumbbell"},"target":{"kind":"home"}}]}"#,
        ),
        (
            "hand me a bottle",
            r#"{"steps":[{"action":"bring","object":{"kind":"bottle","selector":"any"},"target":{"kind":"home"}}]}"#,
        ),
        (
            "deliver the package to the dock",
            r#"{"steps":[{"action":"bring","object":{"kind":"package"},"target":{"kind":"dock"}}]}"#,
        ),
        (
            "bring the red ball to the red bin",
            r#"{"steps":[{"action":"bring","object":{"colour":"red","kind":"ball"},"target":{"kind":"bin","colour":"red"}}]}"#,
        ),
        // navigate: every location form
        ("go to n4", r#"{"steps":[{"action":"navigate","target":{"kind":"place","name":"n4"}}]}"#),
        ("go to node 4", r#"{"steps":[{"action":"navigate","target":{"kind":"place","name":"n4"}}]}"#),
        ("move to (3, 4)", r#"{"steps":[{"action":"navigate","target":{"kind":"point","x":3.0,"y":4.0}}]}"#),
        ("drive to x 3 y 4", r#"{"steps":[{"action":"navigate","target":{"kind":"point","x":3.0,"y":4.0}}]}"#),
        ("navigate to 3, 4", r#"{"steps":[{"action":"navigate","target":{"kind":"point","x":3.0,"y":4.0}}]}"#),
        ("head to x=3 y=4", r#"{"steps":[{"action":"navigate","target":{"kind":"point","x":3.0,"y":4.0}}]}"#),
        ("go to x: 1.5, y: -2", r#"{"steps":[{"action":"navigate","target":{"kind":"point","x":1.5,"y":-2.0}}]}"#),
        ("go to y 2 x 1", r#"{"steps":[{"action":"navigate","target":{"kind":"point","x":1.0,"y":2.0}}]}"#),
        ("go to the point 1.5 2", r#"{"steps":[{"action":"navigate","target":{"kind":"point","x":1.5,"y":2.0}}]}"#),
        (
            "travel to position (0.5, 0.25)",
            r#"{"steps":[{"action":"navigate","target":{"kind":"point","x":0.5,"y":0.25}}]}"#,
        ),
        ("go to [2 m, 3 m]", r#"{"steps":[{"action":"navigate","target":{"kind":"point","x":2.0,"y":3.0}}]}"#),
        ("go to the kitchen", r#"{"steps":[{"action":"navigate","target":{"kind":"place","name":"kitchen"}}]}"#),
        (
            "go to the living room",
            r#"{"steps":[{"action":"navigate","target":{"kind":"place","name":"living_room"}}]}"#,
        ),
        ("walk over to the door", r#"{"steps":[{"action":"navigate","target":{"kind":"place","name":"door"}}]}"#),
        ("go to shelf_a", r#"{"steps":[{"action":"navigate","target":{"kind":"place","name":"shelf_a"}}]}"#),
        ("go to the red bin", r#"{"steps":[{"action":"navigate","target":{"kind":"bin","colour":"red"}}]}"#),
        ("go to the dock", r#"{"steps":[{"action":"navigate","target":{"kind":"dock"}}]}"#),
        ("go to the charging station", r#"{"steps":[{"action":"navigate","target":{"kind":"dock"}}]}"#),
        (
            "go to the red ball",
            r#"{"steps":[{"action":"navigate","target":{"kind":"next_to","object":{"colour":"red","kind":"ball"}}}]}"#,
        ),
        (
            "go next to the blue box",
            r#"{"steps":[{"action":"navigate","target":{"kind":"next_to","object":{"colour":"blue","kind":"box"}}}]}"#,
        ),
        (
            "approach the green cube",
            r#"{"steps":[{"action":"navigate","target":{"kind":"next_to","object":{"colour":"green","kind":"cube"}}}]}"#,
        ),
        ("go near n2", r#"{"steps":[{"action":"navigate","target":{"kind":"place","name":"n2"}}]}"#),
        // return / charge
        ("go home", r#"{"steps":[{"action":"return"}]}"#),
        ("come back", r#"{"steps":[{"action":"return"}]}"#),
        ("return", r#"{"steps":[{"action":"return"}]}"#),
        ("return home", r#"{"steps":[{"action":"return"}]}"#),
        ("go back", r#"{"steps":[{"action":"return"}]}"#),
        ("come here", r#"{"steps":[{"action":"return"}]}"#),
        ("go to where you started", r#"{"steps":[{"action":"return"}]}"#),
        ("charge", r#"{"steps":[{"action":"charge"}]}"#),
        ("go charge", r#"{"steps":[{"action":"charge"}]}"#),
        ("go and charge your battery", r#"{"steps":[{"action":"charge"}]}"#),
        ("dock", r#"{"steps":[{"action":"charge"}]}"#),
        ("recharge at the dock", r#"{"steps":[{"action":"charge"}]}"#),
        // find
        ("find the red ball", r#"{"steps":[{"action":"find","object":{"colour":"red","kind":"ball"}}]}"#),
        ("look for the blue ball", r#"{"steps":[{"action":"find","object":{"colour":"blue","kind":"ball"}}]}"#),
        (
            "search for all the red things",
            r#"{"steps":[{"action":"find","object":{"colour":"red","selector":"all"}}]}"#,
        ),
        (
            "locate the leftmost ball",
            r#"{"steps":[{"action":"find","object":{"kind":"ball","selector":"left_most"}}]}"#,
        ),
        ("where is the yellow cup?", r#"{"steps":[{"action":"find","object":{"colour":"yellow","kind":"cup"}}]}"#),
        ("pickup the red ball", r#"{"steps":[{"action":"pick","object":{"colour":"red","kind":"ball"}}]}"#),
        (
            "search the kitchen for the red ball",
            r#"{"steps":[{"action":"navigate","target":{"kind":"place","name":"kitchen"}},{"action":"find","object":{"colour":"red","kind":"ball"}}]}"#,
        ),
        (
            "look around n4 for a cup",
            r#"{"steps":[{"action":"navigate","target":{"kind":"place","name":"n4"}},{"action":"find","object":{"kind":"cup","selector":"any"}}]}"#,
        ),
        ("look around for the cup", r#"{"steps":[{"action":"find","object":{"kind":"cup"}}]}"#),
        ("go find a book", r#"{"steps":[{"action":"find","object":{"kind":"book","selector":"any"}}]}"#),
        (
            "go and get the ball next to the blue box",
            r#"{"steps":[{"action":"pick","object":{"kind":"ball","near":{"kind":"next_to","object":{"colour":"blue","kind":"box"}}}}]}"#,
        ),
        // sort
        ("sort the objects", r#"{"steps":[{"action":"sort","objects":{"selector":"all"}}]}"#),
        ("sort everything", r#"{"steps":[{"action":"sort","objects":{"selector":"all"}}]}"#),
        ("tidy up", r#"{"steps":[{"action":"sort","objects":{"selector":"all"}}]}"#),
        ("tidy up the room", r#"{"steps":[{"action":"sort","objects":{"selector":"all"}}]}"#),
        ("clean up", r#"{"steps":[{"action":"sort","objects":{"selector":"all"}}]}"#),
        (
            "organize the balls into their bins",
            r#"{"steps":[{"action":"sort","objects":{"kind":"ball","selector":"all"}}]}"#,
        ),
        ("organise every book", r#"{"steps":[{"action":"sort","objects":{"kind":"book","selector":"all"}}]}"#),
        (
            "sort the red things by colour",
            r#"{"steps":[{"action":"sort","objects":{"colour":"red","selector":"all"}}]}"#,
        ),
        (
            "sort all the cubes into the matching bins",
            r#"{"steps":[{"action":"sort","objects":{"kind":"cube","selector":"all"}}]}"#,
        ),
        (
            "sort the balls into the blue bin",
            r#"{"steps":[{"action":"place","object":{"kind":"ball","selector":"all"},"target":{"kind":"bin","colour":"blue"}}]}"#,
        ),
        // follow the line
        ("follow the line to n4", r#"{"steps":[{"action":"follow_line","target":{"kind":"place","name":"n4"}}]}"#),
        (
            "follow the yellow line until you reach n7",
            r#"{"steps":[{"action":"follow_line","target":{"kind":"place","name":"n7"}}]}"#,
        ),
        ("follow the track to node 2", r#"{"steps":[{"action":"follow_line","target":{"kind":"place","name":"n2"}}]}"#),
        ("follow the line home", r#"{"steps":[{"action":"follow_line","target":{"kind":"home"}}]}"#),
        // stop / wait
        ("stop", r#"{"steps":[{"action":"stop"}]}"#),
        ("halt!", r#"{"steps":[{"action":"stop"}]}"#),
        ("Stop moving now.", r#"{"steps":[{"action":"stop"}]}"#),
        ("emergency stop", r#"{"steps":[{"action":"stop"}]}"#),
        ("freeze", r#"{"steps":[{"action":"stop"}]}"#),
        ("wait", r#"{"steps":[{"action":"wait","seconds":1.0}]}"#),
        ("wait 5 seconds", r#"{"steps":[{"action":"wait","seconds":5.0}]}"#),
        ("wait for 2.5 s", r#"{"steps":[{"action":"wait","seconds":2.5}]}"#),
        ("wait for three seconds", r#"{"steps":[{"action":"wait","seconds":3.0}]}"#),
        ("wait twenty five seconds", r#"{"steps":[{"action":"wait","seconds":25.0}]}"#),
        ("pause for a minute", r#"{"steps":[{"action":"wait","seconds":60.0}]}"#),
        ("wait half a minute", r#"{"steps":[{"action":"wait","seconds":30.0}]}"#),
        ("wait a couple of seconds", r#"{"steps":[{"action":"wait","seconds":2.0}]}"#),
        ("hold on a moment", r#"{"steps":[{"action":"wait","seconds":1.0}]}"#),
        ("stay here for 10 seconds", r#"{"steps":[{"action":"wait","seconds":10.0}]}"#),
        // selectors, sizes, quantifiers
        ("pick up the nearest ball", r#"{"steps":[{"action":"pick","object":{"kind":"ball","selector":"nearest"}}]}"#),
        (
            "grab the closest red cube",
            r#"{"steps":[{"action":"pick","object":{"colour":"red","kind":"cube","selector":"nearest"}}]}"#,
        ),
        (
            "pick up the farthest book",
            r#"{"steps":[{"action":"pick","object":{"kind":"book","selector":"farthest"}}]}"#,
        ),
        ("take the furthest can", r#"{"steps":[{"action":"pick","object":{"kind":"can","selector":"farthest"}}]}"#),
        ("take the right-most can", r#"{"steps":[{"action":"pick","object":{"kind":"can","selector":"right_most"}}]}"#),
        (
            "grab the left most block",
            r#"{"steps":[{"action":"pick","object":{"kind":"block","selector":"left_most"}}]}"#,
        ),
        (
            "pick up the cube on the right",
            r#"{"steps":[{"action":"pick","object":{"kind":"cube","selector":"right_most"}}]}"#,
        ),
        ("pick up the small ball", r#"{"steps":[{"action":"pick","object":{"kind":"ball","size":"small"}}]}"#),
        ("get the big box", r#"{"steps":[{"action":"pick","object":{"kind":"box","size":"large"}}]}"#),
        (
            "grab the little grey mug",
            r#"{"steps":[{"action":"pick","object":{"colour":"grey","kind":"mug","size":"small"}}]}"#,
        ),
        ("pick up the gray mug", r#"{"steps":[{"action":"pick","object":{"colour":"grey","kind":"mug"}}]}"#),
        ("pick up the red one", r#"{"steps":[{"action":"pick","object":{"colour":"red"}}]}"#),
        ("pick up any object", r#"{"steps":[{"action":"pick","object":{"selector":"any"}}]}"#),
        (
            "put every book on the shelf",
            r#"{"steps":[{"action":"place","object":{"kind":"book","selector":"all"},"target":{"kind":"place","name":"shelf"}}]}"#,
        ),
        (
            "put each bottle in the green bin",
            r#"{"steps":[{"action":"place","object":{"kind":"bottle","selector":"all"},"target":{"kind":"bin","colour":"green"}}]}"#,
        ),
        (
            "put both balls in the blue bin",
            r#"{"steps":[{"action":"place","object":{"kind":"ball","selector":"all"},"target":{"kind":"bin","colour":"blue"}}]}"#,
        ),
        (
            "put all the red things in the red bin",
            r#"{"steps":[{"action":"place","object":{"colour":"red","selector":"all"},"target":{"kind":"bin","colour":"red"}}]}"#,
        ),
        (
            "put everything in its bin",
            r#"{"steps":[{"action":"place","object":{"selector":"all"},"target":{"kind":"bin"}}]}"#,
        ),
        (
            "bring me all of the cans",
            r#"{"steps":[{"action":"bring","object":{"kind":"can","selector":"all"},"target":{"kind":"home"}}]}"#,
        ),
        ("pick up the dumbells", r#"{"steps":[{"action":"pick","object":{"kind":"dumbbell","selector":"all"}}]}"#),
        ("pick up red_ball", r#"{"steps":[{"action":"pick","object":{"name":"red_ball"}}]}"#),
        // relations inside object phrases
        (
            "pick up the red ball near n2",
            r#"{"steps":[{"action":"pick","object":{"colour":"red","kind":"ball","near":{"kind":"place","name":"n2"}}}]}"#,
        ),
        (
            "pick up the red ball near red_bin",
            r#"{"steps":[{"action":"pick","object":{"colour":"red","kind":"ball","near":{"kind":"bin","name":"red_bin"}}}]}"#,
        ),
        (
            "grab the ball next to the blue box",
            r#"{"steps":[{"action":"pick","object":{"kind":"ball","near":{"kind":"next_to","object":{"colour":"blue","kind":"box"}}}}]}"#,
        ),
        (
            "pick up the cup from the shelf",
            r#"{"steps":[{"action":"pick","object":{"kind":"cup","near":{"kind":"place","name":"shelf"}}}]}"#,
        ),
        (
            "pick up the ball at (3.1, 1)",
            r#"{"steps":[{"action":"pick","object":{"kind":"ball","near":{"kind":"point","x":3.1,"y":1.0}}}]}"#,
        ),
        (
            "put the ball near the green cube in the red bin",
            r#"{"steps":[{"action":"place","object":{"kind":"ball","near":{"kind":"next_to","object":{"colour":"green","kind":"cube"}}},"target":{"kind":"bin","colour":"red"}}]}"#,
        ),
    ]);
}

#[test]
fn sequences_and_pronouns_within_a_command() {
    check(&[
        (
            "pick up the red ball, then put it in the red bin",
            r#"{"steps":[{"action":"pick","object":{"colour":"red","kind":"ball"}},{"action":"place","object":{"colour":"red","kind":"ball"},"target":{"kind":"bin","colour":"red"}}]}"#,
        ),
        (
            "go to n4 and wait 3 seconds and then come back",
            r#"{"steps":[{"action":"navigate","target":{"kind":"place","name":"n4"}},{"action":"wait","seconds":3.0},{"action":"return"}]}"#,
        ),
        (
            "Pick up the red ball. Go to n4. Drop it there.",
            r#"{"steps":[{"action":"pick","object":{"colour":"red","kind":"ball"}},{"action":"navigate","target":{"kind":"place","name":"n4"}},{"action":"place","object":{"colour":"red","kind":"ball"},"target":{"kind":"place","name":"n4"}}]}"#,
        ),
        (
            "find the blue book; after that bring it to me",
            r#"{"steps":[{"action":"find","object":{"colour":"blue","kind":"book"}},{"action":"bring","object":{"colour":"blue","kind":"book"},"target":{"kind":"home"}}]}"#,
        ),
        (
            "first go to (1, 1), next wait, finally charge",
            r#"{"steps":[{"action":"navigate","target":{"kind":"point","x":1.0,"y":1.0}},{"action":"wait","seconds":1.0},{"action":"charge"}]}"#,
        ),
        (
            "pick up the red ball and the blue ball",
            r#"{"steps":[{"action":"pick","object":{"colour":"red","kind":"ball"}},{"action":"pick","object":{"colour":"blue","kind":"ball"}}]}"#,
        ),
        (
            "find all the red things then put them in the red bin",
            r#"{"steps":[{"action":"find","object":{"colour":"red","selector":"all"}},{"action":"place","object":{"colour":"red","selector":"all"},"target":{"kind":"bin","colour":"red"}}]}"#,
        ),
        (
            "grab the cup and go to the kitchen and put it down there",
            r#"{"steps":[{"action":"pick","object":{"kind":"cup"}},{"action":"navigate","target":{"kind":"place","name":"kitchen"}},{"action":"place","object":{"kind":"cup"},"target":{"kind":"place","name":"kitchen"}}]}"#,
        ),
        (
            "go to n2 & pick up the nearest ball",
            r#"{"steps":[{"action":"navigate","target":{"kind":"place","name":"n2"}},{"action":"pick","object":{"kind":"ball","selector":"nearest"}}]}"#,
        ),
        (
            "find the green cube then go to it and go there again",
            r#"{"steps":[{"action":"find","object":{"colour":"green","kind":"cube"}},{"action":"navigate","target":{"kind":"next_to","object":{"colour":"green","kind":"cube"}}},{"action":"navigate","target":{"kind":"next_to","object":{"colour":"green","kind":"cube"}}}]}"#,
        ),
        (
            "look for the red cup, pick that one up and bring it here",
            r#"{"steps":[{"action":"find","object":{"colour":"red","kind":"cup"}},{"action":"pick","object":{"colour":"red","kind":"cup"}},{"action":"bring","object":{"colour":"red","kind":"cup"},"target":{"kind":"home"}}]}"#,
        ),
        (
            "stop. wait 2 seconds. go home.",
            r#"{"steps":[{"action":"stop"},{"action":"wait","seconds":2.0},{"action":"return"}]}"#,
        ),
    ]);
}

#[test]
fn context_carries_it_them_and_there_across_commands() {
    let mut ctx = Context::default();
    ctx.remember_objects(&["red_ball"]);
    ctx.remember_place(Location::Place { name: "n4".into() });
    let named = |n: &str| ObjectQuery { name: Some(n.into()), ..ObjectQuery::default() };
    let got = parse_command("put it there", &ctx).unwrap_or_else(|c| panic!("{c}"));
    assert_eq!(
        got.steps,
        vec![Step::Place { object: Some(named("red_ball")), target: Location::Place { name: "n4".into() } }]
    );
    let got = parse_command("pick up that one", &ctx).unwrap_or_else(|c| panic!("{c}"));
    assert_eq!(got.steps, vec![Step::Pick { object: named("red_ball") }]);
    let got = parse_command("go there", &ctx).unwrap_or_else(|c| panic!("{c}"));
    assert_eq!(got.steps, vec![Step::Navigate { target: Location::Place { name: "n4".into() } }]);

    ctx.remember_objects(&["red_ball", "red_dumbbell"]);
    let got = parse_command("bring them to me", &ctx).unwrap_or_else(|c| panic!("{c}"));
    assert_eq!(
        got.steps,
        vec![
            Step::Bring { object: named("red_ball"), target: Location::Home },
            Step::Bring { object: named("red_dumbbell"), target: Location::Home },
        ]
    );
    let c = parse_command("pick it up", &ctx).err().unwrap_or_else(|| panic!("two things in mind"));
    assert_eq!(c.kind, ClarificationKind::Ambiguous);
    assert_eq!(c.error, "'it' could mean any of 2 objects (red_ball, red_dumbbell); which one?");
    assert_eq!(c.suggestions, vec!["the red_ball".to_string(), "the red_dumbbell".to_string()]);

    // a later mention replaces the context within the command
    let got = parse_command("pick up the blue ball and put it at (1, 2)", &ctx).unwrap_or_else(|c| panic!("{c}"));
    let blue = ObjectQuery { colour: Some("blue".into()), kind: Some("ball".into()), ..ObjectQuery::default() };
    assert_eq!(
        got.steps,
        vec![
            Step::Pick { object: blue.clone() },
            Step::Place { object: Some(blue), target: Location::Point { x: 1.0, y: 2.0 } }
        ]
    );
    ctx.clear();
    assert_eq!(ctx, Context::default());
}

/// Commands that can't be done, each with the kind of answer and a word the answer must name.
#[test]
fn unsupported_ambiguous_and_impossible_commands_get_answers() {
    let cases: &[(&str, ClarificationKind, &str)] = &[
        ("", ClarificationKind::Empty, "Tell me what to do"),
        ("   ", ClarificationKind::Empty, "I can:"),
        ("please!", ClarificationKind::Empty, "I can:"),
        ("frobnicate the ball", ClarificationKind::UnknownWord, "'frobnicate'"),
        ("pik up the ball", ClarificationKind::UnknownWord, "did you mean 'pick'?"),
        ("pick up the bal", ClarificationKind::UnknownWord, "did you mean 'ball'?"),
        ("grab the blorb", ClarificationKind::UnknownWord, "'blorb'"),
        ("turn left", ClarificationKind::UnknownWord, "'turn'"),
        ("dance", ClarificationKind::UnknownWord, "'dance'"),
        ("pick up the red ball quickerly", ClarificationKind::UnknownWord, "'quickerly'"),
        ("lift the wall", ClarificationKind::Impossible, "I can't lift the wall: it is part of the building"),
        ("pick up the table", ClarificationKind::Impossible, "the table: it is furniture"),
        ("grab the floor", ClarificationKind::Impossible, "the floor"),
        ("pick up the door", ClarificationKind::Impossible, "the door"),
        ("pick up the red bin", ClarificationKind::Impossible, "the red bin: bins stay where they are"),
        ("bring me the shelf", ClarificationKind::Impossible, "I can't bring the shelf"),
        ("move the room to n4", ClarificationKind::Impossible, "the room"),
        ("pick up yourself", ClarificationKind::Impossible, "yourself"),
        ("pick up it", ClarificationKind::NoContext, "'it'"),
        ("put them in the bin", ClarificationKind::NoContext, "'them'"),
        ("go there", ClarificationKind::NoContext, "'there'"),
        ("bring that one to me", ClarificationKind::NoContext, "'that'"),
        ("the red ball", ClarificationKind::Unparsed, "the red ball"),
        ("red", ClarificationKind::Unparsed, "'red'"),
        ("go", ClarificationKind::Unparsed, "Go where?"),
        ("pick up", ClarificationKind::Unparsed, "Pick up what?"),
        ("put the ball", ClarificationKind::Unparsed, "Where should I put the ball?"),
        ("follow the line", ClarificationKind::Unparsed, "Follow the line to where?"),
        ("follow the red ball", ClarificationKind::Unparsed, "only follow the floor line"),
        ("pick up the red blue ball", ClarificationKind::Unparsed, "both red and blue"),
        ("move forward", ClarificationKind::Unparsed, "by direction"),
        ("wait -3 seconds", ClarificationKind::Unparsed, "negative"),
        ("go to the point", ClarificationKind::Unparsed, "Which point?"),
        ("bring", ClarificationKind::Unparsed, "Bring what?"),
        ("put the ball in the nearest bin", ClarificationKind::Unparsed, "by colour or name"),
        ("look around", ClarificationKind::Unparsed, "Look for what?"),
        ("help", ClarificationKind::Unparsed, "I can: pick up"),
        ("what can you do?", ClarificationKind::Unparsed, "I can: pick up"),
        ("go to n4 and put", ClarificationKind::Unparsed, "Where should I put it?"),
        ("pick up 3", ClarificationKind::Unparsed, "Pick up what?"),
    ];
    assert!(cases.len() >= 20);
    for (text, kind, needle) in cases {
        match parse_command(text, &Context::default()) {
            Ok(spec) => panic!("{text:?}: expected {kind:?}, got {spec:?}"),
            Err(c) => {
                assert_eq!(c.kind, *kind, "{text:?}: {}", c.error);
                assert!(c.error.contains(needle), "{text:?}: {:?} does not contain {needle:?}", c.error);
            }
        }
    }
}

#[test]
fn unknown_words_list_the_verbs_and_suggest_a_fix() {
    let c = parse_command("frobnicate", &Context::default()).err().unwrap_or_else(|| panic!("unknown"));
    assert_eq!(
        c.error,
        "I don't know the word 'frobnicate'; I can: pick up, put, bring, go, find, sort, follow the line, stop, wait, come back, charge."
    );
    let c = parse_command("pcik up the red ball", &Context::default()).err().unwrap_or_else(|| panic!("typo"));
    assert_eq!(c.kind, ClarificationKind::UnknownWord);
    assert_eq!(c.suggestions, vec!["pick up the red ball".to_string()]);
    // the suggestion parses
    assert!(parse_command(&c.suggestions[0], &Context::default()).is_ok());
    assert_eq!(
        vocabulary(),
        vec!["pick up", "put", "bring", "go", "find", "sort", "follow the line", "stop", "wait", "come back", "charge"]
    );
}

#[test]
fn specs_round_trip_through_json() {
    let s = parse_command(
        "put the small red ball near n2 into the blue bin, then go to (1.5, -2) and wait 3 s",
        &Context::default(),
    )
    .unwrap_or_else(|c| panic!("{c}"));
    let json = serde_json::to_string(&s).unwrap_or_default();
    assert_eq!(serde_json::from_str::<TaskSpec>(&json).ok(), Some(s));
}

// ----- property tests -----

fn tiny_world() -> WorldModel {
    let o = |name: &str, kind: &str, colour: &str, x: f64, y: f64| ObjectInfo {
        name: name.into(),
        kind: kind.into(),
        colour: Some(colour.into()),
        position: [x, y],
        size_m: 0.06,
        mass_kg: 0.1,
        graspable: kind != "cube",
        in_bin: None,
        held: false,
        title: None,
    };
    WorldModel {
        source: ModelSource::GroundTruth,
        robot: RobotInfo {
            name: "r".into(),
            pose: [0.0, 0.0, 0.0],
            home: [0.0, 0.0, 0.0],
            holding: None,
            has_arm: true,
            radius_m: 0.105,
        },
        objects: vec![
            o("red_ball", "ball", "red", 1.0, 0.0),
            o("red_ball_2", "ball", "red", 2.0, 1.0),
            o("blue_cube", "cube", "blue", 0.0, 2.0),
        ],
        bins: vec![BinInfo { name: "red_bin".into(), colour: Some("red".into()), position: [3.0, 0.0] }],
        places: vec![
            PlaceInfo { name: "n4".into(), position: [1.0, 1.0], kind: PlaceKind::LineNode },
            PlaceInfo { name: "dock".into(), position: [0.0, 1.0], kind: PlaceKind::Dock },
        ],
        fixtures: vec!["wall".into()],
        bounds: None,
        solids: Vec::new(),
    }
}

const WORDS: &[&str] = &[
    "pick",
    "up",
    "put",
    "place",
    "drop",
    "bring",
    "me",
    "fetch",
    "go",
    "to",
    "move",
    "find",
    "look",
    "for",
    "sort",
    "tidy",
    "follow",
    "the",
    "line",
    "stop",
    "wait",
    "come",
    "back",
    "return",
    "charge",
    "dock",
    "it",
    "them",
    "there",
    "that",
    "one",
    "red",
    "blue",
    "ball",
    "balls",
    "cube",
    "object",
    "things",
    "everything",
    "all",
    "every",
    "both",
    "a",
    "nearest",
    "leftmost",
    "right",
    "left",
    "small",
    "big",
    "bin",
    "its",
    "matching",
    "where",
    "belongs",
    "near",
    "next",
    "by",
    "n4",
    "red_bin",
    "red_ball",
    "x",
    "y",
    "3",
    "-1.5",
    "(",
    ")",
    ",",
    ".",
    "=",
    "and",
    "then",
    "please",
    "seconds",
    "wall",
    "table",
    "kitchen",
    "frobnicate",
    "shelf",
    "home",
    "here",
    "on",
    "in",
    "at",
    "of",
    "node",
    "point",
    "half",
    "minute",
];

fn assert_answer(text: &str) {
    let mut ctx = Context::default();
    ctx.remember_objects(&["red_ball"]);
    for context in [Context::default(), ctx] {
        match parse_command(text, &context) {
            Ok(spec) => {
                assert!(!spec.steps.is_empty(), "{text:?}: empty spec");
                let json = serde_json::to_string(&spec).unwrap_or_default();
                assert!(!json.contains(r#""kind":"there""#), "{text:?}: 'there' left in {json}");
                let mut c = context.clone();
                if let Err(answer) = resolve(&spec, &tiny_world(), &mut c) {
                    assert!(!answer.error.is_empty(), "{text:?}: empty resolve answer");
                }
            }
            Err(c) => assert!(!c.error.is_empty(), "{text:?}: empty answer"),
        }
    }
}

proptest! {
    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,80}") {
        assert_answer(&text);
    }

    #[test]
    fn arbitrary_known_word_sequences_never_panic(words in proptest::collection::vec(proptest::sample::select(WORDS), 0..14)) {
        assert_answer(&words.join(" "));
    }
}

#[test]
fn pathological_inputs_get_answers() {
    let long = "the ball near ".repeat(200) + "n4";
    let gogo = "go ".repeat(5000);
    let ands = "pick up the ball and ".repeat(500);
    let digits = "go to ".to_string() + &"9".repeat(400) + ", 1";
    for text in [
        long.as_str(),
        gogo.as_str(),
        ands.as_str(),
        digits.as_str(),
        "go and go and go find go get go fetch the ball",
        "pick up the ball near the ball near the ball near the ball near the ball near the ball",
        "go to 1e999, 5",
        "go to 99999999999999999999999999999999999999999999, 1",
        "wait 999999999999999999999999999999999999999999999999999999999999999999999999 hours",
        "((((((((((",
        "ｐｉｃｋ ｕｐ ｔｈｅ ｂａｌｌ",
        "İstanbul",
        "\u{0}\u{1}\u{7f}",
        "pick up the 🍎",
    ] {
        assert_answer(text);
    }
}

#[test]
fn adjectives_share_a_later_noun_and_next_to_a_bin_is_beside_it() {
    check(&[
        (
            "put the red and the blue balls in their bins",
            r#"{"steps":[{"action":"place","object":{"colour":"red","kind":"ball","selector":"all"},"target":{"kind":"bin"}},{"action":"place","object":{"colour":"blue","kind":"ball","selector":"all"},"target":{"kind":"bin"}}]}"#,
        ),
        (
            "bring me the small and the big box",
            r#"{"steps":[{"action":"bring","object":{"kind":"box","size":"small"},"target":{"kind":"home"}},{"action":"bring","object":{"kind":"box","size":"large"},"target":{"kind":"home"}}]}"#,
        ),
        (
            "put the ball next to the red bin",
            r#"{"steps":[{"action":"place","object":{"kind":"ball"},"target":{"kind":"next_to","object":{"colour":"red","kind":"bin"}}}]}"#,
        ),
        (
            "take it to the red bin",
            r#"{"steps":[{"action":"place","object":null,"target":{"kind":"bin","colour":"red"}}]}"#,
        ),
    ]);
}
