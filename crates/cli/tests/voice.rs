//! `ferrobot voice …`: a sentence said to a file and heard back as its command, bad recordings
//! as one error line. The engines are Debian libraries: without them these tests say so and
//! pass, unless FERROBOT_REQUIRE_VOICE=1 (CI installs them and sets it).

use super::{assert_one_error_line, ferrobot, json, scratch};

fn engines() -> bool {
    ferrobot_voice::available_or_skip().unwrap_or_else(|e| panic!("FERROBOT_REQUIRE_VOICE=1 but {e}"))
}

#[test]
fn a_said_command_is_heard_back_as_the_command() {
    if !engines() {
        return;
    }
    let wav = scratch("said.wav", "");
    let out = ferrobot(&["voice", "say", "follow the line to n2", "--out", wav.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let heard = json(&ferrobot(&["voice", "hear", wav.to_str().unwrap(), "--json"]));
    assert_eq!(heard["transcript"], "follow the line to n two", "{heard}");
    // The spoken form goes back to what the parser reads.
    assert_eq!(heard["command"], "follow the line to n2");
    assert!(heard["confidence"].as_f64().is_some_and(|c| (0.0..=1.0).contains(&c)), "{heard}");
    assert_eq!(heard["words"].as_array().map(Vec::len), Some(6));
}

#[test]
fn a_bad_recording_is_one_error_line() {
    let text = scratch("not-audio.wav", "these are words, not samples");
    assert_one_error_line(
        &ferrobot(&["voice", "hear", text.to_str().unwrap()]),
        "not a WAV file (no RIFF/WAVE header) (at byte 0)",
    );
    let out = ferrobot(&["voice", "hear", "/no/such/file.wav"]);
    assert_one_error_line(&out, "/no/such/file.wav");
    let out = ferrobot(&["voice", "hear", text.to_str().unwrap(), "--lm", "huge"]);
    assert_eq!(out.status.code(), Some(2));
}
