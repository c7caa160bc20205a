//! `ferrobot voice …`: speak text, recognize a recording or the microphone, and the speech
//! benchmark (`ferrobot bench speech`): instruction lists spoken by espeak-ng in six voices and
//! three speeds, clean and in noise, recognized by PocketSphinx, run as tasks.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, bail};
use clap::Subcommand;
use ferrobot_core::robot::Robot;
use ferrobot_sim::{SimulatedRobot, World};
use ferrobot_task::{Detector, Instruction, read_instructions};
use ferrobot_voice::{
    Audio, BENCH_RATES, BENCH_VOICES, ModelSpec, Recognizer, Transcript, Voice, domain_spec, speak, spoken,
    word_errors, written,
};
use serde::Serialize;
use serde_json::json;

/// Speech commands.
#[derive(Subcommand, Debug)]
pub enum VoiceCommand {
    /// Speak a sentence with espeak-ng: played on the audio device when there is one, written
    /// as WAV otherwise (or always, with --out).
    Say {
        /// What to say.
        text: String,
        /// espeak-ng voice (`espeak-ng --voices`; `+f3` etc. for a variant).
        #[arg(long, default_value = "en-us")]
        voice: String,
        /// Words per minute (80 to 450).
        #[arg(long, default_value_t = 165)]
        rate: u32,
        /// Output WAV file, written instead of playing.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Recognize a WAV recording (any rate, mono or not) and show the task it means.
    Hear {
        /// The recording.
        file: PathBuf,
        /// The language model: `domain` (built from the task vocabulary) or `general`
        /// (PocketSphinx's US-English model).
        #[arg(long, default_value = "domain")]
        lm: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Record from the default input device (ALSA's `arecord`) until silence, then recognize.
    Listen {
        /// Seconds to record.
        #[arg(long, default_value_t = 6.0)]
        seconds: f64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Spoken instruction lists: word error rate and task success against typed input.
    Bench(SpeechBenchArgs),
}

/// `ferrobot bench speech`'s flags.
#[derive(clap::Args, Debug)]
pub struct SpeechBenchArgs {
    /// Instruction lists (repeat the flag for several); lines with words that have no
    /// pronunciation (the typed lists' deliberate typos) are left out and counted.
    #[arg(long, default_values = ["crates/task/instructions/bench.txt", "crates/task/instructions/heldout.txt"])]
    instructions: Vec<PathBuf>,
    /// Instructions taken from each list, evenly spaced through it (0: all).
    #[arg(long, default_value_t = 24)]
    limit: usize,
    /// Worlds each instruction runs in (typed and spoken alike).
    #[arg(long, default_value_t = 2)]
    worlds: usize,
    /// Seed of the worlds and the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Noise conditions: `clean` or an SNR in dB.
    #[arg(long, value_delimiter = ',', default_value = "clean,20,10")]
    snr: Vec<String>,
    /// Also measure PocketSphinx's general US-English model (clean speech only) for the
    /// comparison that chose the domain model.
    #[arg(long)]
    general: bool,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Runs a speech command.
pub fn run(command: VoiceCommand) -> anyhow::Result<()> {
    match command {
        VoiceCommand::Say { text, voice, rate, out } => {
            let audio = speak(&text, &Voice { name: voice, rate_wpm: rate, pitch: 50 })?;
            play_or_write(&audio, out.as_deref())
        }
        VoiceCommand::Hear { file, lm, json } => {
            let bytes = std::fs::read(&file).with_context(|| format!("reading {}", file.display()))?;
            let audio = Audio::from_wav(&bytes).with_context(|| file.display().to_string())?;
            audio.check_utterance().with_context(|| file.display().to_string())?;
            let mut ears = Recognizer::new(&model_spec(&lm)?)?;
            let heard = ears.recognize(&audio)?;
            report_heard(&heard, audio.duration_s(), json)
        }
        VoiceCommand::Listen { seconds, json } => {
            anyhow::ensure!(seconds > 0.5 && seconds <= 30.0, "--seconds must be within 0.5 to 30");
            let audio = record(seconds)?;
            audio.check_utterance()?;
            let mut ears = Recognizer::new(&model_spec("domain")?)?;
            let heard = ears.recognize(&audio)?;
            report_heard(&heard, audio.duration_s(), json)
        }
        VoiceCommand::Bench(args) => bench(args),
    }
}

fn model_spec(name: &str) -> anyhow::Result<ModelSpec> {
    match name {
        "domain" => Ok(domain_spec(&model_dir())?.0),
        "general" => Ok(ModelSpec::general()?),
        other => bail!("unknown --lm `{other}`: use `domain` or `general`"),
    }
}

/// Where the domain model is written: a folder per user under the temp dir (it is rebuilt in a
/// fraction of a second, so nothing is cached across builds).
pub fn model_dir() -> PathBuf {
    std::env::temp_dir().join(format!("ferrobot-voice-{}", std::process::id()))
}

fn report_heard(heard: &Transcript, duration_s: f64, json: bool) -> anyhow::Result<()> {
    let command = written(&heard.text);
    if json {
        return crate::output::emit(
            true,
            &json!({"transcript": heard.text, "command": command, "confidence": heard.confidence, "words": heard.words, "duration_s": duration_s}),
        );
    }
    outln!("heard: {} (confidence {:.2})", heard.text, heard.confidence);
    outln!("command: {command}");
    Ok(())
}

/// Plays `audio` with ALSA's `aplay` when the machine has a sound card, else writes it (to
/// `out`, always, when given; else to ferrobot-speech.wav).
pub fn play_or_write(audio: &Audio, out: Option<&Path>) -> anyhow::Result<()> {
    match out {
        Some(path) => write_wav(audio, path),
        None => {
            if !play(audio)? {
                let path = Path::new("ferrobot-speech.wav");
                write_wav(audio, path)?;
                eprintln!("no audio device to play on: wrote {} ({:.1} s)", path.display(), audio.duration_s());
            }
            Ok(())
        }
    }
}

/// Plays `audio` on the sound card with `aplay`; `false` when there is none (or no `aplay`).
pub fn play(audio: &Audio) -> anyhow::Result<bool> {
    if !Path::new("/dev/snd").exists() {
        return Ok(false);
    }
    use std::io::Write;
    let Ok(mut child) = std::process::Command::new("aplay").arg("-q").stdin(std::process::Stdio::piped()).spawn()
    else {
        return Ok(false);
    };
    if let Some(stdin) = child.stdin.as_mut() {
        stdin.write_all(&audio.to_wav()).context("playing with aplay")?;
    }
    drop(child.stdin.take());
    Ok(child.wait().is_ok_and(|s| s.success()))
}

/// Writes `audio` as a WAV file.
pub fn write_wav(audio: &Audio, path: &Path) -> anyhow::Result<()> {
    std::fs::write(path, audio.to_wav()).with_context(|| format!("writing {}", path.display()))
}

/// Records `seconds` of 16 kHz mono from the default input device with `arecord`.
fn record(seconds: f64) -> anyhow::Result<Audio> {
    if !Path::new("/dev/snd").exists() {
        bail!(
            "this machine has no sound card (/dev/snd is missing): record a WAV elsewhere and use `ferrobot voice hear FILE`"
        );
    }
    eprintln!("listening for {seconds:.1} s…");
    let out = std::process::Command::new("arecord")
        .args(["-q", "-f", "S16_LE", "-c", "1", "-r", "16000", "-t", "wav", "-d"])
        .arg(format!("{}", seconds.ceil() as u64))
        .output()
        .context("running arecord (Debian's alsa-utils)")?;
    if !out.status.success() {
        bail!("arecord failed: {}", String::from_utf8_lossy(&out.stderr).trim());
    }
    Ok(Audio::from_wav(&out.stdout)?)
}

/// One benchmark utterance: an instruction of a list, spoken in one voice at one rate in one
/// noise condition.
struct Utterance {
    list: usize,
    index: usize,
    voice: usize,
    rate: usize,
    noise: usize,
}

/// What the recognizer made of one utterance.
#[derive(Clone)]
struct Heard {
    transcript: String,
    /// The reading acted on (written form) and its rank in the N-best list.
    reading: String,
    rank: Option<usize>,
    reading_errors: usize,
    confidence: f64,
    errors: usize,
    words: usize,
    decode_s: f64,
    duration_s: f64,
}

#[derive(Serialize, Default, Clone)]
struct Condition {
    utterances: usize,
    word_errors: usize,
    reference_words: usize,
    /// Word error rate of the recognizer's best transcript.
    wer: f64,
    /// Word error rate of the reading acted on (the best transcript, or the first of the
    /// N-best list the task parser understands).
    wer_of_reading: f64,
    /// Readings taken from further down the N-best list because the best did not parse.
    from_alternatives: usize,
    sentence_exact: f64,
    task_runs: usize,
    task_completed: usize,
    task_success: f64,
    typed_success: f64,
    /// Utterances whose confidence is under the ask-back threshold: the server answers these
    /// with "Did you say …?" instead of moving.
    asked_back: usize,
    /// Of the utterances asked back, those whose transcript was wrong (asking was right).
    asked_back_wrong: usize,
    /// Of the utterances not asked back, those whose transcript was wrong (went ahead on a
    /// mishearing).
    unasked_wrong: usize,
    real_time_factor_mean: f64,
    real_time_factor_p95: f64,
    /// The first misheard utterances: (voice, wpm, said, heard).
    misheard: Vec<(String, u32, String, String)>,
    /// Word error rate by voice.
    wer_by_voice: std::collections::BTreeMap<String, f64>,
    /// Word error rate by speaking rate (words per minute).
    wer_by_rate: std::collections::BTreeMap<String, f64>,
}

fn bench(args: SpeechBenchArgs) -> anyhow::Result<()> {
    ferrobot_voice::available()?;
    anyhow::ensure!(args.worlds >= 1, "--worlds must be at least 1");
    let noises: Vec<Option<f64>> = args
        .snr
        .iter()
        .map(|s| match s.as_str() {
            "clean" => Ok(None),
            other => other.parse::<f64>().map(Some).map_err(|_| anyhow::anyhow!("--snr `{other}`: use `clean` or dB")),
        })
        .collect::<anyhow::Result<_>>()?;
    let dir = model_dir();
    let (domain, model) = domain_spec(&dir)?;
    let general = ModelSpec::general()?;
    let dict_words: std::collections::BTreeSet<String> = model.words.iter().cloned().collect();
    // The lists, each cut to the instructions one can say and then to --limit of them.
    let mut lists: Vec<(PathBuf, Vec<Instruction>, usize)> = Vec::new();
    for path in &args.instructions {
        let all = read_instructions(path)?;
        let (sayable, unsayable): (Vec<Instruction>, Vec<Instruction>) =
            all.into_iter().partition(|i| spoken(&i.text).split_whitespace().all(|w| dict_words.contains(w)));
        let picked = if args.limit == 0 || args.limit >= sayable.len() {
            sayable
        } else {
            (0..args.limit).map(|k| sayable[k * sayable.len() / args.limit].clone()).collect()
        };
        lists.push((path.clone(), picked, unsayable.len()));
    }
    let seeds: Vec<u64> = (0..args.worlds as u64).map(|k| args.seed.wrapping_add(k)).collect();
    let built: Vec<(u64, World)> =
        seeds.iter().map(|&s| ferrobot_sim::random_home_world(s).map(|w| (s, w))).collect::<Result<_, _>>()?;
    let make = |s: u64| -> Result<Box<dyn Robot>, String> {
        let (_, world) = built.iter().find(|(k, _)| *k == s).ok_or_else(|| format!("no world {s}"))?;
        Ok(Box::new(SimulatedRobot::new(world.clone(), 0).map_err(|e| e.to_string())?))
    };
    let started = Instant::now();
    let mut per_list = Vec::new();
    let mut overall: std::collections::BTreeMap<String, Vec<Condition>> = std::collections::BTreeMap::new();
    for (li, (path, list, left_out)) in lists.iter().enumerate() {
        let (typed, _) = ferrobot_task::run_bench(list, args.worlds, args.seed, Detector::GroundTruth, &make)?;
        let mut utterances = Vec::new();
        for index in 0..list.len() {
            for voice in 0..BENCH_VOICES.len() {
                for rate in 0..BENCH_RATES.len() {
                    for noise in 0..noises.len() {
                        utterances.push(Utterance { list: li, index, voice, rate, noise });
                    }
                }
            }
        }
        eprintln!("{}: {} instructions, {} utterances…", path.display(), list.len(), utterances.len());
        let heard = recognize_all(&utterances, list, &noises, &domain, args.seed)?;
        let mut conditions = serde_json::Map::new();
        for (ni, noise) in noises.iter().enumerate() {
            let name = noise.map_or("clean".to_string(), |db| format!("snr_{db}db"));
            let picked: Vec<(&Utterance, &Heard)> =
                utterances.iter().zip(&heard).filter(|(u, _)| u.noise == ni).collect();
            let c = condition(&picked, list, &typed, &args, &make)?;
            overall.entry(name.clone()).or_default().push(c.clone());
            conditions.insert(name, serde_json::to_value(&c)?);
        }
        let general_clean = if args.general {
            let clean = noises.iter().position(Option::is_none).unwrap_or(0);
            let picked: Vec<Utterance> = utterances
                .iter()
                .filter(|u| u.noise == clean)
                .map(|u| Utterance { list: u.list, index: u.index, voice: u.voice, rate: u.rate, noise: u.noise })
                .collect();
            let heard = recognize_all(&picked, list, &noises, &general, args.seed)?;
            let pairs: Vec<(&Utterance, &Heard)> = picked.iter().zip(&heard).collect();
            Some(condition(&pairs, list, &typed, &args, &make)?)
        } else {
            None
        };
        per_list.push(json!({
            "instructions": path,
            "used": list.len(),
            "left_out_unsayable": left_out,
            "typed_success": typed.completion_rate,
            "domain_model": conditions,
            "general_model_clean": general_clean,
        }));
    }
    let summary: serde_json::Map<String, serde_json::Value> = overall
        .into_iter()
        .map(|(name, cs)| {
            let (e, n): (usize, usize) = cs.iter().fold((0, 0), |a, c| (a.0 + c.word_errors, a.1 + c.reference_words));
            let (ok, runs): (usize, usize) = cs.iter().fold((0, 0), |a, c| (a.0 + c.task_completed, a.1 + c.task_runs));
            (name, json!({"wer": e as f64 / n.max(1) as f64, "task_success": ok as f64 / runs.max(1) as f64}))
        })
        .collect();
    let out = json!({
        "recognizer": "PocketSphinx 5prealpha (Debian), en-US acoustic model, domain trigram model",
        "domain_model": {"words": model.words.len(), "sentences": model.sentences, "corpus": ferrobot_voice::CORPUS_FILES.iter().map(|f| f.0).collect::<Vec<_>>(), "language_weight": domain.language_weight},
        "voices": BENCH_VOICES,
        "rates_wpm": BENCH_RATES,
        "worlds": args.worlds,
        "seed": args.seed,
        "ask_back_below": ASK_BACK_BELOW,
        "lists": per_list,
        "summary": summary,
        "wall_s": started.elapsed().as_secs_f64(),
        "machine": crate::output::MachineInfo::read(),
    });
    let _ = std::fs::remove_dir_all(&dir);
    crate::output::emit(args.json, &out)
}

/// Below this utterance confidence the server asks "Did you say …?" (the same constant as
/// the server's).
pub const ASK_BACK_BELOW: f64 = ferrobot_voice::ASK_BACK_BELOW;

/// Synthesizes and recognizes every utterance, one decoder per core.
fn recognize_all(
    utterances: &[Utterance],
    list: &[Instruction],
    noises: &[Option<f64>],
    spec: &ModelSpec,
    seed: u64,
) -> anyhow::Result<Vec<Heard>> {
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1).min(utterances.len().max(1));
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Heard>>> = Mutex::new(vec![None; utterances.len()]);
    let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                let mut ears = match Recognizer::new(spec) {
                    Ok(r) => r,
                    Err(e) => {
                        if let Ok(mut f) = failure.lock() {
                            *f = Some(e.into());
                        }
                        return;
                    }
                };
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(u) = utterances.get(k) else { break };
                    match hear_one(&mut ears, u, list, noises, seed) {
                        Ok(h) => {
                            if let Ok(mut r) = results.lock() {
                                r[k] = Some(h);
                            }
                        }
                        Err(e) => {
                            if let Ok(mut f) = failure.lock() {
                                *f = Some(e);
                            }
                            break;
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().ok().flatten() {
        return Err(e);
    }
    results
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a recognizer thread panicked"))?
        .into_iter()
        .collect::<Option<Vec<_>>>()
        .context("an utterance was not recognized")
}

fn hear_one(
    ears: &mut Recognizer,
    u: &Utterance,
    list: &[Instruction],
    noises: &[Option<f64>],
    seed: u64,
) -> anyhow::Result<Heard> {
    let text = &list[u.index].text;
    let voice = Voice { name: BENCH_VOICES[u.voice].into(), rate_wpm: BENCH_RATES[u.rate], pitch: 50 };
    let mut audio = speak(text, &voice)?;
    if let Some(db) = noises[u.noise] {
        let noise_seed = seed ^ ((u.list as u64) << 48) ^ ((u.index as u64) << 16) ^ ((u.voice * 8 + u.rate) as u64);
        audio = audio.with_noise(db, noise_seed);
    }
    let audio = audio.resampled(ferrobot_voice::RECOGNIZER_RATE);
    let t = Instant::now();
    let heard = ears.recognize(&audio)?;
    let decode_s = t.elapsed().as_secs_f64();
    let reference = spoken(text);
    let (errors, words) = word_errors(&reference, &heard.text);
    let context = ferrobot_task::Context::default();
    let (reading, rank) = heard.reading(|t| ferrobot_task::parse_command(t, &context).is_ok());
    let (reading_errors, _) = word_errors(&reference, &spoken(&reading));
    Ok(Heard {
        reading,
        rank,
        reading_errors,
        transcript: heard.text,
        confidence: heard.confidence,
        errors,
        words,
        decode_s,
        duration_s: audio.duration_s(),
    })
}

/// Scores one noise condition: WER over its utterances, and the task runs of their transcripts
/// (each transcript, turned back into written form, runs in every world like a typed line).
fn condition(
    picked: &[(&Utterance, &Heard)],
    list: &[Instruction],
    typed: &ferrobot_task::BenchReport,
    args: &SpeechBenchArgs,
    make: &ferrobot_task::RobotFactory<'_>,
) -> anyhow::Result<Condition> {
    let mut c = Condition { utterances: picked.len(), typed_success: typed.completion_rate, ..Condition::default() };
    let mut rtf = Vec::new();
    let mut exact = 0;
    let mut reading_errors = 0;
    let mut spoken_list = Vec::new();
    for (u, h) in picked {
        c.word_errors += h.errors;
        c.reference_words += h.words;
        exact += usize::from(h.errors == 0);
        reading_errors += h.reading_errors;
        c.from_alternatives += usize::from(h.rank.is_some_and(|r| r > 0));
        rtf.push(h.decode_s / h.duration_s.max(1e-6));
        let asked = h.confidence < ASK_BACK_BELOW;
        c.asked_back += usize::from(asked);
        c.asked_back_wrong += usize::from(asked && h.errors > 0);
        c.unasked_wrong += usize::from(!asked && h.errors > 0);
        if h.errors > 0 && c.misheard.len() < 12 {
            c.misheard.push((
                BENCH_VOICES[u.voice].to_string(),
                BENCH_RATES[u.rate],
                spoken(&list[u.index].text),
                h.transcript.clone(),
            ));
        }
        let original = &list[u.index];
        spoken_list.push(Instruction { text: h.reading.clone(), ..original.clone() });
    }
    c.wer = c.word_errors as f64 / c.reference_words.max(1) as f64;
    c.wer_of_reading = reading_errors as f64 / c.reference_words.max(1) as f64;
    let mut by_voice: std::collections::BTreeMap<String, (usize, usize)> = Default::default();
    let mut by_rate: std::collections::BTreeMap<String, (usize, usize)> = Default::default();
    for (u, h) in picked {
        let v = by_voice.entry(BENCH_VOICES[u.voice].to_string()).or_default();
        *v = (v.0 + h.errors, v.1 + h.words);
        let r = by_rate.entry(BENCH_RATES[u.rate].to_string()).or_default();
        *r = (r.0 + h.errors, r.1 + h.words);
    }
    let rate = |(e, n): (usize, usize)| e as f64 / n.max(1) as f64;
    c.wer_by_voice = by_voice.into_iter().map(|(k, v)| (k, rate(v))).collect();
    c.wer_by_rate = by_rate.into_iter().map(|(k, v)| (k, rate(v))).collect();
    c.sentence_exact = exact as f64 / picked.len().max(1) as f64;
    c.real_time_factor_mean = rtf.iter().sum::<f64>() / rtf.len().max(1) as f64;
    c.real_time_factor_p95 = ferrobot_task::percentile(&rtf, 95.0);
    // An empty transcript is no task: it fails without running.
    let (report, _) = ferrobot_task::run_bench(&spoken_list, args.worlds, args.seed, Detector::GroundTruth, make)?;
    c.task_runs = report.runs;
    c.task_completed = report.completed;
    c.task_success = report.completion_rate;
    Ok(c)
}
