//! `ferrobot bench gestures`: our gesture recogniser against the seed's rules on the same seeded
//! synthetic landmark sequences (issue 25).

use crate::output::{MachineInfo, emit};
use anyhow::bail;
use ferrobot_gesture::eval::{Scores, compare};
use ferrobot_gesture::synth::{SynthConfig, generate};
use ferrobot_gesture::{Gesture, RecognizerConfig};
use serde::Serialize;
use std::time::Instant;

/// `ferrobot bench gestures`.
#[derive(clap::Args, Debug)]
pub struct GesturesArgs {
    /// Synthetic sequences (each one hand, left or right, doing 6 gestures between stretches of
    /// no-gesture motion at 30 fps).
    #[arg(long, default_value_t = 40)]
    sequences: usize,
    /// Seed for the hands, their poses, rotations, motion, jitter and dropped frames.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Factor on the synthetic landmarks' true depth (MediaPipe's z is only roughly on x's
    /// scale): 0.5 flattens it by half, 0 drops it; the recogniser is not told.
    #[arg(long, default_value_t = 1.0)]
    depth_scale: f64,
    /// Give the frames MediaPipe's world landmarks too (metres, true depth): the recogniser's
    /// shape features then use them.
    #[arg(long)]
    world_landmarks: bool,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Report {
    benchmark: &'static str,
    data: SynthConfig,
    frames: usize,
    gesture_segments: usize,
    recognizer: RecognizerConfig,
    ours: Scores,
    baseline: Scores,
    /// Our recogniser's time per frame (µs), features to hysteresis.
    ours_us_per_frame: f64,
    machine: MachineInfo,
}

/// Runs the benchmark.
pub fn run(args: GesturesArgs) -> anyhow::Result<()> {
    if args.sequences == 0 {
        bail!("--sequences: expected at least 1, found 0");
    }
    if !(args.depth_scale.is_finite() && args.depth_scale >= 0.0) {
        bail!("--depth-scale: expected a factor of 0 or more, found {}", args.depth_scale);
    }
    let data = SynthConfig {
        seed: args.seed,
        sequences: args.sequences,
        depth_scale: args.depth_scale,
        world_landmarks: args.world_landmarks,
        ..SynthConfig::default()
    };
    let sequences = generate(&data);
    let frames = sequences.iter().map(|s| s.frames.len()).sum();
    let config = RecognizerConfig::default();
    let started = Instant::now();
    let comparison = compare(&sequences, config)?;
    // Both recognisers ran; ours is the heavier one, so this bounds its cost per frame.
    let us_per_frame = started.elapsed().as_secs_f64() * 1e6 / frames as f64;
    let report = Report {
        benchmark: "gestures",
        data,
        frames,
        gesture_segments: comparison.ours.segments,
        recognizer: config,
        ours: comparison.ours,
        baseline: comparison.baseline,
        ours_us_per_frame: us_per_frame,
        machine: MachineInfo::read(),
    };
    if args.json {
        return emit(true, &report);
    }
    outln!(
        "{} sequences, {} frames at {} fps, {} gesture segments, {:.1} min of no-gesture motion (seed {})",
        args.sequences,
        frames,
        data.fps,
        report.gesture_segments,
        report.ours.no_gesture_minutes,
        args.seed
    );
    outln!(
        "{:<24} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>11} {:>10}",
        "",
        "accuracy",
        "palm",
        "fist",
        "point",
        "thumbs",
        "wave",
        "false/min",
        "latency"
    );
    for s in [&report.ours, &report.baseline] {
        let each = |g: Gesture| s.per_gesture.iter().find(|p| p.gesture == g).map_or(0.0, |p| p.accuracy * 100.0);
        let latency = s.per_gesture.iter().filter_map(|p| p.latency_median_s).fold(0.0, f64::max);
        outln!(
            "{:<24} {:>8.1}% {:>8.1}% {:>8.1}% {:>8.1}% {:>8.1}% {:>8.1}% {:>11.2} {:>8.2} s",
            s.name,
            s.accuracy * 100.0,
            each(Gesture::OpenPalm),
            each(Gesture::Fist),
            each(Gesture::Point),
            each(Gesture::ThumbsUp),
            each(Gesture::Wave),
            s.false_triggers_per_minute,
            latency
        );
    }
    outln!("(latency: the slowest gesture's median from its start; `--json` has the confusion and every figure)");
    Ok(())
}
