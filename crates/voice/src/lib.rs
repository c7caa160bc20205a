//! Speech for ferrobot, offline: the robot's replies spoken with espeak-ng, a person's commands
//! recognized with PocketSphinx over a language model built from the task parser's vocabulary,
//! and what lies between — WAV in and out, resampling, noise at a chosen SNR, written ↔ spoken
//! forms, word error rate.
//!
//! ```
//! use ferrobot_voice::{spoken, word_errors, written};
//!
//! // What one says for a typed command, and what the parser reads for what was heard.
//! assert_eq!(spoken("go to (1.5, 2) then follow the line to n5"), "go to one point five two then follow the line to n five");
//! assert_eq!(written("go to one point five two then follow the line to en five"), "go to (1.5, 2) then follow the line to n5");
//! // One word wrong in six.
//! assert_eq!(word_errors("put the red cube in it", "put the red tube in it"), (1, 6));
//! ```
//!
//! The engines are C libraries from Debian (`libespeak-ng1`, `libpocketsphinx3` with
//! `pocketsphinx-en-us`), opened when first used rather than linked, so the workspace builds on
//! any machine and a server without them answers speech requests with what to install:
//!
//! ```no_run
//! use ferrobot_voice::{Recognizer, Voice, domain_spec, speak};
//!
//! let audio = speak("put the red cube in the blue bin", &Voice::default())?;
//! let (spec, _model) = domain_spec(&std::env::temp_dir().join("ferrobot-voice"))?;
//! let mut ears = Recognizer::new(&spec)?;
//! let heard = ears.recognize(&audio)?;
//! println!("{} ({:.2})", heard.text, heard.confidence);
//! # Ok::<(), ferrobot_voice::VoiceError>(())
//! ```

mod asr;
mod audio;
mod error;
mod lm;
mod spoken;
mod tts;

pub use asr::{
    ALTERNATIVES, DEFAULT_MODEL_DIR, LanguageModel, ModelSpec, NOISE_FLOOR_DB, Recognizer, Transcript, Word,
};
pub use audio::{Audio, MAX_CLIPPED_FRACTION, MAX_UTTERANCE_S, RECOGNIZER_RATE, SILENCE_RMS};
pub use error::{Result, VoiceError};
pub use lm::{
    CORPUS_FILES, DOMAIN_LANGUAGE_WEIGHT, DomainModel, build as build_domain_model, default_corpus, domain_spec,
};
pub use spoken::{spoken, word_errors, written};
pub use tts::{BENCH_RATES, BENCH_VOICES, Voice, speak};

/// Below this utterance confidence (the least sure word's posterior) a spoken command is
/// answered with "Did you say …?" instead of motion.
pub const ASK_BACK_BELOW: f64 = 0.5;

/// Whether both engines load here: `Ok` or the error saying what to install.
pub fn available() -> Result<()> {
    tts::available()?;
    asr::available()
}

/// For tests and checks that may skip without the engines: `Ok(true)` when [`available`];
/// `Ok(false)`, after saying why on stderr, when they are missing and `FERROBOT_REQUIRE_VOICE`
/// is not `1`; the error when it is (CI installs the engines and sets it).
pub fn available_or_skip() -> Result<bool> {
    match available() {
        Ok(()) => Ok(true),
        Err(e) if std::env::var("FERROBOT_REQUIRE_VOICE").as_deref() != Ok("1") => {
            eprintln!("skipped: {e}");
            Ok(false)
        }
        Err(e) => Err(e),
    }
}
