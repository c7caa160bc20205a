//! The traffic rule: the earlier claim on a narrow passage wins; the other robot waits, and
//! ORCA turns a robot aside from one in its way.

use std::sync::Arc;

use ferrobot_core::hardware::Command;
use ferrobot_core::{Pose2, Vec2};
use ferrobot_fleet::protocol::LaneClaim;
use ferrobot_fleet::{Floor, Neighbour, Traffic};

const R: f64 = 0.105;

fn corridor_floor() -> Arc<Floor> {
    Arc::new(Floor::new(&super::corridor(), R))
}

fn neighbour(name: &str, x: f64, vx: f64, claim: Option<LaneClaim>) -> Neighbour {
    Neighbour { name: name.into(), position: Vec2::new(x, 1.5), velocity: Vec2::new(vx, 0.0), radius_m: R, claim }
}

#[test]
fn a_robot_claims_the_passage_its_path_enters_and_waits_when_another_claimed_it_first() {
    let floor = corridor_floor();
    let path = [Vec2::new(0.6, 1.5), Vec2::new(4.4, 1.5)];
    let ahead = Command::new(0.22, 0.0);
    // Far from the mouth: nothing to claim.
    let mut west = Traffic::new("west", floor.clone(), R, 0.05);
    let far = west.decide(10.0, Pose2::new(0.6, 1.5, 0.0), Vec2::new(0.2, 0.0), ahead, &path, &[]);
    assert_eq!((far.claim, far.holding, far.command), (None, false, ahead));
    // 0.5 m before it: claimed, and on it goes.
    let near = west.decide(11.0, Pose2::new(1.0, 1.5, 0.0), Vec2::new(0.2, 0.0), ahead, &path, &[]);
    assert_eq!(near.claim, Some(LaneClaim { lane: 0, since_s: 11.0 }));
    assert!(!near.holding);
    // The claim keeps its first time while it lasts.
    let later = west.decide(12.0, Pose2::new(1.2, 1.5, 0.0), Vec2::new(0.2, 0.0), ahead, &path, &[]);
    assert_eq!(later.claim, Some(LaneClaim { lane: 0, since_s: 11.0 }));
    // East, arriving later from the other side, sees west's claim and waits with zero speed.
    let mut east = Traffic::new("east", floor, R, 0.05);
    let back = [Vec2::new(4.4, 1.5), Vec2::new(0.6, 1.5)];
    let west_claim = [neighbour("west", 1.2, 0.2, later.claim)];
    let wait =
        east.decide(12.5, Pose2::new(4.0, 1.5, std::f64::consts::PI), Vec2::new(-0.2, 0.0), ahead, &back, &west_claim);
    assert!(wait.holding);
    assert_eq!(wait.claim, None);
    assert_eq!(wait.command, Command::STOP);
    // Once west is through and claims nothing, east claims it.
    let gone = [neighbour("west", 4.2, 0.2, None)];
    let go = east.decide(30.0, Pose2::new(4.0, 1.5, std::f64::consts::PI), Vec2::new(0.0, 0.0), ahead, &back, &gone);
    assert!(!go.holding);
    assert_eq!(go.claim, Some(LaneClaim { lane: 0, since_s: 30.0 }));
}

#[test]
fn equal_claims_go_to_the_smaller_name_and_a_robot_inside_keeps_its_passage() {
    let floor = corridor_floor();
    let path = [Vec2::new(1.0, 1.5), Vec2::new(4.4, 1.5)];
    let ahead = Command::new(0.22, 0.0);
    let same = Some(LaneClaim { lane: 0, since_s: 5.0 });
    let mut bob = Traffic::new("bob", floor.clone(), R, 0.05);
    // Bob would claim at 5.0 too; alice's equal claim wins by name.
    let d = bob.decide(
        5.0,
        Pose2::new(1.0, 1.5, 0.0),
        Vec2::default(),
        ahead,
        &path,
        &[neighbour("alice", 4.0, 0.0, same)],
    );
    assert!(d.holding);
    // Bob already in the corridor keeps it whatever the others claim.
    let mut inside = Traffic::new("bob", floor, R, 0.05);
    let d = inside.decide(
        5.0,
        Pose2::new(2.5, 1.5, 0.0),
        Vec2::default(),
        ahead,
        &path,
        &[neighbour("alice", 4.0, 0.0, Some(LaneClaim { lane: 0, since_s: 1.0 }))],
    );
    assert!(!d.holding);
    assert_eq!(d.claim.map(|c| c.lane), Some(0));
}

#[test]
fn orca_turns_a_robot_aside_from_one_coming_at_it_and_leaves_a_clear_road_alone() {
    let open =
        Arc::new(Floor::new(&ferrobot_core::scene::SceneData::empty(Vec2::new(0.0, 0.0), Vec2::new(6.0, 4.0)), R));
    let ahead = Command::new(0.22, 0.0);
    let mut me = Traffic::new("me", open, R, 0.05);
    let clear = me.decide(0.0, Pose2::new(1.0, 2.0, 0.0), Vec2::new(0.22, 0.0), ahead, &[], &[]);
    assert_eq!((clear.command, clear.avoiding), (ahead, false));
    let oncoming = [Neighbour {
        name: "you".into(),
        position: Vec2::new(1.6, 2.0),
        velocity: Vec2::new(-0.22, 0.0),
        radius_m: R,
        claim: None,
    }];
    let dodge = me.decide(0.0, Pose2::new(1.0, 2.0, 0.0), Vec2::new(0.22, 0.0), ahead, &[], &oncoming);
    assert!(dodge.avoiding);
    assert!(dodge.command.vx < 0.22 || dodge.command.omega.abs() > 0.05, "{:?}", dodge.command);
}

#[test]
fn an_idle_robot_on_another_robots_goal_drives_off_it_and_stays_put_otherwise() {
    let open =
        Arc::new(Floor::new(&ferrobot_core::scene::SceneData::empty(Vec2::new(0.0, 0.0), Vec2::new(6.0, 4.0)), R));
    let me = Traffic::new("me", open, R, 0.05);
    assert_eq!(me.make_way(Pose2::new(2.0, 2.0, 0.0), &[Vec2::new(4.0, 2.0)]), None);
    // The goal is right behind: turn towards the free spot first.
    let turn = me.make_way(Pose2::new(2.0, 2.0, 0.0), &[Vec2::new(2.1, 2.0)]).expect("makes way");
    assert_eq!(turn.vx, 0.0);
    assert!(turn.omega.abs() > 1.0);
}
