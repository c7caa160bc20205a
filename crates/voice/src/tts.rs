//! Speech out: text to audio with espeak-ng, through a thin binding of its C API
//! (`speak_lib.h`), opened at run time.
//!
//! espeak-ng keeps one global synthesizer per process, so every call here takes one lock: two
//! threads asking at once are served in turn, never mixed.

use std::ffi::{CString, c_char, c_int, c_short, c_uint, c_void};
use std::sync::{Mutex, OnceLock};

use serde::{Deserialize, Serialize};

use crate::audio::Audio;
use crate::error::{Result, VoiceError};

/// How to speak: an espeak-ng voice (`en-us`, `en-gb-scotland`, `en-us+f3` for a variant) at a
/// rate in words per minute and a pitch (0–99, 50 normal).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Voice {
    /// espeak-ng's voice name, with an optional `+variant`.
    pub name: String,
    /// Words per minute, 80 to 450 (espeak-ng's range; 175 is its normal).
    pub rate_wpm: u32,
    /// Base pitch, 0 to 99.
    pub pitch: u32,
}

impl Default for Voice {
    fn default() -> Voice {
        Voice { name: "en-us".into(), rate_wpm: 165, pitch: 50 }
    }
}

/// The six voices and three speeds `ferrobot bench speech` speaks every instruction in: American,
/// British (`en` is Received Pronunciation's neighbour, espeak-ng's default English), Scottish and Caribbean accents, and a female variant.
pub const BENCH_VOICES: [&str; 6] = ["en-us", "en-us+f3", "en", "en-gb-x-rp", "en-gb-scotland", "en-029"];

/// The bench's speeds (words per minute): slow, espeak-ng's normal, fast.
pub const BENCH_RATES: [u32; 3] = [140, 175, 210];

const LIBRARY: &str = "libespeak-ng.so.1";
const PACKAGE: &str = "libespeak-ng1 espeak-ng-data";
const AUDIO_OUTPUT_SYNCHRONOUS: c_int = 2;
const ESPEAK_CHARS_UTF8: c_uint = 1;
const POS_CHARACTER: c_int = 1;
const ESPEAK_RATE: c_int = 1;
const ESPEAK_PITCH: c_int = 3;
const INITIALIZE_DONT_EXIT: c_int = 0x8000;

type SynthCallback = unsafe extern "C" fn(*mut c_short, c_int, *mut c_void) -> c_int;

struct Engine {
    // Kept so the symbols below stay valid.
    _lib: libloading::Library,
    rate: u32,
    set_voice: unsafe extern "C" fn(*const c_char) -> c_int,
    set_parameter: unsafe extern "C" fn(c_int, c_int, c_int) -> c_int,
    #[allow(clippy::type_complexity)]
    synth: unsafe extern "C" fn(*const c_void, usize, c_uint, c_int, c_uint, c_uint, *mut c_uint, *mut c_void) -> c_int,
    synchronize: unsafe extern "C" fn() -> c_int,
}

// SAFETY: the engine is function pointers into espeak-ng and its library handle; it is only
// reached through ENGINE's lock, so its global state is used by one thread at a time.
unsafe impl Send for Engine {}

static ENGINE: OnceLock<std::result::Result<Mutex<Engine>, String>> = OnceLock::new();
static CAPTURE: Mutex<Vec<i16>> = Mutex::new(Vec::new());

unsafe extern "C" fn capture(wav: *mut c_short, n: c_int, _events: *mut c_void) -> c_int {
    if !wav.is_null() && n > 0 {
        // SAFETY: espeak-ng hands `n` samples at `wav`, valid for this call.
        let chunk = unsafe { std::slice::from_raw_parts(wav, n as usize) };
        if let Ok(mut buf) = CAPTURE.lock() {
            buf.extend_from_slice(chunk);
        }
    }
    0
}

fn open() -> std::result::Result<Mutex<Engine>, String> {
    // SAFETY: loading espeak-ng runs no initialisers with preconditions; the symbols' types are
    // speak_lib.h's.
    unsafe {
        let lib = libloading::Library::new(LIBRARY).map_err(|e| e.to_string())?;
        let init: unsafe extern "C" fn(c_int, c_int, *const c_char, c_int) -> c_int =
            *lib.get(b"espeak_Initialize\0").map_err(|e| e.to_string())?;
        let set_callback: unsafe extern "C" fn(SynthCallback) =
            *lib.get(b"espeak_SetSynthCallback\0").map_err(|e| e.to_string())?;
        let set_voice = *lib.get(b"espeak_SetVoiceByName\0").map_err(|e| e.to_string())?;
        let set_parameter = *lib.get(b"espeak_SetParameter\0").map_err(|e| e.to_string())?;
        let synth = *lib.get(b"espeak_Synth\0").map_err(|e| e.to_string())?;
        let synchronize = *lib.get(b"espeak_Synchronize\0").map_err(|e| e.to_string())?;
        let rate = init(AUDIO_OUTPUT_SYNCHRONOUS, 0, std::ptr::null(), INITIALIZE_DONT_EXIT);
        if rate <= 0 {
            return Err(format!("espeak_Initialize failed ({rate}): is espeak-ng-data installed?"));
        }
        set_callback(capture);
        Ok(Mutex::new(Engine { _lib: lib, rate: rate as u32, set_voice, set_parameter, synth, synchronize }))
    }
}

fn engine() -> Result<&'static Mutex<Engine>> {
    match ENGINE.get_or_init(open) {
        Ok(e) => Ok(e),
        Err(reason) => Err(VoiceError::Library { library: LIBRARY, package: PACKAGE, reason: reason.clone() }),
    }
}

/// Whether espeak-ng can be loaded here (the speech endpoints say what to install when not).
pub fn available() -> Result<()> {
    engine().map(|_| ())
}

/// `text` spoken in `voice`: mono audio at espeak-ng's rate (22 050 Hz).
pub fn speak(text: &str, voice: &Voice) -> Result<Audio> {
    if !(80..=450).contains(&voice.rate_wpm) {
        return Err(VoiceError::Setting(format!("rate {} wpm is outside espeak-ng's 80 to 450", voice.rate_wpm)));
    }
    if voice.pitch > 99 {
        return Err(VoiceError::Setting(format!("pitch {} is outside 0 to 99", voice.pitch)));
    }
    let name = CString::new(voice.name.as_str())
        .map_err(|_| VoiceError::Setting("a voice name cannot hold a NUL byte".into()))?;
    let text = CString::new(text.replace('\0', " ")).map_err(|_| VoiceError::Setting("NUL in text".into()))?;
    let engine = engine()?;
    let e = engine
        .lock()
        .map_err(|_| VoiceError::Engine { engine: "espeak-ng", message: "an earlier call panicked".into() })?;
    if let Ok(mut buf) = CAPTURE.lock() {
        buf.clear();
    }
    // SAFETY: the pointers live across the calls; espeak-ng copies the text before returning
    // (synchronous mode returns when synthesis is done), and the lock keeps others out.
    unsafe {
        let r = (e.set_voice)(name.as_ptr());
        if r != 0 {
            return Err(VoiceError::Setting(format!(
                "espeak-ng has no voice '{}' (`espeak-ng --voices` lists them)",
                voice.name
            )));
        }
        (e.set_parameter)(ESPEAK_RATE, voice.rate_wpm as c_int, 0);
        (e.set_parameter)(ESPEAK_PITCH, voice.pitch as c_int, 0);
        let bytes = text.as_bytes_with_nul();
        let r = (e.synth)(
            bytes.as_ptr().cast(),
            bytes.len(),
            0,
            POS_CHARACTER,
            0,
            ESPEAK_CHARS_UTF8,
            std::ptr::null_mut(),
            std::ptr::null_mut(),
        );
        if r != 0 {
            return Err(VoiceError::Engine { engine: "espeak-ng", message: format!("espeak_Synth returned {r}") });
        }
        (e.synchronize)();
    }
    let samples: Vec<f32> =
        CAPTURE.lock().map(|mut b| b.drain(..).map(|s| f32::from(s) / 32768.0).collect()).unwrap_or_default();
    Ok(Audio { rate: e.rate, samples })
}
