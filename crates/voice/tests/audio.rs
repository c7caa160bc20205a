//! WAV in and out, resampling, noise, and the checks an upload passes: known answers and exact errors.

use ferrobot_voice::{Audio, VoiceError};

fn tone(rate: u32, hz: f64, seconds: f64, amplitude: f32) -> Audio {
    let n = (f64::from(rate) * seconds) as usize;
    let samples = (0..n)
        .map(|k| amplitude * (2.0 * std::f64::consts::PI * hz * k as f64 / f64::from(rate)).sin() as f32)
        .collect();
    Audio { rate, samples }
}

/// A WAV header for `data` bytes in the given format, with the data appended.
fn wav(tag: u16, channels: u16, rate: u32, bits: u16, data: &[u8]) -> Vec<u8> {
    let block = channels * bits / 8;
    let mut out = b"RIFF".to_vec();
    out.extend_from_slice(&(36 + data.len() as u32).to_le_bytes());
    out.extend_from_slice(b"WAVEfmt ");
    out.extend_from_slice(&16u32.to_le_bytes());
    out.extend_from_slice(&tag.to_le_bytes());
    out.extend_from_slice(&channels.to_le_bytes());
    out.extend_from_slice(&rate.to_le_bytes());
    out.extend_from_slice(&(rate * u32::from(block)).to_le_bytes());
    out.extend_from_slice(&block.to_le_bytes());
    out.extend_from_slice(&bits.to_le_bytes());
    out.extend_from_slice(b"data");
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
    out
}

fn message(r: Result<Audio, VoiceError>) -> String {
    match r {
        Ok(a) => panic!("expected an error, read {} samples", a.samples.len()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn wav_round_trips_to_the_sample() {
    let a = tone(22_050, 440.0, 0.5, 0.5);
    let b = Audio::from_wav(&a.to_wav()).expect("reads its own WAV");
    assert_eq!(b.rate, 22_050);
    assert_eq!(b.samples.len(), a.samples.len());
    let worst = a.samples.iter().zip(&b.samples).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
    assert!(worst <= 1.0 / 32767.0, "16-bit round trip off by {worst}");
}

#[test]
fn every_pcm_and_float_width_reads_and_stereo_mixes_down() {
    // Left +0.5, right −0.25 in each format: the mono mix is 0.125.
    let i16s: Vec<u8> = [16384i16, -8192].iter().flat_map(|s| s.to_le_bytes()).collect();
    let f32s: Vec<u8> = [0.5f32, -0.25].iter().flat_map(|s| s.to_le_bytes()).collect();
    let f64s: Vec<u8> = [0.5f64, -0.25].iter().flat_map(|s| s.to_le_bytes()).collect();
    let i24s: Vec<u8> = [0x40_0000i32, -0x20_0000].iter().flat_map(|s| s.to_le_bytes()[..3].to_vec()).collect();
    let i32s: Vec<u8> = [0x4000_0000i32, -0x2000_0000].iter().flat_map(|s| s.to_le_bytes()).collect();
    let u8s: Vec<u8> = vec![192, 96];
    for (tag, bits, data) in [(1, 16, i16s), (3, 32, f32s), (3, 64, f64s), (1, 24, i24s), (1, 32, i32s), (1, 8, u8s)] {
        let a = Audio::from_wav(&wav(tag, 2, 44_100, bits, &data)).expect("reads");
        assert_eq!(a.rate, 44_100);
        assert_eq!(a.samples.len(), 1, "{bits}-bit");
        assert!((a.samples[0] - 0.125).abs() < 1e-6, "{bits}-bit mix {}", a.samples[0]);
    }
}

#[test]
fn a_header_that_lies_about_its_length_is_refused_with_where() {
    let mut bytes = tone(16_000, 300.0, 0.2, 0.3).to_wav();
    // Claim 1000 more data bytes than follow (a truncated upload).
    let claimed = u32::from_le_bytes([bytes[40], bytes[41], bytes[42], bytes[43]]) + 1000;
    bytes[40..44].copy_from_slice(&claimed.to_le_bytes());
    assert_eq!(
        message(Audio::from_wav(&bytes)),
        "audio: chunk 'data' says 7400 bytes but only 6400 follow (a header that lies about its length) (at byte 40)"
    );
    let mut short_riff = tone(16_000, 300.0, 0.2, 0.3).to_wav();
    short_riff.truncate(3000);
    assert_eq!(
        message(Audio::from_wav(&short_riff)),
        "audio: the RIFF header says 6436 bytes follow but only 2992 do (truncated upload?) (at byte 4)"
    );
}

#[test]
fn other_formats_and_odd_headers_are_named() {
    assert_eq!(message(Audio::from_wav(b"")), "audio: 0 bytes is too short for a WAV header (12 at least) (at byte 0)");
    let webm = [0x1a, 0x45, 0xdf, 0xa3, 0, 0, 0, 0, 0, 0, 0, 0];
    assert_eq!(
        message(Audio::from_wav(&webm)),
        "audio: not a WAV file (no RIFF/WAVE header); it is WebM/Matroska: send WAV (the dashboard records WAV) (at byte 0)"
    );
    assert_eq!(
        message(Audio::from_wav(b"hello, this is not audio at all")),
        "audio: not a WAV file (no RIFF/WAVE header) (at byte 0)"
    );
    assert_eq!(
        message(Audio::from_wav(&wav(1, 1, 4_000, 16, &[0, 0]))),
        "audio: a sample rate of 4000 Hz (8000 to 192000 are read) (at byte 24)"
    );
    assert_eq!(
        message(Audio::from_wav(&wav(0x55, 1, 16_000, 16, &[0, 0]))),
        "audio: format tag 0x0055 is not PCM or IEEE float (compressed WAV is not read) (at byte 20)"
    );
    assert_eq!(
        message(Audio::from_wav(&wav(1, 1, 16_000, 12, &[0, 0]))),
        "audio: 12-bit samples are not read (8/16/24/32 PCM, 32/64 float) (at byte 34)"
    );
    assert_eq!(
        message(Audio::from_wav(&wav(1, 2, 16_000, 16, &[0, 0]))),
        "audio: 2 data bytes is not a whole number of 4-byte frames (at byte 44)"
    );
    let nan: Vec<u8> = f32::NAN.to_le_bytes().to_vec();
    assert_eq!(
        message(Audio::from_wav(&wav(3, 1, 16_000, 32, &nan))),
        "audio: sample 0 is not a finite number (at byte 44)"
    );
}

#[test]
fn utterance_checks_name_what_is_wrong() {
    let err = |a: Audio| a.check_utterance().expect_err("refused").to_string();
    assert_eq!(err(Audio { rate: 16_000, samples: vec![] }), "audio: the upload holds no samples");
    assert_eq!(
        err(Audio { rate: 16_000, samples: vec![0.0; 16_000] }),
        "audio: nothing was heard: the level is -180.0 dBFS (silence)"
    );
    assert_eq!(err(tone(8_000, 200.0, 600.0, 0.3)), "audio: 600.0 s is longer than a command may be (30 s at most)");
    assert_eq!(
        err(tone(16_000, 200.0, 1.0, 4.0).clamped()),
        "audio: 82.5 % of the samples are at full scale (clipped); lower the input gain"
    );
    assert!(tone(16_000, 200.0, 1.0, 0.5).check_utterance().is_ok());
}

trait Clamped {
    fn clamped(self) -> Audio;
}

impl Clamped for Audio {
    fn clamped(self) -> Audio {
        Audio { rate: self.rate, samples: self.samples.iter().map(|s| s.clamp(-1.0, 1.0)).collect() }
    }
}

/// The dominant frequency by counting zero crossings.
fn frequency(a: &Audio) -> f64 {
    let crossings = a.samples.windows(2).filter(|w| (w[0] < 0.0) != (w[1] < 0.0)).count();
    crossings as f64 / 2.0 / a.duration_s()
}

#[test]
fn resampling_keeps_pitch_and_level_and_removes_what_cannot_be_kept() {
    let a = tone(22_050, 440.0, 1.0, 0.5);
    let b = a.resampled(16_000);
    assert_eq!(b.samples.len(), 16_000);
    assert!((frequency(&b) - 440.0).abs() < 2.0, "440 Hz became {}", frequency(&b));
    let middle = Audio { rate: 16_000, samples: b.samples[1000..15_000].to_vec() };
    assert!((middle.rms() - 0.5 / 2f32.sqrt()).abs() < 0.005, "level {}", middle.rms());
    // 10 kHz is above the new Nyquist (8 kHz): filtered out, not folded down to 6 kHz.
    let high = tone(44_100, 10_000.0, 0.5, 0.5).resampled(16_000);
    let inner = Audio { rate: 16_000, samples: high.samples[500..7500].to_vec() };
    assert!(inner.rms() < 0.01, "aliased energy left: rms {}", inner.rms());
}

#[test]
fn noise_is_mixed_at_the_asked_snr_and_the_same_seed_gives_the_same_samples() {
    let a = tone(16_000, 300.0, 1.0, 0.3);
    for snr in [20.0, 10.0] {
        let b = a.with_noise(snr, 7);
        let noise: Vec<f32> = b.samples.iter().zip(&a.samples).map(|(x, y)| x - y).collect();
        let n = Audio { rate: 16_000, samples: noise };
        let measured = 20.0 * (f64::from(a.rms()) / f64::from(n.rms())).log10();
        assert!((measured - snr).abs() < 0.6, "asked {snr} dB, got {measured:.2}");
        assert_eq!(b, a.with_noise(snr, 7));
        assert_ne!(b, a.with_noise(snr, 8));
    }
}
