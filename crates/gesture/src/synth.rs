//! Seeded synthetic landmark sequences with per-frame labels: a kinematic hand (palm and finger
//! joint angles per gesture, varied per sample), turned in 3-D, scaled, mirrored for left hands,
//! with MediaPipe-like jitter and dropped frames, at a fixed frame rate.
//!
//! The hand model lives in palm units (wrist to middle knuckle ≈ 1) in a frame `u` (across the
//! palm towards the thumb), `v` (wrist towards the fingers), `w` (out of the palm's front, the way
//! the fingers curl). Each finger is a planar chain from its knuckle with MCP, PIP and DIP flexion;
//! the thumb a chain from its CMC joint. A pose is turned by the gesture's base orientation and a
//! random roll (in the image plane), pitch and yaw (out of it), then projected orthographically
//! (MediaPipe's x, y normalised, z relative to the wrist on the scale of x).

use crate::error::GestureError;
use crate::frame::{HandFrame, Handedness, LANDMARKS, Landmark};
use crate::geometry::{V3, add, scale};
use crate::recognizer::Gesture;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::f64::consts::PI;

/// What to generate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SynthConfig {
    /// The seed: the same seed gives the same bytes.
    pub seed: u64,
    /// How many sequences (each one person's hand, left or right).
    pub sequences: usize,
    /// Gestures per sequence, each between stretches of no-gesture motion.
    pub gestures_per_sequence: usize,
    /// Frames per second.
    pub fps: f64,
    /// Landmark jitter: the standard deviation of x and y (image units; z gets twice it).
    pub noise: f64,
    /// The chance that a frame has no hand (MediaPipe lost it); a few come in bursts.
    pub drop_rate: f64,
    /// A factor on the true depth in the landmarks' z: MediaPipe's z is only roughly on the
    /// scale of x, so 1 is an ideal tracker, 0.5 one that flattens depth by half, 0 none at all.
    pub depth_scale: f64,
    /// Whether frames carry world landmarks too (MediaPipe's `multiHandWorldLandmarks`: metres
    /// from the hand's centre, here with the true depth whatever `depth_scale` is, and the same
    /// jitter relative to the hand's size as the image landmarks).
    pub world_landmarks: bool,
}

impl Default for SynthConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            sequences: 40,
            gestures_per_sequence: 6,
            fps: 30.0,
            noise: 0.003,
            drop_rate: 0.03,
            depth_scale: 1.0,
            world_landmarks: false,
        }
    }
}

/// A stretch of a sequence with one label: a held gesture, or no-gesture motion ([`Gesture::None`]:
/// relaxed or half-curled hands moving, transitions between gestures).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Segment {
    /// Its label.
    pub gesture: Gesture,
    /// Its first frame's time (s).
    pub start_s: f64,
    /// The time just after its last frame (s).
    pub end_s: f64,
}

/// One generated frame: the hand (none when dropped) and its true label.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SynthFrame {
    /// Its time (s).
    pub t: f64,
    /// The hand, or `None` when the tracker lost it.
    pub hand: Option<HandFrame>,
    /// What the hand is doing.
    pub truth: Gesture,
}

/// One labelled sequence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sequence {
    /// Its frames in time order.
    pub frames: Vec<SynthFrame>,
    /// Its segments in time order, covering every frame.
    pub segments: Vec<Segment>,
}

/// A hand pose in joint space, with its placement; poses are interpolated joint by joint.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pose {
    /// MCP, PIP, DIP flexion per finger (rad).
    flex: [[f64; 3]; 4],
    /// Sideways spread of each finger (rad, towards the thumb positive).
    splay: [f64; 4],
    /// The thumb: direction from `v` towards `u` (rad), lift towards `w` (rad), MCP and IP flexion (rad).
    thumb: [f64; 4],
    /// Roll, pitch, yaw (rad) after the base orientation `base_yaw` (rad, about the image's up).
    turn: [f64; 4],
    /// Palm centre in the image (x, y) and the palm's length in image units.
    place: [f64; 3],
}

impl Pose {
    fn lerp(&self, other: &Pose, k: f64) -> Pose {
        let mix = |a: f64, b: f64| a + (b - a) * k;
        let mut p = *self;
        for f in 0..4 {
            for j in 0..3 {
                p.flex[f][j] = mix(self.flex[f][j], other.flex[f][j]);
            }
            p.splay[f] = mix(self.splay[f], other.splay[f]);
            p.thumb[f] = mix(self.thumb[f], other.thumb[f]);
            p.turn[f] = mix(self.turn[f], other.turn[f]);
        }
        for i in 0..3 {
            p.place[i] = mix(self.place[i], other.place[i]);
        }
        p
    }
}

/// One person's hand: its proportions and side.
#[derive(Debug, Clone, Copy)]
struct Hand {
    left: bool,
    /// Bone lengths per finger (proximal, middle, distal), palm units.
    bones: [[f64; 3]; 4],
    /// Thumb metacarpal, proximal, distal.
    thumb_bones: [f64; 3],
    /// Knuckle positions (u, v).
    knuckles: [[f64; 2]; 4],
    /// The hand's size in the image (palm length, image units) at the start.
    size: f64,
}

const FIST: [f64; 3] = [85.0, 100.0, 60.0];

fn deg(d: f64) -> f64 {
    d.to_radians()
}

struct Gen {
    rng: ChaCha8Rng,
}

impl Gen {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.rng.random::<f64>()
    }
    fn around(&mut self, centre: f64, spread: f64) -> f64 {
        self.uniform(centre - spread, centre + spread)
    }
    /// A standard normal sample (Box–Muller; our own so the bytes depend only on rand's uniforms).
    fn normal(&mut self) -> f64 {
        let u1 = self.rng.random::<f64>().max(f64::MIN_POSITIVE);
        let u2 = self.rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
    fn chance(&mut self, p: f64) -> bool {
        self.rng.random::<f64>() < p
    }

    fn hand(&mut self) -> Hand {
        let k = self.uniform(0.9, 1.1);
        let bones = [[0.43, 0.26, 0.2], [0.48, 0.3, 0.21], [0.45, 0.28, 0.2], [0.35, 0.21, 0.18]]
            .map(|b| b.map(|l| l * k * self.uniform(0.95, 1.05)));
        let thumb_bones = [0.45, 0.32, 0.26].map(|l| l * k * self.uniform(0.95, 1.05));
        let knuckles = [[0.33, 0.93], [0.08, 0.98], [-0.15, 0.93], [-0.36, 0.83]]
            .map(|[u, v]| [u * self.uniform(0.92, 1.08), v * self.uniform(0.96, 1.04)]);
        Hand { left: self.chance(0.5), bones, thumb_bones, knuckles, size: self.uniform(0.07, 0.2) }
    }

    fn finger_flex(&mut self, open: bool) -> [f64; 3] {
        if open {
            [self.around(4.0, 8.0), self.around(4.0, 6.0), self.around(2.0, 4.0)].map(deg)
        } else {
            [self.around(FIST[0], 10.0), self.around(FIST[1], 10.0), self.around(FIST[2], 10.0)].map(deg)
        }
    }

    fn splay(&mut self, spread: f64) -> [f64; 4] {
        [8.0, 1.0, -6.0, -14.0].map(|s| deg(s * spread + self.around(0.0, 2.0)))
    }

    fn thumb_open(&mut self) -> [f64; 4] {
        [self.around(45.0, 10.0), self.around(15.0, 8.0), self.around(5.0, 5.0), self.around(5.0, 5.0)].map(deg)
    }
    fn thumb_tucked(&mut self) -> [f64; 4] {
        [self.around(12.0, 6.0), self.around(45.0, 8.0), self.around(35.0, 8.0), self.around(45.0, 10.0)].map(deg)
    }
    fn thumb_up(&mut self) -> [f64; 4] {
        [self.around(5.0, 6.0), self.around(8.0, 6.0), self.around(5.0, 5.0), self.around(4.0, 4.0)].map(deg)
    }

    /// The orientation limits: in-plane roll up to ±90° except where the gesture needs up
    /// (thumbs-up ±20°) or waves (±30°); out-of-plane pitch and yaw up to ±60° (±40° pitch for
    /// thumbs-up, so the thumb stays visibly up).
    fn turn(&mut self, gesture: Gesture) -> [f64; 4] {
        let (roll, pitch, yaw) = match gesture {
            Gesture::ThumbsUp => (20.0, 40.0, 60.0),
            Gesture::Wave => (30.0, 45.0, 45.0),
            _ => (90.0, 60.0, 60.0),
        };
        // Thumbs-up shows the hand's side (palm facing across the image); fists and points
        // face the camera with the palm or the back.
        let base = match gesture {
            Gesture::ThumbsUp => 90.0,
            Gesture::Fist | Gesture::Point | Gesture::None if self.chance(0.3) => 180.0,
            _ => 0.0,
        };
        [self.around(0.0, roll), self.around(0.0, pitch), self.around(0.0, yaw), base].map(deg)
    }

    fn place(&mut self, hand: &Hand) -> [f64; 3] {
        [self.uniform(0.3, 0.7), self.uniform(0.3, 0.7), hand.size * self.uniform(0.9, 1.1)]
    }

    /// A held gesture's pose (a no-gesture pose for [`Gesture::None`]: relaxed, half-curled).
    fn pose(&mut self, hand: &Hand, gesture: Gesture) -> Pose {
        let (flex, thumb, spread) = match gesture {
            Gesture::OpenPalm | Gesture::Wave => {
                ([0; 4].map(|_| self.finger_flex(true)), self.thumb_open(), self.uniform(0.7, 1.4))
            }
            Gesture::Fist => ([0; 4].map(|_| self.finger_flex(false)), self.thumb_tucked(), self.uniform(0.2, 0.5)),
            Gesture::Point => {
                let thumb = if self.chance(0.5) { self.thumb_tucked() } else { self.thumb_half() };
                let index = self.finger_flex(true);
                ([index, self.finger_flex(false), self.finger_flex(false), self.finger_flex(false)], thumb, 0.4)
            }
            Gesture::ThumbsUp => ([0; 4].map(|_| self.finger_flex(false)), self.thumb_up(), self.uniform(0.2, 0.5)),
            Gesture::None => {
                // Half-curled: each finger a share of the fist's flexion, the index least.
                let base = self.uniform(0.25, 0.5);
                let flex = [0.0, 0.04, 0.08, 0.12].map(|k| {
                    let share = base + k + self.around(0.0, 0.06);
                    FIST.map(|a| deg(a * share))
                });
                (flex, self.thumb_half(), self.uniform(0.4, 1.0))
            }
        };
        Pose { flex, splay: self.splay(spread), thumb, turn: self.turn(gesture), place: self.place(hand) }
    }

    fn thumb_half(&mut self) -> [f64; 4] {
        [self.around(30.0, 10.0), self.around(28.0, 10.0), self.around(18.0, 8.0), self.around(22.0, 10.0)].map(deg)
    }
}

/// Rotation of `p` by roll (about the view axis), pitch (about image x), yaw (about image up),
/// after the base yaw; camera axes: X right, Y up, Z towards the viewer.
fn turn(p: V3, [roll, pitch, yaw, base]: [f64; 4]) -> V3 {
    let about_y = |p: V3, a: f64| [p[0] * a.cos() + p[2] * a.sin(), p[1], -p[0] * a.sin() + p[2] * a.cos()];
    let about_x = |p: V3, a: f64| [p[0], p[1] * a.cos() - p[2] * a.sin(), p[1] * a.sin() + p[2] * a.cos()];
    let about_z = |p: V3, a: f64| [p[0] * a.cos() - p[1] * a.sin(), p[0] * a.sin() + p[1] * a.cos(), p[2]];
    about_z(about_x(about_y(about_y(p, base), yaw), pitch), roll)
}

/// The 21 landmarks of a pose in the hand's frame (u, v, w), palm units, wrist at the origin.
fn skeleton(hand: &Hand, pose: &Pose) -> [V3; LANDMARKS] {
    let mut p = [[0.0; 3]; LANDMARKS];
    let w = [0.0, 0.0, 1.0];
    for f in 0..4 {
        let [ku, kv] = hand.knuckles[f];
        let mut at = [ku, kv, 0.0];
        p[5 + 4 * f] = at;
        let d = [pose.splay[f].sin(), pose.splay[f].cos(), 0.0];
        let mut bend = 0.0;
        for j in 0..3 {
            bend += pose.flex[f][j];
            let dir = add(scale(d, bend.cos()), scale(w, bend.sin()));
            at = add(at, scale(dir, hand.bones[f][j]));
            p[6 + 4 * f + j] = at;
        }
    }
    let [alpha, lift, mcp_flex, ip_flex] = pose.thumb;
    let cmc = [0.22, 0.2, 0.04];
    p[1] = cmc;
    let d0 = [alpha.sin() * lift.cos(), alpha.cos() * lift.cos(), lift.sin()];
    // The thumb bends towards the palm's front and the little finger's side.
    let target = [-std::f64::consts::FRAC_1_SQRT_2, 0.0, std::f64::consts::FRAC_1_SQRT_2];
    let along = crate::geometry::dot(target, d0);
    let b = crate::geometry::sub(target, scale(d0, along));
    let b = scale(b, 1.0 / crate::geometry::norm(b).max(1e-9));
    p[2] = add(cmc, scale(d0, hand.thumb_bones[0]));
    let d1 = add(scale(d0, mcp_flex.cos()), scale(b, mcp_flex.sin()));
    p[3] = add(p[2], scale(d1, hand.thumb_bones[1]));
    let d2 = add(scale(d0, (mcp_flex + ip_flex).cos()), scale(b, (mcp_flex + ip_flex).sin()));
    p[4] = add(p[3], scale(d2, hand.thumb_bones[2]));
    if hand.left {
        for q in &mut p {
            q[0] = -q[0];
        }
    }
    p
}

/// Projects a pose into MediaPipe's coordinates, with jitter.
fn project(g: &mut Gen, hand: &Hand, pose: &Pose, noise: f64, depth_scale: f64) -> [Landmark; LANDMARKS] {
    let bones = skeleton(hand, pose);
    let camera = bones.map(|q| turn(q, pose.turn));
    // Place the palm's centre (wrist and knuckles' mean) where the pose says.
    let ids = [0, 5, 9, 13, 17];
    let centre = scale(ids.iter().fold([0.0; 3], |a, &i| add(a, camera[i])), 0.2);
    let [cx, cy, size] = pose.place;
    camera.map(|q| Landmark {
        x: cx + size * (q[0] - centre[0]) + noise * g.normal(),
        y: cy - size * (q[1] - centre[1]) + noise * g.normal(),
        z: -size * (q[2] - camera[0][2]) * depth_scale + 2.0 * noise * g.normal(),
    })
}

/// The pose's world landmarks: metres from the palm's centre, axes as the image's (x right,
/// y down, z away from the camera), jittered like the image landmarks relative to the hand.
fn world(g: &mut Gen, hand: &Hand, pose: &Pose, noise: f64) -> [Landmark; LANDMARKS] {
    let camera = skeleton(hand, pose).map(|q| turn(q, pose.turn));
    let ids = [0, 5, 9, 13, 17];
    let centre = scale(ids.iter().fold([0.0; 3], |a, &i| add(a, camera[i])), 0.2);
    let sigma = noise / pose.place[2] * PALM_M;
    camera.map(|q| Landmark {
        x: PALM_M * (q[0] - centre[0]) + sigma * g.normal(),
        y: -PALM_M * (q[1] - centre[1]) + sigma * g.normal(),
        z: -PALM_M * (q[2] - centre[2]) + 2.0 * sigma * g.normal(),
    })
}

/// An adult palm's length, wrist to middle knuckle (m).
const PALM_M: f64 = 0.09;

/// Generates `config.sequences` labelled sequences.
pub fn generate(config: &SynthConfig) -> Vec<Sequence> {
    let mut g = Gen { rng: ChaCha8Rng::seed_from_u64(config.seed) };
    (0..config.sequences).map(|_| sequence(&mut g, config)).collect()
}

/// A stretch to play: from one pose to another over its duration, with a motion on top.
struct Stretch {
    gesture: Gesture,
    from: Pose,
    to: Pose,
    /// When the interpolation from `from` to `to` is done (share of the stretch, 0..1).
    settle: f64,
    duration_s: f64,
    /// Side-to-side swing: amplitude (palm lengths), frequency (Hz), roll swing (rad).
    wave: Option<[f64; 3]>,
}

fn sequence(g: &mut Gen, config: &SynthConfig) -> Sequence {
    let hand = g.hand();
    let mut stretches = Vec::new();
    let mut current = g.pose(&hand, Gesture::None);
    let idle = |g: &mut Gen, stretches: &mut Vec<Stretch>, current: &mut Pose| {
        // No-gesture motion: one to three moves of a relaxed hand to new places and angles.
        for _ in 0..1 + g.rng.random_range(0..3) {
            let to = g.pose(&hand, Gesture::None);
            let wave = g.chance(0.25).then(|| [g.uniform(0.3, 0.6), g.uniform(1.0, 2.5), deg(g.uniform(0.0, 15.0))]);
            stretches.push(Stretch {
                gesture: Gesture::None,
                from: *current,
                to,
                settle: 1.0,
                duration_s: g.uniform(0.8, 2.0),
                wave,
            });
            *current = to;
        }
    };
    idle(g, &mut stretches, &mut current);
    for _ in 0..config.gestures_per_sequence {
        let gesture = Gesture::COMMANDS[g.rng.random_range(0..Gesture::COMMANDS.len())];
        let mut target = g.pose(&hand, gesture);
        // Keep the hand roughly where it was and the same size over the whole sequence.
        target.place[2] = current.place[2] * g.uniform(0.85, 1.15);
        // The transition into it (no gesture yet), then the hold.
        stretches.push(Stretch {
            gesture: Gesture::None,
            from: current,
            to: target,
            settle: 1.0,
            duration_s: g.uniform(0.3, 0.6),
            wave: None,
        });
        let mut held = target;
        // A held hand drifts a little and turns a little (under 0.3 palm lengths per second).
        let duration_s = if gesture == Gesture::Wave { g.uniform(1.5, 3.0) } else { g.uniform(1.0, 2.5) };
        held.place[0] += target.place[2] * g.around(0.0, 0.25) * duration_s;
        held.place[1] += target.place[2] * g.around(0.0, 0.25) * duration_s;
        held.turn[0] += deg(g.around(0.0, 5.0));
        held.turn[1] += deg(g.around(0.0, 5.0));
        let wave =
            (gesture == Gesture::Wave).then(|| [g.uniform(0.35, 0.7), g.uniform(1.5, 3.0), deg(g.uniform(10.0, 25.0))]);
        stretches.push(Stretch { gesture, from: target, to: held, settle: 1.0, duration_s, wave });
        current = held;
        // Back to idle through a transition.
        let relaxed = g.pose(&hand, Gesture::None);
        stretches.push(Stretch {
            gesture: Gesture::None,
            from: current,
            to: relaxed,
            settle: 1.0,
            duration_s: g.uniform(0.3, 0.6),
            wave: None,
        });
        current = relaxed;
        idle(g, &mut stretches, &mut current);
    }
    play(g, &hand, config, &stretches)
}

fn play(g: &mut Gen, hand: &Hand, config: &SynthConfig, stretches: &[Stretch]) -> Sequence {
    let dt = 1.0 / config.fps;
    let mut frames = Vec::new();
    let mut segments: Vec<Segment> = Vec::new();
    let mut frame_index = 0usize;
    let mut stretch_start = 0.0;
    let mut burst = 0usize;
    for s in stretches {
        let end = stretch_start + s.duration_s;
        let first = frame_index as f64 * dt;
        while (frame_index as f64 * dt) < end {
            let t = frame_index as f64 * dt;
            frame_index += 1;
            let k = ((t - stretch_start) / s.duration_s / s.settle).clamp(0.0, 1.0);
            // Smoothstep: hands accelerate and slow down.
            let k = k * k * (3.0 - 2.0 * k);
            let mut pose = s.from.lerp(&s.to, k);
            if let Some([amplitude, hz, roll]) = s.wave {
                let phase = 2.0 * PI * hz * (t - stretch_start);
                pose.place[0] += amplitude * pose.place[2] * phase.sin();
                pose.turn[0] += roll * phase.sin();
            }
            // Tremor: a degree or two on every joint.
            for f in 0..4 {
                for j in 0..3 {
                    pose.flex[f][j] += deg(1.5) * g.normal();
                }
            }
            let lost = if burst > 0 {
                burst -= 1;
                true
            } else if g.chance(config.drop_rate) {
                if g.chance(0.15) {
                    burst = g.rng.random_range(1..4);
                }
                true
            } else {
                false
            };
            let hand_frame = if lost {
                None
            } else {
                let points = project(g, hand, &pose, config.noise, config.depth_scale);
                let side = if hand.left { Handedness::Left } else { Handedness::Right };
                // Finite by construction; a failure would be a generator bug, dropped as a lost frame.
                let frame = HandFrame::new(t, &points, Some(side)).ok();
                if config.world_landmarks {
                    let world = world(g, hand, &pose, config.noise);
                    frame.and_then(|f| f.with_world(&world).ok())
                } else {
                    frame
                }
            };
            frames.push(SynthFrame { t, hand: hand_frame, truth: s.gesture });
        }
        let last = frame_index as f64 * dt;
        if last > first {
            match segments.last_mut() {
                Some(previous) if previous.gesture == s.gesture => previous.end_s = last,
                _ => segments.push(Segment { gesture: s.gesture, start_s: first, end_s: last }),
            }
        }
        stretch_start = end;
    }
    Sequence { frames, segments }
}

/// A single noiseless frame of a held gesture, for examples and tests: `roll_deg` turns it in the
/// image plane, `pitch_deg` and `yaw_deg` out of it, `size` is the palm's length in image units,
/// `left` mirrors it. Fails only for non-finite inputs.
pub fn pose_frame(
    gesture: Gesture,
    [roll_deg, pitch_deg, yaw_deg]: [f64; 3],
    size: f64,
    left: bool,
    t_s: f64,
) -> Result<HandFrame, GestureError> {
    let mut g = Gen { rng: ChaCha8Rng::seed_from_u64(0) };
    let mut hand = g.hand();
    hand.left = left;
    hand.bones = [[0.43, 0.26, 0.2], [0.48, 0.3, 0.21], [0.45, 0.28, 0.2], [0.35, 0.21, 0.18]];
    hand.knuckles = [[0.33, 0.93], [0.08, 0.98], [-0.15, 0.93], [-0.36, 0.83]];
    let mut pose = g.pose(&hand, gesture);
    // The template's centre values, not a random sample.
    let open = [4.0, 4.0, 2.0].map(deg);
    let fist = FIST.map(deg);
    let half = FIST.map(|a| deg(a * 0.45));
    pose.flex = match gesture {
        Gesture::OpenPalm | Gesture::Wave => [open; 4],
        Gesture::Fist | Gesture::ThumbsUp => [fist; 4],
        Gesture::Point => [open, fist, fist, fist],
        Gesture::None => [half; 4],
    };
    pose.thumb = match gesture {
        Gesture::OpenPalm | Gesture::Wave => [45.0, 15.0, 5.0, 5.0],
        Gesture::Fist | Gesture::Point => [12.0, 45.0, 35.0, 45.0],
        Gesture::ThumbsUp => [5.0, 8.0, 5.0, 4.0],
        Gesture::None => [30.0, 28.0, 18.0, 22.0],
    }
    .map(deg);
    pose.splay = [8.0, 1.0, -6.0, -14.0].map(deg);
    let base = if gesture == Gesture::ThumbsUp { 90.0 } else { 0.0 };
    pose.turn = [roll_deg, pitch_deg, yaw_deg, base].map(deg);
    pose.place = [0.5, 0.5, size];
    let points = project(&mut g, &hand, &pose, 0.0, 1.0);
    let side = if left { Handedness::Left } else { Handedness::Right };
    HandFrame::new(t_s, &points, Some(side))
}
