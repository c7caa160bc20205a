//! Finite MDPs with a known model — [`FiniteMdp`] and its [`Transition`]s, which the grid world and
//! the pick-and-sort robot implement for exact solution — and the action-value table
//! ([`QTable`]) over their states that tabular agents learn and greedy policies read.

/// Action values `Q(s, a)` of a finite MDP, stored row-major by state.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct QTable {
    n_states: usize,
    n_actions: usize,
    values: Vec<f64>,
}

impl QTable {
    /// A table of zeros.
    pub fn new(n_states: usize, n_actions: usize) -> Self {
        Self { n_states, n_actions, values: vec![0.0; n_states * n_actions] }
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// `Q(state, action)`.
    pub fn get(&self, state: usize, action: usize) -> f64 {
        self.values[state * self.n_actions + action]
    }

    /// Sets `Q(state, action)`.
    pub fn set(&mut self, state: usize, action: usize, value: f64) {
        self.values[state * self.n_actions + action] = value;
    }

    /// The values of one state.
    pub fn row(&self, state: usize) -> &[f64] {
        &self.values[state * self.n_actions..(state + 1) * self.n_actions]
    }

    /// `max_a Q(state, a)`.
    pub fn max(&self, state: usize) -> f64 {
        self.row(state).iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    /// The greedy action; ties go to the lowest index, so evaluation is deterministic.
    pub fn greedy(&self, state: usize) -> usize {
        let row = self.row(state);
        let mut best = 0;
        for (action, &value) in row.iter().enumerate() {
            if value > row[best] {
                best = action;
            }
        }
        best
    }
}

/// One possible outcome of an action in a [`FiniteMdp`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// Probability of this outcome.
    pub probability: f64,
    /// The state it leads to.
    pub next_state: usize,
    /// Its reward.
    pub reward: f64,
    /// Whether `next_state` is terminal (its value is 0).
    pub terminal: bool,
}

/// A finite MDP with a known model, for exact solution (ferrobot-learn's `value_iteration`).
pub trait FiniteMdp {
    /// Number of states.
    fn n_states(&self) -> usize;
    /// Number of actions (the same in every state).
    fn n_actions(&self) -> usize;
    /// The outcomes of `action` in `state`; probabilities sum to 1.
    fn transitions(&self, state: usize, action: usize) -> Vec<Transition>;
}
