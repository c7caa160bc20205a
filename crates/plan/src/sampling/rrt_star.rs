use super::nn::Neighbors;
use super::problem::{steer, unit_ball_volume};
use super::rrt_connect::{check_goal_bias, resolve_range};
use super::{ConfigSpace, PlanError, PlannerLimits, Problem, Solution};
use ferrobot_core::seeded_rng;
use rand::Rng;

/// RRT* (Karaman & Frazzoli 2011): an RRT that picks each new state's cheapest parent among its
/// neighbours and rewires the neighbours through it. It runs until its limit (anytime) and
/// returns the best path found.
///
/// The neighbour radius is `r(n) = min(range, γ (ln n / n)^(1/d))` with
/// `γ = rewire_factor × 2 (1 + 1/d)^(1/d) (μ(X) / ζ_d)^(1/d)`, `μ(X)` the space's measure
/// (an upper bound on the free space's) and `ζ_d` the unit ball's volume: any `rewire_factor > 1`
/// satisfies the paper's condition for asymptotic optimality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrtStar {
    /// Longest single extension; `None` uses 0.2 × the maximum extent (OMPL's default).
    pub range: Option<f64>,
    /// Probability of sampling the goal state itself.
    pub goal_bias: f64,
    /// Multiplier on the Karaman–Frazzoli lower bound for γ (OMPL uses 1.1).
    pub rewire_factor: f64,
    /// Informed sampling (Gammell et al. 2014) once a path of cost `c` exists: samples with
    /// `d(start, q) + d(q, goal) ≥ c` cannot improve it and are redrawn (rejection sampling,
    /// valid in any metric space by the triangle inequality).
    pub informed: bool,
}

/// Redraws allowed per informed sample before falling back to the uniform draw, so a nearly
/// optimal path (a very thin ellipse) can't stall an iteration.
const INFORMED_ATTEMPTS: usize = 100;

impl Default for RrtStar {
    fn default() -> Self {
        Self { range: None, goal_bias: 0.05, rewire_factor: 1.1, informed: true }
    }
}

struct Node<T> {
    state: T,
    parent: usize,
    cost: f64,
    children: Vec<usize>,
}

const ROOT: usize = usize::MAX;

impl RrtStar {
    /// The neighbour radius for a tree of `n` states in `space`.
    pub fn radius<S: ConfigSpace>(&self, space: &S, n: usize, range: f64) -> f64 {
        let d = space.dimension() as f64;
        let gamma = self.rewire_factor
            * 2.0
            * (1.0 + 1.0 / d).powf(1.0 / d)
            * (space.measure() / unit_ball_volume(space.dimension())).powf(1.0 / d);
        let n = n.max(2) as f64;
        range.min(gamma * (n.ln() / n).powf(1.0 / d))
    }

    /// Plans until `limits` run out and returns the best path found.
    pub fn solve<S: ConfigSpace>(
        &self,
        problem: &Problem<S>,
        limits: &PlannerLimits,
        seed: u64,
    ) -> Result<Solution<S::State>, PlanError> {
        check_goal_bias(self.goal_bias)?;
        if !(self.rewire_factor > 1.0 && self.rewire_factor.is_finite()) {
            return Err(PlanError::InvalidParameter {
                field: "rewire_factor",
                reason: format!("must be > 1 for asymptotic optimality, got {}", self.rewire_factor),
            });
        }
        let budget = limits.start()?;
        let range = resolve_range(self.range, problem)?;
        let space = problem.space();
        let goal = problem.goal();
        let mut rng = seeded_rng(seed);
        // States are kept in their own vector so nearest-neighbour scans stay contiguous.
        let mut states = vec![problem.start().clone()];
        let mut nn = Neighbors::new(space, problem.start());
        nn.insert(space, &states, 0);
        let mut nodes = vec![Node { state: problem.start().clone(), parent: ROOT, cost: 0.0, children: Vec::new() }];
        let mut goal_node = (problem.start() == goal).then_some(0);
        let mut iterations = 0;
        let mut near: Vec<(usize, f64)> = Vec::new();
        while budget.allows(iterations) {
            iterations += 1;
            let q = if rng.random::<f64>() < self.goal_bias {
                goal.clone()
            } else {
                let mut q = space.sample_uniform(&mut rng);
                if let (true, Some(g)) = (self.informed, goal_node) {
                    let best = nodes[g].cost;
                    for _ in 0..INFORMED_ATTEMPTS {
                        if space.distance(problem.start(), &q) + space.distance(&q, goal) < best {
                            break;
                        }
                        q = space.sample_uniform(&mut rng);
                    }
                }
                q
            };
            let nearest_index = nn.nearest(space, &states, &q);
            let new_state = steer(space, &states[nearest_index], &q, range);
            let is_goal = new_state == *goal;
            if is_goal && goal_node.is_some() {
                continue;
            }
            if !problem.motion_valid(&states[nearest_index], &new_state) {
                continue;
            }
            let r = self.radius(space, states.len() + 1, range);
            near.clear();
            nn.within(space, &states, &new_state, r, &mut near);
            if !near.iter().any(|&(i, _)| i == nearest_index) {
                near.push((nearest_index, space.distance(&states[nearest_index], &new_state)));
            }
            // Cheapest parent first, so the first motion that validates is the best one.
            near.sort_by(|a, b| (nodes[a.0].cost + a.1).total_cmp(&(nodes[b.0].cost + b.1)).then(a.0.cmp(&b.0)));
            let mut parent = nearest_index;
            let mut parent_cost = nodes[nearest_index].cost + space.distance(&states[nearest_index], &new_state);
            for &(i, d) in &near {
                let c = nodes[i].cost + d;
                if c >= parent_cost {
                    break;
                }
                if problem.motion_valid(&states[i], &new_state) {
                    parent = i;
                    parent_cost = c;
                    break;
                }
            }
            let new_index = nodes.len();
            nodes.push(Node { state: new_state.clone(), parent, cost: parent_cost, children: Vec::new() });
            nodes[parent].children.push(new_index);
            states.push(new_state);
            nn.insert(space, &states, new_index);
            if is_goal {
                goal_node = Some(new_index);
            }
            // Rewire: route neighbours through the new state where that is cheaper.
            for &(i, d) in &near {
                if i == parent || i == 0 {
                    continue;
                }
                let c = parent_cost + d;
                if c < nodes[i].cost && problem.motion_valid(&states[new_index], &states[i]) {
                    let old_parent = nodes[i].parent;
                    nodes[old_parent].children.retain(|&k| k != i);
                    nodes[i].parent = new_index;
                    nodes[new_index].children.push(i);
                    let delta = nodes[i].cost - c;
                    // Every descendant gets cheaper by the same amount.
                    let mut stack = vec![i];
                    while let Some(k) = stack.pop() {
                        nodes[k].cost -= delta;
                        stack.extend_from_slice(&nodes[k].children);
                    }
                }
            }
        }
        let elapsed = budget.began.elapsed();
        let Some(g) = goal_node else {
            return Err(PlanError::NotSolved { planner: "rrt-star", iterations, elapsed });
        };
        let mut path = Vec::new();
        let mut k = g;
        while k != ROOT {
            path.push(nodes[k].state.clone());
            k = nodes[k].parent;
        }
        path.reverse();
        if path.len() == 1 {
            path.push(goal.clone());
        }
        Ok(Solution { length: problem.path_length(&path), path, iterations, nodes: nodes.len(), elapsed })
    }
}
