//! The floor plan: narrow passages where two robots cannot pass, travel distances.

use ferrobot_core::Vec2;
use ferrobot_core::scene::SceneData;
use ferrobot_fleet::Floor;

const R: f64 = 0.105;

#[test]
fn the_corridor_is_one_narrow_passage_and_the_rooms_are_not() {
    let floor = Floor::new(&super::corridor(), R);
    assert_eq!(floor.lane_count(), 1, "one passage");
    assert_eq!(floor.lane_at(Vec2::new(2.5, 1.5), 0.0), Some(0), "the corridor's middle");
    assert_eq!(floor.lane_at(Vec2::new(1.6, 1.5), 0.0), Some(0), "just inside its west end");
    assert_eq!(floor.lane_at(Vec2::new(0.8, 1.5), R), None, "the west room");
    assert_eq!(floor.lane_at(Vec2::new(4.2, 1.5), R), None, "the east room");
    // A robot 0.1 m before the mouth overlaps it.
    assert_eq!(floor.lane_at(Vec2::new(1.42, 1.5), R), Some(0));
}

#[test]
fn an_open_room_has_no_narrow_passage() {
    let room = SceneData::empty(Vec2::new(0.0, 0.0), Vec2::new(4.0, 3.0));
    assert_eq!(Floor::new(&room, R).lane_count(), 0);
}

#[test]
fn travel_goes_through_the_corridor_not_through_walls() {
    let floor = Floor::new(&super::corridor(), R);
    let field = floor.distances_to(Vec2::new(4.5, 1.5)).expect("the goal is on free floor");
    // Straight along y = 1.5: 4.0 m, on a 5 cm grid (8-connected, so at most a few % over).
    let d = field.from(Vec2::new(0.5, 1.5)).expect("reachable");
    assert!((4.0..4.15).contains(&d), "{d}");
    // From the west room's corner the path must bend into the corridor's mouth.
    let corner = field.from(Vec2::new(0.3, 2.7)).expect("reachable");
    let straight = Vec2::new(0.3, 2.7).distance(Vec2::new(4.5, 1.5));
    assert!(corner > straight + 0.05, "{corner} vs straight {straight}");
}
