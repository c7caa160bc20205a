//! Nearest-neighbour search over a planner's states.

use super::ConfigSpace;

/// Neighbour queries over states stored by the caller (`states[i]`), indexed by position.
///
/// Spaces whose metric is Euclidean in their coordinates ([`ConfigSpace::euclidean_coordinates`])
/// get an incremental k-d tree; others (SE(2)'s wrap-around heading) a linear scan, which is
/// exact for any metric. The tree is not rebalanced: planners insert states in random order,
/// which keeps its expected depth logarithmic.
pub(crate) struct Neighbors {
    tree: Option<KdTree>,
    len: usize,
}

const NONE: usize = usize::MAX;

struct KdNode {
    index: usize,
    left: usize,
    right: usize,
}

struct KdTree {
    dim: usize,
    nodes: Vec<KdNode>,
}

impl Neighbors {
    /// An empty index for `space`, decided once by whether its metric is Euclidean.
    pub(crate) fn new<S: ConfigSpace>(space: &S, sample: &S::State) -> Self {
        let tree = space.euclidean_coordinates(sample).map(|c| KdTree { dim: c.len(), nodes: Vec::new() });
        Self { tree, len: 0 }
    }

    /// Adds `states[index]`; indices must be added in order 0, 1, 2, …
    pub(crate) fn insert<S: ConfigSpace>(&mut self, space: &S, states: &[S::State], index: usize) {
        debug_assert_eq!(index, self.len);
        self.len += 1;
        let Some(tree) = &mut self.tree else { return };
        let new = tree.nodes.len();
        tree.nodes.push(KdNode { index, left: NONE, right: NONE });
        if new == 0 {
            return;
        }
        let point = coords(space, &states[index]);
        let mut node = 0;
        let mut depth = 0;
        loop {
            let axis = depth % tree.dim;
            let split = coords(space, &states[tree.nodes[node].index])[axis];
            let next = if point[axis] < split { &mut tree.nodes[node].left } else { &mut tree.nodes[node].right };
            if *next == NONE {
                *next = new;
                return;
            }
            node = *next;
            depth += 1;
        }
    }

    /// Index of the state nearest to `q` (the lowest index among equals). At least one state
    /// must have been inserted.
    pub(crate) fn nearest<S: ConfigSpace>(&self, space: &S, states: &[S::State], q: &S::State) -> usize {
        let mut best = (f64::INFINITY, NONE);
        match (&self.tree, space.euclidean_coordinates(q)) {
            (Some(tree), Some(qc)) => tree.nearest(space, states, qc, 0, 0, &mut best),
            _ => {
                for (i, s) in states[..self.len].iter().enumerate() {
                    let d = space.distance(s, q);
                    if d < best.0 {
                        best = (d, i);
                    }
                }
            }
        }
        best.1
    }

    /// Every state within distance `r` of `q` as `(index, distance)`, appended to `out` in
    /// unspecified order (callers sort).
    pub(crate) fn within<S: ConfigSpace>(
        &self,
        space: &S,
        states: &[S::State],
        q: &S::State,
        r: f64,
        out: &mut Vec<(usize, f64)>,
    ) {
        match (&self.tree, space.euclidean_coordinates(q)) {
            (Some(tree), Some(qc)) if !tree.nodes.is_empty() => tree.within(space, states, q, qc, r, 0, 0, out),
            (Some(_), Some(_)) => {}
            _ => {
                for (i, s) in states[..self.len].iter().enumerate() {
                    let d = space.distance(s, q);
                    if d <= r {
                        out.push((i, d));
                    }
                }
            }
        }
    }
}

fn coords<'a, S: ConfigSpace>(space: &S, s: &'a S::State) -> &'a [f64] {
    // The index only exists when the space reported coordinates for its states.
    space.euclidean_coordinates(s).unwrap_or(&[])
}

impl KdTree {
    fn nearest<S: ConfigSpace>(
        &self,
        space: &S,
        states: &[S::State],
        q: &[f64],
        node: usize,
        depth: usize,
        best: &mut (f64, usize),
    ) {
        if node == NONE || self.nodes.is_empty() {
            return;
        }
        let n = &self.nodes[node];
        let p = coords(space, &states[n.index]);
        let d = p.iter().zip(q).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
        if d < best.0 || (d == best.0 && n.index < best.1) {
            *best = (d, n.index);
        }
        let axis = depth % self.dim;
        let diff = q[axis] - p[axis];
        let (near, far) = if diff < 0.0 { (n.left, n.right) } else { (n.right, n.left) };
        self.nearest(space, states, q, near, depth + 1, best);
        if diff.abs() <= best.0 {
            self.nearest(space, states, q, far, depth + 1, best);
        }
    }

    #[allow(clippy::too_many_arguments)] // a private recursion's state
    fn within<S: ConfigSpace>(
        &self,
        space: &S,
        states: &[S::State],
        q: &S::State,
        qc: &[f64],
        r: f64,
        node: usize,
        depth: usize,
        out: &mut Vec<(usize, f64)>,
    ) {
        if node == NONE {
            return;
        }
        let n = &self.nodes[node];
        let p = coords(space, &states[n.index]);
        // The space's own distance, so results match a linear scan bit for bit.
        let d = space.distance(&states[n.index], q);
        if d <= r {
            out.push((n.index, d));
        }
        let axis = depth % self.dim;
        let diff = qc[axis] - p[axis];
        let (near, far) = if diff < 0.0 { (n.left, n.right) } else { (n.right, n.left) };
        self.within(space, states, q, qc, r, near, depth + 1, out);
        if diff.abs() <= r {
            self.within(space, states, q, qc, r, far, depth + 1, out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{RealVectorSpace, Se2Space};
    use ferrobot_core::seeded_rng;

    #[test]
    fn kd_tree_matches_linear_scan() {
        let space = RealVectorSpace::new(vec![0.0, -1.0, 2.0], vec![1.0, 1.0, 5.0]).unwrap();
        let mut rng = seeded_rng(11);
        let states: Vec<Vec<f64>> = (0..2000).map(|_| space.sample_uniform(&mut rng)).collect();
        let mut nn = Neighbors::new(&space, &states[0]);
        assert!(nn.tree.is_some());
        for i in 0..states.len() {
            nn.insert(&space, &states, i);
        }
        for _ in 0..300 {
            let q = space.sample_uniform(&mut rng);
            let linear = (0..states.len())
                .min_by(|&a, &b| space.distance(&states[a], &q).total_cmp(&space.distance(&states[b], &q)))
                .unwrap();
            assert_eq!(nn.nearest(&space, &states, &q), linear);
            let mut got = Vec::new();
            nn.within(&space, &states, &q, 0.3, &mut got);
            got.sort_by_key(|&(i, _)| i);
            let want: Vec<(usize, f64)> =
                (0..states.len()).map(|i| (i, space.distance(&states[i], &q))).filter(|&(_, d)| d <= 0.3).collect();
            assert_eq!(got, want);
        }
    }

    #[test]
    fn non_euclidean_spaces_scan() {
        let space = Se2Space::new(0.0, 1.0, 0.0, 1.0).unwrap();
        let mut rng = seeded_rng(2);
        let states: Vec<_> = (0..50).map(|_| space.sample_uniform(&mut rng)).collect();
        let mut nn = Neighbors::new(&space, &states[0]);
        assert!(nn.tree.is_none());
        for i in 0..states.len() {
            nn.insert(&space, &states, i);
        }
        let q = states[17];
        assert_eq!(nn.nearest(&space, &states, &q), 17);
    }
}
