//! Gestures over time: a per-frame classifier, wave detection from the palm's motion, and the
//! hysteresis that turns frames into one event per gesture onset.

use crate::classify::{FrameClassifier, ShapeClassifier, palm_centre, palm_size};
use crate::error::GestureError;
use crate::frame::{HandFrame, ImageGeometry};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// A hand gesture and the command it stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Gesture {
    /// All four fingers extended, the hand held still: stop everything.
    OpenPalm,
    /// All four fingers curled, the thumb not up: ready for a command.
    Fist,
    /// Only the index finger extended: "what should I do?".
    Point,
    /// A fist with the thumb extended and pointing up in the image: confirm.
    ThumbsUp,
    /// An open palm swinging side to side (at least two reversals within the wave window):
    /// come here / cancel.
    Wave,
    /// No gesture (a relaxed or moving hand, a transition, no hand).
    None,
}

impl Gesture {
    /// The five gestures that are commands, in a fixed order.
    pub const COMMANDS: [Gesture; 5] =
        [Gesture::OpenPalm, Gesture::Fist, Gesture::Point, Gesture::ThumbsUp, Gesture::Wave];

    /// Its name in JSON (`open_palm`, …).
    pub fn name(self) -> &'static str {
        match self {
            Gesture::OpenPalm => "open_palm",
            Gesture::Fist => "fist",
            Gesture::Point => "point",
            Gesture::ThumbsUp => "thumbs_up",
            Gesture::Wave => "wave",
            Gesture::None => "none",
        }
    }
}

/// A gesture that has begun: it held long enough, with enough confidence.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GestureEvent {
    /// Which gesture.
    pub gesture: Gesture,
    /// When it began: the first frame of it in the hold window (s, the frames' clock).
    pub onset_s: f64,
    /// When it was recognised: the frame that completed the hold (s).
    pub t_s: f64,
    /// The mean per-frame confidence over the hold (0..1).
    pub confidence: f64,
}

/// The recogniser's settings; [`Default`] is what the benchmark measures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RecognizerConfig {
    /// The camera image's width over its height: MediaPipe normalises x by the width and y by
    /// the height, so a 640×480 webcam is 4/3. The synthetic data uses 1.
    pub aspect_ratio: f64,
    /// A factor on MediaPipe's z before the features see it: 1 takes its "roughly the scale of
    /// x" at its word. The shape features are 3-D, so a depth scale that is off costs accuracy
    /// (README: z halved or zeroed raises the false triggers); calibrate it on recorded hands.
    pub depth_scale: f64,
    /// A frame counts for a gesture only with at least this confidence (0..1).
    pub min_confidence: f64,
    /// How long a static gesture must hold before it fires (s).
    pub hold_s: f64,
    /// The share of the hold window's frames (no-hand frames included) that must show it: a
    /// gesture fires once this share of the frames over the last `hold_s` show it.
    pub min_fraction: f64,
    /// The fewest frames that must show it within the hold.
    pub min_frames: usize,
    /// A gesture that fired stays until its share of the frames in this last stretch (s)…
    pub release_s: f64,
    /// …falls below this; only then can it fire again.
    pub release_fraction: f64,
    /// An open palm whose centre moves faster than this (palm sizes per second) is not a stop:
    /// it may be a wave in the making.
    pub still_speed: f64,
    /// The wave's window (s): the reversals must fall within it.
    pub wave_window_s: f64,
    /// Direction reversals of the palm's side-to-side motion that make a wave.
    pub wave_reversals: usize,
    /// The least swing between reversals, in palm sizes (the wrist-to-knuckle distance).
    pub wave_swing: f64,
    /// The share of the wave window's frames that must be an open palm.
    pub wave_open_fraction: f64,
    /// How long a detected wave must persist before it fires (s).
    pub wave_hold_s: f64,
}

impl Default for RecognizerConfig {
    fn default() -> Self {
        Self {
            aspect_ratio: 1.0,
            depth_scale: 1.0,
            min_confidence: 0.6,
            hold_s: 0.4,
            min_fraction: 0.8,
            min_frames: 8,
            release_s: 0.3,
            release_fraction: 0.35,
            still_speed: 1.5,
            wave_window_s: 1.5,
            wave_reversals: 2,
            wave_swing: 0.3,
            wave_open_fraction: 0.6,
            wave_hold_s: 0.1,
        }
    }
}

impl RecognizerConfig {
    fn validate(&self) -> Result<(), GestureError> {
        let check = |field: &'static str, value: f64, ok: bool, problem: &'static str| {
            if ok { Ok(()) } else { Err(GestureError::Config { field, problem, value }) }
        };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let share = |v: f64| (0.0..=1.0).contains(&v);
        check("aspect_ratio", self.aspect_ratio, positive(self.aspect_ratio), "must be a positive number")?;
        check(
            "depth_scale",
            self.depth_scale,
            self.depth_scale.is_finite() && self.depth_scale >= 0.0,
            "must be zero or more",
        )?;
        check("min_confidence", self.min_confidence, share(self.min_confidence), "must be within 0..1")?;
        check("hold_s", self.hold_s, positive(self.hold_s), "must be a positive number of seconds")?;
        check("min_fraction", self.min_fraction, share(self.min_fraction), "must be within 0..1")?;
        check("min_frames", self.min_frames as f64, self.min_frames >= 1, "must be at least 1")?;
        check("release_s", self.release_s, positive(self.release_s), "must be a positive number of seconds")?;
        check("release_fraction", self.release_fraction, share(self.release_fraction), "must be within 0..1")?;
        check("still_speed", self.still_speed, positive(self.still_speed), "must be a positive speed")?;
        check(
            "wave_window_s",
            self.wave_window_s,
            positive(self.wave_window_s),
            "must be a positive number of seconds",
        )?;
        check("wave_reversals", self.wave_reversals as f64, self.wave_reversals >= 1, "must be at least 1")?;
        check("wave_swing", self.wave_swing, positive(self.wave_swing), "must be a positive number of palm sizes")?;
        check("wave_open_fraction", self.wave_open_fraction, share(self.wave_open_fraction), "must be within 0..1")?;
        check(
            "wave_hold_s",
            self.wave_hold_s,
            self.wave_hold_s.is_finite() && self.wave_hold_s >= 0.0,
            "must be zero or more seconds",
        )
    }
}

/// One hand-present frame's motion, for the open palm's stillness and the wave.
#[derive(Debug, Clone, Copy)]
struct MotionSample {
    t: f64,
    x: f64,
    y: f64,
    palm: f64,
    open: bool,
}

/// One frame's label after the per-frame rule, stillness and wave detection.
#[derive(Debug, Clone, Copy)]
struct Label {
    t: f64,
    gesture: Gesture,
    confidence: f64,
}

/// Turns a stream of hand frames into gesture events (see the crate docs for an example).
///
/// Each frame is classified on its own ([`ShapeClassifier`] by default, or any
/// [`FrameClassifier`]); a gesture fires once it has held for [`RecognizerConfig::hold_s`] in
/// at least [`RecognizerConfig::min_fraction`] of the frames, so a flicker of a few frames is
/// not a command, and it does not fire again until it has clearly ended.
pub struct Recognizer {
    config: RecognizerConfig,
    classifier: Box<dyn FrameClassifier>,
    last_t: Option<f64>,
    labels: VecDeque<Label>,
    motion: VecDeque<MotionSample>,
    active: Option<Gesture>,
}

impl std::fmt::Debug for Recognizer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recognizer").field("config", &self.config).field("active", &self.active).finish_non_exhaustive()
    }
}

impl Recognizer {
    /// A recogniser with our rotation-, scale- and hand-invariant [`ShapeClassifier`].
    pub fn new(config: RecognizerConfig) -> Result<Self, GestureError> {
        Self::with_classifier(config, ShapeClassifier::default())
    }

    /// The same hysteresis and wave detection over another per-frame rule, such as the seed's
    /// [`SeedRules`](crate::baseline::SeedRules).
    pub fn with_classifier(
        config: RecognizerConfig,
        classifier: impl FrameClassifier + 'static,
    ) -> Result<Self, GestureError> {
        config.validate()?;
        Ok(Self {
            config,
            classifier: Box::new(classifier),
            last_t: None,
            labels: VecDeque::new(),
            motion: VecDeque::new(),
            active: None,
        })
    }

    fn geometry(&self) -> ImageGeometry {
        ImageGeometry { aspect_ratio: self.config.aspect_ratio, depth_scale: self.config.depth_scale }
    }

    /// Its settings.
    pub fn config(&self) -> &RecognizerConfig {
        &self.config
    }

    /// The gesture that fired last and has not ended yet.
    pub fn active(&self) -> Option<Gesture> {
        self.active
    }

    /// Forgets everything seen (a new camera, a new person).
    pub fn reset(&mut self) {
        self.last_t = None;
        self.labels.clear();
        self.motion.clear();
        self.active = None;
    }

    /// Takes the next frame with a hand; returns the event if a gesture began with it.
    /// A frame older than the previous one is refused ([`GestureError::TimeBackwards`]).
    pub fn push(&mut self, frame: &HandFrame) -> Result<Option<GestureEvent>, GestureError> {
        let t = frame.t();
        self.advance_clock(t)?;
        let points = frame.points(self.geometry());
        let (gesture, confidence) = self.classifier.classify(frame, self.geometry());
        let confident = confidence >= self.config.min_confidence;
        let centre = palm_centre(&points);
        self.motion.push_back(MotionSample {
            t,
            x: centre[0],
            y: centre[1],
            palm: palm_size(&points),
            open: confident && gesture == Gesture::OpenPalm,
        });
        while self.motion.front().is_some_and(|m| m.t < t - self.config.wave_window_s) {
            self.motion.pop_front();
        }
        let label = if let Some(wave_confidence) = self.waving() {
            (Gesture::Wave, wave_confidence)
        } else if !confident || (gesture == Gesture::OpenPalm && self.palm_speed() > self.config.still_speed) {
            (Gesture::None, 0.0)
        } else {
            (gesture, confidence)
        };
        Ok(self.vote(Label { t, gesture: label.0, confidence: label.1 }))
    }

    /// Takes a frame in which no hand was found (MediaPipe lost it) at time `t_s`; it counts
    /// against whatever gesture is holding, but one dropped frame does not end a gesture.
    pub fn push_none(&mut self, t_s: f64) -> Result<Option<GestureEvent>, GestureError> {
        if !t_s.is_finite() {
            return Err(GestureError::TimeNotFinite { value: t_s });
        }
        self.advance_clock(t_s)?;
        while self.motion.front().is_some_and(|m| m.t < t_s - self.config.wave_window_s) {
            self.motion.pop_front();
        }
        Ok(self.vote(Label { t: t_s, gesture: Gesture::None, confidence: 0.0 }))
    }

    fn advance_clock(&mut self, t: f64) -> Result<(), GestureError> {
        if let Some(previous) = self.last_t
            && t < previous
        {
            return Err(GestureError::TimeBackwards { t_s: t, previous_s: previous });
        }
        self.last_t = Some(t);
        Ok(())
    }

    /// The palm centre's speed over the last 0.2 s, in palm sizes per second.
    fn palm_speed(&self) -> f64 {
        let Some(last) = self.motion.back() else { return 0.0 };
        let Some(first) = self.motion.iter().find(|m| m.t >= last.t - 0.2) else { return 0.0 };
        let dt = last.t - first.t;
        if dt <= 0.0 {
            return 0.0;
        }
        let palm = 0.5 * (first.palm + last.palm);
        ((last.x - first.x).hypot(last.y - first.y) / palm.max(f64::MIN_POSITIVE)) / dt
    }

    /// A wave over the motion window: mostly open-palm frames whose palm centre reverses its
    /// side-to-side direction often enough, each swing at least `wave_swing` palm sizes
    /// (the swing threshold is the hysteresis that keeps jitter from counting as reversals).
    /// Returns the share of open frames as the confidence.
    fn waving(&self) -> Option<f64> {
        let n = self.motion.len();
        if n < 5 {
            return None;
        }
        let open = self.motion.iter().filter(|m| m.open).count() as f64 / n as f64;
        if open < self.config.wave_open_fraction {
            return None;
        }
        let palm = self.motion.iter().map(|m| m.palm).sum::<f64>() / n as f64;
        let swing = self.config.wave_swing * palm;
        let mut direction = 0i8;
        let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut extreme = 0.0;
        let mut reversals = 0;
        for m in &self.motion {
            let x = m.x;
            match direction {
                0 => {
                    low = low.min(x);
                    high = high.max(x);
                    if x - low >= swing {
                        direction = 1;
                        extreme = x;
                    } else if high - x >= swing {
                        direction = -1;
                        extreme = x;
                    }
                }
                1 if x > extreme => extreme = x,
                1 if extreme - x >= swing => {
                    direction = -1;
                    extreme = x;
                    reversals += 1;
                }
                -1 if x < extreme => extreme = x,
                -1 if x - extreme >= swing => {
                    direction = 1;
                    extreme = x;
                    reversals += 1;
                }
                _ => {}
            }
        }
        (reversals >= self.config.wave_reversals).then_some(open)
    }

    /// The hysteresis: ends the active gesture when it has clearly stopped, fires a new one
    /// when it has held.
    fn vote(&mut self, label: Label) -> Option<GestureEvent> {
        let c = &self.config;
        let t = label.t;
        self.labels.push_back(label);
        // Enough history for the frame before the longest window, even across a gap in the frames.
        let keep = c.hold_s.max(c.release_s).max(c.wave_hold_s) + 1.0;
        while self.labels.front().is_some_and(|l| l.t < t - keep) {
            self.labels.pop_front();
        }
        if let Some(active) = self.active {
            let (n, hits) = self.count(active, t - c.release_s);
            if (hits as f64) < c.release_fraction * n as f64 {
                self.active = None;
            }
        }
        let g = label.gesture;
        if g == Gesture::None || self.active == Some(g) {
            return None;
        }
        let (hold, min_frames) = if g == Gesture::Wave {
            (c.wave_hold_s, ((c.min_frames as f64 * c.wave_hold_s / c.hold_s).ceil() as usize).max(1))
        } else {
            (c.hold_s, c.min_frames)
        };
        // The hold window reaches back to the frame that covers the hold's start (the last one
        // at or before `t - hold`): frame times need not fall on a grid.
        let since = self.labels.iter().rev().map(|l| l.t).find(|&lt| lt <= t - hold + 1e-9)?;
        let (n, hits) = self.count(g, since);
        if hits < min_frames || (hits as f64) < c.min_fraction * n as f64 {
            return None;
        }
        let onset = self.labels.iter().find(|l| l.t >= since && l.gesture == g).map_or(t, |l| l.t);
        let confidence =
            self.labels.iter().filter(|l| l.t >= since && l.gesture == g).map(|l| l.confidence).sum::<f64>()
                / hits as f64;
        self.active = Some(g);
        Some(GestureEvent { gesture: g, onset_s: onset, t_s: t, confidence })
    }

    /// Frames since `since` (all, and those labelled `g`).
    fn count(&self, g: Gesture, since: f64) -> (usize, usize) {
        self.labels
            .iter()
            .filter(|l| l.t >= since)
            .fold((0, 0), |(n, hits), l| (n + 1, hits + usize::from(l.gesture == g)))
    }
}
