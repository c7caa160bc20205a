use super::nn::Neighbors;
use super::problem::steer;
use super::rrt_connect::{check_goal_bias, resolve_range};
use super::{ConfigSpace, PlanError, PlannerLimits, Problem, Solution};
use ferrobot_core::seeded_rng;
use rand::Rng;

/// RRT (LaValle 1998): one tree from the start, extended towards uniform samples (the goal with
/// probability `goal_bias`); stops when the goal state itself joins the tree.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rrt {
    /// Longest single extension; `None` uses 0.2 × the maximum extent (OMPL's default).
    pub range: Option<f64>,
    /// Probability of sampling the goal state itself (OMPL's default 0.05).
    pub goal_bias: f64,
}

impl Default for Rrt {
    fn default() -> Self {
        Self { range: None, goal_bias: 0.05 }
    }
}

impl Rrt {
    /// Plans from the problem's start to its goal with the random stream of `seed`.
    pub fn solve<S: ConfigSpace>(
        &self,
        problem: &Problem<S>,
        limits: &PlannerLimits,
        seed: u64,
    ) -> Result<Solution<S::State>, PlanError> {
        check_goal_bias(self.goal_bias)?;
        let budget = limits.start()?;
        let range = resolve_range(self.range, problem)?;
        let space = problem.space();
        let goal = problem.goal();
        let mut rng = seeded_rng(seed);
        let mut states = vec![problem.start().clone()];
        let mut parents = vec![usize::MAX];
        let mut nn = Neighbors::new(space, problem.start());
        nn.insert(space, &states, 0);
        let mut iterations = 0;
        let mut reached = (problem.start() == goal).then_some(0);
        while reached.is_none() && budget.allows(iterations) {
            iterations += 1;
            let q = if rng.random::<f64>() < self.goal_bias { goal.clone() } else { space.sample_uniform(&mut rng) };
            let near = nn.nearest(space, &states, &q);
            let new_state = steer(space, &states[near], &q, range);
            if !problem.motion_valid(&states[near], &new_state) {
                continue;
            }
            let is_goal = new_state == *goal;
            states.push(new_state);
            parents.push(near);
            nn.insert(space, &states, states.len() - 1);
            if is_goal {
                reached = Some(states.len() - 1);
            }
        }
        let elapsed = budget.began.elapsed();
        let Some(mut k) = reached else {
            return Err(PlanError::NotSolved { planner: "rrt", iterations, elapsed });
        };
        let mut path = Vec::new();
        while k != usize::MAX {
            path.push(states[k].clone());
            k = parents[k];
        }
        path.reverse();
        if path.len() == 1 {
            path.push(goal.clone());
        }
        Ok(Solution { length: problem.path_length(&path), path, iterations, nodes: states.len(), elapsed })
    }
}
