//! `ferrobot bench gestures`: one JSON object with both recognisers' figures on the same
//! sequences, the same figures for the same seed, and a sentence for a bad count.

use super::{ferrobot, json};

#[test]
fn bench_gestures_prints_both_recognisers_on_the_same_sequences() {
    let args = ["bench", "gestures", "--sequences", "3", "--seed", "4", "--json"];
    let report = json(&ferrobot(&args));
    assert_eq!(report["benchmark"], "gestures");
    assert_eq!(report["data"]["seed"], 4);
    assert_eq!(report["gesture_segments"], 18);
    for side in ["ours", "baseline"] {
        let s = &report[side];
        assert_eq!(s["segments"], 18, "{side}");
        assert_eq!(s["per_gesture"].as_array().unwrap().len(), 5, "{side}");
        assert!(s["false_triggers_per_minute"].as_f64().unwrap() >= 0.0, "{side}");
    }
    assert!(report["ours"]["accuracy"].as_f64().unwrap() > report["baseline"]["accuracy"].as_f64().unwrap());
    // The same seed gives the same figures (the timing aside).
    let mut again = json(&ferrobot(&args));
    let mut first = report.clone();
    for r in [&mut first, &mut again] {
        r.as_object_mut().unwrap().remove("ours_us_per_frame");
    }
    assert_eq!(first, again);
    let zero = ferrobot(&["bench", "gestures", "--sequences", "0"]);
    assert_eq!(zero.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&zero.stderr), "error: --sequences: expected at least 1, found 0\n");
}
