//! Replays Gymnasium's golden trajectories and counts every bit that differs.
//!
//! Format (one record a line, whitespace separated; see `tests/data/gym/SOURCE.txt`):
//! `T <env_id> <seed> <max_episode_steps> <n_state> <state as f64 bit patterns>` starts a
//! trajectory from a given internal state, and each following
//! `S <action> <reward bits> <terminated> <truncated> <state bits…> | <observation f32 bits…>` is one
//! step. Discrete actions are integers, continuous ones f32 bit patterns.

use crate::classic::{Acrobot, CartPole, MountainCarContinuous, Pendulum};
use crate::env::{Env, Space, Step};
use crate::error::EnvError;
use crate::wrappers::TimeLimit;
use std::path::{Path, PathBuf};

/// The outcome of replaying a golden file.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct GoldenReport {
    /// Trajectories replayed.
    pub trajectories: usize,
    /// Steps replayed.
    pub steps: usize,
    /// Steps whose observation, reward, flags or internal state differ in any bit.
    pub mismatches: usize,
    /// Trajectories whose initial state differs from what `reset(Some(seed))` draws (NumPy's
    /// PCG64 stream reproduced).
    pub reset_mismatches: usize,
    /// A description of the first few mismatching steps, for debugging.
    pub first_mismatches: Vec<String>,
}

/// One env behind the replay: set an internal state, step a parsed action, read the state back.
trait Replay {
    fn reset_with_seed(&mut self, seed: u64) -> Vec<f64>;
    fn start(&mut self, state: &[f64]);
    fn step_token(&mut self, token: &str) -> Option<Step<Vec<f32>>>;
    fn state(&self) -> Vec<f64>;
}

/// Discrete actions must lie in the space; continuous ones may lie outside (Gymnasium clips).
trait ValidAction {
    fn valid_in(&self, space: &Space) -> bool;
}

impl ValidAction for usize {
    fn valid_in(&self, space: &Space) -> bool {
        space.contains_discrete(*self as i64)
    }
}

impl ValidAction for Vec<f32> {
    fn valid_in(&self, space: &Space) -> bool {
        self.len() == space.flat_dim()
    }
}

fn valid_action<A: ValidAction>(space: &Space, action: &A) -> bool {
    action.valid_in(space)
}

fn parse_discrete(token: &str) -> Option<usize> {
    token.parse().ok()
}

fn parse_box(token: &str) -> Option<Vec<f32>> {
    u32::from_str_radix(token, 16).ok().map(|bits| vec![f32::from_bits(bits)])
}

macro_rules! replay_impl {
    ($env:ty, $n:literal, $parse:ident) => {
        impl Replay for TimeLimit<$env> {
            fn reset_with_seed(&mut self, seed: u64) -> Vec<f64> {
                self.reset(Some(seed));
                self.inner().state().to_vec()
            }
            fn start(&mut self, state: &[f64]) {
                self.reset(None);
                let mut s = [0.0; $n];
                s.copy_from_slice(state);
                self.inner_mut().set_state(s);
            }
            fn step_token(&mut self, token: &str) -> Option<Step<Vec<f32>>> {
                let action = $parse(token)?;
                if !valid_action(&self.action_space(), &action) {
                    return None;
                }
                Some(self.step(&action))
            }
            fn state(&self) -> Vec<f64> {
                self.inner().state().to_vec()
            }
        }
    };
}

replay_impl!(CartPole, 4, parse_discrete);
replay_impl!(Pendulum, 2, parse_box);
replay_impl!(MountainCarContinuous, 2, parse_box);
replay_impl!(Acrobot, 4, parse_discrete);

fn make_replay(id: &str, max_steps: usize) -> Option<(Box<dyn Replay>, usize)> {
    Some(match id {
        "CartPole-v1" => (Box::new(TimeLimit::new(CartPole::new(), max_steps)), 4),
        "Pendulum-v1" => (Box::new(TimeLimit::new(Pendulum::new(), max_steps)), 2),
        "MountainCarContinuous-v0" => (Box::new(TimeLimit::new(MountainCarContinuous::new(), max_steps)), 2),
        "Acrobot-v1" => (Box::new(TimeLimit::new(Acrobot::new(), max_steps)), 4),
        _ => return None,
    })
}

fn hex64(token: &str) -> Option<u64> {
    u64::from_str_radix(token, 16).ok()
}

fn hex32(token: &str) -> Option<u32> {
    u32::from_str_radix(token, 16).ok()
}

/// Replays a golden file.
pub fn check_golden_file(path: &Path) -> Result<GoldenReport, EnvError> {
    let text = std::fs::read_to_string(path).map_err(|source| EnvError::Io { path: path.to_path_buf(), source })?;
    check_golden(&text, path)
}

/// Replays golden text; `path` only names the input in errors.
pub fn check_golden(text: &str, path: &Path) -> Result<GoldenReport, EnvError> {
    let bad = |line: usize, message: String| EnvError::Parse { path: PathBuf::from(path), line, message };
    let mut report =
        GoldenReport { trajectories: 0, steps: 0, mismatches: 0, reset_mismatches: 0, first_mismatches: Vec::new() };
    let mut env: Option<(Box<dyn Replay>, String)> = None;
    let mut step_in_trajectory = 0;
    for (index, line) in text.lines().enumerate() {
        let line_no = index + 1;
        let fields: Vec<&str> = line.split_whitespace().collect();
        match fields.first() {
            None => continue,
            Some(&"T") => {
                if fields.len() < 5 {
                    return Err(bad(line_no, "a T record needs env id, seed, max steps and state size".into()));
                }
                let id = fields[1];
                let seed: u64 = fields[2].parse().map_err(|_| bad(line_no, format!("bad seed `{}`", fields[2])))?;
                let max_steps: usize =
                    fields[3].parse().map_err(|_| bad(line_no, format!("bad max steps `{}`", fields[3])))?;
                let (mut replay, n_state) =
                    make_replay(id, max_steps).ok_or_else(|| bad(line_no, format!("unknown environment `{id}`")))?;
                let state: Option<Vec<f64>> = fields[5..].iter().map(|t| hex64(t).map(f64::from_bits)).collect();
                let state = state.filter(|s| s.len() == n_state).ok_or_else(|| {
                    bad(line_no, format!("{id} needs {n_state} state values as 16-digit hex bit patterns"))
                })?;
                let seeded = replay.reset_with_seed(seed);
                if seeded.iter().map(|v| v.to_bits()).ne(state.iter().map(|v| v.to_bits())) {
                    report.reset_mismatches += 1;
                }
                replay.start(&state);
                report.trajectories += 1;
                step_in_trajectory = 0;
                env = Some((replay, id.to_string()));
            }
            Some(&"S") => {
                let Some((replay, id)) = env.as_mut() else {
                    return Err(bad(line_no, "an S record before any T record".into()));
                };
                let bar = fields
                    .iter()
                    .position(|f| *f == "|")
                    .ok_or_else(|| bad(line_no, "no `|` before the observation".into()))?;
                if bar < 5 {
                    return Err(bad(line_no, "an S record needs action, reward, terminated, truncated".into()));
                }
                let reward = hex64(fields[2]).ok_or_else(|| bad(line_no, format!("bad reward `{}`", fields[2])))?;
                let terminated = fields[3] == "1";
                let truncated = fields[4] == "1";
                let state: Option<Vec<u64>> = fields[5..bar].iter().map(|t| hex64(t)).collect();
                let obs: Option<Vec<u32>> = fields[bar + 1..].iter().map(|t| hex32(t)).collect();
                let (Some(state), Some(obs)) = (state, obs) else {
                    return Err(bad(line_no, "state and observation must be hex bit patterns".into()));
                };
                let step = replay
                    .step_token(fields[1])
                    .ok_or_else(|| bad(line_no, format!("bad action `{}` for {id}", fields[1])))?;
                report.steps += 1;
                step_in_trajectory += 1;
                let got_state: Vec<u64> = replay.state().iter().map(|v| v.to_bits()).collect();
                let got_obs: Vec<u32> = step.obs.iter().map(|v| v.to_bits()).collect();
                let ok = step.reward.to_bits() == reward
                    && step.terminated == terminated
                    && step.truncated == truncated
                    && got_state == state
                    && got_obs == obs;
                if !ok {
                    report.mismatches += 1;
                    if report.first_mismatches.len() < 5 {
                        report.first_mismatches.push(format!(
                            "line {line_no} ({id} step {step_in_trajectory}): reward {:016x} vs {reward:016x}, \
                             flags {}{} vs {}{}, state {got_state:016x?} vs {state:016x?}, obs {got_obs:08x?} vs {obs:08x?}",
                            step.reward.to_bits(),
                            u8::from(step.terminated),
                            u8::from(step.truncated),
                            u8::from(terminated),
                            u8::from(truncated),
                        ));
                    }
                }
            }
            Some(other) => return Err(bad(line_no, format!("unknown record `{other}` (expected T or S)"))),
        }
    }
    Ok(report)
}
