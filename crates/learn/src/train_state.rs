//! The resumable state of a run and how a run saves and resumes ([`TrainOptions`]).
//!
//! DQN, PPO, TD3/DDPG and SAC share one layout: networks with their Adam moments, target
//! networks, optimizers, random generators, replay buffers, the environment's own state (its
//! generator included), counters and the learning curve, each trainer writing its part with a
//! [`StateWriter`]. REINFORCE keeps its own older layout (the same two files: Adam's moments and
//! step counts, the generator's position, the step / episode / update counters and the curve).
//!
//! Tensors go to `train_state.safetensors`, everything else to `train_state.json`, next to the
//! policy checkpoint every run writes. [`drive`] runs any [`Resumable`] trainer to its budget
//! with periodic checkpoints, an optional early stop and an optional resume, so an interrupted
//! run continued with the same budget ends with the same bytes as one that never stopped.

use crate::checkpoint::{
    StateReader, StateWriter, bad, check_network, f32_tensor, flat, insert_moments, insert_network, io_error,
    read_json, read_moments, read_network, read_tensors,
};
use crate::curve::{LearningCurve, write_file};
use crate::dqn::DqnTrainer;
use crate::error::LearnError;
use crate::ppo::PpoTrainer;
use crate::progress::Progress;
use crate::reinforce::{PolicyAction, PolicyHead, ReinforceAgent, ReinforceTrainer};
use crate::request::{Algorithm, CheckpointFile, CheckpointInfo, TrainRequest};
use crate::sac::SacTrainer;
use crate::td3::Td3Trainer;
use ferrobot_env::{Env, EnvState};
use ferrobot_nn::{Adam, LrSchedule, Tensor, TensorData, to_safetensors};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// How a training run saves and resumes, beyond what it trains.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrainOptions {
    /// Save a resumable checkpoint into the output folder whenever the step count crosses a
    /// multiple of this (at the end of the update that crosses it).
    pub checkpoint_every: Option<usize>,
    /// Continue the run saved in this folder (its hyperparameters and seed; env and algorithm
    /// must match the request).
    pub resume: Option<PathBuf>,
    /// Stop (with a resumable checkpoint) after the update that reaches this many steps, as an
    /// interrupted run would; the schedule still spans the request's whole budget.
    pub stop_after: Option<usize>,
    /// Replace the algorithm's default learning-rate schedule.
    pub lr_schedule: Option<LrSchedule>,
}

/// A trainer that advances in pieces and saves and restores its whole state.
pub(crate) trait Resumable {
    /// Environment steps taken.
    fn steps(&self) -> usize;
    /// Whether the budget is spent.
    fn finished(&self) -> bool;
    /// Trains towards `until` steps: exactly there for per-step algorithms, to the first
    /// update boundary at or past it for rollout-based ones (never past the budget).
    fn advance(&mut self, until: usize, on_episode: &mut dyn FnMut(usize, f64)) -> Result<(), LearnError>;
    /// Everything [`load_state`](Self::load_state) needs.
    fn save_state(&self, state: &mut StateWriter);
    /// Restores a saved state into a trainer built with the run's hyperparameters.
    fn load_state(&mut self, state: &StateReader) -> Result<(), LearnError>;
    /// The policy checkpoint's tensors (what `rl eval` reads).
    fn policy_tensors(&self) -> BTreeMap<String, Tensor>;
}

/// The hyperparameters a resumed run continues with: the checkpoint's, which must be for the
/// request's env and algorithm. `None` without `--resume`.
pub(crate) fn resumed_info(
    options: &TrainOptions,
    request: &TrainRequest,
) -> Result<Option<CheckpointInfo>, LearnError> {
    options.resume.as_deref().map(|dir| checkpoint_for(dir, request)).transpose()
}

/// The `checkpoint.json` in `dir`, which must be for `request`'s env and algorithm (checked
/// before its hyperparameters are read).
fn checkpoint_for(dir: &Path, request: &TrainRequest) -> Result<CheckpointInfo, LearnError> {
    let path = dir.join("checkpoint.json");
    let file: CheckpointFile = read_json(&path)?;
    let (env, algo) = (&file.request.env, &file.request.algo);
    if *env != request.env || algo != request.algorithm.name() {
        return Err(bad(
            &path,
            format!("the checkpoint is {env} {algo}; cannot resume it as {} {}", request.env, request.algorithm.name()),
        ));
    }
    CheckpointInfo::try_from(file).map_err(|message| bad(&path, message))
}

/// What [`drive`] leaves besides the trained trainer.
pub(crate) struct Driven {
    pub(crate) curve: LearningCurve,
    /// The step the run resumed at, if it did.
    pub(crate) resumed_at: Option<usize>,
}

fn save(run: &impl Resumable, info: &CheckpointInfo, curve: &LearningCurve, out_dir: &Path) -> Result<(), LearnError> {
    write_deep_run(out_dir, info, &run.policy_tensors(), curve)?;
    let mut state = StateWriter::new(&info.request.env, info.request.algorithm.name(), run.steps());
    run.save_state(&mut state);
    state.curve(curve);
    state.write(out_dir)
}

/// Trains `run` (restored from `options.resume` first, if given) to its budget or to
/// `options.stop_after`, checkpointing every `options.checkpoint_every` steps and at the end.
pub(crate) fn drive(
    run: &mut impl Resumable,
    info: &CheckpointInfo,
    options: &TrainOptions,
    out_dir: &Path,
    progress: &dyn Progress,
    window: usize,
) -> Result<Driven, LearnError> {
    let mut curve = LearningCurve::default();
    let mut resumed_at = None;
    if let Some(dir) = &options.resume {
        let state = StateReader::open(dir, &info.request.env, info.request.algorithm.name())?;
        run.load_state(&state)?;
        curve = state.curve()?;
        resumed_at = Some(run.steps());
    }
    let every = options.checkpoint_every.filter(|e| *e > 0);
    let stop = options.stop_after.unwrap_or(usize::MAX);
    progress.start(info.request.steps, run.steps());
    while !run.finished() && run.steps() < stop {
        let before = run.steps();
        let until = every.map_or(usize::MAX, |e| (before / e + 1) * e).min(stop);
        run.advance(until, &mut |step, episode_return| {
            curve.push(step, episode_return);
            progress.advance(step);
            progress.message(format!("return (last {window}) {:.1}", curve.recent_mean(window)));
        })?;
        let crossed = every.is_some_and(|e| run.steps() / e > before / e);
        if crossed && run.steps() < stop && !run.finished() {
            save(run, info, &curve, out_dir)?;
        }
    }
    progress.finish();
    save(run, info, &curve, out_dir)?;
    Ok(Driven { curve, resumed_at })
}

/// The hyperparameter set `name` of a resumed checkpoint, or an error naming the file.
pub(crate) fn saved_config<T: Clone>(options: &TrainOptions, config: Option<&T>, name: &str) -> Result<T, LearnError> {
    let dir = options.resume.clone().unwrap_or_default();
    config.cloned().ok_or_else(|| bad(&dir.join("checkpoint.json"), format!("no `{name}` hyperparameters")))
}

/// An environment of the crate's runs: one with Gymnasium's contract whose state saves.
pub(crate) trait StatefulEnv<A>: Env<Observation = Vec<f32>, Action = A> + EnvState {}

impl<A, T: Env<Observation = Vec<f32>, Action = A> + EnvState + ?Sized> StatefulEnv<A> for T {}

/// A single-env trainer (DQN, TD3/DDPG, SAC) and the environment it trains on, as one
/// resumable run.
pub(crate) struct EnvRun<T, E> {
    pub(crate) trainer: T,
    pub(crate) env: E,
}

/// The one [`Resumable`] of every single-env trainer: the trainer's own state plus its env's.
macro_rules! resumable_env_run {
    ($trainer:ty, $action:ty) => {
        impl<E: StatefulEnv<$action>> Resumable for EnvRun<$trainer, E> {
            fn steps(&self) -> usize {
                self.trainer.steps()
            }

            fn finished(&self) -> bool {
                self.trainer.finished()
            }

            fn advance(&mut self, until: usize, on_episode: &mut dyn FnMut(usize, f64)) -> Result<(), LearnError> {
                self.trainer.advance(&mut self.env, until, on_episode)
            }

            fn save_state(&self, state: &mut StateWriter) {
                self.trainer.save_state(state);
                state.env("env_state", &self.env);
            }

            fn load_state(&mut self, state: &StateReader) -> Result<(), LearnError> {
                self.trainer.load_state(state)?;
                state.env("env_state", &mut self.env)
            }

            fn policy_tensors(&self) -> BTreeMap<String, Tensor> {
                self.trainer.policy_tensors()
            }
        }
    };
}

resumable_env_run!(DqnTrainer, usize);
resumable_env_run!(Td3Trainer, Vec<f32>);
resumable_env_run!(SacTrainer, Vec<f32>);

impl DqnTrainer {
    /// The policy checkpoint: the online Q-network.
    fn policy_tensors(&self) -> BTreeMap<String, Tensor> {
        let mut tensors = BTreeMap::new();
        insert_network(&mut tensors, "q_net.q_net", &self.agent().q_net);
        tensors
    }
}

impl Td3Trainer {
    /// The policy checkpoint: the actor and the action bounds.
    fn policy_tensors(&self) -> BTreeMap<String, Tensor> {
        let agent = self.agent();
        let mut tensors = BTreeMap::new();
        insert_network(&mut tensors, "actor.mu", &agent.actor);
        with_bounds(tensors, &agent.low, &agent.high)
    }
}

impl SacTrainer {
    /// The policy checkpoint: the actor and the action bounds.
    fn policy_tensors(&self) -> BTreeMap<String, Tensor> {
        let agent = self.agent();
        let mut tensors = BTreeMap::new();
        insert_network(&mut tensors, "actor.net", &agent.actor);
        with_bounds(tensors, &agent.low, &agent.high)
    }
}

fn with_bounds(mut tensors: BTreeMap<String, Tensor>, low: &[f32], high: &[f32]) -> BTreeMap<String, Tensor> {
    tensors.insert("action_low".into(), flat(low));
    tensors.insert("action_high".into(), flat(high));
    tensors
}

/// A PPO run: the trainer owns its vector env.
impl<E: StatefulEnv<usize>> Resumable for PpoTrainer<E> {
    fn steps(&self) -> usize {
        PpoTrainer::steps(self)
    }

    fn finished(&self) -> bool {
        PpoTrainer::finished(self)
    }

    fn advance(&mut self, until: usize, on_episode: &mut dyn FnMut(usize, f64)) -> Result<(), LearnError> {
        PpoTrainer::advance(self, until, on_episode);
        Ok(())
    }

    fn save_state(&self, state: &mut StateWriter) {
        PpoTrainer::save_state(self, state);
        state.env("envs_state", &self.envs);
    }

    fn load_state(&mut self, state: &StateReader) -> Result<(), LearnError> {
        PpoTrainer::load_state(self, state)?;
        state.env("envs_state", &mut self.envs)
    }

    fn policy_tensors(&self) -> BTreeMap<String, Tensor> {
        let agent = self.agent();
        let mut tensors = BTreeMap::new();
        insert_network(&mut tensors, "actor", &agent.actor);
        insert_network(&mut tensors, "critic", &agent.critic);
        tensors
    }
}

/// What `train_state.json` holds (the tensors are in `train_state.safetensors`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct TrainState {
    step: usize,
    episode: u64,
    updates: usize,
    /// ChaCha8's key as 64 hex digits, its stream and its word position (a decimal u128).
    rng_seed: String,
    rng_stream: u64,
    rng_word_pos: String,
    actor_adam: Adam,
    baseline_adam: Adam,
    log_std_adam: Adam,
}

fn policy_tensors(agent: &ReinforceAgent) -> BTreeMap<String, Tensor> {
    let mut tensors = BTreeMap::new();
    insert_network(&mut tensors, "actor", &agent.actor);
    if let Some(baseline) = &agent.baseline {
        insert_network(&mut tensors, "baseline", baseline);
    }
    if let PolicyHead::Gaussian { low, high } = &agent.head {
        tensors.insert("log_std".into(), flat(&agent.log_std));
        tensors.insert("action_low".into(), flat(low));
        tensors.insert("action_high".into(), flat(high));
    }
    tensors
}

/// Writes a REINFORCE run's policy checkpoint and train state into `dir`.
pub(crate) fn save_reinforce(
    dir: &Path,
    info: &CheckpointInfo,
    trainer: &ReinforceTrainer,
    curve: &LearningCurve,
) -> Result<(), LearnError> {
    write_deep_run(dir, info, &policy_tensors(&trainer.agent()), curve)?;
    let mut tensors = BTreeMap::new();
    insert_moments(&mut tensors, "actor", &trainer.actor);
    if let Some(baseline) = &trainer.baseline {
        insert_moments(&mut tensors, "baseline", baseline);
    }
    tensors.insert("log_std.exp_avg".into(), flat(&trainer.log_std.m));
    tensors.insert("log_std.exp_avg_sq".into(), flat(&trainer.log_std.v));
    let steps: Vec<f64> = curve.points.iter().map(|p| p.0 as f64).collect();
    let returns: Vec<f64> = curve.points.iter().map(|p| p.1).collect();
    tensors.insert("curve.step".into(), Tensor { shape: vec![steps.len()], data: TensorData::F64(steps) });
    tensors.insert("curve.return".into(), Tensor { shape: vec![returns.len()], data: TensorData::F64(returns) });
    write_file(&dir.join("train_state.safetensors"), &to_safetensors(&tensors, &BTreeMap::new()))?;
    let seed: String = trainer.rng.get_seed().iter().map(|b| format!("{b:02x}")).collect();
    let state = TrainState {
        step: trainer.step,
        episode: trainer.episode,
        updates: trainer.updates,
        rng_seed: seed,
        rng_stream: trainer.rng.get_stream(),
        rng_word_pos: trainer.rng.get_word_pos().to_string(),
        actor_adam: trainer.actor_adam.clone(),
        baseline_adam: trainer.baseline_adam.clone(),
        log_std_adam: trainer.log_std_adam.clone(),
    };
    let json = serde_json::to_string_pretty(&state)
        .map_err(|e| LearnError::Parameter { name: "train_state", message: e.to_string() })?;
    write_file(&dir.join("train_state.json"), json.as_bytes())
}

/// Rebuilds the trainer and curve saved in `dir` for `env`.
pub(crate) fn load_reinforce<E>(
    dir: &Path,
    request: &TrainRequest,
    env: &E,
) -> Result<(ReinforceTrainer, LearningCurve), LearnError>
where
    E: Env<Observation = Vec<f32>>,
    E::Action: PolicyAction,
{
    let info = checkpoint_for(dir, request)?;
    let Algorithm::Reinforce(config) = info.request.algorithm else {
        return Err(bad(&dir.join("checkpoint.json"), "no `reinforce` hyperparameters".into()));
    };
    let mut trainer = ReinforceTrainer::new(env, &config)?;
    let policy_path = dir.join("checkpoint.safetensors");
    let policy = read_tensors(&policy_path)?;
    let sizes = trainer.actor.sizes();
    let squash = trainer.actor.has_tanh_output();
    let actor = read_network(&policy, "actor", &policy_path)?.with_tanh_hidden();
    trainer.actor = if squash { actor.with_tanh_output() } else { actor };
    check_network(&trainer.actor, sizes[0], sizes[sizes.len() - 1], "actor", &policy_path)?;
    if trainer.actor.sizes() != sizes {
        return Err(bad(
            &policy_path,
            format!("actor has layer sizes {:?}; the run needs {sizes:?}", trainer.actor.sizes()),
        ));
    }
    let state_path = dir.join("train_state.safetensors");
    let state_tensors = read_tensors(&state_path)?;
    read_moments(&state_tensors, "actor", &mut trainer.actor, &state_path)?;
    if let Some(fresh) = &trainer.baseline {
        let baseline = read_network(&policy, "baseline", &policy_path)?.with_tanh_hidden();
        if baseline.sizes() != fresh.sizes() {
            return Err(bad(&policy_path, format!("baseline has layer sizes {:?}", baseline.sizes())));
        }
        let mut baseline = baseline;
        read_moments(&state_tensors, "baseline", &mut baseline, &state_path)?;
        trainer.baseline = Some(baseline);
    }
    if !trainer.log_std.value.is_empty() {
        let n = trainer.log_std.value.len();
        let value = f32_tensor(&policy, "log_std", &policy_path)?;
        let m = f32_tensor(&state_tensors, "log_std.exp_avg", &state_path)?;
        let v = f32_tensor(&state_tensors, "log_std.exp_avg_sq", &state_path)?;
        if value.len() != n || m.len() != n || v.len() != n {
            return Err(bad(&state_path, format!("log_std needs {n} values")));
        }
        (trainer.log_std.value, trainer.log_std.m, trainer.log_std.v) = (value, m, v);
    }
    let curve_steps = match state_tensors.get("curve.step").map(|t| &t.data) {
        Some(TensorData::F64(values)) => values.clone(),
        _ => return Err(bad(&state_path, "no F64 tensor `curve.step`".into())),
    };
    let curve_returns = match state_tensors.get("curve.return").map(|t| &t.data) {
        Some(TensorData::F64(values)) if values.len() == curve_steps.len() => values.clone(),
        _ => return Err(bad(&state_path, "no F64 tensor `curve.return` as long as `curve.step`".into())),
    };
    let curve = LearningCurve { points: curve_steps.iter().map(|s| *s as usize).zip(curve_returns).collect() };
    let json_path = dir.join("train_state.json");
    let state: TrainState = read_json(&json_path)?;
    let mut seed = [0u8; 32];
    let digits = state.rng_seed.as_bytes();
    if digits.len() != 64 {
        return Err(bad(&json_path, "rng_seed must be 64 hex digits".into()));
    }
    for (byte, pair) in seed.iter_mut().zip(digits.chunks(2)) {
        let text = std::str::from_utf8(pair).unwrap_or("");
        *byte = u8::from_str_radix(text, 16).map_err(|_| bad(&json_path, "rng_seed must be 64 hex digits".into()))?;
    }
    let word_pos: u128 =
        state.rng_word_pos.parse().map_err(|_| bad(&json_path, "rng_word_pos must be a decimal integer".into()))?;
    let mut rng = <ChaCha8Rng as rand::SeedableRng>::from_seed(seed);
    rng.set_stream(state.rng_stream);
    rng.set_word_pos(word_pos);
    trainer.rng = rng;
    trainer.step = state.step;
    trainer.episode = state.episode;
    trainer.updates = state.updates;
    trainer.actor_adam = state.actor_adam;
    trainer.baseline_adam = state.baseline_adam;
    trainer.log_std_adam = state.log_std_adam;
    Ok((trainer, curve))
}

pub(crate) fn write_deep_run(
    out_dir: &Path,
    info: &CheckpointInfo,
    tensors: &BTreeMap<String, Tensor>,
    curve: &LearningCurve,
) -> Result<(), LearnError> {
    std::fs::create_dir_all(out_dir).map_err(io_error(out_dir))?;
    let metadata = BTreeMap::from([
        ("env".to_string(), info.request.env.clone()),
        ("algo".to_string(), info.request.algorithm.name().to_string()),
    ]);
    write_file(&out_dir.join("checkpoint.safetensors"), &to_safetensors(tensors, &metadata))?;
    let json = serde_json::to_string_pretty(info)
        .map_err(|e| LearnError::Parameter { name: "checkpoint", message: e.to_string() })?;
    write_file(&out_dir.join("checkpoint.json"), json.as_bytes())?;
    curve.write_csv(&out_dir.join("curve.csv"))?;
    curve.write_png(&out_dir.join("curve.png"), 640, 360)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dqn::DqnConfig;
    use crate::ppo::PpoConfig;
    use crate::sac::SacConfig;
    use crate::td3::{ActionNoise, Td3Config};
    use ferrobot_env::{CartPole, Pendulum};

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("ferrobot_train_state_{name}_{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        dir
    }

    fn info(env: &str, algo: &str, steps: usize) -> CheckpointInfo {
        CheckpointInfo { request: TrainRequest::new(env, algo, steps, 1, 1).unwrap(), max_episode_steps: 0 }
    }

    /// An uninterrupted run, a run stopped at `k` and resumed by a fresh trainer, and one
    /// checkpointing every `every` steps leave the same files.
    fn resumes_exactly<R: Resumable>(make: impl Fn() -> R, info: &CheckpointInfo, k: usize, every: usize) {
        let name = info.request.algorithm.name();
        let (whole, stopped, marked) =
            (scratch(&format!("{name}_w")), scratch(&format!("{name}_s")), scratch(&format!("{name}_m")));
        let mut run = make();
        drive(&mut run, info, &TrainOptions::default(), &whole, &crate::NoProgress, 10).unwrap();
        let stop = TrainOptions { stop_after: Some(k), ..TrainOptions::default() };
        drive(&mut make(), info, &stop, &stopped, &crate::NoProgress, 10).unwrap();
        let resume = TrainOptions { resume: Some(stopped.clone()), ..TrainOptions::default() };
        let mut resumed = make();
        let driven = drive(&mut resumed, info, &resume, &stopped, &crate::NoProgress, 10).unwrap();
        assert!(driven.resumed_at.is_some_and(|at| at >= k));
        assert_eq!(run.policy_tensors(), resumed.policy_tensors(), "{name}");
        let every = TrainOptions { checkpoint_every: Some(every), ..TrainOptions::default() };
        drive(&mut make(), info, &every, &marked, &crate::NoProgress, 10).unwrap();
        for file in ["checkpoint.safetensors", "train_state.safetensors", "train_state.json", "curve.csv"] {
            let read = |dir: &Path| std::fs::read(dir.join(file)).unwrap();
            assert!(read(&whole) == read(&stopped), "{name}: {file} differs after resuming");
            assert!(read(&whole) == read(&marked), "{name}: {file} differs with checkpoints");
        }
        for dir in [whole, stopped, marked] {
            std::fs::remove_dir_all(dir).ok();
        }
    }

    #[test]
    fn td3_with_ou_noise_resumes_across_episode_ends() {
        // Pendulum's episodes end at 200 and 400; the stop at 330 is mid-episode.
        let config = Td3Config {
            hidden: vec![16],
            batch_size: 16,
            learning_starts: 50,
            action_noise: ActionNoise::ornstein_uhlenbeck(0.5),
            seed: 4,
            ..Td3Config::default()
        };
        let make = || {
            let mut env = Pendulum::make();
            EnvRun { trainer: Td3Trainer::new(&mut env, &config, 450).unwrap(), env }
        };
        resumes_exactly(make, &info("Pendulum-v1", "td3", 450), 330, 170);
    }

    #[test]
    fn sac_resumes_across_episode_ends() {
        let config =
            SacConfig { hidden: vec![16], batch_size: 16, learning_starts: 50, seed: 4, ..SacConfig::default() };
        let make = || {
            let mut env: Box<dyn StatefulEnv<Vec<f32>>> = Box::new(Pendulum::make());
            EnvRun { trainer: SacTrainer::new(&mut env, &config, 450).unwrap(), env }
        };
        resumes_exactly(make, &info("Pendulum-v1", "sac", 450), 310, 130);
    }

    #[test]
    fn dqn_resumes_with_a_wrapped_replay() {
        // A 300-transition replay overwritten several times before the stop.
        let config = DqnConfig {
            hidden: vec![16],
            batch_size: 16,
            buffer_size: 300,
            learning_starts: 100,
            train_freq: 4,
            gradient_steps: 1,
            seed: 4,
            ..DqnConfig::default()
        };
        let make = || {
            let mut env = CartPole::make();
            EnvRun { trainer: DqnTrainer::new(&mut env, &config, 1_500).unwrap(), env }
        };
        resumes_exactly(make, &info("CartPole-v1", "dqn", 1_500), 1_111, 400);
    }

    #[test]
    fn ppo_resumes_between_rollouts() {
        let config = PpoConfig {
            n_envs: 3,
            n_steps: 20,
            batch_size: 16,
            n_epochs: 2,
            hidden: vec![8],
            seed: 4,
            ..PpoConfig::default()
        };
        let make = || PpoTrainer::new(CartPole::make, &config, 600).unwrap();
        resumes_exactly(make, &info("CartPole-v1", "ppo", 600), 250, 100);
    }

    #[test]
    fn env_states_round_trip_mid_episode() {
        use ferrobot_env::MountainCarContinuous;
        use ferrobot_env::TwoLinkReach;
        fn check<E: StatefulEnv<Vec<f32>>>(mut env: E, mut fresh: E, action: Vec<f32>) {
            env.reset(Some(9));
            for _ in 0..5 {
                env.step(&action);
            }
            let words = env.save_state();
            assert!(fresh.load_state(&words));
            assert!(!fresh.load_state(&words[..words.len() - 1]));
            for _ in 0..3 {
                assert_eq!(env.step(&action), fresh.step(&action));
            }
            // The generators continue alike too.
            assert_eq!(env.reset(None), fresh.reset(None));
        }
        check(Pendulum::make(), Pendulum::make(), vec![0.7]);
        check(MountainCarContinuous::make(), MountainCarContinuous::make(), vec![0.9]);
        check(TwoLinkReach::make(), TwoLinkReach::make(), vec![0.3, -0.2]);
        let (mut cart, mut fresh) = (CartPole::make(), CartPole::make());
        cart.reset(Some(3));
        cart.step(&1);
        assert!(fresh.load_state(&cart.save_state()));
        assert_eq!(cart.step(&0), fresh.step(&0));
        assert_eq!(cart.reset(None), fresh.reset(None));
    }
}
