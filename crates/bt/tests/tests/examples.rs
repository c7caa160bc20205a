//! The examples are also tests: their outcomes are asserted here.

use super::delivery_robot;
use super::search_and_rescue::{World, fly, world};
use ferrobot_bt::NodeStatus;

#[test]
fn delivery_robot_delivers_then_charges_when_the_battery_is_low() {
    let (first, second) = delivery_robot::run().unwrap();
    assert_eq!(first.status, NodeStatus::Success);
    assert_eq!((first.robot.delivered, first.robot.battery_percent), (1, 60.0));
    assert!(!first.robot.has_package);
    assert_eq!(first.ticks, 4, "Navigate takes 3 ticks after the tick that starts it");
    assert_eq!(second.status, NodeStatus::Success);
    assert_eq!((second.robot.delivered, second.robot.battery_percent), (0, 100.0));
}

#[test]
fn drone_in_calm_weather_finds_the_survivor_and_rejects_the_hot_rock() {
    let outcome = fly(world()).unwrap();
    assert_eq!(outcome.ending, "returned: mission complete");
    assert_eq!(outcome.marked_m, [(10.0, 20.0)]);
    assert_eq!(outcome.supplies, [(1, 2)]);
    assert_eq!(outcome.false_positives, [(3, 0)]);
    assert_eq!(outcome.moves, 16);
    assert_eq!(outcome.battery_percent, 52.0);
    assert!(!outcome.patrol_halted);
}

#[test]
fn drone_returns_to_base_when_the_battery_drops_under_20_percent() {
    let outcome = fly(World { battery_percent: 40.0, ..world() }).unwrap();
    assert_eq!(outcome.ending, "returned: battery");
    // 7 cells × 3 % = 21 %: the safety layer sees 19 % and halts the patrol.
    assert_eq!(outcome.moves, 7);
    assert!(outcome.patrol_halted);
    assert!(outcome.marked_m.is_empty());
    assert_eq!(outcome.false_positives, [(3, 0)]);
}

#[test]
fn drone_lands_at_once_on_a_wind_gust() {
    let outcome = fly(World { wind_gust: Some((2, 15.0)), ..world() }).unwrap();
    assert_eq!(outcome.ending, "landed");
    assert_eq!(outcome.moves, 2);
    assert!(outcome.patrol_halted);
}
