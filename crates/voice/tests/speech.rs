//! espeak-ng and PocketSphinx end to end. They are Debian libraries: without them these tests
//! say so and pass, unless FERROBOT_REQUIRE_VOICE=1 (CI installs them and sets it).

use ferrobot_voice::{Recognizer, Voice, domain_spec, speak, spoken, word_errors};

fn engines() -> bool {
    ferrobot_voice::available_or_skip().unwrap_or_else(|e| panic!("FERROBOT_REQUIRE_VOICE=1 but {e}"))
}

#[test]
fn espeak_speaks_and_pocketsphinx_hears_commands() {
    if !engines() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("ferrobot-voice-test-{}", std::process::id()));
    let (spec, model) = domain_spec(&dir).expect("domain model");
    assert!(model.sentences > 300, "trained on {} sentences", model.sentences);
    let mut ears = Recognizer::new(&spec).expect("decoder");
    let mut errors = (0, 0);
    for text in ["put the blue ball in the blue bin", "go to the kitchen", "bring me the red cube"] {
        let audio = speak(text, &Voice::default()).expect("speaks");
        assert_eq!(audio.rate, 22_050);
        assert!(audio.duration_s() > 0.5, "{text}: {} s", audio.duration_s());
        let heard = ears.recognize(&audio).expect("recognizes");
        eprintln!("{text:?} -> {:?} ({:.2})", heard.text, heard.confidence);
        let (e, n) = word_errors(&spoken(text), &heard.text);
        errors = (errors.0 + e, errors.1 + n);
        for w in &heard.words {
            assert!((0.0..=1.0).contains(&w.confidence) && w.start_s <= w.end_s, "{w:?}");
        }
    }
    // Deterministic for a given espeak-ng and PocketSphinx build: all three heard word for word
    // (Debian 12's 1.51 and 5-prealpha; allow one slip for other builds).
    assert!(errors.0 <= 1, "word errors {}/{}", errors.0, errors.1);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn decoders_load_and_decode_on_several_threads_at_once() {
    // PocketSphinx 5-prealpha's model loading and its global log file are not thread-safe: two
    // decoders built at once deadlocked (both closing one FILE) before loading was serialized
    // and logging turned off once for the process.
    if !engines() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("ferrobot-voice-threads-{}", std::process::id()));
    let (spec, _) = domain_spec(&dir).expect("domain model");
    let audio = speak("go to the kitchen", &Voice::default()).expect("speaks");
    let heard: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..3)
            .map(|_| {
                s.spawn(|| {
                    let mut ears = Recognizer::new(&spec).expect("decoder");
                    (0..2).map(|_| ears.recognize(&audio).expect("recognizes").text).last().unwrap_or_default()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("thread")).collect()
    });
    // Same audio, same model: every decoder hears the same words.
    assert!(heard.windows(2).all(|w| w[0] == w[1]), "{heard:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
