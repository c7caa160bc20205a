//! A bounding-volume hierarchy over segments and discs, for ray casts and overlap queries.
//!
//! Hand-written rather than parry's because it is faster on the LiDAR workload at the same
//! exactness. parry2d is f32, but parry2d-f64 is not: the `bvh_vs_parry` example casts the same
//! 100,000 rays (free-space origins, uniform directions, 3.5 m range) through this tree and
//! through a parry2d-f64 0.25 `Compound` of `Segment`s and `Ball`s built from the benchmark
//! world's 344 static primitives. Every ray agrees (85,472 hits, largest difference 9.4e-12 m),
//! and parry takes 1.33–1.50× as long per ray (397–443 ns against 264–334 ns, three runs on a
//! shared 2-core machine). parry builds its tree faster (53–67 µs against 136–161 µs), but the
//! static tree is built once per world and cast through hundreds of thousands of times. The
//! tree here is a flat binary BVH in one array (SAH splits, leaves of two, typed primitive
//! tests without dynamic dispatch, a fixed stack and no allocation per ray).

use crate::geometry::{Aabb, Primitive, Vec2};

/// Who a primitive belongs to, packed as `kind << 24 | index` so hits carry their owner cheaply.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub struct Owner(pub u32);

impl Owner {
    /// The world's boundary walls.
    pub const WALL: u32 = 0;
    /// A static obstacle from the scenario.
    pub const OBSTACLE: u32 = 1;
    /// An occupied cell region of the static map.
    pub const MAP: u32 = 2;
    /// A movable object.
    pub const OBJECT: u32 = 3;
    /// A robot.
    pub const ROBOT: u32 = 4;

    /// An owner of `kind` (one of the constants) with index `index`.
    pub const fn new(kind: u32, index: usize) -> Owner {
        Owner((kind << 24) | (index as u32 & 0x00ff_ffff))
    }

    /// The owner's kind.
    pub const fn kind(self) -> u32 {
        self.0 >> 24
    }

    /// The owner's index among its kind.
    pub const fn index(self) -> usize {
        (self.0 & 0x00ff_ffff) as usize
    }
}

#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    /// Leaf: first primitive; inner: index of the left child (the right one follows it).
    first: u32,
    /// Number of primitives in a leaf; 0 for an inner node.
    count: u32,
}

/// A static BVH. Build once per world (or once per step for moving things); query many times.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    primitives: Vec<Primitive>,
    owners: Vec<Owner>,
}

/// The nearest hit of a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHit {
    /// Distance along the ray (m).
    pub distance_m: f64,
    /// What was hit.
    pub owner: Owner,
}

const LEAF_SIZE: usize = 2;
/// Boxes grow by this much so rays that run exactly along an axis-aligned wall still enter the
/// wall's zero-width box; the primitive test that follows is exact.
const PAD: f64 = 1e-9;

impl Bvh {
    /// Builds the tree over `items` (primitive, owner).
    pub fn build(items: Vec<(Primitive, Owner)>) -> Bvh {
        let mut bvh = Bvh::default();
        if items.is_empty() {
            return bvh;
        }
        let mut items: Vec<(Primitive, Owner, Aabb, Vec2)> = items
            .into_iter()
            .map(|(p, o)| {
                let mut b = p.aabb();
                b.min = b.min - Vec2::new(PAD, PAD);
                b.max = b.max + Vec2::new(PAD, PAD);
                (p, o, b, b.center())
            })
            .collect();
        bvh.nodes.reserve(2 * items.len() / LEAF_SIZE + 1);
        bvh.nodes.push(Node { bounds: Aabb::EMPTY, first: 0, count: 0 });
        let len = items.len();
        bvh.subdivide(0, &mut items, 0, len);
        bvh.primitives = items.iter().map(|i| i.0).collect();
        bvh.owners = items.iter().map(|i| i.1).collect();
        bvh
    }

    fn subdivide(&mut self, node: usize, items: &mut [(Primitive, Owner, Aabb, Vec2)], start: usize, end: usize) {
        let slice = &mut items[start..end];
        let bounds = slice.iter().fold(Aabb::EMPTY, |b, i| b.union(i.2));
        self.nodes[node].bounds = bounds;
        if slice.len() <= LEAF_SIZE {
            self.nodes[node].first = start as u32;
            self.nodes[node].count = slice.len() as u32;
            return;
        }
        let centroids = slice.iter().fold(Aabb::EMPTY, |b, i| b.union(Aabb { min: i.3, max: i.3 }));
        let mid = sah_split(slice, &centroids);
        let left = self.nodes.len();
        self.nodes.push(Node { bounds: Aabb::EMPTY, first: 0, count: 0 });
        self.nodes.push(Node { bounds: Aabb::EMPTY, first: 0, count: 0 });
        self.nodes[node].first = left as u32;
        self.subdivide(left, items, start, start + mid);
        self.subdivide(left + 1, items, start + mid, end);
    }

    /// Number of primitives.
    pub fn len(&self) -> usize {
        self.primitives.len()
    }

    /// Whether the tree holds nothing.
    pub fn is_empty(&self) -> bool {
        self.primitives.is_empty()
    }

    /// The primitives with their owners, in tree order.
    pub fn items(&self) -> impl Iterator<Item = (&Primitive, Owner)> {
        self.primitives.iter().zip(self.owners.iter().copied())
    }

    /// The nearest hit of the ray `origin + t·dir` (`dir` unit length) with `t ≤ t_max`,
    /// ignoring primitives owned by `ignore`.
    pub fn cast_ray(&self, origin: Vec2, dir: Vec2, t_max: f64, ignore: Option<Owner>) -> Option<RayHit> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv = Vec2::new(1.0 / dir.x, 1.0 / dir.y);
        let mut best = t_max;
        let mut hit = None;
        // Far children wait on the stack with their entry distance, so a pop can be rejected
        // without testing the box again.
        let mut stack = [(0u32, 0f64); 64];
        let mut top = 0usize;
        let mut node = 0usize;
        slab(&self.nodes[0].bounds, origin, inv, best)?;
        loop {
            let n = self.nodes[node];
            if n.count > 0 {
                let first = n.first as usize;
                for i in first..first + n.count as usize {
                    if Some(self.owners[i]) == ignore {
                        continue;
                    }
                    if let Some(t) = self.primitives[i].ray_cast(origin, dir, best) {
                        best = t;
                        hit = Some(RayHit { distance_m: t, owner: self.owners[i] });
                    }
                }
            } else {
                let (l, r) = (n.first as usize, n.first as usize + 1);
                let tl = slab(&self.nodes[l].bounds, origin, inv, best);
                let tr = slab(&self.nodes[r].bounds, origin, inv, best);
                match (tl, tr) {
                    (Some(a), Some(b)) => {
                        // Visit the nearer child first so `best` shrinks early and prunes the other.
                        let (near, far, t_far) = if a <= b { (l, r, b) } else { (r, l, a) };
                        stack[top] = (far as u32, t_far);
                        top += 1;
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = l;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = r;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop until a node whose box can still beat the best hit.
            loop {
                if top == 0 {
                    return hit;
                }
                top -= 1;
                let (candidate, t_enter) = stack[top];
                if t_enter <= best {
                    node = candidate as usize;
                    break;
                }
            }
        }
    }

    /// Calls `visit` for every primitive whose box overlaps `query`.
    pub fn for_each_overlapping(&self, query: &Aabb, mut visit: impl FnMut(&Primitive, Owner)) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = [0u32; 64];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let n = self.nodes[stack[top] as usize];
            if !n.bounds.overlaps(query) {
                continue;
            }
            if n.count > 0 {
                let first = n.first as usize;
                for i in first..first + n.count as usize {
                    visit(&self.primitives[i], self.owners[i]);
                }
            } else {
                stack[top] = n.first;
                stack[top + 1] = n.first + 1;
                top += 2;
            }
        }
    }

    /// The first primitive (other than `ignore`'s) closer than `radius` to `center`, if any.
    pub fn disc_overlap(&self, center: Vec2, radius: f64, ignore: Option<Owner>) -> Option<Owner> {
        let mut found = None;
        let query = Aabb::around_disc(center, radius);
        self.for_each_overlapping(&query, |p, o| {
            if found.is_none() && Some(o) != ignore && p.distance_to(center) < radius {
                found = Some(o);
            }
        });
        found
    }
}

/// Half the perimeter of a box: the 2-D surface-area heuristic's cost of entering it.
fn half_perimeter(b: &Aabb) -> f64 {
    (b.max.x - b.min.x) + (b.max.y - b.min.y)
}

/// Partitions `slice` by the binned surface-area heuristic (MacDonald & Booth 1990; Wald 2007)
/// over both axes and returns the split index; falls back to the median when no bin boundary
/// separates anything (all centroids equal).
fn sah_split(slice: &mut [(Primitive, Owner, Aabb, Vec2)], centroids: &Aabb) -> usize {
    const BINS: usize = 12;
    let mut best: Option<(f64, bool, f64)> = None; // (cost, x axis, threshold)
    for x_axis in [true, false] {
        let (lo, hi) = if x_axis { (centroids.min.x, centroids.max.x) } else { (centroids.min.y, centroids.max.y) };
        if hi - lo <= 0.0 {
            continue;
        }
        let bin_of = |c: Vec2| {
            let v = if x_axis { c.x } else { c.y };
            (((v - lo) / (hi - lo) * BINS as f64) as usize).min(BINS - 1)
        };
        let mut boxes = [Aabb::EMPTY; BINS];
        let mut counts = [0usize; BINS];
        for item in slice.iter() {
            let b = bin_of(item.3);
            boxes[b] = boxes[b].union(item.2);
            counts[b] += 1;
        }
        for split in 1..BINS {
            let (mut left, mut right) = (Aabb::EMPTY, Aabb::EMPTY);
            let (mut nl, mut nr) = (0, 0);
            for b in 0..split {
                left = left.union(boxes[b]);
                nl += counts[b];
            }
            for b in split..BINS {
                right = right.union(boxes[b]);
                nr += counts[b];
            }
            if nl == 0 || nr == 0 {
                continue;
            }
            let cost = half_perimeter(&left) * nl as f64 + half_perimeter(&right) * nr as f64;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, x_axis, lo + (hi - lo) * split as f64 / BINS as f64));
            }
        }
    }
    let Some((_, x_axis, threshold)) = best else {
        return slice.len() / 2;
    };
    // Stable partition keeps the build deterministic.
    let (mut left, mut right): (Vec<_>, Vec<_>) =
        slice.iter().copied().partition(|i| if x_axis { i.3.x < threshold } else { i.3.y < threshold });
    let mid = left.len();
    left.append(&mut right);
    slice.copy_from_slice(&left);
    if mid == 0 || mid == slice.len() {
        // Rounding put every centroid on one side of the threshold: split at the median.
        let half = slice.len() / 2;
        slice.select_nth_unstable_by(
            half,
            |a, b| if x_axis { a.3.x.total_cmp(&b.3.x) } else { a.3.y.total_cmp(&b.3.y) },
        );
        return half;
    }
    mid
}

/// Entry distance of a ray into a box, if it enters before `t_max`. NaN-safe: `f64::min/max`
/// drop the NaN that `0 · ∞` gives for a ray starting exactly on a slab plane.
#[inline(always)]
fn slab(b: &Aabb, o: Vec2, inv: Vec2, t_max: f64) -> Option<f64> {
    let tx1 = (b.min.x - o.x) * inv.x;
    let tx2 = (b.max.x - o.x) * inv.x;
    let ty1 = (b.min.y - o.y) * inv.y;
    let ty2 = (b.max.y - o.y) * inv.y;
    let t_enter = tx1.min(tx2).max(ty1.min(ty2)).max(0.0);
    let t_exit = tx1.max(tx2).min(ty1.max(ty2)).min(t_max);
    (t_enter <= t_exit).then_some(t_enter)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bvh_matches_brute_force() {
        let mut items = Vec::new();
        for i in 0..200 {
            let x = (i % 20) as f64 * 0.5;
            let y = (i / 20) as f64 * 0.7;
            if i % 3 == 0 {
                items.push((Primitive::Circle { center: Vec2::new(x, y), radius: 0.1 }, Owner::new(1, i)));
            } else {
                items.push((
                    Primitive::Segment { a: Vec2::new(x, y), b: Vec2::new(x + 0.2, y + 0.15) },
                    Owner::new(1, i),
                ));
            }
        }
        let bvh = Bvh::build(items.clone());
        for k in 0..720 {
            let dir = Vec2::from_angle(k as f64 * 0.5f64.to_radians());
            let o = Vec2::new(4.13, 3.21);
            let brute = items.iter().filter_map(|(p, _)| p.ray_cast(o, dir, 20.0)).fold(f64::INFINITY, f64::min);
            let got = bvh.cast_ray(o, dir, 20.0, None).map_or(f64::INFINITY, |h| h.distance_m);
            assert_eq!(got, brute, "beam {k}");
        }
    }
}
