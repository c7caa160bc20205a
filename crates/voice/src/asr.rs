//! Speech in: PocketSphinx (Debian's `libpocketsphinx3`, the 5-prealpha API) over its en-US
//! acoustic model, with either its general language model or the domain model built from the
//! task parser's vocabulary ([`crate::lm`]). A thin binding of `pocketsphinx.h`, opened at run
//! time.
//!
//! Each [`Recognizer`] owns one decoder; a decoder is not shared between threads, so a server
//! keeps one behind a lock or one per worker.

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use crate::audio::{Audio, RECOGNIZER_RATE};
use crate::error::{Result, VoiceError};

const LIBRARY: &str = "libpocketsphinx.so.3";
const BASE_LIBRARY: &str = "libsphinxbase.so.3";
const PACKAGE: &str = "libpocketsphinx3 pocketsphinx-en-us";

/// Where Debian's `pocketsphinx-en-us` puts the model (`FERROBOT_PS_MODEL` overrides it).
pub const DEFAULT_MODEL_DIR: &str = "/usr/share/pocketsphinx/model/en-us";

/// How far below the speech (dB) the noise floor [`Recognizer::recognize`] adds lies.
pub const NOISE_FLOOR_DB: f64 = 40.0;

/// Feature frames per second (PocketSphinx's default `-frate`).
const FRAMES_PER_S: f64 = 100.0;

/// The language side of a decoder.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LanguageModel {
    /// An N-gram model file (ARPA text or PocketSphinx's binary form).
    Ngram(PathBuf),
    /// A JSGF grammar file.
    Jsgf(PathBuf),
}

/// What a [`Recognizer`] loads: the acoustic model folder, the pronouncing dictionary and the
/// language model, plus the language weight (how much the language model counts against the
/// acoustics).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelSpec {
    /// The acoustic model folder (`…/en-us/en-us`).
    pub hmm: PathBuf,
    /// The pronouncing dictionary.
    pub dict: PathBuf,
    /// The language model or grammar.
    pub language: LanguageModel,
    /// `-lw`: PocketSphinx's default is 6.5.
    pub language_weight: f64,
}

impl ModelSpec {
    /// The model folder: `FERROBOT_PS_MODEL` or [`DEFAULT_MODEL_DIR`].
    pub fn model_dir() -> PathBuf {
        std::env::var_os("FERROBOT_PS_MODEL").map(PathBuf::from).unwrap_or_else(|| PathBuf::from(DEFAULT_MODEL_DIR))
    }

    /// PocketSphinx's general US-English model: its 130 000-word dictionary and trigram model.
    pub fn general() -> Result<ModelSpec> {
        let dir = Self::model_dir();
        let spec = ModelSpec {
            hmm: dir.join("en-us"),
            dict: dir.join("cmudict-en-us.dict"),
            language: LanguageModel::Ngram(dir.join("en-us.lm.bin")),
            language_weight: 6.5,
        };
        spec.check()?;
        Ok(spec)
    }

    /// Checks every file is there, naming the package that ships it when not.
    pub fn check(&self) -> Result<()> {
        let lm = match &self.language {
            LanguageModel::Ngram(p) | LanguageModel::Jsgf(p) => p,
        };
        for p in [&self.hmm, &self.dict, lm] {
            if !p.exists() {
                return Err(VoiceError::Model {
                    path: p.clone(),
                    reason: format!("missing (Debian's {PACKAGE} ships the en-US model)"),
                });
            }
        }
        Ok(())
    }
}

/// One recognized word: the word, its posterior probability (0–1: how sure the decoder is
/// that this word, not another, was said here) and its time span in the utterance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Word {
    /// The word, lowercase.
    pub word: String,
    /// Posterior probability from the decoder's lattice.
    pub confidence: f64,
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
}

/// What was heard: the words, and the utterance's confidence (the lowest word's: one word the
/// decoder doubts is enough to ask "Did you say …?").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Transcript {
    /// The words joined by spaces (spoken forms: "n five", "one point five").
    pub text: String,
    /// Each word with its confidence and times; fillers (silence, breath) left out.
    pub words: Vec<Word>,
    /// The lowest word confidence (1 when nothing was heard).
    pub confidence: f64,
    /// The decoder's next-best readings, best first (its N-best list from the lattice, without
    /// the transcript itself, at most [`ALTERNATIVES`]): what a caller that knows the language
    /// can choose from when the best one makes no sense.
    pub alternatives: Vec<String>,
}

impl Transcript {
    /// The reading to act on: the transcript, or the first of its alternatives whose written
    /// form `understands` accepts when the transcript's does not (the task parser as a filter
    /// over the recognizer's N-best list: "the the red ball and put it …" is not a command,
    /// "pick up the red ball and put it …" is). Returns the written form and its rank (0 = the
    /// transcript itself; `None` when no reading is understood, and then the transcript).
    pub fn reading(&self, understands: impl Fn(&str) -> bool) -> (String, Option<usize>) {
        let best = crate::spoken::written(&self.text);
        if understands(&best) {
            return (best, Some(0));
        }
        for (k, alt) in self.alternatives.iter().enumerate() {
            let w = crate::spoken::written(alt);
            if understands(&w) {
                return (w, Some(k + 1));
            }
        }
        (best, None)
    }
}

/// How many next-best readings a [`Transcript`] keeps.
pub const ALTERNATIVES: usize = 8;

struct Api {
    _base: libloading::Library,
    _lib: libloading::Library,
    args: unsafe extern "C" fn() -> *const c_void,
    parse: unsafe extern "C" fn(*mut c_void, *const c_void, i32, *mut *mut c_char, i32) -> *mut c_void,
    cmd_free: unsafe extern "C" fn(*mut c_void) -> c_int,
    init: unsafe extern "C" fn(*mut c_void) -> *mut c_void,
    free: unsafe extern "C" fn(*mut c_void) -> c_int,
    start: unsafe extern "C" fn(*mut c_void) -> c_int,
    process: unsafe extern "C" fn(*mut c_void, *const i16, usize, c_int, c_int) -> c_int,
    end: unsafe extern "C" fn(*mut c_void) -> c_int,
    hyp: unsafe extern "C" fn(*mut c_void, *mut i32) -> *const c_char,
    prob: unsafe extern "C" fn(*mut c_void) -> i32,
    seg_iter: unsafe extern "C" fn(*mut c_void) -> *mut c_void,
    seg_next: unsafe extern "C" fn(*mut c_void) -> *mut c_void,
    seg_word: unsafe extern "C" fn(*mut c_void) -> *const c_char,
    seg_frames: unsafe extern "C" fn(*mut c_void, *mut c_int, *mut c_int),
    seg_prob: unsafe extern "C" fn(*mut c_void, *mut i32, *mut i32, *mut i32) -> i32,
    nbest: unsafe extern "C" fn(*mut c_void) -> *mut c_void,
    nbest_next: unsafe extern "C" fn(*mut c_void) -> *mut c_void,
    nbest_hyp: unsafe extern "C" fn(*mut c_void, *mut i32) -> *const c_char,
    nbest_free: unsafe extern "C" fn(*mut c_void),
    logmath: unsafe extern "C" fn(*mut c_void) -> *mut c_void,
    logmath_exp: unsafe extern "C" fn(*mut c_void, c_int) -> f64,
    log_to: unsafe extern "C" fn(*mut c_void),
}

// SAFETY: the fields are C function pointers and library handles, which any thread may hold
// and call; what is not thread-safe (a decoder) lives in `Recognizer`, not here.
unsafe impl Send for Api {}
// SAFETY: as for Send: nothing in `Api` is mutated after it is built.
unsafe impl Sync for Api {}

static API: OnceLock<std::result::Result<Api, String>> = OnceLock::new();

fn open() -> std::result::Result<Api, String> {
    // SAFETY: the symbols' types are those of pocketsphinx.h / sphinxbase's cmd_ln.h and
    // logmath.h in Debian's 0.8+5prealpha.
    unsafe {
        let base = libloading::Library::new(BASE_LIBRARY).map_err(|e| e.to_string())?;
        let lib = libloading::Library::new(LIBRARY).map_err(|e| e.to_string())?;
        macro_rules! sym {
            ($l:expr, $name:literal) => {
                *$l.get(concat!($name, "\0").as_bytes()).map_err(|e| e.to_string())?
            };
        }
        Ok(Api {
            args: sym!(lib, "ps_args"),
            parse: sym!(base, "cmd_ln_parse_r"),
            cmd_free: sym!(base, "cmd_ln_free_r"),
            init: sym!(lib, "ps_init"),
            free: sym!(lib, "ps_free"),
            start: sym!(lib, "ps_start_utt"),
            process: sym!(lib, "ps_process_raw"),
            end: sym!(lib, "ps_end_utt"),
            hyp: sym!(lib, "ps_get_hyp"),
            prob: sym!(lib, "ps_get_prob"),
            seg_iter: sym!(lib, "ps_seg_iter"),
            seg_next: sym!(lib, "ps_seg_next"),
            seg_word: sym!(lib, "ps_seg_word"),
            seg_frames: sym!(lib, "ps_seg_frames"),
            seg_prob: sym!(lib, "ps_seg_prob"),
            nbest: sym!(lib, "ps_nbest"),
            nbest_next: sym!(lib, "ps_nbest_next"),
            nbest_hyp: sym!(lib, "ps_nbest_hyp"),
            nbest_free: sym!(lib, "ps_nbest_free"),
            logmath: sym!(lib, "ps_get_logmath"),
            logmath_exp: sym!(base, "logmath_exp"),
            log_to: sym!(base, "err_set_logfp"),
            _base: base,
            _lib: lib,
        })
    }
}

/// Held while a decoder loads: PocketSphinx 5-prealpha's model loading is not thread-safe (two
/// `ps_init` at once deadlocked in the bench, both closing the same FILE).
static INIT: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn api() -> Result<&'static Api> {
    match API.get_or_init(|| {
        let api = open()?;
        // Logging off, once, for the process. Its log file is global: a `-logfn` per decoder
        // would close the file other decoders write to as they finish utterances.
        // SAFETY: err_set_logfp(NULL) only sets sphinxbase's global log stream to none.
        unsafe { (api.log_to)(std::ptr::null_mut()) };
        Ok(api)
    }) {
        Ok(a) => Ok(a),
        Err(reason) => Err(VoiceError::Library { library: LIBRARY, package: PACKAGE, reason: reason.clone() }),
    }
}

/// Whether PocketSphinx can be loaded here.
pub fn available() -> Result<()> {
    api().map(|_| ())
}

/// A PocketSphinx decoder with its models loaded.
pub struct Recognizer {
    api: &'static Api,
    decoder: *mut c_void,
    config: *mut c_void,
    spec: ModelSpec,
}

// SAFETY: a PocketSphinx decoder has no thread affinity; it may move between threads as long as
// one uses it at a time, which `&mut self` on every call guarantees.
unsafe impl Send for Recognizer {}

impl std::fmt::Debug for Recognizer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recognizer").field("spec", &self.spec).finish()
    }
}

fn path_arg(p: &Path) -> Result<CString> {
    CString::new(p.to_string_lossy().as_bytes())
        .map_err(|_| VoiceError::Model { path: p.to_path_buf(), reason: "a NUL byte in the path".into() })
}

impl Recognizer {
    /// Loads a decoder for `spec` (about a quarter of a second for the en-US model).
    pub fn new(spec: &ModelSpec) -> Result<Recognizer> {
        let api = api()?;
        spec.check()?;
        let extra: Vec<String> = std::env::var("FERROBOT_PS_ARGS")
            .map(|e| e.split_whitespace().map(str::to_string).collect())
            .unwrap_or_default();
        let lw = format!("{}", spec.language_weight);
        let mut args: Vec<CString> = vec![
            CString::new("-hmm").unwrap_or_default(),
            path_arg(&spec.hmm)?,
            CString::new("-dict").unwrap_or_default(),
            path_arg(&spec.dict)?,
            CString::new("-lw").unwrap_or_default(),
            CString::new(lw).unwrap_or_default(),
            CString::new("-bestpath").unwrap_or_default(),
            CString::new("yes").unwrap_or_default(),
            CString::new("-samprate").unwrap_or_default(),
            CString::new(RECOGNIZER_RATE.to_string()).unwrap_or_default(),
        ];
        // Extra decoder settings, `-name value` pairs (FERROBOT_PS_ARGS, for measuring settings
        // other than ours); one it names replaces ours.
        for pair in extra.chunks(2) {
            if let Some(k) = args.iter().position(|a| a.to_bytes() == pair[0].as_bytes()) {
                args.drain(k..k + 2);
            }
            for a in pair {
                args.push(CString::new(a.as_str()).unwrap_or_default());
            }
        }
        match &spec.language {
            LanguageModel::Ngram(p) => {
                args.push(CString::new("-lm").unwrap_or_default());
                args.push(path_arg(p)?);
            }
            LanguageModel::Jsgf(p) => {
                args.push(CString::new("-jsgf").unwrap_or_default());
                args.push(path_arg(p)?);
            }
        }
        let mut argv: Vec<*mut c_char> = args.iter().map(|a| a.as_ptr().cast_mut()).collect();
        let _loading = INIT.lock().unwrap_or_else(|e| e.into_inner());
        // SAFETY: argv points into `args`, alive across the calls; cmd_ln copies the strings.
        unsafe {
            let config = (api.parse)(std::ptr::null_mut(), (api.args)(), argv.len() as i32, argv.as_mut_ptr(), 1);
            if config.is_null() {
                return Err(VoiceError::Engine {
                    engine: "PocketSphinx",
                    message: "the decoder's settings were refused".into(),
                });
            }
            let decoder = (api.init)(config);
            if decoder.is_null() {
                (api.cmd_free)(config);
                return Err(VoiceError::Engine {
                    engine: "PocketSphinx",
                    message: format!(
                        "the models did not load (acoustic {}, dictionary {}, language {:?}); a word of the language model missing from the dictionary does this",
                        spec.hmm.display(),
                        spec.dict.display(),
                        spec.language
                    ),
                });
            }
            Ok(Recognizer { api, decoder, config, spec: spec.clone() })
        }
    }

    /// What this decoder loaded.
    pub fn spec(&self) -> &ModelSpec {
        &self.spec
    }

    /// Recognizes one whole utterance (resampled to 16 kHz first when it is not, and given a
    /// faint noise floor, [`NOISE_FLOOR_DB`] below the speech).
    pub fn recognize(&mut self, audio: &Audio) -> Result<Transcript> {
        let audio = if audio.rate == RECOGNIZER_RATE { audio.clone() } else { audio.resampled(RECOGNIZER_RATE) };
        // Synthesized or gated audio has stretches of digital silence between words, which
        // PocketSphinx's noise and silence estimates never see in a microphone's signal: on
        // espeak-ng's voices the clean WER was 0.35 and with a floor 40 dB down 0.11 (6 bench
        // lines × 18 voice/speed pairs). The floor is seeded, so the same audio gives the same
        // transcript.
        let audio = audio.with_noise(NOISE_FLOOR_DB, 0x5eed);
        // A quarter second of silence each side: the decoder's cepstral mean and its first
        // frames need a lead-in, or the first word is lost ("put the …" heard as "the …").
        // The lead-in is faint deterministic noise, not digital zero: log energies of zero
        // samples would skew the noise and mean estimates.
        let pad: Vec<i16> =
            (0..RECOGNIZER_RATE / 4).map(|k| ((k.wrapping_mul(2_654_435_761) >> 28) as i16) - 8).collect();
        let pcm: Vec<i16> = pad.iter().copied().chain(audio.to_i16()).chain(pad.iter().copied()).collect();
        let api = self.api;
        let fail = |what: &str| VoiceError::Engine { engine: "PocketSphinx", message: format!("{what} failed") };
        // SAFETY: `self.decoder` is a live decoder used only through `&mut self`; `pcm` lives
        // across the call; the segment iterator is walked to its end (which frees it).
        unsafe {
            if (api.start)(self.decoder) < 0 {
                return Err(fail("ps_start_utt"));
            }
            if (api.process)(self.decoder, pcm.as_ptr(), pcm.len(), 0, 1) < 0 {
                (api.end)(self.decoder);
                return Err(fail("ps_process_raw"));
            }
            if (api.end)(self.decoder) < 0 {
                return Err(fail("ps_end_utt"));
            }
            let mut score = 0i32;
            let hyp = (api.hyp)(self.decoder, &mut score);
            if hyp.is_null() {
                return Ok(Transcript {
                    text: String::new(),
                    words: Vec::new(),
                    confidence: 1.0,
                    alternatives: Vec::new(),
                });
            }
            // Computes the lattice's posteriors, which ps_seg_prob then reports.
            (api.prob)(self.decoder);
            let logmath = (api.logmath)(self.decoder);
            let mut words = Vec::new();
            let mut seg = (api.seg_iter)(self.decoder);
            while !seg.is_null() {
                let w = (api.seg_word)(seg);
                if !w.is_null() {
                    let raw = CStr::from_ptr(w).to_string_lossy().into_owned();
                    if let Some(word) = spoken_word(&raw) {
                        let (mut sf, mut ef) = (0, 0);
                        (api.seg_frames)(seg, &mut sf, &mut ef);
                        let (mut a, mut l, mut b) = (0, 0, 0);
                        let lp = (api.seg_prob)(seg, &mut a, &mut l, &mut b);
                        let confidence = (api.logmath_exp)(logmath, lp).clamp(0.0, 1.0);
                        words.push(Word {
                            word,
                            confidence,
                            start_s: (f64::from(sf) / FRAMES_PER_S - 0.25).max(0.0),
                            end_s: (f64::from(ef + 1) / FRAMES_PER_S - 0.25).max(0.0),
                        });
                    }
                }
                seg = (api.seg_next)(seg);
            }
            let text = words.iter().map(|w| w.word.as_str()).collect::<Vec<_>>().join(" ");
            let confidence = words.iter().map(|w| w.confidence).fold(1.0, f64::min);
            let mut alternatives: Vec<String> = Vec::new();
            let mut it = (api.nbest)(self.decoder);
            let mut looked = 0;
            while !it.is_null() {
                looked += 1;
                let mut score = 0i32;
                let h = (api.nbest_hyp)(it, &mut score);
                if !h.is_null() {
                    let alt = CStr::from_ptr(h)
                        .to_string_lossy()
                        .split_whitespace()
                        .filter_map(spoken_word)
                        .collect::<Vec<_>>()
                        .join(" ");
                    if !alt.is_empty() && alt != text && !alternatives.contains(&alt) {
                        alternatives.push(alt);
                    }
                }
                if alternatives.len() >= ALTERNATIVES || looked >= 200 {
                    (api.nbest_free)(it);
                    break;
                }
                it = (api.nbest_next)(it);
            }
            Ok(Transcript { text, words, confidence, alternatives })
        }
    }
}

/// A decoder's word as the transcript shows it: fillers (`<s>`, `</s>`, `<sil>`, `[NOISE]`)
/// dropped and alternate pronunciations (`the(2)`) folded.
fn spoken_word(raw: &str) -> Option<String> {
    if raw.starts_with('<') || raw.starts_with('[') || raw.starts_with('+') {
        return None;
    }
    let w = raw.split('(').next().unwrap_or(raw);
    (!w.is_empty()).then(|| w.to_lowercase())
}

impl Drop for Recognizer {
    fn drop(&mut self) {
        // SAFETY: both were made by ps_init / cmd_ln_parse_r and are freed once.
        unsafe {
            (self.api.free)(self.decoder);
            (self.api.cmd_free)(self.config);
        }
    }
}
