//! One frame of MediaPipe Hands output: 21 landmarks, the hand's side, the time.

use crate::error::GestureError;
use serde::{Deserialize, Serialize};

/// Landmarks per hand in MediaPipe Hands' layout.
pub const LANDMARKS: usize = 21;

/// Landmark indices of MediaPipe Hands (`HandLandmark` in its Python API).
pub mod landmark {
    /// The wrist.
    pub const WRIST: usize = 0;
    /// Thumb carpometacarpal joint.
    pub const THUMB_CMC: usize = 1;
    /// Thumb metacarpophalangeal joint.
    pub const THUMB_MCP: usize = 2;
    /// Thumb interphalangeal joint.
    pub const THUMB_IP: usize = 3;
    /// Thumb tip.
    pub const THUMB_TIP: usize = 4;
    /// Index finger knuckle; middle, ring and pinky follow at 9, 13 and 17, each finger being
    /// MCP, PIP, DIP, TIP.
    pub const INDEX_MCP: usize = 5;
    /// Index fingertip.
    pub const INDEX_TIP: usize = 8;
    /// Middle finger knuckle (the palm's length is measured to it).
    pub const MIDDLE_MCP: usize = 9;
    /// Ring finger knuckle.
    pub const RING_MCP: usize = 13;
    /// Pinky knuckle.
    pub const PINKY_MCP: usize = 17;
}

/// One landmark as MediaPipe gives it: `x`, `y` normalised to the image's width and height
/// (0..1, y pointing down), `z` the depth relative to the wrist on roughly the scale of `x`
/// (smaller is nearer the camera).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Landmark {
    /// Image x over the image's width.
    pub x: f64,
    /// Image y over the image's height (down).
    pub y: f64,
    /// Depth relative to the wrist, on the scale of `x`.
    pub z: f64,
}

/// How MediaPipe's normalised coordinates map to isotropic ones.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ImageGeometry {
    /// The image's width over its height (MediaPipe normalises x by the width, y by the height).
    pub aspect_ratio: f64,
    /// A factor on z (MediaPipe's depth is only roughly on the scale of x).
    pub depth_scale: f64,
}

impl Default for ImageGeometry {
    fn default() -> Self {
        Self { aspect_ratio: 1.0, depth_scale: 1.0 }
    }
}

/// Which hand MediaPipe says it saw (its label; the recogniser does not need it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Handedness {
    /// `"Left"`.
    Left,
    /// `"Right"`.
    Right,
}

/// One validated frame: exactly 21 finite landmarks, a finite time, an optional side.
///
/// As JSON it is the shape a browser builds from `@mediapipe/hands`' results:
/// `{"t": 1.25, "landmarks": [{"x": .., "y": .., "z": ..} ×21], "handedness": "Right"}`
/// (`handedness` may be left out; other fields of a landmark, such as `visibility`, are ignored),
/// optionally with `"worldLandmarks": [{"x", "y", "z"} ×21]` (metres; see [`HandFrame::with_world`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawHandFrame")]
pub struct HandFrame {
    t: f64,
    landmarks: [Landmark; LANDMARKS],
    #[serde(skip_serializing_if = "Option::is_none")]
    handedness: Option<Handedness>,
    #[serde(rename = "worldLandmarks", skip_serializing_if = "Option::is_none")]
    world: Option<[Landmark; LANDMARKS]>,
}

/// 21 finite points, or the error naming `field` and the point.
fn checked(field: &'static str, points: &[Landmark]) -> Result<[Landmark; LANDMARKS], GestureError> {
    let array: [Landmark; LANDMARKS] =
        points.try_into().map_err(|_| GestureError::PointCount { field, found: points.len() })?;
    for (index, p) in array.iter().enumerate() {
        for (axis, value) in [("x", p.x), ("y", p.y), ("z", p.z)] {
            if !value.is_finite() {
                return Err(GestureError::NotFinite { field, index, axis, value });
            }
        }
    }
    Ok(array)
}

/// The frame as it arrives, before validation.
#[derive(Deserialize)]
struct RawHandFrame {
    t: f64,
    landmarks: Vec<Landmark>,
    #[serde(default)]
    handedness: Option<String>,
    #[serde(default, rename = "worldLandmarks")]
    world: Option<Vec<Landmark>>,
}

impl TryFrom<RawHandFrame> for HandFrame {
    type Error = GestureError;
    fn try_from(raw: RawHandFrame) -> Result<Self, GestureError> {
        let handedness = match raw.handedness.as_deref() {
            None => None,
            Some("Left") => Some(Handedness::Left),
            Some("Right") => Some(Handedness::Right),
            Some(other) => return Err(GestureError::Handedness { found: other.to_string() }),
        };
        let frame = HandFrame::new(raw.t, &raw.landmarks, handedness)?;
        match raw.world {
            Some(world) => frame.with_world(&world),
            None => Ok(frame),
        }
    }
}

impl HandFrame {
    /// A frame from its parts: `landmarks` must hold 21 finite points and `t_s` (seconds) be finite.
    pub fn new(t_s: f64, landmarks: &[Landmark], handedness: Option<Handedness>) -> Result<Self, GestureError> {
        if !t_s.is_finite() {
            return Err(GestureError::TimeNotFinite { value: t_s });
        }
        let landmarks = checked("landmarks", landmarks)?;
        Ok(Self { t: t_s, landmarks, handedness, world: None })
    }

    /// The same frame with MediaPipe's world landmarks (`multiHandWorldLandmarks` in its JS
    /// API: metres, origin at the hand's centre). When a frame has them, the shape features use
    /// them instead of the image landmarks, so the image's aspect ratio and MediaPipe's image
    /// depth scale no longer matter to them; the thumb's direction and the palm's motion still
    /// come from the image.
    pub fn with_world(mut self, world: &[Landmark]) -> Result<Self, GestureError> {
        self.world = Some(checked("worldLandmarks", world)?);
        Ok(self)
    }

    /// MediaPipe's world landmarks (m), if the frame came with them.
    pub fn world_landmarks(&self) -> Option<&[Landmark; LANDMARKS]> {
        self.world.as_ref()
    }

    /// Reads one frame from MediaPipe-shaped JSON (see the type's docs).
    pub fn from_json(text: &str) -> Result<Self, GestureError> {
        serde_json::from_str(text).map_err(|e| {
            // Our own validation errors come back through serde as custom messages; keep
            // their sentence and add where serde was.
            GestureError::Json { message: e.to_string() }
        })
    }

    /// The frame's time (s).
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The 21 landmarks.
    pub fn landmarks(&self) -> &[Landmark; LANDMARKS] {
        &self.landmarks
    }

    /// MediaPipe's label for the hand, if it came with one.
    pub fn handedness(&self) -> Option<Handedness> {
        self.handedness
    }

    /// The landmarks as isotropic 3-D points: x and z scaled by the image's aspect ratio
    /// (width / height), so that one unit is one image height on every axis, z also by the
    /// depth scale.
    pub fn points(&self, geometry: ImageGeometry) -> [[f64; 3]; LANDMARKS] {
        let ImageGeometry { aspect_ratio: a, depth_scale: d } = geometry;
        self.landmarks.map(|p| [p.x * a, p.y, p.z * a * d])
    }
}
