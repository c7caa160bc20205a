use super::nn::Neighbors;
use super::problem::steer;
use super::{ConfigSpace, PlanError, PlannerLimits, Problem, Solution};
use ferrobot_core::seeded_rng;

/// RRT-Connect (Kuffner & LaValle 2000): two trees, one from the start and one from the goal,
/// grown alternately; each new state is greedily connected to the other tree.
///
/// Not asymptotically optimal: it stops at the first path. Shortcut the result with
/// [`super::shortcut`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RrtConnect {
    /// Longest single extension; `None` uses OMPL's default, 0.2 × the maximum extent.
    pub range: Option<f64>,
}

#[derive(PartialEq)]
enum Extend {
    Trapped,
    Advanced,
    Reached,
}

struct Tree<T> {
    states: Vec<T>,
    parents: Vec<usize>,
    nn: Neighbors,
}

impl<T: Clone> Tree<T> {
    fn new<S: ConfigSpace<State = T>>(space: &S, root: T) -> Self {
        let mut nn = Neighbors::new(space, &root);
        let states = vec![root];
        nn.insert(space, &states, 0);
        Self { states, parents: vec![usize::MAX], nn }
    }

    /// States from `node` up to the root.
    fn branch(&self, mut node: usize) -> Vec<T> {
        let mut out = Vec::new();
        loop {
            out.push(self.states[node].clone());
            if self.parents[node] == usize::MAX {
                return out;
            }
            node = self.parents[node];
        }
    }
}

fn extend<S: ConfigSpace>(problem: &Problem<S>, tree: &mut Tree<S::State>, q: &S::State, range: f64) -> Extend {
    let space = problem.space();
    let near = tree.nn.nearest(space, &tree.states, q);
    let target = steer(space, &tree.states[near], q, range);
    if !problem.motion_valid(&tree.states[near], &target) {
        return Extend::Trapped;
    }
    let reached = target == *q;
    tree.states.push(target);
    tree.parents.push(near);
    tree.nn.insert(space, &tree.states, tree.states.len() - 1);
    if reached { Extend::Reached } else { Extend::Advanced }
}

impl RrtConnect {
    /// Plans from the problem's start to its goal with the random stream of `seed`.
    pub fn solve<S: ConfigSpace>(
        &self,
        problem: &Problem<S>,
        limits: &PlannerLimits,
        seed: u64,
    ) -> Result<Solution<S::State>, PlanError> {
        let budget = limits.start()?;
        let range = resolve_range(self.range, problem)?;
        let space = problem.space();
        let mut rng = seeded_rng(seed);
        let mut trees = [Tree::new(space, problem.start().clone()), Tree::new(space, problem.goal().clone())];
        let mut iterations = 0;
        // Index of the tree grown this iteration: 0 = start tree.
        let mut a = 0;
        while budget.allows(iterations) {
            iterations += 1;
            let q = space.sample_uniform(&mut rng);
            let (first, second) = trees.split_at_mut(1);
            let (grow, other) = if a == 0 { (&mut first[0], &mut second[0]) } else { (&mut second[0], &mut first[0]) };
            if extend(problem, grow, &q, range) != Extend::Trapped {
                let new_state = grow.states.last().cloned().unwrap_or_else(|| q.clone());
                let mut step = extend(problem, other, &new_state, range);
                while step == Extend::Advanced {
                    step = extend(problem, other, &new_state, range);
                }
                if step == Extend::Reached {
                    let mut from_grow = grow.branch(grow.states.len() - 1);
                    let mut from_other = other.branch(other.states.len() - 1);
                    // Both branches start at the shared state; keep it once.
                    from_grow.reverse();
                    from_other.remove(0);
                    from_grow.extend(from_other);
                    let mut path = from_grow;
                    if a == 1 {
                        path.reverse();
                    }
                    let nodes = trees[0].states.len() + trees[1].states.len();
                    return Ok(Solution {
                        length: problem.path_length(&path),
                        path,
                        iterations,
                        nodes,
                        elapsed: budget.began.elapsed(),
                    });
                }
            }
            a = 1 - a;
        }
        Err(PlanError::NotSolved { planner: "rrt-connect", iterations, elapsed: budget.began.elapsed() })
    }
}

/// Rejects a goal bias outside [0, 1] (shared by RRT and RRT*).
pub(crate) fn check_goal_bias(goal_bias: f64) -> Result<(), PlanError> {
    if (0.0..=1.0).contains(&goal_bias) {
        Ok(())
    } else {
        Err(PlanError::InvalidParameter { field: "goal_bias", reason: format!("must be in [0, 1], got {goal_bias}") })
    }
}

/// The extension range: given, or 0.2 × the maximum extent as in OMPL.
pub(crate) fn resolve_range<S: ConfigSpace>(range: Option<f64>, problem: &Problem<S>) -> Result<f64, PlanError> {
    match range {
        None => Ok(0.2 * problem.space().maximum_extent()),
        Some(r) if r > 0.0 && r.is_finite() => Ok(r),
        Some(r) => Err(PlanError::InvalidParameter { field: "range", reason: format!("must be > 0, got {r}") }),
    }
}
