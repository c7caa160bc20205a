//! The pick-and-sort robot (seed "roomba"): a robot on a graph of floor lines picks objects and
//! drops each in the bin of its colour, learning the order that maximizes value minus distance.

use crate::env::{Env, Info, Space, Step};
use crate::error::EnvError;
use crate::mdp::{FiniteMdp, QTable, Transition};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// All-pairs shortest paths of a weighted undirected graph (Floyd 1962, Warshall 1962), with
/// next hops to rebuild the paths.
#[derive(Debug, Clone, PartialEq)]
pub struct ShortestPaths {
    n: usize,
    distance: Vec<f64>,
    next: Vec<usize>,
}

impl ShortestPaths {
    /// Runs Floyd–Warshall over `n` nodes and undirected `(a, b, length)` edges (length ≥ 0).
    pub fn floyd_warshall(n: usize, edges: &[(usize, usize, f64)]) -> Self {
        let mut distance = vec![f64::INFINITY; n * n];
        let mut next = vec![usize::MAX; n * n];
        for i in 0..n {
            distance[i * n + i] = 0.0;
            next[i * n + i] = i;
        }
        for &(a, b, length) in edges {
            // Parallel edges: keep the shorter one.
            if length < distance[a * n + b] {
                distance[a * n + b] = length;
                distance[b * n + a] = length;
                next[a * n + b] = b;
                next[b * n + a] = a;
            }
        }
        for k in 0..n {
            for i in 0..n {
                let dik = distance[i * n + k];
                if dik == f64::INFINITY {
                    continue;
                }
                for j in 0..n {
                    let through = dik + distance[k * n + j];
                    if through < distance[i * n + j] {
                        distance[i * n + j] = through;
                        next[i * n + j] = next[i * n + k];
                    }
                }
            }
        }
        Self { n, distance, next }
    }

    /// The shortest distance from `a` to `b` (infinite if unreachable).
    pub fn distance(&self, a: usize, b: usize) -> f64 {
        self.distance[a * self.n + b]
    }

    /// The nodes of a shortest path from `a` to `b`, both included; empty if unreachable.
    pub fn path(&self, a: usize, b: usize) -> Vec<usize> {
        if self.next[a * self.n + b] == usize::MAX {
            return Vec::new();
        }
        let mut path = vec![a];
        let mut at = a;
        while at != b {
            at = self.next[at * self.n + b];
            path.push(at);
        }
        path
    }
}

/// An object lying at a node, to be dropped in the bin of its colour.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SortObject {
    /// Its kind (the seed's "dumbbell", "kettlebell").
    pub kind: String,
    /// Its colour; it belongs in the bin of this colour.
    pub colour: String,
    /// The reward for sorting it.
    pub value: f64,
    /// The node it lies at.
    pub node: usize,
}

/// A bin at a node.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SortBin {
    /// The colour of objects it takes.
    pub colour: String,
    /// The node it stands at.
    pub node: usize,
}

/// The pick-and-sort task as an environment.
///
/// State `node · 2^m + sorted_mask` (`n · 2^m` states): where the robot is and which objects are
/// already in their bins. Action `o` (of `m`) drives to object `o`, picks it, drives to its bin
/// and drops it: reward `value − distance` (shortest-path metres), and the robot ends at the
/// bin. Choosing an object already sorted changes nothing and costs
/// [`invalid_penalty`](PickAndSort::invalid_penalty). The episode terminates when all objects
/// are sorted.
#[derive(Debug, Clone, PartialEq)]
pub struct PickAndSort {
    n_nodes: usize,
    start: usize,
    objects: Vec<SortObject>,
    bins: Vec<SortBin>,
    /// `bin_of[o]`: the node of object `o`'s bin.
    bin_node: Vec<usize>,
    paths: ShortestPaths,
    invalid_penalty: f64,
    state: usize,
}

/// The most objects a [`PickAndSort`] takes (the state space grows as `2^m`).
pub const MAX_OBJECTS: usize = 16;

impl PickAndSort {
    /// Builds the task; fails if an object has no bin of its colour, a node is out of range, or a
    /// needed node is unreachable.
    pub fn new(
        n_nodes: usize,
        edges: &[(usize, usize, f64)],
        start: usize,
        objects: Vec<SortObject>,
        bins: Vec<SortBin>,
    ) -> Result<Self, EnvError> {
        let parameter = |name, message: String| EnvError::Parameter { name, message };
        if objects.is_empty() || objects.len() > MAX_OBJECTS {
            return Err(parameter("objects", format!("{} objects; 1 to {MAX_OBJECTS} are supported", objects.len())));
        }
        for &(a, b, length) in edges {
            if a >= n_nodes || b >= n_nodes || length < 0.0 || !length.is_finite() {
                return Err(parameter(
                    "edges",
                    format!("edge {a}-{b} of length {length} m is invalid for {n_nodes} nodes"),
                ));
            }
        }
        if start >= n_nodes {
            return Err(parameter("start", format!("node {start} is not among the {n_nodes} nodes")));
        }
        let paths = ShortestPaths::floyd_warshall(n_nodes, edges);
        let mut bin_node = Vec::new();
        for object in &objects {
            let bin = bins.iter().find(|bin| bin.colour == object.colour).ok_or_else(|| {
                parameter("objects", format!("the {} {} has no {} bin", object.colour, object.kind, object.colour))
            })?;
            for node in [object.node, bin.node] {
                if node >= n_nodes || paths.distance(start, node).is_infinite() {
                    return Err(parameter("objects", format!("node {node} is missing or unreachable from the start")));
                }
            }
            bin_node.push(bin.node);
        }
        // A no-op must never pay: cost it more than any single pick can earn.
        let invalid_penalty = 1.0 + objects.iter().map(|o| o.value.abs()).fold(0.0, f64::max);
        let state = start << objects.len();
        Ok(Self { n_nodes, start, objects, bins, bin_node, paths, invalid_penalty, state })
    }

    /// The shipped example, after the seed's world: 10 nodes of floor lines (metres), a red and
    /// a blue dumbbell (value 100) and kettlebell (value 50), a red and a blue bin.
    pub fn example() -> Self {
        Self::parse(EXAMPLE, Path::new("<example>")).unwrap_or_else(|_| unreachable!("the built-in example parses"))
    }

    /// Parses an instance: lines `nodes N`, `start NODE`, `edge A B LENGTH_M`,
    /// `object KIND COLOUR VALUE NODE`, `bin COLOUR NODE`; `#` starts a comment.
    pub fn parse(text: &str, path: &Path) -> Result<Self, EnvError> {
        let bad = |line: usize, message: String| EnvError::Parse { path: PathBuf::from(path), line, message };
        let mut n_nodes = None;
        let mut start = 0;
        let (mut edges, mut objects, mut bins) = (Vec::new(), Vec::new(), Vec::new());
        for (index, raw) in text.lines().enumerate() {
            let line_no = index + 1;
            let line = raw.split('#').next().unwrap_or("").trim();
            let fields: Vec<&str> = line.split_whitespace().collect();
            let number = |i: usize| -> Result<f64, EnvError> {
                fields
                    .get(i)
                    .and_then(|f| f.parse::<f64>().ok())
                    .ok_or_else(|| bad(line_no, format!("field {} of `{line}` must be a number", i + 1)))
            };
            let node = |i: usize| -> Result<usize, EnvError> {
                fields
                    .get(i)
                    .and_then(|f| f.parse::<usize>().ok())
                    .ok_or_else(|| bad(line_no, format!("field {} of `{line}` must be a node number", i + 1)))
            };
            match fields.first() {
                None => {}
                Some(&"nodes") => n_nodes = Some(node(1)?),
                Some(&"start") => start = node(1)?,
                Some(&"edge") => edges.push((node(1)?, node(2)?, number(3)?)),
                Some(&"object") if fields.len() == 5 => objects.push(SortObject {
                    kind: fields[1].to_string(),
                    colour: fields[2].to_string(),
                    value: number(3)?,
                    node: node(4)?,
                }),
                Some(&"bin") if fields.len() == 3 => {
                    bins.push(SortBin { colour: fields[1].to_string(), node: node(2)? })
                }
                Some(other) => {
                    return Err(bad(
                        line_no,
                        format!(
                            "cannot read `{line}` (record `{other}`: expected nodes, start, edge, object KIND COLOUR VALUE NODE, bin COLOUR NODE)"
                        ),
                    ));
                }
            }
        }
        let n_nodes = n_nodes.ok_or_else(|| bad(1, "no `nodes N` line".into()))?;
        Self::new(n_nodes, &edges, start, objects, bins)
    }

    /// A random instance: a connected graph of `n_nodes` (a random spanning tree plus extra
    /// edges, lengths uniform in [1, 10) m), `m` objects of values 50 or 100 at random nodes in
    /// `n_colours` colours, one bin per colour. Same seed, same instance.
    pub fn random(n_nodes: usize, m: usize, n_colours: usize, seed: u64) -> Result<Self, EnvError> {
        if n_nodes < 2 || n_colours == 0 {
            return Err(EnvError::Parameter { name: "n_nodes", message: "need at least 2 nodes and 1 colour".into() });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut edges = Vec::new();
        for node in 1..n_nodes {
            edges.push((node, rng.random_range(0..node), rng.random_range(1.0..10.0)));
        }
        for _ in 0..n_nodes {
            let (a, b) = (rng.random_range(0..n_nodes), rng.random_range(0..n_nodes));
            if a != b {
                edges.push((a, b, rng.random_range(1.0..10.0)));
            }
        }
        let colours: Vec<String> = (0..n_colours).map(|c| format!("colour{c}")).collect();
        let bins = colours
            .iter()
            .map(|colour| SortBin { colour: colour.clone(), node: rng.random_range(0..n_nodes) })
            .collect();
        let objects = (0..m)
            .map(|_| {
                let heavy = rng.random_bool(0.5);
                SortObject {
                    kind: if heavy { "dumbbell" } else { "kettlebell" }.to_string(),
                    colour: colours[rng.random_range(0..n_colours)].clone(),
                    value: if heavy { 100.0 } else { 50.0 },
                    node: rng.random_range(0..n_nodes),
                }
            })
            .collect();
        Self::new(n_nodes, &edges, 0, objects, bins)
    }

    /// Number of graph nodes.
    pub fn n_nodes(&self) -> usize {
        self.n_nodes
    }

    /// The objects, in action order.
    pub fn objects(&self) -> &[SortObject] {
        &self.objects
    }

    /// The bins.
    pub fn bins(&self) -> &[SortBin] {
        &self.bins
    }

    /// The shortest paths between nodes.
    pub fn paths(&self) -> &ShortestPaths {
        &self.paths
    }

    /// The cost of choosing an object that is already sorted.
    pub fn invalid_penalty(&self) -> f64 {
        self.invalid_penalty
    }

    /// The start state (robot at the start node, nothing sorted).
    pub fn start_state(&self) -> usize {
        self.start << self.objects.len()
    }

    /// The distance (m) of action `object` from `node`: to the object, then to its bin.
    pub fn action_distance(&self, node: usize, object: usize) -> f64 {
        let at = self.objects[object].node;
        self.paths.distance(node, at) + self.paths.distance(at, self.bin_node[object])
    }

    fn outcome(&self, state: usize, object: usize) -> (usize, f64, bool) {
        let m = self.objects.len();
        let node = state >> m;
        let mask = state & ((1 << m) - 1);
        if mask & (1 << object) != 0 {
            return (state, -self.invalid_penalty, false);
        }
        let reward = self.objects[object].value - self.action_distance(node, object);
        let mask = mask | (1 << object);
        ((self.bin_node[object] << m) | mask, reward, mask == (1 << m) - 1)
    }

    /// The total reward of sorting the objects in `order` from the start (each once).
    pub fn order_return(&self, order: &[usize]) -> f64 {
        let mut state = self.start_state();
        let mut total = 0.0;
        for &object in order {
            let (next, reward, _) = self.outcome(state, object);
            total += reward;
            state = next;
        }
        total
    }

    /// The best order by trying all `m!` orders, and its return (the exact reference).
    pub fn brute_force(&self) -> (Vec<usize>, f64) {
        let m = self.objects.len();
        let mut order: Vec<usize> = (0..m).collect();
        let mut best = (order.clone(), self.order_return(&order));
        // Heap's algorithm, iterative: every permutation exactly once.
        let mut counters = vec![0; m];
        let mut i = 1;
        while i < m {
            if counters[i] < i {
                if i % 2 == 0 {
                    order.swap(0, i);
                } else {
                    order.swap(counters[i], i);
                }
                let value = self.order_return(&order);
                if value > best.1 {
                    best = (order.clone(), value);
                }
                counters[i] += 1;
                i = 1;
            } else {
                counters[i] = 0;
                i += 1;
            }
        }
        best
    }

    /// The order the greedy policy of `q` sorts the objects in, from the start state; stops after
    /// `m` actions or at a no-op (an unconverged table).
    pub fn greedy_order(&self, q: &QTable) -> Vec<usize> {
        let mut state = self.start_state();
        let mut order = Vec::new();
        for _ in 0..self.objects.len() {
            let object = q.greedy(state);
            let (next, _, done) = self.outcome(state, object);
            if next == state {
                break;
            }
            order.push(object);
            state = next;
            if done {
                break;
            }
        }
        order
    }

    /// The nodes the robot drives through to sort in `order`: shortest paths start → object →
    /// bin → next object …, without repeating a node at the joins.
    pub fn node_sequence(&self, order: &[usize]) -> Vec<usize> {
        let mut nodes = vec![self.start];
        let mut at = self.start;
        for &object in order {
            for target in [self.objects[object].node, self.bin_node[object]] {
                nodes.extend(self.paths.path(at, target).into_iter().skip(1));
                at = target;
            }
        }
        nodes
    }
}

impl Env for PickAndSort {
    type Observation = usize;
    type Action = usize;

    fn reset(&mut self, _seed: Option<u64>) -> (usize, Info) {
        self.state = self.start_state();
        (self.state, Info::new())
    }

    fn step(&mut self, action: &usize) -> Step<usize> {
        assert!(*action < self.objects.len(), "pick-and-sort action {action} is not an object");
        let (next, reward, terminated) = self.outcome(self.state, *action);
        self.state = next;
        Step { obs: next, reward, terminated, truncated: false, info: Info::new() }
    }

    fn observation_space(&self) -> Space {
        Space::discrete(self.n_nodes << self.objects.len())
    }

    fn action_space(&self) -> Space {
        Space::discrete(self.objects.len())
    }
}

impl FiniteMdp for PickAndSort {
    fn n_states(&self) -> usize {
        self.n_nodes << self.objects.len()
    }

    fn n_actions(&self) -> usize {
        self.objects.len()
    }

    fn transitions(&self, state: usize, action: usize) -> Vec<Transition> {
        let m = self.objects.len();
        if state & ((1 << m) - 1) == (1 << m) - 1 {
            return vec![Transition { probability: 1.0, next_state: state, reward: 0.0, terminal: true }];
        }
        let (next_state, reward, terminal) = self.outcome(state, action);
        vec![Transition { probability: 1.0, next_state, reward, terminal }]
    }
}

/// The shipped example (also ferrobot-learn's `tests/data/pick_and_sort_example.txt`).
const EXAMPLE: &str = "\
# The roomba seed's world: floor lines between 10 marked nodes (lengths in metres).
nodes 10
start 0
edge 0 1 1.0
edge 1 2 1.5
edge 2 3 1.0
edge 0 4 2.0
edge 4 5 1.0
edge 5 6 1.5
edge 1 5 2.0
edge 2 6 2.5
edge 3 7 2.0
edge 6 7 1.0
edge 4 8 1.5
edge 8 9 2.0
edge 5 9 2.5
# object KIND COLOUR VALUE NODE
object dumbbell red 100 3
object kettlebell red 50 8
object dumbbell blue 100 9
object kettlebell blue 50 2
# bin COLOUR NODE
bin red 7
bin blue 4
";
