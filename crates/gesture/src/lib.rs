//! Hand-gesture commands from MediaPipe Hands landmarks (issue 25).
//!
//! A browser running `@mediapipe/hands` posts one [`HandFrame`] per camera frame (21 landmarks,
//! the time, the hand's side); a [`Recognizer`] turns the stream into [`GestureEvent`]s, one per
//! gesture onset: [`Gesture::OpenPalm`] (stop everything), [`Gesture::Fist`] (ready for a
//! command), [`Gesture::Point`] ("what should I do?"), [`Gesture::ThumbsUp`] (confirm) and
//! [`Gesture::Wave`] (come here / cancel).
//!
//! - **Per frame**, [`ShapeClassifier`] reads the hand's shape from features that do not change
//!   when the hand turns in the image plane or out of it, moves, changes size or is a left hand:
//!   each finger's curl (the sum of its bend angles at MCP, PIP and DIP, in 3-D) and its tip's
//!   reach from the wrist over the finger's own length. Thumbs-up alone also needs the image's
//!   up: the thumb (MCP → tip) must point within `thumb_up_tolerance_deg` (45°) of straight up.
//!   The features are 3-D: from MediaPipe's image landmarks (x, y and its relative z, made
//!   isotropic by [`ImageGeometry`]) or, when a frame carries them, its metric world landmarks
//!   ([`HandFrame::with_world`]), which do not depend on the image's depth scale.
//! - **Over time**, a gesture fires once it has held for [`RecognizerConfig::hold_s`] in most
//!   frames, and stays until it has clearly ended, so a flicker is not a command; an open palm
//!   must be still (a moving one may be a wave), and a wave is an open palm whose centre swings
//!   side to side with at least two reversals within 1.5 s.
//! - [`baseline::SeedRules`] is the seed's rule set (fingertip above the joint below it) under
//!   the same hysteresis; [`synth`] generates seeded labelled sequences (rotations, scale,
//!   mirroring, jitter, dropped frames) and [`eval`] scores both: `ferrobot bench gestures`.
//!
//! ```
//! use ferrobot_gesture::{Gesture, HandFrame, Recognizer, RecognizerConfig, synth};
//!
//! let mut recognizer = Recognizer::new(RecognizerConfig::default())?;
//! let mut events = Vec::new();
//! // An open palm turned 70° in the image and 40° away from the camera, a left hand, held 1 s
//! // at 30 frames per second.
//! for i in 0..30 {
//!     let frame: HandFrame = synth::pose_frame(Gesture::OpenPalm, [70.0, 0.0, 40.0], 0.12, true, i as f64 / 30.0)?;
//!     events.extend(recognizer.push(&frame)?);
//! }
//! assert_eq!(events.len(), 1); // one event per onset, however long it is held
//! assert_eq!(events[0].gesture, Gesture::OpenPalm);
//! assert!(events[0].t_s >= 0.4); // after the hold
//!
//! // Frames arrive as MediaPipe's JS output; bad ones get a sentence.
//! let error = HandFrame::from_json(r#"{"t": 0.5, "landmarks": [{"x": 0.5, "y": 0.5, "z": 0.0}]}"#).unwrap_err();
//! assert!(error.to_string().contains("expected 21 points"));
//! # Ok::<(), ferrobot_gesture::GestureError>(())
//! ```

#![deny(missing_docs)]

pub mod baseline;
mod classify;
mod error;
pub mod eval;
mod frame;
mod geometry;
mod recognizer;
pub mod synth;

pub use classify::{FrameClassifier, ShapeClassifier};
pub use error::GestureError;
pub use frame::{HandFrame, Handedness, ImageGeometry, LANDMARKS, Landmark, landmark};
pub use recognizer::{Gesture, GestureEvent, Recognizer, RecognizerConfig};
