//! Exact planar geometry in f64: vectors, shapes, ray casts and distances — the one 2-D vector
//! type of the workspace (the simulator, the task layer and swarms all use [`Vec2`]).
//!
//! Everything here is closed-form: a ray against a segment is one 2×2 solve, against a circle
//! one numerically stable quadratic, so LiDAR ranges in hand-built worlds match analytic
//! distances to rounding error.

use crate::geometry::Pose2;
use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul, Neg, Sub};

/// A point or vector in the plane (m).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vec2 {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
}

impl Vec2 {
    /// A vector from its components (m).
    #[inline]
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// The unit vector at angle `theta` (rad) from +x.
    pub fn from_angle(theta: f64) -> Self {
        let (s, c) = theta.sin_cos();
        Self { x: c, y: s }
    }

    /// Dot product.
    #[inline]
    pub fn dot(self, o: Vec2) -> f64 {
        self.x * o.x + self.y * o.y
    }

    /// z component of the 3-D cross product (positive when `o` is counter-clockwise of `self`).
    #[inline]
    pub fn cross(self, o: Vec2) -> f64 {
        self.x * o.y - self.y * o.x
    }

    /// Euclidean length.
    pub fn length(self) -> f64 {
        self.x.hypot(self.y)
    }

    /// Squared length.
    #[inline]
    pub fn length_squared(self) -> f64 {
        self.dot(self)
    }

    /// Distance to another point (m).
    pub fn distance(self, o: Vec2) -> f64 {
        (self - o).length()
    }

    /// The vector rotated by `theta` (rad) counter-clockwise.
    pub fn rotated(self, theta: f64) -> Vec2 {
        let (s, c) = theta.sin_cos();
        Vec2::new(c * self.x - s * self.y, s * self.x + c * self.y)
    }

    /// The point given in `pose`'s frame, expressed in the parent frame.
    pub fn transformed(self, pose: &Pose2) -> Vec2 {
        let (x, y) = pose.transform_point(self.x, self.y);
        Vec2::new(x, y)
    }

    /// The 2×2 determinant `[self o]` (the same number as [`Vec2::cross`], under the name the
    /// ORCA paper uses).
    #[inline]
    pub fn det(self, o: Vec2) -> f64 {
        self.x * o.y - self.y * o.x
    }

    /// Squared length (as [`Vec2::length_squared`]).
    #[inline]
    pub fn norm_sq(self) -> f64 {
        self.x * self.x + self.y * self.y
    }

    /// Length as `√(x² + y²)`: cheaper than [`Vec2::length`]'s overflow-safe `hypot` and what
    /// the swarm's inner loops (and RVO2) compute; the two may differ in the last bit.
    #[inline]
    pub fn norm(self) -> f64 {
        self.norm_sq().sqrt()
    }

    /// Unit vector in the same direction (the zero vector stays zero), by [`Vec2::norm`].
    #[inline]
    pub fn normalized(self) -> Vec2 {
        let n = self.norm();
        if n > 0.0 { Vec2::new(self.x / n, self.y / n) } else { self }
    }

    /// Rotated by +90°.
    #[inline]
    pub fn perp(self) -> Vec2 {
        Vec2::new(-self.y, self.x)
    }
}

impl Mul<Vec2> for f64 {
    type Output = Vec2;
    #[inline]
    fn mul(self, v: Vec2) -> Vec2 {
        Vec2::new(self * v.x, self * v.y)
    }
}

impl Add for Vec2 {
    type Output = Vec2;
    #[inline]
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}

impl Sub for Vec2 {
    type Output = Vec2;
    #[inline]
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}

impl Mul<f64> for Vec2 {
    type Output = Vec2;
    #[inline]
    fn mul(self, s: f64) -> Vec2 {
        Vec2::new(self.x * s, self.y * s)
    }
}

impl Neg for Vec2 {
    type Output = Vec2;
    #[inline]
    fn neg(self) -> Vec2 {
        Vec2::new(-self.x, -self.y)
    }
}

/// An axis-aligned bounding box (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower-left corner.
    pub min: Vec2,
    /// Upper-right corner.
    pub max: Vec2,
}

impl Aabb {
    /// The empty box (grows from nothing under [`Aabb::union`]).
    pub const EMPTY: Aabb =
        Aabb { min: Vec2::new(f64::INFINITY, f64::INFINITY), max: Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY) };

    /// The smallest box holding both.
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb {
            min: Vec2::new(self.min.x.min(o.min.x), self.min.y.min(o.min.y)),
            max: Vec2::new(self.max.x.max(o.max.x), self.max.y.max(o.max.y)),
        }
    }

    /// Whether two boxes overlap (touching counts).
    pub fn overlaps(&self, o: &Aabb) -> bool {
        self.min.x <= o.max.x && o.min.x <= self.max.x && self.min.y <= o.max.y && o.min.y <= self.max.y
    }

    /// The box around a disc.
    pub fn around_disc(center: Vec2, radius: f64) -> Aabb {
        Aabb {
            min: Vec2::new(center.x - radius, center.y - radius),
            max: Vec2::new(center.x + radius, center.y + radius),
        }
    }

    /// Centre of the box.
    pub fn center(&self) -> Vec2 {
        (self.min + self.max) * 0.5
    }
}

/// One collision and ray-cast primitive: everything in a world is built from these.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Primitive {
    /// A line segment (walls, polygon and box edges).
    Segment {
        /// First end (m).
        a: Vec2,
        /// Second end (m).
        b: Vec2,
    },
    /// A disc (circular obstacles and objects, robots).
    Circle {
        /// Centre (m).
        center: Vec2,
        /// Radius (m).
        radius: f64,
    },
}

impl Primitive {
    /// Bounding box.
    pub fn aabb(&self) -> Aabb {
        match *self {
            Primitive::Segment { a, b } => {
                Aabb { min: Vec2::new(a.x.min(b.x), a.y.min(b.y)), max: Vec2::new(a.x.max(b.x), a.y.max(b.y)) }
            }
            Primitive::Circle { center, radius } => Aabb::around_disc(center, radius),
        }
    }

    /// Distance along the ray `origin + t·dir` (`dir` unit length) to the first hit with
    /// `0 ≤ t ≤ t_max`, if any.
    #[inline]
    pub fn ray_cast(&self, origin: Vec2, dir: Vec2, t_max: f64) -> Option<f64> {
        match *self {
            Primitive::Segment { a, b } => ray_segment(origin, dir, a, b, t_max),
            Primitive::Circle { center, radius } => ray_circle(origin, dir, center, radius, t_max),
        }
    }

    /// Shortest distance from `p` to the primitive (0 inside a disc).
    pub fn distance_to(&self, p: Vec2) -> f64 {
        match *self {
            Primitive::Segment { a, b } => point_segment_distance(p, a, b),
            Primitive::Circle { center, radius } => (p.distance(center) - radius).max(0.0),
        }
    }
}

/// Ray against segment `a`–`b`: solves `origin + t·dir = a + s·(b − a)` by Cramer's rule.
#[inline]
pub fn ray_segment(origin: Vec2, dir: Vec2, a: Vec2, b: Vec2, t_max: f64) -> Option<f64> {
    let e = b - a;
    let denom = dir.cross(e);
    // A ray parallel to the segment grazes it: the segment's ends are hit by the segments that
    // meet it, so skipping the degenerate case loses nothing in closed shapes.
    if denom == 0.0 {
        return None;
    }
    let ao = a - origin;
    let t = ao.cross(e) / denom;
    let s = ao.cross(dir) / denom;
    (t >= 0.0 && t <= t_max && (0.0..=1.0).contains(&s)).then_some(t)
}

/// Ray against a circle: the smaller root of `|origin + t·dir − center|² = r²`, computed as
/// `c / (−b + √disc)` so a far origin does not cancel digits.
#[inline]
pub fn ray_circle(origin: Vec2, dir: Vec2, center: Vec2, radius: f64, t_max: f64) -> Option<f64> {
    let f = origin - center;
    let b = f.dot(dir);
    let c = f.length_squared() - radius * radius;
    if c > 0.0 && b > 0.0 {
        return None; // outside and moving away
    }
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    let t = if c > 0.0 { c / (-b + sq) } else { -b + sq }; // inside: the exit point
    (t >= 0.0 && t <= t_max).then_some(t)
}

/// Shortest distance from `p` to segment `a`–`b` (m).
pub fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let e = b - a;
    let len2 = e.length_squared();
    let s = if len2 > 0.0 { ((p - a).dot(e) / len2).clamp(0.0, 1.0) } else { 0.0 };
    p.distance(a + e * s)
}

/// A shape in its own frame, placed in the world by a pose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// A disc of the given radius (m) centred on the pose.
    Circle {
        /// Radius (m).
        radius: f64,
    },
    /// A rectangle `width × height` (m) centred on the pose, `width` along the pose's x axis.
    Box {
        /// Extent along the local x axis (m).
        width: f64,
        /// Extent along the local y axis (m).
        height: f64,
    },
    /// A simple polygon, vertices in the local frame (m), either winding.
    Polygon {
        /// Vertices.
        points: Vec<Vec2>,
    },
}

impl Shape {
    /// Vertices of a box or polygon in the world (empty for a circle).
    pub fn vertices(&self, pose: &Pose2) -> Vec<Vec2> {
        match self {
            Shape::Circle { .. } => Vec::new(),
            Shape::Box { width, height } => {
                let (hx, hy) = (width / 2.0, height / 2.0);
                [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
                    .iter()
                    .map(|&(x, y)| Vec2::new(x, y).transformed(pose))
                    .collect()
            }
            Shape::Polygon { points } => points.iter().map(|p| p.transformed(pose)).collect(),
        }
    }

    /// The primitives that make up the shape's boundary at `pose`.
    pub fn primitives(&self, pose: &Pose2) -> Vec<Primitive> {
        match self {
            Shape::Circle { radius } => vec![Primitive::Circle { center: Vec2::new(pose.x, pose.y), radius: *radius }],
            _ => {
                let v = self.vertices(pose);
                (0..v.len()).map(|i| Primitive::Segment { a: v[i], b: v[(i + 1) % v.len()] }).collect()
            }
        }
    }

    /// Whether the world point `p` lies inside the shape placed at `pose` (boundary included).
    pub fn contains(&self, pose: &Pose2, p: Vec2) -> bool {
        let local = {
            let (x, y) = pose.inverse().transform_point(p.x, p.y);
            Vec2::new(x, y)
        };
        match self {
            Shape::Circle { radius } => local.length() <= *radius,
            Shape::Box { width, height } => local.x.abs() <= width / 2.0 && local.y.abs() <= height / 2.0,
            Shape::Polygon { points } => point_in_polygon(local, points),
        }
    }

    /// Width a parallel gripper must open to close on the shape: the diameter of a disc, the
    /// shorter side of a box, the minimum width of a polygon over its edge directions (m).
    pub fn grasp_width(&self) -> f64 {
        match self {
            Shape::Circle { radius } => 2.0 * radius,
            Shape::Box { width, height } => width.min(*height),
            Shape::Polygon { points } => {
                let n = points.len();
                let mut best = f64::INFINITY;
                // The minimum width of a convex hull is attained across one of its edges; for a
                // non-convex polygon the same bound is still what a gripper would see.
                for i in 0..n {
                    let e = points[(i + 1) % n] - points[i];
                    let len = e.length();
                    if len == 0.0 {
                        continue;
                    }
                    let normal = Vec2::new(-e.y / len, e.x / len);
                    let (lo, hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                        let d = p.dot(normal);
                        (lo.min(d), hi.max(d))
                    });
                    best = best.min(hi - lo);
                }
                best
            }
        }
    }

    /// Radius of the smallest disc about the local origin that holds the shape (m).
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Shape::Circle { radius } => *radius,
            Shape::Box { width, height } => width.hypot(*height) / 2.0,
            Shape::Polygon { points } => points.iter().map(|p| p.length()).fold(0.0, f64::max),
        }
    }

    /// Shortest distance from world point `p` to the shape's boundary or interior (0 inside).
    pub fn distance_to(&self, pose: &Pose2, p: Vec2) -> f64 {
        if self.contains(pose, p) {
            return 0.0;
        }
        self.primitives(pose).iter().map(|q| q.distance_to(p)).fold(f64::INFINITY, f64::min)
    }
}

/// Even–odd point-in-polygon test.
pub fn point_in_polygon(p: Vec2, points: &[Vec2]) -> bool {
    let n = points.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (points[i], points[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_hits_wall_and_circle_exactly() {
        let o = Vec2::new(0.0, 0.0);
        let t = ray_segment(o, Vec2::new(1.0, 0.0), Vec2::new(2.0, -1.0), Vec2::new(2.0, 1.0), 10.0);
        assert_eq!(t, Some(2.0));
        let t = ray_circle(o, Vec2::new(0.0, 1.0), Vec2::new(0.0, 3.0), 0.5, 10.0);
        assert_eq!(t, Some(2.5));
        assert_eq!(ray_circle(o, Vec2::new(0.0, -1.0), Vec2::new(0.0, 3.0), 0.5, 10.0), None);
    }

    #[test]
    fn grasp_width_of_shapes() {
        assert_eq!(Shape::Circle { radius: 0.02 }.grasp_width(), 0.04);
        assert_eq!(Shape::Box { width: 0.05, height: 0.03 }.grasp_width(), 0.03);
        let tri = Shape::Polygon { points: vec![Vec2::new(0.0, 0.0), Vec2::new(0.1, 0.0), Vec2::new(0.0, 0.1)] };
        assert!((tri.grasp_width() - 0.1 / 2f64.sqrt()).abs() < 1e-12);
    }
}
