//! The crate's one integration-test binary: poses under rotation, scale and mirroring, the seed's
//! rules failing where ours hold, the hysteresis, the generator's determinism and the errors.

use ferrobot_gesture::baseline::SeedRules;
use ferrobot_gesture::eval::compare;
use ferrobot_gesture::synth::{SynthConfig, generate, pose_frame};
use ferrobot_gesture::{
    FrameClassifier, Gesture, GestureError, GestureEvent, HandFrame, ImageGeometry, Landmark, Recognizer,
    RecognizerConfig, ShapeClassifier,
};

/// How many of the 63 turned poses of `the_seed_rule_fails_a_rotated_palm_where_ours_holds` the
/// seed's rules get right (measured; the pin catches a change to either side).
const SEED_RIGHT_OF_63: usize = 37;

const STATIC: [Gesture; 4] = [Gesture::OpenPalm, Gesture::Fist, Gesture::Point, Gesture::ThumbsUp];

fn frame(g: Gesture, turn: [f64; 3], size: f64, left: bool, t: f64) -> HandFrame {
    pose_frame(g, turn, size, left, t).expect("finite pose")
}

/// The same frame moved by `dx` (image units) and re-timed.
fn shifted(f: &HandFrame, dx: f64, t: f64) -> HandFrame {
    let points: Vec<Landmark> = f.landmarks().iter().map(|p| Landmark { x: p.x + dx, ..*p }).collect();
    HandFrame::new(t, &points, f.handedness()).expect("finite")
}

/// Pushes `frames` (None = no hand at that time) and collects the events.
fn run(r: &mut Recognizer, frames: &[(f64, Option<HandFrame>)]) -> Vec<GestureEvent> {
    let mut events = Vec::new();
    for (t, f) in frames {
        let e = match f {
            Some(f) => r.push(f).expect("in order"),
            None => r.push_none(*t).expect("in order"),
        };
        events.extend(e);
    }
    events
}

/// `seconds` of a held pose at 30 fps from `t0`.
fn hold(g: Gesture, turn: [f64; 3], t0: f64, seconds: f64) -> Vec<(f64, Option<HandFrame>)> {
    let n = (seconds * 30.0).round() as usize;
    (0..n).map(|i| t0 + i as f64 / 30.0).map(|t| (t, Some(frame(g, turn, 0.12, false, t)))).collect()
}

fn rolls(g: Gesture) -> Vec<f64> {
    if g == Gesture::ThumbsUp { vec![-20.0, 0.0, 20.0] } else { vec![-90.0, -60.0, -30.0, 0.0, 30.0, 60.0, 90.0] }
}

#[test]
fn known_poses_classify_correctly_under_rotation_scale_and_mirroring() {
    let ours = ShapeClassifier::default();
    let mut checked = 0;
    for g in STATIC {
        let pitch_limit = if g == Gesture::ThumbsUp { 40.0 } else { 60.0 };
        for roll in rolls(g) {
            for pitch in [-pitch_limit, 0.0, pitch_limit] {
                for yaw in [-60.0, 0.0, 60.0] {
                    for size in [0.06, 0.25] {
                        for left in [false, true] {
                            let f = frame(g, [roll, pitch, yaw], size, left, 0.0);
                            let (got, confidence) = ours.classify(&f, ImageGeometry::default());
                            assert_eq!(
                                got, g,
                                "{g:?} at roll {roll}°, pitch {pitch}°, yaw {yaw}°, size {size}, left {left}"
                            );
                            assert!(
                                confidence >= 0.9,
                                "{g:?} roll {roll} pitch {pitch} yaw {yaw}: confidence {confidence}"
                            );
                            checked += 1;
                        }
                    }
                }
            }
        }
    }
    assert_eq!(checked, 3 * 7 * 3 * 3 * 2 * 2 + 3 * 3 * 3 * 2 * 2);
    // A relaxed, half-curled hand is no gesture, however it is turned.
    for roll in rolls(Gesture::None) {
        let (got, confidence) =
            ours.classify(&frame(Gesture::None, [roll, 30.0, -30.0], 0.12, roll > 0.0, 0.0), ImageGeometry::default());
        assert!(got == Gesture::None || confidence < 0.6, "relaxed hand at roll {roll}°: {got:?} {confidence}");
    }
}

#[test]
fn thumbs_up_needs_the_thumb_up_in_the_image() {
    let ours = ShapeClassifier::default();
    let up = frame(Gesture::ThumbsUp, [0.0, 0.0, 0.0], 0.12, false, 0.0);
    assert_eq!(ours.classify(&up, ImageGeometry::default()).0, Gesture::ThumbsUp);
    // Thumb sideways or down: the same hand shape, but not "confirm".
    for roll in [90.0, -90.0, 180.0] {
        let (got, _) =
            ours.classify(&frame(Gesture::ThumbsUp, [roll, 0.0, 0.0], 0.12, false, 0.0), ImageGeometry::default());
        assert_eq!(got, Gesture::Fist, "thumb turned {roll}°");
    }
    // The tolerance is the documented one.
    assert_eq!(ours.thumb_up_tolerance_deg, 45.0);
}

#[test]
fn the_seed_rule_fails_a_rotated_palm_where_ours_holds() {
    let seed = SeedRules;
    let ours = ShapeClassifier::default();
    // Upright and facing the camera, the seed's rules are right: the baseline is implemented faithfully.
    for g in [Gesture::OpenPalm, Gesture::Fist, Gesture::Point, Gesture::ThumbsUp] {
        assert_eq!(
            seed.classify(&frame(g, [0.0, 0.0, 0.0], 0.12, false, 0.0), ImageGeometry::default()).0,
            g,
            "upright {g:?}"
        );
    }
    // Turned 90° in the image, the fingertips are level with their PIP joints (some fingers,
    // splayed, point below them): "tip above the joint below it" no longer says "open".
    for roll in [90.0, -90.0] {
        let palm = frame(Gesture::OpenPalm, [roll, 0.0, 0.0], 0.12, false, 0.0);
        assert_ne!(
            seed.classify(&palm, ImageGeometry::default()).0,
            Gesture::OpenPalm,
            "seed on a palm turned {roll}°"
        );
        assert_eq!(ours.classify(&palm, ImageGeometry::default()).0, Gesture::OpenPalm);
    }
    // Over the benchmark's range of turns the seed is right only near upright; ours everywhere.
    let (mut seed_right, mut ours_right, mut total) = (0, 0, 0);
    for g in [Gesture::OpenPalm, Gesture::Fist, Gesture::Point] {
        for roll in rolls(g) {
            for pitch in [-60.0, 0.0, 60.0] {
                let f = frame(g, [roll, pitch, 0.0], 0.12, false, 0.0);
                seed_right += usize::from(seed.classify(&f, ImageGeometry::default()).0 == g);
                ours_right += usize::from(ours.classify(&f, ImageGeometry::default()).0 == g);
                total += 1;
            }
        }
    }
    assert_eq!((ours_right, total), (63, 63));
    assert_eq!(seed_right, SEED_RIGHT_OF_63, "the seed's rules on turned hands");
    // And an idle, half-curled upright hand has its tips below its PIPs: the seed calls it a
    // fist (a false "ready"), ours calls it nothing.
    let relaxed = frame(Gesture::None, [0.0, 0.0, 0.0], 0.12, false, 0.0);
    assert_eq!(seed.classify(&relaxed, ImageGeometry::default()).0, Gesture::Fist);
    assert_eq!(ours.classify(&relaxed, ImageGeometry::default()).0, Gesture::None);
}

#[test]
fn hysteresis_suppresses_a_three_frame_flicker() {
    let mut r = Recognizer::new(RecognizerConfig::default()).unwrap();
    let mut frames = hold(Gesture::None, [0.0, 0.0, 0.0], 0.0, 1.0);
    frames.extend(hold(Gesture::Fist, [0.0, 0.0, 0.0], 1.0, 0.1)); // 3 frames
    frames.extend(hold(Gesture::None, [0.0, 0.0, 0.0], 1.1, 1.0));
    assert_eq!(frames.len(), 63);
    assert_eq!(run(&mut r, &frames), vec![], "a 3-frame fist is not a command");
    // With a hold shorter than the flicker (two frame intervals) the same frames fire.
    let eager = RecognizerConfig { hold_s: 0.06, min_frames: 1, ..RecognizerConfig::default() };
    let events = run(&mut Recognizer::new(eager).unwrap(), &frames);
    assert_eq!(events.iter().map(|e| e.gesture).collect::<Vec<_>>(), vec![Gesture::Fist]);
}

#[test]
fn one_event_per_onset_and_a_held_gesture_survives_dropped_frames() {
    let mut r = Recognizer::new(RecognizerConfig::default()).unwrap();
    let mut frames = hold(Gesture::Fist, [20.0, 0.0, 30.0], 0.0, 2.0);
    // Three frames without a hand in the middle of the hold, then the same fist again.
    for (t, f) in frames.iter_mut().skip(30).take(3) {
        let _ = t;
        *f = None;
    }
    frames.extend(hold(Gesture::None, [0.0, 0.0, 0.0], 2.0, 1.0));
    frames.extend(hold(Gesture::Fist, [-40.0, 0.0, 0.0], 3.0, 1.0));
    let events = run(&mut r, &frames);
    assert_eq!(events.iter().map(|e| e.gesture).collect::<Vec<_>>(), vec![Gesture::Fist, Gesture::Fist]);
    // Each fired after the hold (0.4 s), dated from its first frame.
    assert_eq!(events[0].onset_s, 0.0);
    assert!((events[0].t_s - 0.4).abs() < 1e-9, "{:?}", events[0]);
    assert_eq!(events[1].onset_s, 3.0);
    assert!(events[1].confidence > 0.9);
    assert_eq!(r.active(), Some(Gesture::Fist));
    r.reset();
    assert_eq!(r.active(), None);
}

#[test]
fn a_wave_is_an_open_palm_swinging_and_it_is_not_a_stop() {
    let config = RecognizerConfig::default();
    let base = frame(Gesture::OpenPalm, [0.0, 0.0, 0.0], 0.12, true, 0.0);
    // 2 s at 2 Hz, ±0.5 palm lengths (the palm is 0.12 wide in the image).
    let waving: Vec<_> = (0..60)
        .map(|i| {
            let t = i as f64 / 30.0;
            (t, Some(shifted(&base, 0.06 * (2.0 * std::f64::consts::PI * 2.0 * t).sin(), t)))
        })
        .collect();
    let events = run(&mut Recognizer::new(config).unwrap(), &waving);
    assert_eq!(events.iter().map(|e| e.gesture).collect::<Vec<_>>(), vec![Gesture::Wave]);
    // Two reversals take at least half a period after the first swing: it cannot fire before.
    assert!(events[0].t_s > 0.5, "{:?}", events[0]);
    // Held still, the same hand is a stop.
    let still = run(&mut Recognizer::new(config).unwrap(), &hold(Gesture::OpenPalm, [0.0, 0.0, 0.0], 0.0, 2.0));
    assert_eq!(still.iter().map(|e| e.gesture).collect::<Vec<_>>(), vec![Gesture::OpenPalm]);
    // A single sweep across (one direction, no reversal) is neither.
    let sweep: Vec<_> = (0..30).map(|i| i as f64 / 30.0).map(|t| (t, Some(shifted(&base, 0.3 * t, t)))).collect();
    assert_eq!(run(&mut Recognizer::new(config).unwrap(), &sweep), vec![]);
}

#[test]
fn same_seed_same_bytes_and_labels_cover_every_frame() {
    let config = SynthConfig { seed: 11, sequences: 3, ..SynthConfig::default() };
    let a = serde_json::to_string(&generate(&config)).unwrap();
    let b = serde_json::to_string(&generate(&config)).unwrap();
    assert_eq!(a, b);
    let other = serde_json::to_string(&generate(&SynthConfig { seed: 12, ..config })).unwrap();
    assert_ne!(a, other);
    for s in generate(&config) {
        // 30 fps, in order; every frame inside exactly one segment with its label.
        for pair in s.frames.windows(2) {
            assert!((pair[1].t - pair[0].t - 1.0 / 30.0).abs() < 1e-9);
        }
        for f in &s.frames {
            let inside: Vec<_> = s.segments.iter().filter(|g| f.t >= g.start_s && f.t < g.end_s).collect();
            assert_eq!(inside.len(), 1, "frame at {}", f.t);
            assert_eq!(inside[0].gesture, f.truth);
        }
        let gestures = s.segments.iter().filter(|g| g.gesture != Gesture::None).count();
        assert_eq!(gestures, config.gestures_per_sequence);
        let dropped = s.frames.iter().filter(|f| f.hand.is_none()).count();
        assert!(dropped > 0 && dropped < s.frames.len() / 10, "{dropped} of {} dropped", s.frames.len());
    }
}

#[test]
fn ours_beats_the_seed_rules_on_the_same_sequences() {
    let sequences = generate(&SynthConfig { seed: 5, sequences: 8, ..SynthConfig::default() });
    let c = compare(&sequences, RecognizerConfig::default()).unwrap();
    assert_eq!(c.ours.segments, 48);
    assert_eq!(c.ours.segments, c.baseline.segments);
    assert!(c.ours.accuracy >= 0.95, "ours: {:?}", c.ours);
    assert!(c.ours.false_triggers_per_minute < 1.0, "ours: {:?}", c.ours);
    assert!(c.baseline.accuracy < c.ours.accuracy);
    assert!(c.baseline.false_triggers_per_minute > 5.0 * c.ours.false_triggers_per_minute.max(1.0));
    // Every segment is in the confusion matrix once.
    let total: usize = c.ours.confusion.values().flat_map(|row| row.values()).sum();
    assert_eq!(total, c.ours.segments);
}

#[test]
fn frames_read_and_write_mediapipes_js_shape() {
    let f = frame(Gesture::Point, [10.0, 0.0, 0.0], 0.12, false, 1.5);
    let text = serde_json::to_string(&f).unwrap();
    assert!(text.starts_with(r#"{"t":1.5,"landmarks":[{"x":"#), "{text}");
    assert!(text.ends_with(r#"}],"handedness":"Right"}"#), "{text}");
    let read = HandFrame::from_json(&text).unwrap();
    assert_eq!(read.t(), f.t());
    for (a, b) in read.landmarks().iter().zip(f.landmarks()) {
        // serde_json's default float parsing may differ in the last bit.
        assert!((a.x - b.x).abs() < 1e-15 && (a.y - b.y).abs() < 1e-15 && (a.z - b.z).abs() < 1e-15);
    }
    assert_eq!(read.handedness(), f.handedness());
    // Without a side, and with MediaPipe's extra `visibility` field.
    let point = r#"{"x":0.5,"y":0.5,"z":0.0,"visibility":0.9}"#;
    let bare = format!(r#"{{"t":0,"landmarks":[{}]}}"#, vec![point; 21].join(","));
    let read = HandFrame::from_json(&bare).unwrap();
    assert_eq!(read.handedness(), None);
    assert_eq!(read.landmarks()[20], Landmark { x: 0.5, y: 0.5, z: 0.0 });
}

#[test]
fn bad_input_gets_a_sentence_naming_the_field() {
    let point = r#"{"x":0.5,"y":0.5,"z":0.0}"#;
    let twenty = format!(r#"{{"t":0,"landmarks":[{}]}}"#, vec![point; 20].join(","));
    assert_eq!(
        HandFrame::from_json(&twenty).unwrap_err().to_string(),
        "hand frame JSON: landmarks: expected 21 points (MediaPipe Hands' layout: wrist, thumb 1-4, index 5-8, \
         middle 9-12, ring 13-16, pinky 17-20), found 20"
    );
    let lower = format!(r#"{{"t":0,"landmarks":[{}],"handedness":"left"}}"#, vec![point; 21].join(","));
    assert_eq!(
        HandFrame::from_json(&lower).unwrap_err().to_string(),
        "hand frame JSON: handedness: expected \"Left\" or \"Right\", found \"left\""
    );
    let text_x = r#"{"t":0,"landmarks":[{"x":"a","y":0,"z":0}]}"#;
    assert_eq!(
        HandFrame::from_json(text_x).unwrap_err().to_string(),
        "hand frame JSON: invalid type: string \"a\", expected f64 at line 1 column 28"
    );
    let mut points = vec![Landmark { x: 0.5, y: 0.5, z: 0.0 }; 21];
    points[7].y = f64::NAN;
    assert!(matches!(
        HandFrame::new(0.0, &points, None),
        Err(GestureError::NotFinite { field: "landmarks", index: 7, axis: "y", value }) if value.is_nan()
    ));
    assert_eq!(
        HandFrame::new(0.0, &points, None).unwrap_err().to_string(),
        "landmarks[7].y: expected a finite number, found NaN"
    );
    points[7].y = 0.5;
    assert_eq!(
        HandFrame::new(f64::INFINITY, &points, None).unwrap_err().to_string(),
        "t: expected a finite time in seconds, found inf"
    );
    // Time going backwards, to a frame or a no-hand frame.
    let mut r = Recognizer::new(RecognizerConfig::default()).unwrap();
    r.push(&HandFrame::new(1.0, &points, None).unwrap()).unwrap();
    assert_eq!(
        r.push(&HandFrame::new(0.5, &points, None).unwrap()).unwrap_err().to_string(),
        "t: 0.5 s is before the previous frame's 1 s (frames must come in time order)"
    );
    assert_eq!(r.push_none(0.9).unwrap_err(), GestureError::TimeBackwards { t_s: 0.9, previous_s: 1.0 });
    assert_eq!(r.push_none(f64::NAN).unwrap_err().to_string(), "t: expected a finite time in seconds, found NaN");
    // The same time again is not backwards.
    assert_eq!(r.push_none(1.0).unwrap(), None);
    // Settings out of range.
    let bad = RecognizerConfig { hold_s: -1.0, ..RecognizerConfig::default() };
    assert_eq!(
        Recognizer::new(bad).unwrap_err().to_string(),
        "RecognizerConfig.hold_s: must be a positive number of seconds, found -1"
    );
    let bad = RecognizerConfig { min_fraction: 1.5, ..RecognizerConfig::default() };
    assert_eq!(
        Recognizer::new(bad).unwrap_err().to_string(),
        "RecognizerConfig.min_fraction: must be within 0..1, found 1.5"
    );
}

#[test]
fn a_wide_image_is_made_isotropic_by_its_aspect_ratio() {
    // MediaPipe divides x by the image's width: on a 640×480 webcam the same hand has x (and z)
    // 3/4 of what an isotropic frame has. With the aspect ratio the features see the same hand.
    let square = frame(Gesture::Point, [60.0, 20.0, -30.0], 0.15, false, 0.0);
    let wide_points: Vec<Landmark> =
        square.landmarks().iter().map(|p| Landmark { x: p.x * 0.75, y: p.y, z: p.z * 0.75 }).collect();
    let wide = HandFrame::new(0.0, &wide_points, square.handedness()).unwrap();
    let geometry = ImageGeometry { aspect_ratio: 4.0 / 3.0, depth_scale: 1.0 };
    for (a, b) in wide.points(geometry).iter().zip(square.points(ImageGeometry::default())) {
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 1e-12);
        }
    }
    let ours = ShapeClassifier::default();
    assert_eq!(ours.classify(&wide, geometry), ours.classify(&square, ImageGeometry::default()));
    let config = RecognizerConfig { aspect_ratio: 4.0 / 3.0, ..RecognizerConfig::default() };
    let frames: Vec<_> =
        (0..20).map(|i| i as f64 / 30.0).map(|t| (t, Some(HandFrame::new(t, &wide_points, None).unwrap()))).collect();
    let events = run(&mut Recognizer::new(config).unwrap(), &frames);
    assert_eq!(events.iter().map(|e| e.gesture).collect::<Vec<_>>(), vec![Gesture::Point]);
}

#[test]
fn world_landmarks_make_the_shape_independent_of_the_image_depth() {
    // The image's z flattened away entirely: with world landmarks the shape features keep their
    // 3-D; without them, relaxed hands facing the camera look like open palms.
    let flat = SynthConfig { seed: 5, sequences: 8, depth_scale: 0.0, ..SynthConfig::default() };
    let with_world = generate(&SynthConfig { world_landmarks: true, ..flat });
    assert!(
        with_world
            .iter()
            .flat_map(|s| &s.frames)
            .filter_map(|f| f.hand.as_ref())
            .all(|h| h.world_landmarks().is_some())
    );
    let world = compare(&with_world, RecognizerConfig::default()).unwrap().ours;
    let image = compare(&generate(&flat), RecognizerConfig::default()).unwrap().ours;
    assert!(world.accuracy >= 0.95 && world.false_triggers_per_minute < 1.0, "{world:?}");
    assert!(image.false_triggers_per_minute > world.false_triggers_per_minute, "{image:?}");
    // As JSON: MediaPipe's JS name, validated like the image landmarks.
    let f = &with_world[0].frames.iter().find_map(|f| f.hand.clone()).unwrap();
    let text = serde_json::to_string(f).unwrap();
    assert!(text.contains(r#""worldLandmarks":[{"x":"#), "{text}");
    let read = HandFrame::from_json(&text).unwrap();
    assert_eq!(read.world_landmarks().map(|w| w.len()), Some(21));
    let point = r#"{"x":0.5,"y":0.5,"z":0.0}"#;
    let three =
        format!(r#"{{"t":0,"landmarks":[{}],"worldLandmarks":[{}]}}"#, vec![point; 21].join(","), [point; 3].join(","));
    assert_eq!(
        HandFrame::from_json(&three).unwrap_err().to_string(),
        "hand frame JSON: worldLandmarks: expected 21 points (MediaPipe Hands' layout: wrist, thumb 1-4, index 5-8, \
         middle 9-12, ring 13-16, pinky 17-20), found 3"
    );
    let mut points = vec![Landmark { x: 0.0, y: 0.0, z: 0.0 }; 21];
    points[20].z = f64::INFINITY;
    let bare = HandFrame::new(0.0, &[Landmark { x: 0.5, y: 0.5, z: 0.0 }; 21], None).unwrap();
    assert_eq!(
        bare.with_world(&points).unwrap_err().to_string(),
        "worldLandmarks[20].z: expected a finite number, found inf"
    );
}
