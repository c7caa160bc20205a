//! Tabular reinforcement learning: Q-learning, SARSA, ε-greedy schedules and value iteration.

use crate::error::LearnError;
use ferrobot_env::{Env, FiniteMdp, QTable, Transition};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A value that changes with training progress: exploration rates, learning rates.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Schedule {
    /// The same value throughout.
    Constant(f64),
    /// From `start` to `end` linearly over the first `fraction` of training, then `end`.
    Linear {
        /// Value at the start.
        start: f64,
        /// Value from `fraction` of training on.
        end: f64,
        /// Share of training over which the value moves, in `(0, 1]`.
        fraction: f64,
    },
    /// `max(end, start · decay^t)` with `t` the training step.
    Exponential {
        /// Value at the start.
        start: f64,
        /// Floor.
        end: f64,
        /// Factor per step, in `(0, 1]`.
        decay: f64,
    },
}

impl Schedule {
    /// The value at `step` of `total` steps.
    pub fn value(&self, step: usize, total: usize) -> f64 {
        match *self {
            Schedule::Constant(value) => value,
            Schedule::Linear { start, end, fraction } => {
                let span = (fraction * total as f64).max(1.0);
                let progress = step as f64 / span;
                if progress >= 1.0 { end } else { start + (end - start) * progress }
            }
            Schedule::Exponential { start, end, decay } => (start * decay.powf(step as f64)).max(end),
        }
    }
}

/// A greedy action with ties broken uniformly at random (training: a zero-initialized table
/// must not always try action 0 first).
fn greedy_random_ties(q: &QTable, state: usize, rng: &mut ChaCha8Rng) -> usize {
    let best = q.max(state);
    let row = q.row(state);
    let ties = row.iter().filter(|&&v| v == best).count();
    let mut pick = rng.random_range(0..ties.max(1));
    for (action, &value) in row.iter().enumerate() {
        if value == best {
            if pick == 0 {
                return action;
            }
            pick -= 1;
        }
    }
    0
}

/// ε-greedy: a uniform action with probability `epsilon`, else a greedy one (ties at random).
fn epsilon_greedy(q: &QTable, state: usize, epsilon: f64, rng: &mut ChaCha8Rng) -> usize {
    if rng.random::<f64>() < epsilon { rng.random_range(0..q.n_actions()) } else { greedy_random_ties(q, state, rng) }
}

/// Hyperparameters of [`q_learning`] and [`sarsa`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TabularConfig {
    /// Environment steps to train for (the last episode is cut when the budget runs out).
    pub total_steps: usize,
    /// Learning rate α (per step, may decay).
    pub alpha: Schedule,
    /// Discount γ in `[0, 1]`; 1 suits episodic shortest-path tasks.
    pub gamma: f64,
    /// Exploration rate ε of the ε-greedy behaviour policy, scheduled over steps.
    pub epsilon: Schedule,
    /// Seed of the agent's random choices; the environment is reset with this seed once.
    pub seed: u64,
}

impl Default for TabularConfig {
    fn default() -> Self {
        Self {
            total_steps: 100_000,
            alpha: Schedule::Constant(0.1),
            gamma: 0.99,
            epsilon: Schedule::Linear { start: 0.5, end: 0.01, fraction: 0.8 },
            seed: 0,
        }
    }
}

/// A trained table and the learning curve that produced it.
#[derive(Debug, Clone, PartialEq)]
pub struct TabularOutcome {
    /// The learned action values.
    pub q: QTable,
    /// Undiscounted return of each finished training episode.
    pub episode_returns: Vec<f64>,
    /// Length of each finished training episode.
    pub episode_lengths: Vec<usize>,
    /// Environment step at which each finished episode ended.
    pub episode_end_steps: Vec<usize>,
}

#[derive(Clone, Copy, PartialEq)]
enum Target {
    /// Off-policy: bootstrap from `max_a Q(s', a)`.
    Max,
    /// On-policy: bootstrap from `Q(s', a')` with `a'` the next behaviour action.
    Sarsa,
}

fn check_config(config: &TabularConfig) -> Result<(), LearnError> {
    if !(0.0..=1.0).contains(&config.gamma) {
        return Err(LearnError::Parameter { name: "gamma", message: format!("{} is not in [0, 1]", config.gamma) });
    }
    Ok(())
}

fn table_size<E: Env<Observation = usize, Action = usize>>(env: &E) -> Result<(usize, usize), LearnError> {
    let n_states = env.observation_space().n().ok_or(LearnError::Parameter {
        name: "env",
        message: "tabular agents need a Discrete observation space".into(),
    })?;
    let n_actions = env
        .action_space()
        .n()
        .ok_or(LearnError::Parameter { name: "env", message: "tabular agents need a Discrete action space".into() })?;
    Ok((n_states, n_actions))
}

fn train<E: Env<Observation = usize, Action = usize>>(
    env: &mut E,
    config: &TabularConfig,
    target: Target,
    mut on_episode: impl FnMut(usize, f64),
) -> Result<TabularOutcome, LearnError> {
    check_config(config)?;
    let (n_states, n_actions) = table_size(env)?;
    let mut q = QTable::new(n_states, n_actions);
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let mut outcome = TabularOutcome {
        q: QTable::new(0, 0),
        episode_returns: Vec::new(),
        episode_lengths: Vec::new(),
        episode_end_steps: Vec::new(),
    };
    let total = config.total_steps;
    let mut step = 0;
    let mut seed = Some(config.seed);
    while step < total {
        let (mut state, _) = env.reset(seed.take());
        let mut action = epsilon_greedy(&q, state, config.epsilon.value(step, total), &mut rng);
        let mut episode_return = 0.0;
        let mut length = 0;
        loop {
            let transition = env.step(&action);
            step += 1;
            length += 1;
            episode_return += transition.reward;
            let next = transition.obs;
            let next_action = epsilon_greedy(&q, next, config.epsilon.value(step, total), &mut rng);
            // A terminal state has value 0; a truncated one keeps its value (bootstrap).
            let bootstrap = if transition.terminated {
                0.0
            } else {
                match target {
                    Target::Max => q.max(next),
                    Target::Sarsa => q.get(next, next_action),
                }
            };
            let alpha = config.alpha.value(step, total);
            let old = q.get(state, action);
            q.set(state, action, old + alpha * (transition.reward + config.gamma * bootstrap - old));
            state = next;
            action = next_action;
            if transition.done() {
                outcome.episode_returns.push(episode_return);
                outcome.episode_lengths.push(length);
                outcome.episode_end_steps.push(step);
                on_episode(step, episode_return);
                break;
            }
            if step >= total {
                break;
            }
        }
    }
    outcome.q = q;
    Ok(outcome)
}

/// Watkins' Q-learning (Sutton & Barto 2018, §6.5) with an ε-greedy behaviour policy.
pub fn q_learning<E: Env<Observation = usize, Action = usize>>(
    env: &mut E,
    config: &TabularConfig,
) -> Result<TabularOutcome, LearnError> {
    train(env, config, Target::Max, |_, _| {})
}

/// SARSA (Sutton & Barto 2018, §6.4): on-policy TD control with an ε-greedy policy.
pub fn sarsa<E: Env<Observation = usize, Action = usize>>(
    env: &mut E,
    config: &TabularConfig,
) -> Result<TabularOutcome, LearnError> {
    train(env, config, Target::Sarsa, |_, _| {})
}

/// Which tabular learner [`train_tabular`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum TabularAlgorithm {
    /// Off-policy Q-learning.
    QLearning,
    /// On-policy SARSA.
    Sarsa,
}

/// Runs `algorithm`, calling `on_episode(step, episode_return)` after every finished episode
/// (progress bars, learning curves).
pub fn train_tabular<E: Env<Observation = usize, Action = usize>>(
    env: &mut E,
    algorithm: TabularAlgorithm,
    config: &TabularConfig,
    on_episode: impl FnMut(usize, f64),
) -> Result<TabularOutcome, LearnError> {
    let target = match algorithm {
        TabularAlgorithm::QLearning => Target::Max,
        TabularAlgorithm::Sarsa => Target::Sarsa,
    };
    train(env, config, target, on_episode)
}

/// Runs the greedy policy of `q` for `episodes` episodes (reset with `seed`, `seed + 1`, …) and
/// returns each episode's undiscounted return. Wrap `env` in a time limit: a greedy policy can
/// loop forever.
pub fn evaluate_greedy<E: Env<Observation = usize, Action = usize>>(
    env: &mut E,
    q: &QTable,
    episodes: usize,
    seed: u64,
) -> Vec<f64> {
    ferrobot_env::evaluate_policy(env, |state| q.greedy(*state), episodes, seed)
}

/// The exact solution of a finite MDP.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueIterationOutcome {
    /// Optimal action values.
    pub q: QTable,
    /// Optimal state values `V*(s) = max_a Q*(s, a)`.
    pub values: Vec<f64>,
    /// Sweeps until the largest change fell below the tolerance.
    pub iterations: usize,
}

/// Value iteration (Bellman 1957; Sutton & Barto 2018, §4.4): repeats
/// `V(s) ← max_a Σ p (r + γ V(s'))` until no value changes by more than `tolerance`.
///
/// With `gamma = 1` it solves stochastic shortest-path problems whose every improper policy
/// has unbounded cost (each step costs something), such as the terrain grid.
pub fn value_iteration(
    mdp: &impl FiniteMdp,
    gamma: f64,
    tolerance: f64,
    max_iterations: usize,
) -> ValueIterationOutcome {
    let (n_states, n_actions) = (mdp.n_states(), mdp.n_actions());
    let model: Vec<Vec<Transition>> =
        (0..n_states * n_actions).map(|i| mdp.transitions(i / n_actions, i % n_actions)).collect();
    let mut values = vec![0.0; n_states];
    let mut q = QTable::new(n_states, n_actions);
    let mut iterations = 0;
    while iterations < max_iterations {
        iterations += 1;
        let mut delta: f64 = 0.0;
        for state in 0..n_states {
            for action in 0..n_actions {
                let value: f64 = model[state * n_actions + action]
                    .iter()
                    .map(|t| t.probability * (t.reward + if t.terminal { 0.0 } else { gamma * values[t.next_state] }))
                    .sum();
                q.set(state, action, value);
            }
            let best = q.max(state);
            delta = delta.max((best - values[state]).abs());
            values[state] = best;
        }
        if delta <= tolerance {
            break;
        }
    }
    ValueIterationOutcome { q, values, iterations }
}
