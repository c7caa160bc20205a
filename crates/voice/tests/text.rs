//! Written ↔ spoken forms and word error rate: known answers.

use ferrobot_voice::{spoken, word_errors, written};

#[test]
fn numbers_nodes_and_points_round_trip() {
    for (typed, said) in [
        ("go to (1.5, 2.0)", "go to one point five two point zero"),
        ("go to x 4.5 y 3.5", "go to x four point five y three point five"),
        ("follow the line to n2", "follow the line to n two"),
        ("wait 25 seconds", "wait twenty five seconds"),
        ("wait 120 seconds", "wait one hundred twenty seconds"),
        ("Put the RED cube in the blue bin!", "put the red cube in the blue bin"),
        ("drive to (-1, 2)", "drive to minus one two"),
        ("what's the cube's colour", "what's the cube's colour"),
    ] {
        assert_eq!(spoken(typed), said, "spoken form of {typed:?}");
    }
    assert_eq!(written("go to one point five two point zero"), "go to (1.5, 2.0)");
    assert_eq!(written("go to x four point five y three point five"), "go to x 4.5 y 3.5");
    assert_eq!(written("follow the line to en two"), "follow the line to n2");
    assert_eq!(written("wait twenty five seconds"), "wait 25 seconds");
    assert_eq!(written("wait one hundred and two seconds"), "wait 102 seconds");
    assert_eq!(written("put the red cube in the blue bin"), "put the red cube in the blue bin");
    // A lone number after "to" stays a number (the parser decides what it means).
    assert_eq!(written("go to two"), "go to 2");
    // After "to", two numbers are a point, even when the first's decimals run into the second.
    assert_eq!(written("drive to one point five two"), "drive to (1.5, 2)");
    assert_eq!(written("drive to one point two five three point five"), "drive to (1.25, 3.5)");
    assert_eq!(written("wait one point five two seconds"), "wait 1.52 seconds");
}

#[test]
fn word_error_rate_counts_each_kind_of_error() {
    assert_eq!(word_errors("a b c", "a b c"), (0, 3));
    assert_eq!(word_errors("a b c", "a x c"), (1, 3));
    assert_eq!(word_errors("a b c", "a c"), (1, 3));
    assert_eq!(word_errors("a b c", "a b c d e"), (2, 3));
    assert_eq!(word_errors("", "a"), (1, 0));
    assert_eq!(word_errors("put the red ball", ""), (4, 4));
}
