//! Collision model of a serial arm: its links as capsules along the chain's frames, checked
//! against axis-aligned boxes and against each other.

use nalgebra::{Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::chain::{Chain, JointKind};
use crate::error::KinError;

/// An axis-aligned box obstacle in the chain's base frame (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Aabb {
    /// Lowest corner (m).
    pub min: [f64; 3],
    /// Highest corner (m).
    pub max: [f64; 3],
}

impl Aabb {
    /// A box from its lowest and highest corners; every edge must be finite and `min < max`.
    pub fn new(min: [f64; 3], max: [f64; 3]) -> Result<Aabb, KinError> {
        for axis in 0..3 {
            if !(min[axis].is_finite() && max[axis].is_finite() && min[axis] < max[axis]) {
                return Err(KinError::InvalidParameter {
                    name: format!("box axis {axis} [{}, {}] (m)", min[axis], max[axis]),
                    value: min[axis],
                    reason: "needs finite min < max",
                });
            }
        }
        Ok(Aabb { min, max })
    }

    /// The box grown by `margin_m` on every side.
    pub fn inflated(&self, margin_m: f64) -> Aabb {
        Aabb { min: self.min.map(|v| v - margin_m), max: self.max.map(|v| v + margin_m) }
    }

    /// Distance (m) from a point to the box; 0 inside.
    pub fn distance_to_point(&self, p: &Point3<f64>) -> f64 {
        let mut sq = 0.0;
        for axis in 0..3 {
            let d = (self.min[axis] - p[axis]).max(0.0).max(p[axis] - self.max[axis]);
            sq += d * d;
        }
        sq.sqrt()
    }

    /// Whether segment `a`–`b` meets the (closed) box: slab clipping.
    pub fn intersects_segment(&self, a: &Point3<f64>, b: &Point3<f64>) -> bool {
        let d = b - a;
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        for axis in 0..3 {
            if d[axis] == 0.0 {
                if a[axis] < self.min[axis] || a[axis] > self.max[axis] {
                    return false;
                }
                continue;
            }
            let inv = 1.0 / d[axis];
            let (mut near, mut far) = ((self.min[axis] - a[axis]) * inv, (self.max[axis] - a[axis]) * inv);
            if near > far {
                std::mem::swap(&mut near, &mut far);
            }
            t0 = t0.max(near);
            t1 = t1.min(far);
            if t0 > t1 {
                return false;
            }
        }
        true
    }

    /// Exact distance (m) from segment `a`–`b` to the box; 0 when they meet.
    ///
    /// Disjoint convex shapes are closest either at an endpoint of the segment (against a face)
    /// or between the segment and one of the box's twelve edges, so those cases are all there is.
    pub fn distance_to_segment(&self, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
        if self.intersects_segment(a, b) {
            return 0.0;
        }
        let mut best = self.distance_to_point(a).min(self.distance_to_point(b));
        let corner = |bits: usize| {
            Point3::new(
                if bits & 1 == 0 { self.min[0] } else { self.max[0] },
                if bits & 2 == 0 { self.min[1] } else { self.max[1] },
                if bits & 4 == 0 { self.min[2] } else { self.max[2] },
            )
        };
        for from in 0..8usize {
            for flip in [1usize, 2, 4] {
                if from & flip == 0 {
                    best = best.min(segment_distance(a, b, &corner(from), &corner(from | flip)));
                }
            }
        }
        best
    }

    /// Whether a capsule (segment `a`–`b` thickened by `radius_m`) touches the box.
    pub fn touches_capsule(&self, a: &Point3<f64>, b: &Point3<f64>, radius_m: f64) -> bool {
        // The capsule lies inside the segment swept by a cube of half-side r, so missing the box
        // grown by r settles most queries with one slab test; hitting the box itself, another.
        if !self.inflated(radius_m).intersects_segment(a, b) {
            return false;
        }
        self.intersects_segment(a, b) || self.distance_to_segment(a, b) <= radius_m
    }
}

/// Distance (m) between segments `p1`–`q1` and `p2`–`q2` (Ericson, *Real-Time Collision
/// Detection*, §5.1.9), robust to zero-length and parallel segments.
pub fn segment_distance(p1: &Point3<f64>, q1: &Point3<f64>, p2: &Point3<f64>, q2: &Point3<f64>) -> f64 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    const EPS: f64 = 1e-18;
    let (s, t) = if a <= EPS && e <= EPS {
        (0.0, 0.0)
    } else if a <= EPS {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > EPS * a * e { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    let c1 = p1 + d1 * s;
    let c2 = p2 + d2 * t;
    (c1 - c2).norm()
}

/// A segment's two endpoints (m).
pub type Segment = (Point3<f64>, Point3<f64>);

/// One link capsule: the segment between the origins of two consecutive frames of the chain.
#[derive(Debug, Clone, Serialize)]
pub struct ArmCapsule {
    /// Link whose frame origin starts the segment.
    pub from_link: String,
    /// Link whose frame origin ends it.
    pub to_link: String,
    /// Index of the start frame in [`Chain::link_names`] order (the end frame is the next one).
    pub frame: usize,
    /// Radius (m), without the motion margin.
    pub radius_m: f64,
    /// Segment length (m).
    pub length_m: f64,
    /// Whether no joint moves it (it is fixed to the base), so obstacles are not checked against
    /// it: the base stands where it is mounted.
    pub fixed_to_base: bool,
}

/// Which two capsules are never checked against each other, and why.
#[derive(Debug, Clone, Serialize)]
pub struct DisabledPair {
    /// First capsule (index into [`ArmCollisionModel::capsules`]).
    pub a: usize,
    /// Second capsule.
    pub b: usize,
    /// `adjacent` (they share a frame, so they always touch at the joint) or `always` (they
    /// touched in every one of the sampled configurations: a structural contact such as a UR
    /// wrist's two short links, which a real arm's geometry makes impossible to avoid).
    pub reason: &'static str,
}

/// What touched first at a configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum Contact {
    /// Capsule `capsule` touches obstacle box `obstacle`.
    Obstacle {
        /// Capsule index.
        capsule: usize,
        /// Obstacle index.
        obstacle: usize,
    },
    /// Capsules `a` and `b` touch each other.
    SelfCollision {
        /// First capsule index.
        a: usize,
        /// Second capsule index.
        b: usize,
    },
}

/// Random configurations sampled to find capsule pairs that always touch.
const ALWAYS_SAMPLES: usize = 256;

/// A chain's links as capsules, a set of box obstacles, and the self-collision pairs to check.
///
/// Each capsule runs between the origins of two consecutive frames of [`Chain::fk_links`] that
/// are apart (zero-length links get none). Every radius is padded by `margin_m` when checked, which
/// is how [`ArmCollisionModel::motion_margin`] turns a discrete motion check into a guarantee.
#[derive(Debug, Clone)]
pub struct ArmCollisionModel {
    chain: Chain,
    capsules: Vec<ArmCapsule>,
    obstacles: Vec<Aabb>,
    margin_m: f64,
    checked_pairs: Vec<(usize, usize)>,
    disabled_pairs: Vec<DisabledPair>,
}

impl ArmCollisionModel {
    /// The capsules a chain yields, as (from link, to link), in order: the length `radii_m` of
    /// [`ArmCollisionModel::new`] must have when it is not a single value.
    pub fn capsule_links(chain: &Chain) -> Vec<(String, String)> {
        capsule_frames(chain)
            .into_iter()
            .map(|(frame, _)| {
                let names = chain.link_names();
                (names[frame].to_string(), names[frame + 1].to_string())
            })
            .collect()
    }

    /// Builds the model: `radii_m` holds one radius for every capsule or a single one for all
    /// (m, finite, > 0); `margin_m` (≥ 0) pads every radius. Self-collision pairs that share a
    /// frame, or that touch in each of 256 seeded random configurations, are disabled.
    pub fn new(chain: &Chain, radii_m: &[f64], obstacles: &[Aabb], margin_m: f64) -> Result<Self, KinError> {
        let frames = capsule_frames(chain);
        if radii_m.len() != 1 && radii_m.len() != frames.len() {
            return Err(KinError::InvalidParameter {
                name: format!("capsule radii ({} given, the chain has {} capsules)", radii_m.len(), frames.len()),
                value: radii_m.len() as f64,
                reason: "give one radius per capsule or a single radius for all",
            });
        }
        for &r in radii_m {
            if !(r.is_finite() && r > 0.0) {
                return Err(KinError::InvalidParameter {
                    name: "capsule radius (m)".into(),
                    value: r,
                    reason: "must be a finite number > 0",
                });
            }
        }
        if !(margin_m.is_finite() && margin_m >= 0.0) {
            return Err(KinError::InvalidParameter {
                name: "collision margin (m)".into(),
                value: margin_m,
                reason: "must be a finite number >= 0",
            });
        }
        let names = chain.link_names();
        let capsules: Vec<ArmCapsule> = frames
            .iter()
            .enumerate()
            .map(|(i, &(frame, fixed_to_base))| ArmCapsule {
                from_link: names[frame].to_string(),
                to_link: names[frame + 1].to_string(),
                frame,
                radius_m: if radii_m.len() == 1 { radii_m[0] } else { radii_m[i] },
                length_m: chain.joints()[frame].origin.translation.vector.norm(),
                fixed_to_base,
            })
            .collect();
        let mut model = ArmCollisionModel {
            chain: chain.clone(),
            capsules,
            obstacles: obstacles.to_vec(),
            margin_m,
            checked_pairs: Vec::new(),
            disabled_pairs: Vec::new(),
        };
        let n = model.capsules.len();
        let mut candidates = Vec::new();
        for a in 0..n {
            for b in a + 1..n {
                let ca = &model.capsules[a];
                let cb = &model.capsules[b];
                if ca.frame + 1 >= cb.frame {
                    model.disabled_pairs.push(DisabledPair { a, b, reason: "adjacent" });
                } else if !(ca.fixed_to_base && cb.fixed_to_base) {
                    candidates.push((a, b));
                }
            }
        }
        let mut touched = vec![0usize; candidates.len()];
        let mut rng = ChaCha8Rng::seed_from_u64(0xC011);
        for _ in 0..ALWAYS_SAMPLES {
            let q = chain.random_configuration(&mut rng);
            let segments = model.segments_unchecked(&q);
            for (count, &(a, b)) in touched.iter_mut().zip(&candidates) {
                if model.capsules_touch(&segments, a, b) {
                    *count += 1;
                }
            }
        }
        for (&(a, b), &count) in candidates.iter().zip(&touched) {
            if count == ALWAYS_SAMPLES {
                model.disabled_pairs.push(DisabledPair { a, b, reason: "always" });
            } else {
                model.checked_pairs.push((a, b));
            }
        }
        model.disabled_pairs.sort_by_key(|p| (p.a, p.b));
        Ok(model)
    }

    /// Bound `L` (m per rad) on how far any capsule axis point moves per unit of joint-space
    /// (Euclidean) motion: `|Δp| ≤ L·|Δq|₂`.
    ///
    /// A point hanging `R_i` metres (along the chain) beyond rotary joint i moves at most `R_i`
    /// per radian of that joint (1 per metre for prismatic), and Cauchy–Schwarz sums the joints:
    /// `L = √Σ R_i²`. When motions are checked every `h` (joint-space), each swept state is within
    /// `h/2` of a checked one, so a margin of `h·L/2` makes the discrete check a proof.
    pub fn motion_bound_m_per_rad(chain: &Chain) -> f64 {
        let frames = capsule_frames(chain);
        let lengths: Vec<f64> =
            frames.iter().map(|&(f, _)| chain.joints()[f].origin.translation.vector.norm()).collect();
        let mut sum_sq = 0.0;
        for (index, joint) in chain.joints().iter().enumerate() {
            if !joint.kind.is_movable() {
                continue;
            }
            if joint.kind == JointKind::Prismatic {
                sum_sq += 1.0;
                continue;
            }
            // Capsule k spans frames k → k+1 and joint k's axis passes through frame k+1, so
            // every capsule from frame index+1 on hangs beyond this joint; prismatic joints
            // further out can lengthen that reach by up to their largest |limit|.
            let mut reach: f64 = frames.iter().zip(&lengths).filter(|((f, _), _)| *f > index).map(|(_, l)| l).sum();
            for later in &chain.joints()[index + 1..] {
                if later.kind == JointKind::Prismatic {
                    reach += later.limits.lower.abs().max(later.limits.upper.abs());
                }
            }
            sum_sq += reach * reach;
        }
        sum_sq.sqrt()
    }

    /// The margin (m) that makes motions checked every `step_rad` (joint-space Euclidean) safe:
    /// `step_rad · L / 2` with `L` from [`ArmCollisionModel::motion_bound_m_per_rad`].
    pub fn motion_margin(chain: &Chain, step_rad: f64) -> f64 {
        0.5 * step_rad * Self::motion_bound_m_per_rad(chain)
    }

    /// The same model with another margin (m, ≥ 0), keeping the self-collision pairs decided at
    /// construction (so a margin-0 copy verifies exactly what the padded model plans with).
    pub fn with_margin(&self, margin_m: f64) -> Result<Self, KinError> {
        if !(margin_m.is_finite() && margin_m >= 0.0) {
            return Err(KinError::InvalidParameter {
                name: "collision margin (m)".into(),
                value: margin_m,
                reason: "must be a finite number >= 0",
            });
        }
        Ok(ArmCollisionModel { margin_m, ..self.clone() })
    }

    /// The chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The capsules, in chain order.
    pub fn capsules(&self) -> &[ArmCapsule] {
        &self.capsules
    }

    /// The obstacle boxes.
    pub fn obstacles(&self) -> &[Aabb] {
        &self.obstacles
    }

    /// Padding added to every radius (m).
    pub fn margin_m(&self) -> f64 {
        self.margin_m
    }

    /// Capsule pairs checked for self-collision.
    pub fn checked_pairs(&self) -> &[(usize, usize)] {
        &self.checked_pairs
    }

    /// Capsule pairs never checked, with the reason.
    pub fn disabled_pairs(&self) -> &[DisabledPair] {
        &self.disabled_pairs
    }

    /// Capsule segments (start, end) in the base frame at `q`.
    pub fn segments(&self, q: &[f64]) -> Result<Vec<Segment>, KinError> {
        self.chain.check_joints(q)?;
        Ok(self.segments_unchecked(q))
    }

    fn segments_unchecked(&self, q: &[f64]) -> Vec<Segment> {
        let poses = self.chain.fk_links(q).unwrap_or_default();
        let origin = |i: usize| Point3::from(poses.get(i).map_or(Vector3::zeros(), |p| p.translation.vector));
        self.capsules.iter().map(|c| (origin(c.frame), origin(c.frame + 1))).collect()
    }

    fn capsules_touch(&self, segments: &[Segment], a: usize, b: usize) -> bool {
        let reach = self.capsules[a].radius_m + self.capsules[b].radius_m + 2.0 * self.margin_m;
        let (pa, qa) = &segments[a];
        let (pb, qb) = &segments[b];
        segment_distance(pa, qa, pb, qb) <= reach
    }

    /// The first contact at `q` (obstacles first, then self-collision), or `None` when free.
    /// Joint limits are not part of it.
    pub fn first_contact(&self, q: &[f64]) -> Result<Option<Contact>, KinError> {
        self.chain.check_joints(q)?;
        Ok(self.first_contact_unchecked(q))
    }

    fn first_contact_unchecked(&self, q: &[f64]) -> Option<Contact> {
        let segments = self.segments_unchecked(q);
        for (capsule, (c, (a, b))) in self.capsules.iter().zip(&segments).enumerate() {
            if c.fixed_to_base {
                continue;
            }
            let r = c.radius_m + self.margin_m;
            if let Some(obstacle) = self.obstacles.iter().position(|o| o.touches_capsule(a, b, r)) {
                return Some(Contact::Obstacle { capsule, obstacle });
            }
        }
        self.checked_pairs
            .iter()
            .find(|&&(a, b)| self.capsules_touch(&segments, a, b))
            .map(|&(a, b)| Contact::SelfCollision { a, b })
    }

    /// Whether the arm touches an obstacle or itself at `q`; a malformed `q` counts as a collision.
    pub fn in_collision(&self, q: &[f64]) -> bool {
        self.chain.check_joints(q).is_err() || self.first_contact_unchecked(q).is_some()
    }

    /// Within the joint limits and collision-free.
    pub fn is_valid(&self, q: &[f64]) -> bool {
        self.chain.within_limits(q) && !self.in_collision(q)
    }
}

/// (start frame, fixed to base) of every capsule: consecutive frames whose origins are apart.
fn capsule_frames(chain: &Chain) -> Vec<(usize, bool)> {
    let mut out = Vec::new();
    let mut moved = false;
    for (index, joint) in chain.joints().iter().enumerate() {
        // Frame index+1 sits at joint `index`'s origin; for a rotary joint its position depends
        // only on the joints before it (a prismatic joint also moves its own child).
        let moves = moved || joint.kind == JointKind::Prismatic;
        if joint.origin.translation.vector.norm() > 1e-9 {
            out.push((index, !moves));
        }
        moved |= joint.kind.is_movable();
    }
    out
}

#[cfg(test)]
mod unit {
    use super::*;

    #[test]
    fn segment_distance_cases() {
        let p = |x: f64, y: f64, z: f64| Point3::new(x, y, z);
        // Crossing at right angles, 1 apart in z.
        assert!(
            (segment_distance(&p(-1., 0., 0.), &p(1., 0., 0.), &p(0., -1., 1.), &p(0., 1., 1.)) - 1.0).abs() < 1e-15
        );
        // Parallel, overlapping.
        assert!(
            (segment_distance(&p(0., 0., 0.), &p(2., 0., 0.), &p(1., 0.5, 0.), &p(3., 0.5, 0.)) - 0.5).abs() < 1e-15
        );
        // Collinear, apart end to end.
        assert!((segment_distance(&p(0., 0., 0.), &p(1., 0., 0.), &p(3., 0., 0.), &p(4., 0., 0.)) - 2.0).abs() < 1e-15);
        // Points.
        assert!((segment_distance(&p(0., 0., 0.), &p(0., 0., 0.), &p(3., 4., 0.), &p(3., 4., 0.)) - 5.0).abs() < 1e-15);
    }
}
