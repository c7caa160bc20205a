//! The seed's rule set (the robot-arm blog's `recognize_gesture`), the baseline to beat.
//!
//! The seed compares image heights only: a finger is "up" when its tip is above (smaller y
//! than) the joint two landmarks below it, its PIP joint (`landmarks[i][1] < landmarks[i-2][1]`
//! for the tips 8, 12, 16, 20). Its three rules, in its order:
//!
//! 1. **point**: the index is up and the middle finger is not (tip 8 above PIP 6, tip 12 below
//!    PIP 10; ring and pinky are not looked at);
//! 2. **open palm**: all four fingers up;
//! 3. **closed fist**: all four fingers down.
//!
//! The seed has no thumbs-up and no wave. So that it can be scored on all five gestures, this
//! baseline adds a thumbs-up in the same spirit, checked before the fist (which it would
//! otherwise be): the four fingers down and the thumb's tip above its IP joint, its IP above its
//! MCP, and its tip above the index's PIP. The wave is the [`Recognizer`](crate::Recognizer)'s
//! own temporal rule over the frames a classifier calls open palm, the same for both.
//!
//! Every rule assumes an upright hand facing the camera: turn a palm 90° in the image and its
//! fingertips are level with their joints, so the seed sees no gesture, or the wrong one.

use crate::classify::FrameClassifier;
use crate::frame::{HandFrame, ImageGeometry};
use crate::recognizer::Gesture;

/// The seed's per-frame rules (see the module's docs). A matched rule has confidence 1.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SeedRules;

impl FrameClassifier for SeedRules {
    fn classify(&self, frame: &HandFrame, _geometry: ImageGeometry) -> (Gesture, f64) {
        let y = |i: usize| frame.landmarks()[i].y;
        let up = |tip: usize| y(tip) < y(tip - 2);
        let tips = [8, 12, 16, 20];
        if up(8) && y(12) > y(10) {
            (Gesture::Point, 1.0)
        } else if tips.iter().all(|&i| up(i)) {
            (Gesture::OpenPalm, 1.0)
        } else if tips.iter().all(|&i| y(i) > y(i - 2)) {
            if y(4) < y(3) && y(3) < y(2) && y(4) < y(6) { (Gesture::ThumbsUp, 1.0) } else { (Gesture::Fist, 1.0) }
        } else {
            (Gesture::None, 0.0)
        }
    }
}
