use super::{ConfigSpace, PlanError, PlannerLimits, Problem, Solution};
use ferrobot_core::seeded_rng;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Probabilistic roadmap (Kavraki et al. 1996) for a single query: valid samples are connected
/// to their nearest neighbours by valid motions until start and goal share a component.
///
/// `star: false` is PRM with `k` neighbours and stops at the first path. `star: true` is PRM*
/// (Karaman & Frazzoli): `k(n) = ⌈e (1 + 1/d) ln n⌉` neighbours, and it keeps growing until its
/// limit, then returns the shortest roadmap path.
///
/// Neighbours are found by a linear scan with a partial sort (`select_nth_unstable`): on the 2-D
/// test worlds a 1 s PRM* roadmap holds a few thousand states, where the scan is not the cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prm {
    /// Neighbours tried per new sample (plain PRM; OMPL's default is 10).
    pub k: usize,
    /// PRM*: growing `k`, run to the limit.
    pub star: bool,
}

impl Default for Prm {
    fn default() -> Self {
        Self { k: 10, star: false }
    }
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

impl Prm {
    /// Builds a roadmap for the problem's query.
    pub fn solve<S: ConfigSpace>(
        &self,
        problem: &Problem<S>,
        limits: &PlannerLimits,
        seed: u64,
    ) -> Result<Solution<S::State>, PlanError> {
        if self.k == 0 && !self.star {
            return Err(PlanError::InvalidParameter { field: "k", reason: "must be at least 1".into() });
        }
        let budget = limits.start()?;
        let space = problem.space();
        let planner = if self.star { "prm-star" } else { "prm" };
        let mut rng = seeded_rng(seed);
        let mut states = vec![problem.start().clone(), problem.goal().clone()];
        let mut edges: Vec<Vec<(usize, f64)>> = vec![Vec::new(), Vec::new()];
        let mut components = vec![0, 1];
        if problem.start() == problem.goal() {
            components[1] = 0;
        }
        let d = space.dimension() as f64;
        let k_star = std::f64::consts::E * (1.0 + 1.0 / d);
        let mut iterations = 0;
        let mut by_distance: Vec<(f64, usize)> = Vec::new();
        while budget.allows(iterations) {
            iterations += 1;
            let q = space.sample_uniform(&mut rng);
            if !problem.is_valid(&q) {
                continue;
            }
            let n = states.len();
            let k = if self.star { (k_star * ((n + 1) as f64).ln()).ceil() as usize } else { self.k };
            by_distance.clear();
            by_distance.extend(states.iter().enumerate().map(|(i, s)| (space.distance(s, &q), i)));
            let k = k.min(n);
            if k < n {
                by_distance.select_nth_unstable_by(k, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            }
            by_distance.truncate(k);
            by_distance.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            states.push(q);
            edges.push(Vec::new());
            components.push(n);
            for &(dist, j) in &by_distance {
                // PRM skips a neighbour already in the same component (a tree roadmap is enough
                // to connect); PRM* keeps cycles because they carry shorter paths.
                if !self.star && find(&mut components, j) == find(&mut components, n) {
                    continue;
                }
                if problem.motion_valid(&states[j], &states[n]) {
                    edges[n].push((j, dist));
                    edges[j].push((n, dist));
                    let (a, b) = (find(&mut components, j), find(&mut components, n));
                    components[a.max(b)] = a.min(b);
                }
            }
            if !self.star && find(&mut components, 0) == find(&mut components, 1) {
                break;
            }
        }
        let elapsed = budget.began.elapsed();
        if find(&mut components, 0) != find(&mut components, 1) {
            return Err(PlanError::NotSolved { planner, iterations, elapsed });
        }
        let path = shortest_path(&edges, &states, problem);
        Ok(Solution { length: problem.path_length(&path), path, iterations, nodes: states.len(), elapsed })
    }
}

/// Dijkstra from node 0 (start) to node 1 (goal) over the roadmap.
fn shortest_path<S: ConfigSpace>(
    edges: &[Vec<(usize, f64)>],
    states: &[S::State],
    problem: &Problem<S>,
) -> Vec<S::State> {
    if problem.start() == problem.goal() {
        return vec![problem.start().clone(), problem.goal().clone()];
    }
    let mut dist = vec![f64::INFINITY; states.len()];
    let mut prev = vec![usize::MAX; states.len()];
    let mut heap = BinaryHeap::new();
    dist[0] = 0.0;
    heap.push(Reverse((Ordered(0.0), 0usize)));
    while let Some(Reverse((Ordered(d), u))) = heap.pop() {
        if d > dist[u] {
            continue;
        }
        if u == 1 {
            break;
        }
        for &(v, w) in &edges[u] {
            if d + w < dist[v] {
                dist[v] = d + w;
                prev[v] = u;
                heap.push(Reverse((Ordered(d + w), v)));
            }
        }
    }
    let mut path = vec![states[1].clone()];
    let mut k = 1;
    while prev[k] != usize::MAX {
        k = prev[k];
        path.push(states[k].clone());
    }
    path.reverse();
    path
}

/// A totally ordered f64 for the heap (lengths are never NaN).
#[derive(PartialEq, Clone, Copy)]
struct Ordered(f64);
impl Eq for Ordered {}
impl PartialOrd for Ordered {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Ordered {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}
