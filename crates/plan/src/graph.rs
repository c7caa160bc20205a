//! Shortest paths on weighted directed graphs: single-source Dijkstra and all-pairs
//! Floyd–Warshall with path reconstruction. The two must agree (a property test checks it).

use crate::PlanError;
use ferrobot_core::Graph;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Distances and shortest-path tree from one source.
#[derive(Clone, Debug, PartialEq)]
pub struct ShortestPaths {
    /// The source node.
    pub source: usize,
    /// Distance to every node (∞ when unreachable).
    pub distance: Vec<f64>,
    /// Predecessor on a shortest path (`usize::MAX` for the source and unreachable nodes).
    pub predecessor: Vec<usize>,
}

impl ShortestPaths {
    /// The node sequence from the source to `target`, or `None` when unreachable.
    pub fn path_to(&self, target: usize) -> Option<Vec<usize>> {
        if target >= self.distance.len() || !self.distance[target].is_finite() {
            return None;
        }
        let mut path = vec![target];
        let mut at = target;
        while at != self.source {
            at = self.predecessor[at];
            path.push(at);
        }
        path.reverse();
        Some(path)
    }
}

#[derive(Clone, Copy, PartialEq)]
struct Entry(f64, usize);
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then_with(|| other.1.cmp(&self.1))
    }
}

/// Dijkstra's algorithm from `source` over non-negative edge costs.
///
/// ```
/// let g = ferrobot_core::Graph::from_edges(3, &[(0, 1, 1.0), (1, 2, 1.0), (0, 2, 5.0)])?;
/// let tree = ferrobot_plan::graph::dijkstra(&g, 0)?;
/// assert_eq!(tree.distance[2], 2.0);
/// assert_eq!(tree.path_to(2), Some(vec![0, 1, 2]));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn dijkstra(graph: &Graph, source: usize) -> Result<ShortestPaths, PlanError> {
    let n = graph.node_count();
    if source >= n {
        return Err(PlanError::UnknownNode { node: source, nodes: n });
    }
    let mut distance = vec![f64::INFINITY; n];
    let mut predecessor = vec![usize::MAX; n];
    let mut done = vec![false; n];
    let mut heap = BinaryHeap::new();
    distance[source] = 0.0;
    heap.push(Entry(0.0, source));
    while let Some(Entry(d, u)) = heap.pop() {
        if done[u] {
            continue;
        }
        done[u] = true;
        for &(v, w) in graph.neighbors(u) {
            let nd = d + w;
            if nd < distance[v] {
                distance[v] = nd;
                predecessor[v] = u;
                heap.push(Entry(nd, v));
            }
        }
    }
    Ok(ShortestPaths { source, distance, predecessor })
}

/// A point-to-point shortest path found by [`bidirectional_dijkstra`].
#[derive(Clone, Debug, PartialEq)]
pub struct PointToPoint {
    /// The node sequence from source to target.
    pub path: Vec<usize>,
    /// Its cost.
    pub distance: f64,
    /// Nodes settled by both searches together.
    pub settled: usize,
}

/// Bidirectional Dijkstra for one source–target query: a forward search from the source and a
/// backward one (over reversed edges) from the target, alternating by the smaller frontier key,
/// stopping when the two top keys together reach the best meeting cost found (Pohl 1971; the
/// stopping rule of Goldberg & Harrelson 2005). On road-like graphs it settles roughly half the
/// nodes a one-sided search does. Returns `Ok(None)` when the target is unreachable.
///
/// ```
/// let g = ferrobot_core::Graph::from_edges(4, &[(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0), (0, 3, 5.0)])?;
/// let found = ferrobot_plan::graph::bidirectional_dijkstra(&g, 0, 3)?.expect("connected");
/// assert_eq!((found.distance, found.path), (3.0, vec![0, 1, 2, 3]));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn bidirectional_dijkstra(graph: &Graph, source: usize, target: usize) -> Result<Option<PointToPoint>, PlanError> {
    let n = graph.node_count();
    for node in [source, target] {
        if node >= n {
            return Err(PlanError::UnknownNode { node, nodes: n });
        }
    }
    // Reversed adjacency for the backward search.
    let mut reverse: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for u in 0..n {
        for &(v, w) in graph.neighbors(u) {
            reverse[v].push((u, w));
        }
    }
    let mut distance = [vec![f64::INFINITY; n], vec![f64::INFINITY; n]];
    let mut parent = [vec![usize::MAX; n], vec![usize::MAX; n]];
    let mut settled = [vec![false; n], vec![false; n]];
    let mut heaps = [BinaryHeap::new(), BinaryHeap::new()];
    distance[0][source] = 0.0;
    distance[1][target] = 0.0;
    heaps[0].push(Entry(0.0, source));
    heaps[1].push(Entry(0.0, target));
    let (mut best, mut meeting) = (if source == target { 0.0 } else { f64::INFINITY }, source);
    let mut count = 0;
    loop {
        let top = |h: &BinaryHeap<Entry>| h.peek().map_or(f64::INFINITY, |e| e.0);
        let (forward_top, backward_top) = (top(&heaps[0]), top(&heaps[1]));
        if forward_top + backward_top >= best || (forward_top.is_infinite() && backward_top.is_infinite()) {
            break;
        }
        let side = if forward_top <= backward_top { 0 } else { 1 };
        let Some(Entry(d, u)) = heaps[side].pop() else { break };
        if settled[side][u] || d > distance[side][u] {
            continue;
        }
        settled[side][u] = true;
        count += 1;
        let edges: &[(usize, f64)] = if side == 0 { graph.neighbors(u) } else { &reverse[u] };
        for &(v, w) in edges {
            let nd = d + w;
            if nd < distance[side][v] {
                distance[side][v] = nd;
                parent[side][v] = u;
                heaps[side].push(Entry(nd, v));
            }
            let through = distance[side][v] + distance[1 - side][v];
            if through < best {
                best = through;
                meeting = v;
            }
        }
    }
    if !best.is_finite() {
        return Ok(None);
    }
    let mut path = vec![meeting];
    let mut at = meeting;
    while at != source {
        at = parent[0][at];
        path.push(at);
    }
    path.reverse();
    let mut at = meeting;
    while at != target {
        at = parent[1][at];
        path.push(at);
    }
    Ok(Some(PointToPoint { path, distance: best, settled: count }))
}

/// All-pairs shortest paths: an `n × n` distance matrix and a successor matrix for
/// reconstructing any path (the pick-and-sort robot plans over exactly this).
#[derive(Clone, Debug, PartialEq)]
pub struct AllPairs {
    n: usize,
    distance: Vec<f64>,
    next: Vec<usize>,
}

impl AllPairs {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the graph had no nodes.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Shortest distance from `u` to `v` (∞ when unreachable).
    pub fn distance(&self, u: usize, v: usize) -> f64 {
        self.distance[u * self.n + v]
    }

    /// The node sequence of a shortest path from `u` to `v`, or `None` when unreachable.
    pub fn path(&self, u: usize, v: usize) -> Option<Vec<usize>> {
        if u >= self.n || v >= self.n || !self.distance(u, v).is_finite() {
            return None;
        }
        let mut path = vec![u];
        let mut at = u;
        while at != v {
            at = self.next[at * self.n + v];
            path.push(at);
            if path.len() > self.n {
                return None; // only possible with a negative cycle, which inputs can't hold
            }
        }
        Some(path)
    }
}

/// Floyd–Warshall (O(n³)); for parallel edges the cheapest counts.
pub fn floyd_warshall(graph: &Graph) -> AllPairs {
    let n = graph.node_count();
    let mut distance = vec![f64::INFINITY; n * n];
    let mut next = vec![usize::MAX; n * n];
    for u in 0..n {
        distance[u * n + u] = 0.0;
        next[u * n + u] = u;
        for &(v, w) in graph.neighbors(u) {
            if w < distance[u * n + v] {
                distance[u * n + v] = w;
                next[u * n + v] = v;
            }
        }
    }
    for k in 0..n {
        for i in 0..n {
            let dik = distance[i * n + k];
            if !dik.is_finite() {
                continue;
            }
            let next_ik = next[i * n + k];
            for j in 0..n {
                let through = dik + distance[k * n + j];
                if through < distance[i * n + j] {
                    distance[i * n + j] = through;
                    next[i * n + j] = next_ik;
                }
            }
        }
    }
    AllPairs { n, distance, next }
}

/// All-pairs distances by Dijkstra from every source, in parallel (`rayon`): faster than
/// Floyd–Warshall on sparse graphs.
pub fn dijkstra_all_pairs(graph: &Graph) -> Vec<ShortestPaths> {
    use rayon::prelude::*;
    (0..graph.node_count())
        .into_par_iter()
        .map(|s| dijkstra(graph, s).unwrap_or_else(|_| unreachable!("source {s} is in range")))
        .collect()
}
