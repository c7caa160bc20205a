//! Scoring a recogniser on labelled sequences: per-gesture accuracy, confusion, latency from the
//! gesture's start, and false triggers per minute of no-gesture motion.
//!
//! A gesture segment is **detected** when the first event the recogniser emits between the
//! segment's start and [`GRACE_S`] after its end (cut at the next gesture's start) is that
//! gesture; the **latency** is that event's time minus the segment's start. Every event outside
//! those windows fired during no-gesture motion: a **false trigger**.

use crate::baseline::SeedRules;
use crate::error::GestureError;
use crate::recognizer::{Gesture, GestureEvent, Recognizer, RecognizerConfig};
use crate::synth::Sequence;
use serde::Serialize;
use std::collections::BTreeMap;

/// How long after a gesture segment's end an event still counts for it (s): the hold makes
/// every event late, and a gesture released into a transition is still being recognised.
pub const GRACE_S: f64 = 0.5;

/// One gesture's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GestureScore {
    /// The gesture.
    pub gesture: Gesture,
    /// Its segments.
    pub segments: usize,
    /// Those detected as it.
    pub correct: usize,
    /// `correct / segments`.
    pub accuracy: f64,
    /// Median latency of the correct detections (s), null when none.
    pub latency_median_s: Option<f64>,
    /// 90th-percentile latency (s), null when none.
    pub latency_p90_s: Option<f64>,
}

/// A recogniser's figures on a set of sequences.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scores {
    /// Which recogniser.
    pub name: String,
    /// Gesture segments over all sequences.
    pub segments: usize,
    /// Those detected with the right gesture.
    pub correct: usize,
    /// `correct / segments`.
    pub accuracy: f64,
    /// Per gesture, in [`Gesture::COMMANDS`] order.
    pub per_gesture: Vec<GestureScore>,
    /// Rows: the true gesture; columns: the first event's gesture, or `missed`.
    pub confusion: BTreeMap<String, BTreeMap<String, usize>>,
    /// Events after the first within a gesture's window (a gesture that fired twice, or a
    /// wrong one after the right one).
    pub extra_events: usize,
    /// Events during no-gesture motion.
    pub false_triggers: usize,
    /// Which gestures those were.
    pub false_triggers_by_gesture: BTreeMap<String, usize>,
    /// Minutes of no-gesture motion (the sequences' time outside the gesture windows).
    pub no_gesture_minutes: f64,
    /// `false_triggers / no_gesture_minutes`.
    pub false_triggers_per_minute: f64,
}

/// Both recognisers on the same sequences.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// Ours: [`Recognizer::new`].
    pub ours: Scores,
    /// The seed's rules under the same hysteresis.
    pub baseline: Scores,
}

/// Scores ours and the seed's rules, both with `config`, on `sequences`.
pub fn compare(sequences: &[Sequence], config: RecognizerConfig) -> Result<Comparison, GestureError> {
    let mut ours = Recognizer::new(config)?;
    let mut baseline = Recognizer::with_classifier(config, SeedRules)?;
    Ok(Comparison {
        ours: evaluate("ours (shape features)", sequences, &mut ours)?,
        baseline: evaluate("baseline (seed rules)", sequences, &mut baseline)?,
    })
}

/// Runs every sequence through `recognizer` (reset before each) and scores its events.
pub fn evaluate(name: &str, sequences: &[Sequence], recognizer: &mut Recognizer) -> Result<Scores, GestureError> {
    let mut per: BTreeMap<Gesture, (usize, usize, Vec<f64>)> = BTreeMap::new();
    let mut confusion: BTreeMap<String, BTreeMap<String, usize>> = BTreeMap::new();
    let mut false_by: BTreeMap<String, usize> = BTreeMap::new();
    let (mut extra, mut false_triggers, mut no_gesture_s) = (0, 0, 0.0);
    for sequence in sequences {
        recognizer.reset();
        let mut events: Vec<GestureEvent> = Vec::new();
        for frame in &sequence.frames {
            let event = match &frame.hand {
                Some(hand) => recognizer.push(hand)?,
                None => recognizer.push_none(frame.t)?,
            };
            events.extend(event);
        }
        let duration = sequence.frames.last().map_or(0.0, |f| f.t) + frame_step(sequence);
        // Each gesture segment's window: [start, end + grace), cut at the next gesture's start.
        let gestures: Vec<_> = sequence.segments.iter().filter(|s| s.gesture != Gesture::None).collect();
        let mut windows = Vec::with_capacity(gestures.len());
        for (i, s) in gestures.iter().enumerate() {
            let next = gestures.get(i + 1).map_or(f64::INFINITY, |n| n.start_s);
            windows.push((s.gesture, s.start_s, (s.end_s + GRACE_S).min(next).min(duration)));
        }
        no_gesture_s += duration - windows.iter().map(|(_, a, b)| b - a).sum::<f64>();
        let mut claimed = vec![false; events.len()];
        for &(truth, start, end) in &windows {
            let inside: Vec<usize> =
                (0..events.len()).filter(|&e| events[e].t_s >= start && events[e].t_s < end).collect();
            for &e in &inside {
                claimed[e] = true;
            }
            extra += inside.len().saturating_sub(1);
            let entry = per.entry(truth).or_default();
            entry.0 += 1;
            let detected = inside.first().map(|&e| events[e]);
            let column = detected.map_or("missed", |e| e.gesture.name());
            *confusion.entry(truth.name().to_string()).or_default().entry(column.to_string()).or_default() += 1;
            if let Some(e) = detected
                && e.gesture == truth
            {
                entry.1 += 1;
                entry.2.push(e.t_s - start);
            }
        }
        for (e, event) in events.iter().enumerate() {
            if !claimed[e] {
                false_triggers += 1;
                *false_by.entry(event.gesture.name().to_string()).or_default() += 1;
            }
        }
    }
    let per_gesture: Vec<GestureScore> = Gesture::COMMANDS
        .iter()
        .map(|&g| {
            let (segments, correct, mut latencies) = per.get(&g).cloned().unwrap_or_default();
            latencies.sort_by(f64::total_cmp);
            GestureScore {
                gesture: g,
                segments,
                correct,
                accuracy: ratio(correct, segments),
                latency_median_s: quantile(&latencies, 0.5),
                latency_p90_s: quantile(&latencies, 0.9),
            }
        })
        .collect();
    let segments = per_gesture.iter().map(|g| g.segments).sum();
    let correct = per_gesture.iter().map(|g| g.correct).sum();
    let minutes = no_gesture_s / 60.0;
    Ok(Scores {
        name: name.to_string(),
        segments,
        correct,
        accuracy: ratio(correct, segments),
        per_gesture,
        confusion,
        extra_events: extra,
        false_triggers,
        false_triggers_by_gesture: false_by,
        no_gesture_minutes: minutes,
        false_triggers_per_minute: if minutes > 0.0 { false_triggers as f64 / minutes } else { 0.0 },
    })
}

fn frame_step(sequence: &Sequence) -> f64 {
    match sequence.frames.as_slice() {
        [a, b, ..] => b.t - a.t,
        _ => 0.0,
    }
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 { 0.0 } else { a as f64 / b as f64 }
}

/// The `q` quantile of sorted values (nearest rank), none when empty.
fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    Some(sorted[rank - 1])
}
