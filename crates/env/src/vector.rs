//! Several copies of an environment stepped together — one after the other or in parallel —
//! with automatic resets.

#[cfg(feature = "parallel")]
use crate::env::Step;
use crate::env::{Env, Info, Space};
use crate::state::EnvState;
#[cfg(feature = "parallel")]
use rayon::prelude::*;

/// The result of one [`VecEnv::step`], one entry per sub-environment.
#[derive(Debug, Clone, PartialEq)]
pub struct VecStep<O> {
    /// The next observation of each env: the first observation of a new episode where that env's
    /// episode just ended (see [`final_obs`](Self::final_obs)).
    pub obs: Vec<O>,
    /// Rewards.
    pub rewards: Vec<f64>,
    /// Terminal-state flags.
    pub terminated: Vec<bool>,
    /// Truncation flags.
    pub truncated: Vec<bool>,
    /// For an env whose episode ended on this step, the episode's last observation (needed to
    /// bootstrap truncated episodes); `None` elsewhere.
    pub final_obs: Vec<Option<O>>,
    /// Each env's step info (for an env that reset, the info of the ending step).
    pub infos: Vec<Info>,
}

/// `n` environments stepped in lockstep, each reset automatically when its episode ends.
///
/// Resets happen in the same step (Gymnasium's `AutoresetMode.SAME_STEP`, Stable-Baselines3's
/// convention): the returned observation already belongs to the new episode and the old
/// episode's last observation is in [`VecStep::final_obs`]. `reset(Some(seed))` seeds env `i`
/// with `seed + i`, as Gymnasium's vector envs do.
#[derive(Debug, Clone)]
pub struct VecEnv<E> {
    envs: Vec<E>,
}

impl<E: Env> VecEnv<E> {
    /// Wraps the given environments (at least one).
    pub fn new(envs: Vec<E>) -> Self {
        assert!(!envs.is_empty(), "a VecEnv needs at least one environment");
        Self { envs }
    }

    /// `n` environments built by `make`.
    pub fn from_fn(n: usize, make: impl FnMut() -> E) -> Self {
        Self::new(std::iter::repeat_with(make).take(n).collect())
    }

    /// Number of sub-environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Always false: a VecEnv holds at least one env.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The sub-environments.
    pub fn envs(&self) -> &[E] {
        &self.envs
    }

    /// The observation space of one sub-environment.
    pub fn single_observation_space(&self) -> Space {
        self.envs[0].observation_space()
    }

    /// The action space of one sub-environment.
    pub fn single_action_space(&self) -> Space {
        self.envs[0].action_space()
    }

    /// Resets every env; env `i` gets `seed + i` when a seed is given.
    pub fn reset(&mut self, seed: Option<u64>) -> Vec<E::Observation> {
        self.envs.iter_mut().enumerate().map(|(i, env)| env.reset(seed.map(|s| s.wrapping_add(i as u64))).0).collect()
    }

    /// Steps env `i` with `actions[i]`, resetting those whose episode ends.
    pub fn step(&mut self, actions: &[E::Action]) -> VecStep<E::Observation> {
        assert_eq!(actions.len(), self.envs.len(), "one action per sub-environment");
        let n = self.envs.len();
        let mut out = VecStep {
            obs: Vec::with_capacity(n),
            rewards: Vec::with_capacity(n),
            terminated: Vec::with_capacity(n),
            truncated: Vec::with_capacity(n),
            final_obs: Vec::with_capacity(n),
            infos: Vec::with_capacity(n),
        };
        for (env, action) in self.envs.iter_mut().zip(actions) {
            let step = env.step(action);
            let done = step.done();
            out.rewards.push(step.reward);
            out.terminated.push(step.terminated);
            out.truncated.push(step.truncated);
            out.infos.push(step.info);
            if done {
                let (first, _) = env.reset(None);
                out.final_obs.push(Some(step.obs));
                out.obs.push(first);
            } else {
                out.final_obs.push(None);
                out.obs.push(step.obs);
            }
        }
        out
    }
}

/// Stepping and resetting the envs in parallel on rayon's threads. Each env owns its state and
/// random streams, so the results are [`step`](VecEnv::step)'s and [`reset`](VecEnv::reset)'s
/// exactly, whatever the thread scheduling (worth it for envs whose step is expensive, such as
/// a simulated world with a LiDAR). With the `parallel` feature.
#[cfg(feature = "parallel")]
impl<E> VecEnv<E>
where
    E: Env + Send,
    E::Observation: Send,
    E::Action: Sync,
{
    /// [`reset`](Self::reset), the envs in parallel.
    pub fn par_reset(&mut self, seed: Option<u64>) -> Vec<E::Observation> {
        self.envs
            .par_iter_mut()
            .enumerate()
            .map(|(i, env)| env.reset(seed.map(|s| s.wrapping_add(i as u64))).0)
            .collect()
    }

    /// [`step`](Self::step), the envs in parallel.
    pub fn par_step(&mut self, actions: &[E::Action]) -> VecStep<E::Observation> {
        assert_eq!(actions.len(), self.envs.len(), "one action per sub-environment");
        let outcomes: Vec<_> =
            self.envs.par_iter_mut().zip(actions.par_iter()).map(|(env, action)| step_one(env, action)).collect();
        gather(outcomes.len(), outcomes)
    }
}

/// One env's step and, where its episode ended, the first observation of the next one.
#[cfg(feature = "parallel")]
fn step_one<E: Env>(env: &mut E, action: &E::Action) -> (Step<E::Observation>, Option<E::Observation>) {
    let step = env.step(action);
    let first = step.done().then(|| env.reset(None).0);
    (step, first)
}

/// The `n` envs' outcomes, in order, as one [`VecStep`] (what [`VecEnv::step`] builds env by env).
#[cfg(feature = "parallel")]
fn gather<O>(n: usize, outcomes: impl IntoIterator<Item = (Step<O>, Option<O>)>) -> VecStep<O> {
    let mut out = VecStep {
        obs: Vec::with_capacity(n),
        rewards: Vec::with_capacity(n),
        terminated: Vec::with_capacity(n),
        truncated: Vec::with_capacity(n),
        final_obs: Vec::with_capacity(n),
        infos: Vec::with_capacity(n),
    };
    for (step, first) in outcomes {
        out.rewards.push(step.reward);
        out.terminated.push(step.terminated);
        out.truncated.push(step.truncated);
        out.infos.push(step.info);
        match first {
            Some(first) => {
                out.final_obs.push(Some(step.obs));
                out.obs.push(first);
            }
            None => {
                out.final_obs.push(None);
                out.obs.push(step.obs);
            }
        }
    }
    out
}

/// The number of envs, then each env's word count and words.
impl<E: EnvState> EnvState for VecEnv<E> {
    fn save_state(&self) -> Vec<u64> {
        let mut words = vec![self.envs.len() as u64];
        for env in &self.envs {
            let state = env.save_state();
            words.push(state.len() as u64);
            words.extend(state);
        }
        words
    }

    fn load_state(&mut self, words: &[u64]) -> bool {
        if words.first() != Some(&(self.envs.len() as u64)) {
            return false;
        }
        let mut rest = &words[1..];
        for env in &mut self.envs {
            let Some((&n, tail)) = rest.split_first() else { return false };
            let n = n as usize;
            if tail.len() < n || !env.load_state(&tail[..n]) {
                return false;
            }
            rest = &tail[n..];
        }
        rest.is_empty()
    }
}
