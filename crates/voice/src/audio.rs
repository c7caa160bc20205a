//! Mono audio in memory: WAV in and out, resampling, noise at a chosen SNR, and the checks an
//! upload passes before it is recognized.
//!
//! The WAV reader trusts nothing in the header: every chunk size is checked against the bytes
//! that follow, and a header that claims more data than the file holds is an error naming the
//! chunk and its offset (a truncated upload must not be heard as a shorter command).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{Result, VoiceError};

/// Mono samples in [-1, 1] at a sample rate (Hz).
#[derive(Clone, Debug, PartialEq)]
pub struct Audio {
    /// Samples per second.
    pub rate: u32,
    /// The samples, mono.
    pub samples: Vec<f32>,
}

/// The rate PocketSphinx's en-US acoustic model was trained at.
pub const RECOGNIZER_RATE: u32 = 16_000;

/// The longest utterance taken for recognition: a command, not a dictation.
pub const MAX_UTTERANCE_S: f64 = 30.0;

/// Below this RMS (about −60 dBFS) an upload is silence.
pub const SILENCE_RMS: f32 = 0.001;

/// An upload with more than this share of samples at full scale is clipped beyond recognition.
pub const MAX_CLIPPED_FRACTION: f64 = 0.05;

impl Audio {
    /// Seconds of audio.
    pub fn duration_s(&self) -> f64 {
        self.samples.len() as f64 / f64::from(self.rate.max(1))
    }

    /// Root-mean-square level.
    pub fn rms(&self) -> f32 {
        if self.samples.is_empty() {
            return 0.0;
        }
        let sum: f64 = self.samples.iter().map(|s| f64::from(*s) * f64::from(*s)).sum();
        (sum / self.samples.len() as f64).sqrt() as f32
    }

    /// Share of samples at (or within 1/256 of) full scale.
    pub fn clipped_fraction(&self) -> f64 {
        if self.samples.is_empty() {
            return 0.0;
        }
        let n = self.samples.iter().filter(|s| s.abs() >= 1.0 - 1.0 / 256.0).count();
        n as f64 / self.samples.len() as f64
    }

    /// Checks that this is something to recognize: not empty, not silent, not over
    /// [`MAX_UTTERANCE_S`], not clipped beyond [`MAX_CLIPPED_FRACTION`].
    pub fn check_utterance(&self) -> Result<()> {
        if self.samples.is_empty() {
            return Err(VoiceError::Unusable("the upload holds no samples".into()));
        }
        let d = self.duration_s();
        if d < 0.1 {
            return Err(VoiceError::Unusable(format!("{:.3} s is too short for a command (0.1 s at least)", d)));
        }
        if d > MAX_UTTERANCE_S {
            return Err(VoiceError::Unusable(format!(
                "{d:.1} s is longer than a command may be ({MAX_UTTERANCE_S} s at most)"
            )));
        }
        let rms = self.rms();
        if rms < SILENCE_RMS {
            return Err(VoiceError::Unusable(format!(
                "nothing was heard: the level is {:.1} dBFS (silence)",
                20.0 * f64::from(rms.max(1e-9)).log10()
            )));
        }
        let clipped = self.clipped_fraction();
        if clipped > MAX_CLIPPED_FRACTION {
            return Err(VoiceError::Unusable(format!(
                "{:.1} % of the samples are at full scale (clipped); lower the input gain",
                100.0 * clipped
            )));
        }
        Ok(())
    }

    /// This audio at `rate`, through a windowed-sinc low-pass (Blackman, 32 zero crossings)
    /// at the lower of the two Nyquist frequencies, so downsampling does not alias.
    pub fn resampled(&self, rate: u32) -> Audio {
        if rate == self.rate || self.samples.is_empty() {
            return Audio { rate, samples: self.samples.clone() };
        }
        let ratio = f64::from(rate) / f64::from(self.rate);
        let cutoff = ratio.min(1.0); // relative to the input's Nyquist
        let zeros = 32.0;
        let half = (zeros / cutoff).ceil() as i64;
        let n_out = ((self.samples.len() as f64) * ratio).round() as usize;
        let mut out = Vec::with_capacity(n_out);
        for k in 0..n_out {
            let centre = k as f64 / ratio;
            let first = (centre.floor() as i64 - half).max(0);
            let last = (centre.floor() as i64 + half).min(self.samples.len() as i64 - 1);
            let (mut acc, mut norm) = (0.0f64, 0.0f64);
            for j in first..=last {
                let x = (j as f64 - centre) * cutoff;
                let sinc =
                    if x.abs() < 1e-12 { 1.0 } else { (std::f64::consts::PI * x).sin() / (std::f64::consts::PI * x) };
                let t = (j as f64 - centre) / (half as f64 + 1.0);
                let w = 0.42 + 0.5 * (std::f64::consts::PI * t).cos() + 0.08 * (2.0 * std::f64::consts::PI * t).cos();
                let h = sinc * w.max(0.0);
                acc += h * f64::from(self.samples[j as usize]);
                norm += h;
            }
            out.push(if norm.abs() > 1e-12 { (acc / norm) as f32 } else { 0.0 });
        }
        Audio { rate, samples: out }
    }

    /// This audio with noise mixed in at `snr_db` below the speech's level (its RMS over the
    /// samples louder than −40 dB relative to the peak, so pauses do not dilute it). The noise
    /// is pink (−3 dB/octave, Paul Kellet's filter over seeded white noise), like a room's.
    pub fn with_noise(&self, snr_db: f64, seed: u64) -> Audio {
        let peak = self.samples.iter().fold(0.0f32, |m, s| m.max(s.abs()));
        let floor = peak * 0.01;
        let active: Vec<f64> =
            self.samples.iter().filter(|s| s.abs() > floor).map(|s| f64::from(*s) * f64::from(*s)).collect();
        if active.is_empty() {
            return self.clone();
        }
        let speech_rms = (active.iter().sum::<f64>() / active.len() as f64).sqrt();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut b = [0.0f64; 7];
        let mut noise: Vec<f64> = Vec::with_capacity(self.samples.len());
        for _ in 0..self.samples.len() {
            let white: f64 = rng.random_range(-1.0..1.0);
            b[0] = 0.99886 * b[0] + white * 0.0555179;
            b[1] = 0.99332 * b[1] + white * 0.0750759;
            b[2] = 0.96900 * b[2] + white * 0.1538520;
            b[3] = 0.86650 * b[3] + white * 0.3104856;
            b[4] = 0.55000 * b[4] + white * 0.5329522;
            b[5] = -0.7616 * b[5] - white * 0.0168980;
            let pink = b[0] + b[1] + b[2] + b[3] + b[4] + b[5] + b[6] + white * 0.5362;
            b[6] = white * 0.115926;
            noise.push(pink);
        }
        let noise_rms = (noise.iter().map(|n| n * n).sum::<f64>() / noise.len() as f64).sqrt().max(1e-12);
        let gain = speech_rms / noise_rms / 10f64.powf(snr_db / 20.0);
        let samples =
            self.samples.iter().zip(&noise).map(|(s, n)| (f64::from(*s) + gain * n).clamp(-1.0, 1.0) as f32).collect();
        Audio { rate: self.rate, samples }
    }

    /// 16-bit PCM samples (rounded, saturating), what the recognizer takes.
    pub fn to_i16(&self) -> Vec<i16> {
        self.samples.iter().map(|s| (s.clamp(-1.0, 1.0) * 32767.0).round() as i16).collect()
    }

    /// A mono 16-bit PCM WAV file of this audio.
    pub fn to_wav(&self) -> Vec<u8> {
        let data = self.to_i16();
        let bytes = (data.len() * 2) as u32;
        let mut out = Vec::with_capacity(44 + data.len() * 2);
        out.extend_from_slice(b"RIFF");
        out.extend_from_slice(&(36 + bytes).to_le_bytes());
        out.extend_from_slice(b"WAVEfmt ");
        out.extend_from_slice(&16u32.to_le_bytes());
        out.extend_from_slice(&1u16.to_le_bytes()); // PCM
        out.extend_from_slice(&1u16.to_le_bytes()); // mono
        out.extend_from_slice(&self.rate.to_le_bytes());
        out.extend_from_slice(&(self.rate * 2).to_le_bytes());
        out.extend_from_slice(&2u16.to_le_bytes());
        out.extend_from_slice(&16u16.to_le_bytes());
        out.extend_from_slice(b"data");
        out.extend_from_slice(&bytes.to_le_bytes());
        for s in data {
            out.extend_from_slice(&s.to_le_bytes());
        }
        out
    }

    /// Reads a WAV file: PCM 8/16/24/32-bit, IEEE float 32/64-bit (plain or
    /// WAVE_FORMAT_EXTENSIBLE), 1–8 channels (mixed down to mono), 8–192 kHz.
    pub fn from_wav(bytes: &[u8]) -> Result<Audio> {
        let bad = |message: String, at: usize| VoiceError::BadAudio { message, at };
        if bytes.len() < 12 {
            return Err(bad(format!("{} bytes is too short for a WAV header (12 at least)", bytes.len()), 0));
        }
        if &bytes[0..4] != b"RIFF" || &bytes[8..12] != b"WAVE" {
            let what = sniff(bytes);
            return Err(bad(format!("not a WAV file (no RIFF/WAVE header){what}"), 0));
        }
        let riff_size = u32_at(bytes, 4) as usize;
        if riff_size + 8 > bytes.len() {
            return Err(bad(
                format!(
                    "the RIFF header says {} bytes follow but only {} do (truncated upload?)",
                    riff_size,
                    bytes.len() - 8
                ),
                4,
            ));
        }
        let mut format: Option<Format> = None;
        let mut at = 12;
        while at + 8 <= bytes.len() {
            let id = &bytes[at..at + 4];
            let size = u32_at(bytes, at + 4) as usize;
            let body = at + 8;
            if body + size > bytes.len() {
                return Err(bad(
                    format!(
                        "chunk '{}' says {} bytes but only {} follow (a header that lies about its length)",
                        String::from_utf8_lossy(id),
                        size,
                        bytes.len() - body
                    ),
                    at + 4,
                ));
            }
            match id {
                b"fmt " => format = Some(Format::parse(&bytes[body..body + size], body)?),
                b"data" => {
                    let Some(f) = format else {
                        return Err(bad("the data chunk comes before the fmt chunk".into(), at));
                    };
                    return f.decode(&bytes[body..body + size], body);
                }
                _ => {}
            }
            at = body + size + (size & 1);
        }
        Err(bad(if format.is_some() { "no data chunk".into() } else { "no fmt chunk".into() }, bytes.len()))
    }
}

/// What a non-WAV upload looks like, for the error.
fn sniff(bytes: &[u8]) -> &'static str {
    if bytes.starts_with(&[0x1a, 0x45, 0xdf, 0xa3]) {
        "; it is WebM/Matroska: send WAV (the dashboard records WAV)"
    } else if bytes.starts_with(b"OggS") {
        "; it is Ogg: send WAV"
    } else if bytes.starts_with(b"ID3") || bytes.starts_with(&[0xff, 0xfb]) {
        "; it is MP3: send WAV"
    } else if bytes.starts_with(b"fLaC") {
        "; it is FLAC: send WAV"
    } else {
        ""
    }
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

#[derive(Clone, Copy, Debug)]
struct Format {
    float: bool,
    channels: u16,
    rate: u32,
    bits: u16,
}

impl Format {
    fn parse(b: &[u8], at: usize) -> Result<Format> {
        let bad = |message: String, off: usize| VoiceError::BadAudio { message, at: at + off };
        if b.len() < 16 {
            return Err(bad(format!("the fmt chunk is {} bytes (16 at least)", b.len()), 0));
        }
        let mut tag = u16_at(b, 0);
        let channels = u16_at(b, 2);
        let rate = u32_at(b, 4);
        let block = u16_at(b, 12);
        let bits = u16_at(b, 14);
        if tag == 0xfffe {
            if b.len() < 26 {
                return Err(bad("WAVE_FORMAT_EXTENSIBLE without its sub-format".into(), 0));
            }
            tag = u16_at(b, 24);
        }
        let float = match (tag, bits) {
            (1, 8 | 16 | 24 | 32) => false,
            (3, 32 | 64) => true,
            (1 | 3, _) => {
                return Err(bad(format!("{bits}-bit samples are not read (8/16/24/32 PCM, 32/64 float)"), 14));
            }
            (t, _) => {
                return Err(bad(
                    format!("format tag {t:#06x} is not PCM or IEEE float (compressed WAV is not read)"),
                    0,
                ));
            }
        };
        if channels == 0 || channels > 8 {
            return Err(bad(format!("{channels} channels (1 to 8 are read)"), 2));
        }
        if !(8_000..=192_000).contains(&rate) {
            return Err(bad(format!("a sample rate of {rate} Hz (8000 to 192000 are read)"), 4));
        }
        if u32::from(block) != u32::from(channels) * u32::from(bits / 8) {
            return Err(bad(format!("block align {block} does not match {channels} channels of {bits} bits"), 12));
        }
        Ok(Format { float, channels, rate, bits })
    }

    fn decode(self, data: &[u8], at: usize) -> Result<Audio> {
        let width = usize::from(self.bits / 8);
        let frame = width * usize::from(self.channels);
        if data.len() % frame != 0 {
            return Err(VoiceError::BadAudio {
                message: format!("{} data bytes is not a whole number of {frame}-byte frames", data.len()),
                at,
            });
        }
        let sample = |b: &[u8]| -> f32 {
            match (self.float, width) {
                (false, 1) => (f32::from(b[0]) - 128.0) / 128.0,
                (false, 2) => f32::from(i16::from_le_bytes([b[0], b[1]])) / 32768.0,
                (false, 3) => (i32::from_le_bytes([0, b[0], b[1], b[2]]) >> 8) as f32 / 8_388_608.0,
                (false, _) => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32 / 2_147_483_648.0,
                (true, 4) => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                (true, _) => f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]) as f32,
            }
        };
        let mut samples = Vec::with_capacity(data.len() / frame);
        for (k, f) in data.chunks_exact(frame).enumerate() {
            let sum: f32 = f.chunks_exact(width).map(sample).sum();
            let s = sum / f32::from(self.channels);
            if !s.is_finite() {
                return Err(VoiceError::BadAudio {
                    message: format!("sample {k} is not a finite number"),
                    at: at + k * frame,
                });
            }
            samples.push(s.clamp(-1.0, 1.0));
        }
        Ok(Audio { rate: self.rate, samples })
    }
}
