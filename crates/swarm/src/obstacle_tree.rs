//! A static bounding-box tree over obstacle edges, for the obstacle-neighbour query.
//!
//! RVO2 keeps its obstacles in a BSP tree that splits edges crossing a splitting line into new
//! obstacle vertices; its neighbour set then consists of edge pieces. This tree splits nothing:
//! each edge lives in exactly one leaf and every node stores the bounding box of its edges, so a
//! query returns exactly the edges the linear scan returns (a point's distance to a segment is
//! never below its distance to the segment's box, so pruning by box distance loses nothing), in
//! the same order once sorted. The tree is rebuilt only when obstacles are added.

use crate::vec2::Vec2;

/// At most this many edges in a leaf.
const LEAF_SIZE: usize = 8;

/// Relative slack on the pruning test: a box is skipped only when clearly out of range, so the
/// rounding of the point–segment distance can never make the tree drop an edge the linear scan
/// keeps.
const PRUNE_SLACK: f64 = 1e-9;

#[derive(Clone, Copy, Debug)]
struct Node {
    min: Vec2,
    max: Vec2,
    /// Leaf: `begin..end` into `edges`; inner: `left`, `left + 1`.
    begin: u32,
    end: u32,
    left: u32,
}

/// The tree: edge ids (the index of their first vertex) in tree order, with their end points.
#[derive(Clone, Debug, Default)]
pub(crate) struct ObstacleTree {
    edges: Vec<u32>,
    a: Vec<Vec2>,
    b: Vec<Vec2>,
    nodes: Vec<Node>,
    stack: Vec<u32>,
}

impl ObstacleTree {
    /// Builds the tree over edges `id → (start, end)`.
    pub(crate) fn build(&mut self, edges: impl Iterator<Item = (u32, Vec2, Vec2)>) {
        let mut items: Vec<(u32, Vec2, Vec2)> = edges.collect();
        self.nodes.clear();
        if !items.is_empty() {
            self.nodes.push(Node { min: Vec2::default(), max: Vec2::default(), begin: 0, end: 0, left: 0 });
            let n = items.len();
            self.build_node(&mut items, 0, n, 0);
        }
        self.edges = items.iter().map(|e| e.0).collect();
        self.a = items.iter().map(|e| e.1).collect();
        self.b = items.iter().map(|e| e.2).collect();
    }

    fn build_node(&mut self, items: &mut [(u32, Vec2, Vec2)], begin: usize, end: usize, node: usize) {
        let (mut min, mut max) = (Vec2::new(f64::MAX, f64::MAX), Vec2::new(f64::MIN, f64::MIN));
        for (_, a, b) in &items[begin..end] {
            min = Vec2::new(min.x.min(a.x).min(b.x), min.y.min(a.y).min(b.y));
            max = Vec2::new(max.x.max(a.x).max(b.x), max.y.max(a.y).max(b.y));
        }
        self.nodes[node] = Node { min, max, begin: begin as u32, end: end as u32, left: 0 };
        if end - begin <= LEAF_SIZE {
            return;
        }
        // Median split of the edge midpoints along the wider side; ties broken by edge id so the
        // tree is the same for the same obstacles.
        let x_axis = max.x - min.x >= max.y - min.y;
        let key = |e: &(u32, Vec2, Vec2)| if x_axis { e.1.x + e.2.x } else { e.1.y + e.2.y };
        let mid = (end - begin) / 2;
        items[begin..end].select_nth_unstable_by(mid, |p, q| key(p).total_cmp(&key(q)).then(p.0.cmp(&q.0)));
        let left = self.nodes.len();
        let blank = self.nodes[node];
        self.nodes.push(blank);
        self.nodes.push(blank);
        self.nodes[node].left = left as u32;
        self.build_node(items, begin, begin + mid, left);
        self.build_node(items, begin + mid, end, left + 1);
    }

    /// Every edge that has `position` strictly to its right (seen from outside, polygons being
    /// counter-clockwise) and lies closer than `range_sq` (squared), as `(squared distance,
    /// edge id)`, appended to `out` in no particular order.
    pub(crate) fn query(&mut self, position: Vec2, range_sq: f64, out: &mut Vec<(f64, u32)>) {
        if self.nodes.is_empty() {
            return;
        }
        let limit = range_sq * (1.0 + PRUNE_SLACK);
        self.stack.clear();
        self.stack.push(0);
        while let Some(index) = self.stack.pop() {
            let n = self.nodes[index as usize];
            let dx = (n.min.x - position.x).max(0.0) + (position.x - n.max.x).max(0.0);
            let dy = (n.min.y - position.y).max(0.0) + (position.y - n.max.y).max(0.0);
            if dx * dx + dy * dy > limit {
                continue;
            }
            if n.left != 0 {
                self.stack.push(n.left + 1);
                self.stack.push(n.left);
                continue;
            }
            for e in n.begin as usize..n.end as usize {
                let (a, b) = (self.a[e], self.b[e]);
                if left_of(a, b, position) >= 0.0 {
                    continue;
                }
                let d = dist_sq_point_segment(a, b, position);
                if d < range_sq {
                    out.push((d, self.edges[e]));
                }
            }
        }
    }
}

/// Positive when `c` lies to the left of the directed line `a → b`.
#[inline]
pub(crate) fn left_of(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    (a - c).det(b - a)
}

/// Squared distance from `c` to the segment `a b`.
#[inline]
pub(crate) fn dist_sq_point_segment(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    let ab = b - a;
    let r = (c - a).dot(ab) / ab.norm_sq();
    if r < 0.0 {
        (c - a).norm_sq()
    } else if r > 1.0 {
        (c - b).norm_sq()
    } else {
        (c - (a + r * ab)).norm_sq()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The linear scan the tree replaces (`Orca`'s former obstacle query), sorted the same way.
    fn linear(edges: &[(u32, Vec2, Vec2)], p: Vec2, range_sq: f64) -> Vec<(f64, u32)> {
        let mut out: Vec<(f64, u32)> = edges
            .iter()
            .filter(|(_, a, b)| left_of(*a, *b, p) < 0.0)
            .map(|(k, a, b)| (dist_sq_point_segment(*a, *b, p), *k))
            .filter(|(d, _)| *d < range_sq)
            .collect();
        out.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        out
    }

    #[test]
    fn returns_exactly_the_linear_scans_neighbours_on_random_polygons() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut uniform = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64) / ((1u64 << 53) as f64)
        };
        for trial in 0..20 {
            // Random star-shaped CCW polygons (3–12 vertices) scattered over a 200 m square, plus
            // some bare segments; polygons may overlap, which the query does not care about.
            let mut edges = Vec::new();
            let polygons = 5 + trial * 10;
            for _ in 0..polygons {
                let (cx, cy) = (200.0 * uniform() - 100.0, 200.0 * uniform() - 100.0);
                let n = if uniform() < 0.15 { 2 } else { 3 + (uniform() * 10.0) as usize };
                let mut angles: Vec<f64> = (0..n).map(|_| std::f64::consts::TAU * uniform()).collect();
                angles.sort_by(f64::total_cmp);
                let pts: Vec<Vec2> = angles
                    .iter()
                    .map(|a| {
                        let r = 0.5 + 6.0 * uniform();
                        Vec2::new(cx + r * a.cos(), cy + r * a.sin())
                    })
                    .collect();
                let first = edges.len() as u32;
                for (i, &p) in pts.iter().enumerate() {
                    edges.push((first + i as u32, p, pts[(i + 1) % n]));
                }
            }
            let mut tree = ObstacleTree::default();
            tree.build(edges.iter().copied());
            let mut got = Vec::new();
            for q in 0..300 {
                let p = Vec2::new(240.0 * uniform() - 120.0, 240.0 * uniform() - 120.0);
                let range = [5.0, 21.65, 60.0][q % 3];
                got.clear();
                tree.query(p, range * range, &mut got);
                got.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                assert_eq!(got, linear(&edges, p, range * range), "trial {trial}, query {q} at {p:?}");
            }
        }
    }

    #[test]
    fn empty_tree_finds_nothing() {
        let mut tree = ObstacleTree::default();
        tree.build(std::iter::empty());
        let mut out = Vec::new();
        tree.query(Vec2::new(0.0, 0.0), 100.0, &mut out);
        assert!(out.is_empty());
    }
}
