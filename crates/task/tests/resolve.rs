//! Grounding specs in hand-built world models: the plan each command becomes, and the answer
//! when it can't become one.

use ferrobot_task::{
    Action, BinInfo, ClarificationKind, Context, Delivery, Destination, Location, ModelSource, ObjectInfo, ObjectQuery,
    PlaceInfo, PlaceKind, Plan, RobotInfo, Selector, Step, TaskSpec, WorldModel, parse_command, resolve,
};

fn obj(name: &str, kind: &str, colour: &str, x: f64, y: f64) -> ObjectInfo {
    ObjectInfo {
        name: name.into(),
        kind: kind.into(),
        colour: Some(colour.into()),
        position: [x, y],
        size_m: 0.06,
        mass_kg: 0.1,
        graspable: true,
        in_bin: None,
        held: false,
        title: None,
    }
}

fn place(name: &str, x: f64, y: f64, kind: PlaceKind) -> PlaceInfo {
    PlaceInfo { name: name.into(), position: [x, y], kind }
}

/// The pick-and-sort room: a 3 × 3 grid of floor-line nodes 1.5 m × 1 m apart, two bins, a dock
/// and a shelf; the robot at n0 facing +x.
fn room(objects: Vec<ObjectInfo>) -> WorldModel {
    let mut places = Vec::new();
    for (i, (x, y)) in
        [(0.6, 0.6), (2.1, 0.6), (3.6, 0.6), (0.6, 1.6), (2.1, 1.6), (3.6, 1.6), (0.6, 2.6), (2.1, 2.6), (3.6, 2.6)]
            .into_iter()
            .enumerate()
    {
        places.push(place(&format!("n{i}"), x, y, PlaceKind::LineNode));
    }
    places.push(place("dock", 0.2, 1.6, PlaceKind::Dock));
    places.push(place("shelf_a", 4.0, 2.0, PlaceKind::Shelf));
    WorldModel {
        source: ModelSource::GroundTruth,
        robot: RobotInfo {
            name: "burger".into(),
            pose: [0.6, 0.6, 0.0],
            home: [0.6, 0.6, 0.0],
            holding: None,
            has_arm: true,
            radius_m: 0.105,
        },
        objects,
        bins: vec![
            BinInfo { name: "red_bin".into(), colour: Some("red".into()), position: [1.35, 0.2] },
            BinInfo { name: "blue_bin".into(), colour: Some("blue".into()), position: [2.85, 2.95] },
        ],
        places,
        fixtures: vec!["wall".into(), "table".into(), "cube".into()],
        bounds: None,
        solids: Vec::new(),
    }
}

fn standard() -> WorldModel {
    let mut block = obj("green_block", "cube", "green", 2.1, 1.9);
    block.graspable = false;
    block.mass_kg = 1.0;
    block.size_m = 0.12;
    room(vec![
        obj("red_ball", "ball", "red", 3.85, 0.6),
        obj("blue_ball", "ball", "blue", 3.85, 2.6),
        obj("red_dumbbell", "dumbbell", "red", 0.35, 2.6),
        obj("blue_dumbbell", "dumbbell", "blue", 2.1, 2.85),
        block,
    ])
}

fn plan(text: &str, model: &WorldModel, ctx: &mut Context) -> Plan {
    let spec = parse_command(text, ctx).unwrap_or_else(|c| panic!("{text}: {c}"));
    resolve(&spec, model, ctx).unwrap_or_else(|c| panic!("{text}: {c}"))
}

fn answer(text: &str, model: &WorldModel) -> ferrobot_task::Clarification {
    let mut ctx = Context::default();
    let spec = parse_command(text, &ctx).unwrap_or_else(|c| panic!("{text} did not parse: {c}"));
    match resolve(&spec, model, &mut ctx) {
        Ok(p) => panic!("{text}: expected a clarification, got {p:?}"),
        Err(c) => c,
    }
}

fn to_bin(name: &str, point: [f64; 2]) -> Destination {
    Destination { label: name.into(), point, bin: Some(name.into()) }
}

fn deliveries(plan: &Plan) -> Vec<(String, String)> {
    plan.actions
        .iter()
        .flat_map(|a| match a {
            Action::Deliver { items } => items.iter().map(|d| (d.object.clone(), d.to.label.clone())).collect(),
            _ => Vec::new(),
        })
        .collect()
}

#[test]
fn put_the_red_ball_in_the_red_bin_is_one_delivery_and_is_remembered() {
    let model = standard();
    let mut ctx = Context::default();
    let p = plan("put the red ball in the red bin", &model, &mut ctx);
    assert_eq!(
        p.actions,
        vec![Action::Deliver {
            items: vec![Delivery { object: "red_ball".into(), to: to_bin("red_bin", [1.35, 0.2]) }]
        }]
    );
    assert_eq!(ctx.objects, vec![ObjectQuery { name: Some("red_ball".into()), ..ObjectQuery::default() }]);
    assert_eq!(ctx.place, Some(Location::Bin { name: Some("red_bin".into()), colour: None }));
}

#[test]
fn two_red_balls_are_ambiguous_and_each_suggestion_picks_one() {
    let mut model = standard();
    model.objects.push(obj("red_ball_2", "ball", "red", 1.3, 0.45));
    let c = answer("pick up the red ball", &model);
    assert_eq!(c.kind, ClarificationKind::Ambiguous);
    assert_eq!(c.error, "There are 2 red balls — the one near n2 or the one near red_bin?");
    assert_eq!(c.suggestions, vec!["the red ball near n2".to_string(), "the red ball near red_bin".to_string()]);
    for (suggestion, expected) in c.suggestions.iter().zip(["red_ball", "red_ball_2"]) {
        let mut ctx = Context::default();
        let p = plan(&format!("pick up {suggestion}"), &model, &mut ctx);
        assert_eq!(p.actions, vec![Action::Pick { object: expected.into() }], "{suggestion}");
    }
}

#[test]
fn candidates_sharing_a_landmark_are_told_apart_by_position() {
    // Two red balls 0.1 m apart: no landmark singles either out, so the answer gives points.
    let model = room(vec![obj("a", "ball", "red", 3.0, 1.0), obj("b", "ball", "red", 3.1, 1.0)]);
    let c = answer("pick up the red ball", &model);
    assert_eq!(c.error, "There are 2 red balls — the one at (3, 1) or the one at (3.1, 1)?");
    let mut ctx = Context::default();
    let p = plan("pick up the red ball at (3.1, 1)", &model, &mut ctx);
    assert_eq!(p.actions, vec![Action::Pick { object: "b".into() }]);
}

#[test]
fn nothing_matching_says_what_can_be_seen() {
    let c = answer("pick up the green ball", &standard());
    assert_eq!(c.kind, ClarificationKind::NotFound);
    assert_eq!(
        c.error,
        "I can't see a green ball; I can see: red ball, blue ball, red dumbbell, blue dumbbell, green cube."
    );
    assert_eq!(c.suggestions[0], "the red ball");
}

#[test]
fn non_graspable_objects_and_armless_robots_are_impossible() {
    let c = answer("pick up the green cube", &standard());
    assert_eq!(c.kind, ClarificationKind::Impossible);
    assert_eq!(c.error, "I can't lift green_block: it is not graspable (1 kg, 0.12 m across).");
    // the green block is a cube: "block" names the same kind
    assert_eq!(answer("grab the green block", &standard()).error, c.error);
    let mut armless = standard();
    armless.robot.has_arm = false;
    let c = answer("pick up the red ball", &armless);
    assert_eq!(c.kind, ClarificationKind::Impossible);
    assert_eq!(c.error, "I can't pick up anything: burger has no arm or gripper.");
    assert_eq!(answer("bring me the red ball", &armless).kind, ClarificationKind::Impossible);
}

#[test]
fn world_fixtures_are_impossible_to_lift() {
    let mut model = standard();
    model.fixtures.push("statue".into());
    let spec = TaskSpec {
        steps: vec![Step::Pick { object: ObjectQuery { kind: Some("statue".into()), ..ObjectQuery::default() } }],
    };
    let c = resolve(&spec, &model, &mut Context::default()).err().unwrap_or_else(|| panic!("a statue is a fixture"));
    assert_eq!(c.kind, ClarificationKind::Impossible);
    assert_eq!(c.error, "I can't lift the statue: it is a fixed part of this world.");
}

#[test]
fn sorting_skips_sorted_ungraspable_and_binless_objects() {
    let mut model = standard();
    model.objects[1].in_bin = Some("blue_bin".into()); // blue_ball already sorted
    model.objects.push(obj("yellow_cup", "cup", "yellow", 1.0, 1.0)); // no yellow bin
    let mut ctx = Context::default();
    let p = plan("sort everything", &model, &mut ctx);
    assert_eq!(
        deliveries(&p),
        vec![
            ("red_ball".to_string(), "red_bin".to_string()),
            ("red_dumbbell".to_string(), "red_bin".to_string()),
            ("blue_dumbbell".to_string(), "blue_bin".to_string()),
        ]
    );
    assert_eq!(p.actions.len(), 1, "one Deliver: the executor orders the items");
    // "them" now means the three sorted objects
    assert_eq!(ctx.objects.len(), 3);
}

#[test]
fn sorting_with_nothing_to_do_says_why() {
    let mut model = standard();
    for o in &mut model.objects {
        o.in_bin = o.colour.as_ref().map(|c| format!("{c}_bin"));
    }
    let c = answer("sort the balls", &model);
    assert_eq!(c.kind, ClarificationKind::NotFound);
    assert_eq!(c.error, "Nothing to do: red_ball is already in red_bin; blue_ball is already in blue_bin.");
    let c = answer("sort the purple things", &standard());
    assert_eq!(c.kind, ClarificationKind::NotFound);
    assert!(
        c.error.starts_with("There is nothing to sort: I can't see any purple objects; I can see: red ball"),
        "{}",
        c.error
    );
    let c = answer("tidy up the green things", &standard());
    assert_eq!(c.kind, ClarificationKind::Impossible);
    assert!(c.error.contains("green_block: it is not graspable"), "{}", c.error);
}

#[test]
fn an_object_without_a_bin_of_its_colour_is_impossible() {
    let mut model = standard();
    model.objects.push(obj("yellow_cup", "cup", "yellow", 1.0, 1.0));
    let c = answer("put the yellow cup in its bin", &model);
    assert_eq!(c.kind, ClarificationKind::Impossible);
    assert_eq!(
        c.error,
        "yellow_cup is yellow, but there is no yellow bin to put it in; bins: red_bin (red), blue_bin (blue)."
    );
    let c = answer("put the red ball in the green bin", &model);
    assert_eq!(c.kind, ClarificationKind::NotFound);
    assert_eq!(c.error, "There is no green bin; bins: red_bin (red), blue_bin (blue).");
}

#[test]
fn superlatives_use_the_robot_position_and_rep103_left() {
    let model = standard();
    let cases = [
        ("pick up the nearest ball", "red_ball"), // 3.25 m vs 3.8 m from (0.6, 0.6)
        ("pick up the farthest ball", "blue_ball"),
        ("pick up the leftmost dumbbell", "blue_dumbbell"), // largest y
        ("pick up the right-most dumbbell", "red_dumbbell"),
        ("pick up the dumbbell on the left", "blue_dumbbell"),
        ("pick up a ball", "red_ball"),
        ("grab any red object", "red_dumbbell"), // 2.01 m vs 3.25 m
    ];
    for (text, expected) in cases {
        let p = plan(text, &model, &mut Context::default());
        assert_eq!(p.actions, vec![Action::Pick { object: expected.into() }], "{text}");
    }
    // After driving to n8, the nearest ball is the blue one.
    let p = plan("go to n8 and pick up the nearest ball", &model, &mut Context::default());
    assert_eq!(p.actions[1], Action::Pick { object: "blue_ball".into() });
}

#[test]
fn size_words_are_relative_to_the_matches() {
    let mut big = obj("big_box", "box", "red", 1.0, 1.0);
    big.size_m = 0.3;
    let model = room(vec![obj("small_box", "box", "red", 2.0, 1.0), big]);
    let p = plan("pick up the small box", &model, &mut Context::default());
    assert_eq!(p.actions, vec![Action::Pick { object: "small_box".into() }]);
    let p = plan("pick up the big box", &model, &mut Context::default());
    assert_eq!(p.actions, vec![Action::Pick { object: "big_box".into() }]);
    assert_eq!(answer("pick up the box", &model).kind, ClarificationKind::Ambiguous);
}

#[test]
fn put_without_an_object_uses_what_is_held_or_the_context() {
    let mut model = standard();
    model.robot.holding = Some("red_ball".into());
    model.objects[0].held = true;
    let p = plan("put it in the red bin", &model, &mut Context::default());
    assert_eq!(p.actions, vec![Action::PlaceHeld { to: to_bin("red_bin", [1.35, 0.2]) }]);
    // "drop it in its bin": the held object's colour decides
    let p = plan("drop it in its bin", &model, &mut Context::default());
    assert_eq!(p.actions, vec![Action::PlaceHeld { to: to_bin("red_bin", [1.35, 0.2]) }]);

    // Not holding: the context's object is picked first.
    let model = standard();
    let mut ctx = Context::default();
    ctx.remember_objects(&["blue_ball"]);
    let spec =
        TaskSpec { steps: vec![Step::Place { object: None, target: Location::Bin { name: None, colour: None } }] };
    let p = resolve(&spec, &model, &mut ctx).unwrap_or_else(|c| panic!("{c}"));
    assert_eq!(deliveries(&p), vec![("blue_ball".to_string(), "blue_bin".to_string())]);

    let c = resolve(&spec, &model, &mut Context::default()).err().unwrap_or_else(|| panic!("nothing to put"));
    assert_eq!(c.kind, ClarificationKind::NoContext);
}

#[test]
fn pick_then_put_in_one_command_places_the_held_object() {
    let model = standard();
    let mut ctx = Context::default();
    let p = plan("pick up the blue ball, go to n4 and put it down there", &model, &mut ctx);
    assert_eq!(
        p.actions,
        vec![
            Action::Pick { object: "blue_ball".into() },
            Action::GoTo { to: Destination { label: "n4".into(), point: [2.1, 1.6], bin: None }, follow_line: false },
            Action::PlaceHeld { to: Destination { label: "n4".into(), point: [2.1, 1.6], bin: None } },
        ]
    );
}

#[test]
fn context_carries_across_commands() {
    let mut model = standard();
    let mut ctx = Context::default();
    assert_eq!(
        plan("pick up the blue ball", &model, &mut ctx).actions,
        vec![Action::Pick { object: "blue_ball".into() }]
    );
    // the executor ran it: the robot now holds the ball
    model.robot.holding = Some("blue_ball".into());
    model.objects[1].held = true;
    let p = plan("go to n5", &model, &mut ctx);
    assert_eq!(p.actions.len(), 1);
    let p = plan("then put it there", &model, &mut ctx);
    assert_eq!(
        p.actions,
        vec![Action::PlaceHeld { to: Destination { label: "n5".into(), point: [3.6, 1.6], bin: None } }]
    );
    // "there" is n5 for a later command too
    let p = plan("follow the line there", &model, &mut ctx);
    assert_eq!(
        p.actions,
        vec![Action::GoTo { to: Destination { label: "n5".into(), point: [3.6, 1.6], bin: None }, follow_line: true }]
    );

    // "them" after a group
    let model = standard();
    let mut ctx = Context::default();
    plan("find all the red things", &model, &mut ctx);
    let p = plan("put them in the red bin", &model, &mut ctx);
    let mut got = deliveries(&p);
    got.sort();
    assert_eq!(
        got,
        vec![("red_ball".to_string(), "red_bin".to_string()), ("red_dumbbell".to_string(), "red_bin".to_string())]
    );
    // "it" with two objects in mind is a question, not a guess
    let c = parse_command("pick it up", &ctx).err().unwrap_or_else(|| panic!("'it' is ambiguous"));
    assert_eq!(c.kind, ClarificationKind::Ambiguous);
}

#[test]
fn a_failed_command_leaves_the_context_alone() {
    let model = standard();
    let mut ctx = Context::default();
    plan("pick up the red ball", &model, &mut ctx);
    let before = ctx.clone();
    let spec = parse_command("pick up the green ball", &ctx).unwrap_or_else(|c| panic!("{c}"));
    assert!(resolve(&spec, &model, &mut ctx).is_err());
    assert_eq!(ctx, before);
}

#[test]
fn bring_goes_home_and_all_items_are_one_delivery() {
    let model = standard();
    let p = plan("bring me the blue ball", &model, &mut Context::default());
    assert_eq!(
        p.actions,
        vec![Action::Deliver {
            items: vec![Delivery {
                object: "blue_ball".into(),
                to: Destination { label: "home".into(), point: [0.6, 0.6], bin: None }
            }]
        }]
    );
    let p = plan("put all red objects in the red bin", &model, &mut Context::default());
    assert_eq!(deliveries(&p), vec![("red_ball".into(), "red_bin".into()), ("red_dumbbell".into(), "red_bin".into())]);
    // fetching and then putting is one delivery, to the last place
    let p = plan("fetch the red ball and put it in the red bin", &model, &mut Context::default());
    assert_eq!(
        p.actions,
        vec![Action::Deliver {
            items: vec![Delivery { object: "red_ball".into(), to: to_bin("red_bin", [1.35, 0.2]) }]
        }]
    );
    let p = plan("put the red ball and the blue ball in their bins", &model, &mut Context::default());
    assert_eq!(deliveries(&p), vec![("red_ball".into(), "red_bin".into()), ("blue_ball".into(), "blue_bin".into())]);
}

#[test]
fn motion_steps_become_their_actions() {
    let model = standard();
    let home = Destination { label: "home".into(), point: [0.6, 0.6], bin: None };
    let dock = Destination { label: "dock".into(), point: [0.2, 1.6], bin: None };
    let p = plan("go to (3, 1.5), wait 2 seconds, stop, come back and charge", &model, &mut Context::default());
    assert_eq!(
        p.actions,
        vec![
            Action::GoTo {
                to: Destination { label: "(3, 1.5)".into(), point: [3.0, 1.5], bin: None },
                follow_line: false
            },
            Action::Wait { seconds: 2.0 },
            Action::Stop,
            Action::GoTo { to: home, follow_line: false },
            Action::Dock { at: dock.clone() },
        ]
    );
    let p = plan("go to the dock", &model, &mut Context::default());
    assert_eq!(p.actions, vec![Action::GoTo { to: dock, follow_line: false }]);
    let p = plan("go to the shelf", &model, &mut Context::default());
    assert_eq!(
        p.actions,
        vec![Action::GoTo {
            to: Destination { label: "shelf_a".into(), point: [4.0, 2.0], bin: None },
            follow_line: false
        }]
    );
}

#[test]
fn following_the_line_ends_at_the_node_nearest_the_target() {
    let model = standard();
    let p = plan("follow the line to the blue bin", &model, &mut Context::default());
    assert_eq!(
        p.actions,
        vec![Action::GoTo { to: Destination { label: "n7".into(), point: [2.1, 2.6], bin: None }, follow_line: true }]
    );
    let mut lineless = standard();
    lineless.places.retain(|p| p.kind != PlaceKind::LineNode);
    assert_eq!(answer("follow the line to n4", &lineless).kind, ClarificationKind::Impossible);
}

#[test]
fn next_to_is_a_point_beside_the_object_on_the_robots_side() {
    let model = standard();
    let p = plan("go next to the red ball", &model, &mut Context::default());
    // red ball at (3.85, 0.6), robot at (0.6, 0.6): 0.35 m towards the robot
    match &p.actions[0] {
        Action::GoTo { to, follow_line: false } => {
            assert_eq!(to.label, "next to red_ball");
            assert!((to.point[0] - 3.5).abs() < 1e-12 && (to.point[1] - 0.6).abs() < 1e-12, "{:?}", to.point);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn find_lists_candidates_nearest_first() {
    let model = standard();
    let p = plan("look for the dumbbells", &model, &mut Context::default());
    match &p.actions[0] {
        Action::Find { query, candidates } => {
            assert_eq!(query.selector, Selector::All);
            assert_eq!(candidates, &vec!["red_dumbbell".to_string(), "blue_dumbbell".to_string()]);
        }
        other => panic!("{other:?}"),
    }
    // Ground truth lacks it: not found. Perception may not have seen it yet: go looking.
    assert_eq!(answer("find the purple cup", &model).kind, ClarificationKind::NotFound);
    let mut seen = model.clone();
    seen.source = ModelSource::Perception;
    let p = plan("find the purple cup", &seen, &mut Context::default());
    assert!(matches!(&p.actions[0], Action::Find { candidates, .. } if candidates.is_empty()));
}

#[test]
fn holding_rules() {
    let mut model = standard();
    model.robot.holding = Some("red_ball".into());
    model.objects[0].held = true;
    let c = answer("pick up the blue ball", &model);
    assert_eq!(c.kind, ClarificationKind::Impossible);
    assert!(c.error.starts_with("I'm holding red_ball; I can hold one thing at a time"), "{}", c.error);
    assert_eq!(answer("pick up the red ball", &model).error, "I'm already holding red_ball.");
    let c = answer("pick up all the balls", &standard());
    assert_eq!(c.kind, ClarificationKind::Impossible);
    assert!(c.error.starts_with("I can hold one thing at a time, and there are 2 balls"), "{}", c.error);
    // picking two things in a row: the second is refused
    assert_eq!(answer("pick up the red ball and the blue ball", &standard()).kind, ClarificationKind::Impossible);
}

#[test]
fn unknown_places_and_bins_are_named() {
    let model = standard();
    let c = answer("go to the kitchen", &model);
    assert_eq!(c.kind, ClarificationKind::NotFound);
    assert!(c.error.starts_with("I don't know a place called 'kitchen'; places I know: n0, n1,"), "{}", c.error);
    let mut with_kitchen = standard();
    with_kitchen.places.push(place("kitchen", 1.0, 3.0, PlaceKind::Waypoint));
    let c = answer("go to the kitchn", &with_kitchen);
    assert!(
        c.error.starts_with("I don't know a place called 'kitchn' — did you mean 'kitchen'? places I know:"),
        "{}",
        c.error
    );
    assert_eq!(c.suggestions[0], "go to kitchen");
    let c = answer("pick up red_bal", &model);
    assert_eq!(c.kind, ClarificationKind::NotFound);
    assert!(
        c.error.starts_with("I can't see anything called 'red_bal' — did you mean 'red_ball'? I can see:"),
        "{}",
        c.error
    );
    assert_eq!(c.suggestions[0], "red_ball");
    let c = answer("put the red ball in green_bin", &model);
    assert_eq!(c.error, "There is no bin called 'green_bin'; bins: red_bin (red), blue_bin (blue).");
    let mut dockless = standard();
    dockless.places.retain(|p| p.kind != PlaceKind::Dock);
    assert_eq!(answer("charge", &dockless).error, "There is no charging dock in this world.");
}

#[test]
fn the_default_world_grounds_its_own_names() {
    let world = crate::default_world(0).unwrap_or_else(|e| panic!("{e}"));
    let model = WorldModel::from_robot(&ferrobot_sim::SimulatedRobot::new(world, 0).unwrap(), [0.9, 0.9, 0.0]);
    for text in [
        "put the red ball in the red bin",
        "sort everything",
        "go to the kitchen",
        "go to the door",
        "go to the shelf",
        "charge",
        "bring me the blue book",
        "follow the line to n4",
    ] {
        let mut ctx = Context::default();
        let spec = parse_command(text, &ctx).unwrap_or_else(|c| panic!("{text}: {c}"));
        resolve(&spec, &model, &mut ctx).unwrap_or_else(|c| panic!("{text}: {c}"));
    }
    assert_eq!(answer("pick up the crate", &model).kind, ClarificationKind::Impossible);
    // built-in fixtures are refused by the parser already
    let c =
        parse_command("pick up the table", &Context::default()).err().unwrap_or_else(|| panic!("a table is furniture"));
    assert_eq!(c.kind, ClarificationKind::Impossible);
}

#[test]
fn next_to_a_bin_is_beside_it_not_in_it() {
    let model = standard();
    let p = plan("put the blue ball next to the red bin", &model, &mut Context::default());
    match &p.actions[..] {
        [Action::Deliver { items }] => {
            assert_eq!(items[0].to.label, "next to red_bin");
            assert_eq!(items[0].to.bin, None);
        }
        other => panic!("{other:?}"),
    }
    let p = plan("put the red and the blue balls in their bins", &model, &mut Context::default());
    assert_eq!(deliveries(&p), vec![("red_ball".into(), "red_bin".into()), ("blue_ball".into(), "blue_bin".into())]);
}

#[test]
fn a_bare_reply_answers_which_one() {
    let mut model = standard();
    model.objects.push(obj("red_ball_2", "ball", "red", 1.3, 0.45));
    let mut ctx = Context::default();
    let spec = parse_command("put the red ball in the blue bin", &ctx).unwrap_or_else(|c| panic!("{c}"));
    let c = resolve(&spec, &model, &mut ctx).err().unwrap_or_else(|| panic!("ambiguous"));
    assert_eq!(c.kind, ClarificationKind::Ambiguous);
    assert!(ctx.pending.is_some());
    for (reply, expected) in
        [("the one near red_bin", "red_ball_2"), ("near n2", "red_ball"), ("I mean red_ball_2", "red_ball_2")]
    {
        let mut c2 = ctx.clone();
        let p = plan(reply, &model, &mut c2);
        assert_eq!(deliveries(&p), vec![(expected.to_string(), "blue_bin".to_string())], "{reply}");
        assert_eq!(c2.pending, None);
    }
    // a new command replaces the question
    let p = plan("go to n4", &model, &mut ctx);
    assert_eq!(p.actions.len(), 1);
    assert_eq!(ctx.pending, None);
}

/// Did-you-mean uses ferrobot-core's exact edit distance: a long unknown name is no longer
/// offered a name whose length is merely within the limit (the task layer's old copy returned
/// the length difference as the distance when lengths differed by more than 2, and suggested
/// 'blue_bin' for 'garage_door' and 'yellow_dumbbell' for 'the_green_cylinder').
#[test]
fn long_unknown_names_get_no_far_fetched_suggestion() {
    let mut session = crate::session(crate::default_world(7).unwrap_or_else(|e| panic!("{e}")));
    let c = session.parse("go to garage_door").err().unwrap_or_else(|| panic!("garage_door is no place"));
    assert!(c.error.starts_with("I don't know a place called 'garage_door'; places I know: n0,"), "{}", c.error);
    let c = session.parse("pick up the_green_cylinder").err().unwrap_or_else(|| panic!("no such object"));
    assert!(c.error.starts_with("I can't see anything called 'the_green_cylinder'; I can see:"), "{}", c.error);
    // Typos are still caught, and the whole sentence is offered back.
    let c = session.parse("go to kitchn").err().unwrap_or_else(|| panic!("kitchn is a typo"));
    assert_eq!(c.error, "Did you mean 'go to kitchen'?");
    assert_eq!(c.kind, ferrobot_task::ClarificationKind::Confirm);
}
