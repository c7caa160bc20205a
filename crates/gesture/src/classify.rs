//! Per-frame hand shape: invariant features and the classifier over them.

use crate::frame::{HandFrame, ImageGeometry, LANDMARKS, landmark};
use crate::geometry::{V3, add, angle, distance, dot, norm, ramp, scale, sub};
use crate::recognizer::Gesture;

/// A per-frame rule: one frame's hand shape as a gesture (never [`Gesture::Wave`], which needs
/// time) with a confidence in 0..1. The [`Recognizer`](crate::Recognizer) adds time.
pub trait FrameClassifier: Send + Sync {
    /// The frame's static gesture and its confidence; `geometry` says how to make the frame's
    /// coordinates isotropic ([`HandFrame::points`]).
    fn classify(&self, frame: &HandFrame, geometry: ImageGeometry) -> (Gesture, f64);
}

/// The four fingers' landmark indices: MCP, PIP, DIP, TIP.
const FINGERS: [[usize; 4]; 4] = [[5, 6, 7, 8], [9, 10, 11, 12], [13, 14, 15, 16], [17, 18, 19, 20]];

/// Shape features of one hand that do not change when the hand turns (in the image plane or
/// out of it), moves, grows or is mirrored: angles between bones and distances over the palm's
/// size, all in 3-D.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct HandShape {
    /// Per finger (index, middle, ring, pinky): the bend at the MCP joint plus the bend from the
    /// proximal bone to the PIP → tip chord (rad): about 0 for a straight finger, 3–4 for one
    /// curled into a fist.
    pub curl: [f64; 4],
    /// Per finger: fingertip-to-wrist distance over (knuckle-to-wrist + the finger's own length),
    /// 1 for a finger straight out along the palm, about 0.4 curled.
    pub reach: [f64; 4],
    /// How far the thumb's tip reaches along the palm (wrist → middle knuckle), in palm sizes:
    /// beyond the knuckles (> 1) when it sticks up out of a fist, short of them when tucked.
    pub thumb_along: f64,
    /// The thumb's chord (MCP → tip) over its two bones' length: 1 straight, less bent.
    pub thumb_straight: f64,
    /// The angle between the thumb (MCP → tip) in the image and the image's up (rad).
    pub thumb_from_up: f64,
    /// The thumb's (MCP → tip) length in the image over its 3-D length: small when it points at
    /// the camera, so its image direction means little.
    pub thumb_in_image: f64,
}

/// The palm's size: the mean wrist-to-knuckle distance (the knuckles stay put while fingers
/// curl, unlike the fingertips), in the points' units.
pub(crate) fn palm_size(p: &[V3; LANDMARKS]) -> f64 {
    let w = p[landmark::WRIST];
    [landmark::INDEX_MCP, landmark::MIDDLE_MCP, landmark::RING_MCP, landmark::PINKY_MCP]
        .iter()
        .map(|&i| distance(p[i], w))
        .sum::<f64>()
        / 4.0
}

/// The palm's centre: the mean of the wrist and the four knuckles.
pub(crate) fn palm_centre(p: &[V3; LANDMARKS]) -> V3 {
    let ids = [landmark::WRIST, landmark::INDEX_MCP, landmark::MIDDLE_MCP, landmark::RING_MCP, landmark::PINKY_MCP];
    scale(ids.iter().fold([0.0; 3], |acc, &i| add(acc, p[i])), 1.0 / ids.len() as f64)
}

impl HandShape {
    /// The features of a hand whose 3-D shape is `p` (isotropic image points or world
    /// landmarks) and whose image is `image` (isotropic image points).
    pub(crate) fn of(p: &[V3; LANDMARKS], image: &[V3; LANDMARKS]) -> Self {
        let wrist = p[landmark::WRIST];
        let palm = palm_size(p).max(f64::MIN_POSITIVE);
        let mut curl = [0.0; 4];
        let mut reach = [0.0; 4];
        for (f, ids) in FINGERS.iter().enumerate() {
            let [mcp, pip, dip, tip] = ids.map(|i| p[i]);
            let bones = [sub(mcp, wrist), sub(pip, mcp), sub(dip, pip), sub(tip, dip)];
            // The bend at MCP, then PIP and DIP together (PIP → tip): the distal bone alone is
            // short enough that landmark jitter swings its angle by tens of degrees.
            curl[f] = angle(bones[0], bones[1]) + angle(bones[1], sub(tip, pip));
            let length = norm(bones[1]) + norm(bones[2]) + norm(bones[3]);
            reach[f] = distance(tip, wrist) / (norm(bones[0]) + length).max(f64::MIN_POSITIVE);
        }
        let [mcp, ip, tip] = [2, 3, 4].map(|i| p[i]);
        let along = sub(p[landmark::MIDDLE_MCP], wrist);
        let thumb_along = dot(sub(tip, wrist), along) / (norm(along) * palm).max(f64::MIN_POSITIVE);
        let thumb_straight = distance(tip, mcp) / (distance(ip, mcp) + distance(tip, ip)).max(f64::MIN_POSITIVE);
        let thumb = sub(image[4], image[2]);
        // Image up is -y (MediaPipe's y points down).
        let in_image = [thumb[0], thumb[1], 0.0];
        let thumb_from_up = angle(in_image, [0.0, -1.0, 0.0]);
        let thumb_in_image = norm(in_image) / norm(thumb).max(f64::MIN_POSITIVE);
        Self { curl, reach, thumb_along, thumb_straight, thumb_from_up, thumb_in_image }
    }
}

/// Our per-frame classifier over shape features: finger curl from the joint
/// angles along each finger and fingertip reach from the wrist (both invariant to rotation in
/// and out of the image plane, to scale and to the hand's side), and, for thumbs-up only, the
/// thumb's direction in the image, which must be within `thumb_up_tolerance_deg` of straight up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeClassifier {
    /// How far the thumb may lean from the image's up and still be a thumbs-up (degrees).
    pub thumb_up_tolerance_deg: f64,
}

impl Default for ShapeClassifier {
    fn default() -> Self {
        Self { thumb_up_tolerance_deg: 45.0 }
    }
}

impl ShapeClassifier {
    /// The four static gestures' scores (0..1).
    fn scores(&self, s: &HandShape) -> [(Gesture, f64); 4] {
        // A finger is extended when its tip reaches nearly its full length from the wrist and it
        // is not bent much; curled when its tip is back near the palm. Between the two (a
        // relaxed, half-curled hand) it is neither, which keeps idle hands from being commands.
        // Reach leads: the bend angles of short distal bones are noisy under landmark jitter.
        let extended = |f: usize| 0.5 * (ramp(s.reach[f], 0.85, 0.92) + ramp(s.curl[f], 1.6, 1.1));
        let curled = |f: usize| 0.5 * (ramp(s.reach[f], 0.6, 0.5) + ramp(s.curl[f], 2.6, 3.1));
        let all_extended = (0..4).map(extended).fold(1.0, f64::min);
        let all_curled = (0..4).map(curled).fold(1.0, f64::min);
        let others_curled = (1..4).map(curled).fold(1.0, f64::min);
        let tolerance = self.thumb_up_tolerance_deg.to_radians();
        let slack = 10f64.to_radians();
        let thumb_out = ramp(s.thumb_along, THUMB_ALONG[0], THUMB_ALONG[1]).min(ramp(s.thumb_straight, 0.7, 0.8));
        let thumb_up =
            ramp(s.thumb_from_up, tolerance + slack, tolerance - slack).min(ramp(s.thumb_in_image, 0.35, 0.55));
        let thumbs_up = all_curled.min(thumb_out).min(thumb_up);
        [
            (Gesture::OpenPalm, all_extended),
            (Gesture::Fist, all_curled.min(1.0 - thumbs_up)),
            (Gesture::Point, extended(0).min(others_curled)),
            (Gesture::ThumbsUp, thumbs_up),
        ]
    }
}

/// Where the thumb's tip must reach along the palm for a thumbs-up (palm sizes; 0 → 1 score).
const THUMB_ALONG: [f64; 2] = [0.85, 1.05];

impl FrameClassifier for ShapeClassifier {
    fn classify(&self, frame: &HandFrame, geometry: ImageGeometry) -> (Gesture, f64) {
        let image = frame.points(geometry);
        let shape = match frame.world_landmarks() {
            Some(world) => HandShape::of(&world.map(|p| [p.x, p.y, p.z]), &image),
            None => HandShape::of(&image, &image),
        };
        let mut best = (Gesture::None, 0.0);
        for (g, score) in self.scores(&shape) {
            if score > best.1 {
                best = (g, score);
            }
        }
        best
    }
}
