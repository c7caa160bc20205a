//! The resumable state of a deep-RL run, shared by DQN, PPO, TD3/DDPG and SAC: networks with
//! their Adam moments, target networks, optimizers, random generators, replay buffers, the
//! environment's own state (its generator included), counters and the learning curve.
//!
//! Tensors go to `train_state.safetensors`, everything else to `train_state.json`, next to the
//! policy checkpoint every run writes. [`drive`] runs any [`Resumable`] trainer to its budget
//! with periodic checkpoints, an optional early stop and an optional resume, so an interrupted
//! run continued with the same budget ends with the same bytes as one that never stopped.

use crate::curve::{LearningCurve, write_file};
use crate::dqn::DqnTrainer;
use crate::error::LearnError;
use crate::ppo::PpoTrainer;
use crate::resume::TrainOptions;
use crate::run::{CheckpointInfo, TrainRequest, insert_network, io_error, progress_bar, read_network, write_deep_run};
use crate::sac::SacTrainer;
use crate::td3::Td3Trainer;
use ferrobot_env::Env;
use ferrobot_env::EnvState;
use ferrobot_nn::{Adam, Mlp};
use ferrobot_nn::{Tensor, TensorData, from_safetensors, to_safetensors};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A ChaCha8 generator's position in `train_state.json`: the key as 64 hex digits, the stream
/// and the word position as a decimal string (a u128).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct RngState {
    seed: String,
    stream: u64,
    word_pos: String,
}

/// Collects a run's state, then writes the two files.
pub(crate) struct StateWriter {
    tensors: BTreeMap<String, Tensor>,
    json: serde_json::Map<String, serde_json::Value>,
}

fn flat(values: &[f32]) -> Tensor {
    Tensor { shape: vec![values.len()], data: TensorData::F32(values.to_vec()) }
}

impl StateWriter {
    pub(crate) fn new(request: &TrainRequest, step: usize) -> Self {
        let mut json = serde_json::Map::new();
        json.insert("env".into(), serde_json::json!(request.env));
        json.insert("algo".into(), serde_json::json!(request.algo));
        json.insert("step".into(), serde_json::json!(step));
        Self { tensors: BTreeMap::new(), json }
    }

    /// A trained network: weights and Adam moments.
    pub(crate) fn network(&mut self, prefix: &str, network: &Mlp) {
        self.weights(prefix, network);
        for (i, [mw, vw, mb, vb]) in network.moments().iter().enumerate() {
            let name = format!("{prefix}.{}", 2 * i);
            self.tensors.insert(format!("{name}.weight.exp_avg"), flat(mw));
            self.tensors.insert(format!("{name}.weight.exp_avg_sq"), flat(vw));
            self.tensors.insert(format!("{name}.bias.exp_avg"), flat(mb));
            self.tensors.insert(format!("{name}.bias.exp_avg_sq"), flat(vb));
        }
    }

    /// A network's weights only (a target network, never stepped by Adam).
    pub(crate) fn weights(&mut self, prefix: &str, network: &Mlp) {
        insert_network(&mut self.tensors, prefix, network);
    }

    pub(crate) fn f32s(&mut self, name: &str, values: &[f32]) {
        self.tensors.insert(name.into(), flat(values));
    }

    pub(crate) fn flags(&mut self, name: &str, values: &[bool]) {
        let values: Vec<f32> = values.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect();
        self.f32s(name, &values);
    }

    /// Any serializable value in the JSON file (exact for integers, strings and f32s).
    pub(crate) fn value<T: serde::Serialize>(&mut self, name: &str, value: &T) {
        let value = serde_json::to_value(value).unwrap_or(serde_json::Value::Null);
        self.json.insert(name.into(), value);
    }

    pub(crate) fn adam(&mut self, name: &str, adam: &Adam) {
        self.value(name, adam);
    }

    pub(crate) fn rng(&mut self, name: &str, rng: &ChaCha8Rng) {
        let state = RngState {
            seed: rng.get_seed().iter().map(|b| format!("{b:02x}")).collect(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos().to_string(),
        };
        self.value(name, &state);
    }

    /// An environment's state words.
    pub(crate) fn env(&mut self, name: &str, env: &(impl EnvState + ?Sized)) {
        self.value(name, &env.save_state());
    }

    fn curve(&mut self, curve: &LearningCurve) {
        let steps: Vec<f64> = curve.points.iter().map(|p| p.0 as f64).collect();
        let returns: Vec<f64> = curve.points.iter().map(|p| p.1).collect();
        self.tensors.insert("curve.step".into(), Tensor { shape: vec![steps.len()], data: TensorData::F64(steps) });
        self.tensors
            .insert("curve.return".into(), Tensor { shape: vec![returns.len()], data: TensorData::F64(returns) });
    }

    fn write(self, dir: &Path) -> Result<(), LearnError> {
        write_file(&dir.join("train_state.safetensors"), &to_safetensors(&self.tensors, &BTreeMap::new()))?;
        let json = serde_json::to_string_pretty(&serde_json::Value::Object(self.json))
            .map_err(|e| LearnError::Parameter { name: "train_state", message: e.to_string() })?;
        write_file(&dir.join("train_state.json"), json.as_bytes())
    }
}

/// A saved run's state, read back; every getter names the file and the missing or misfitting
/// entry in its error.
pub(crate) struct StateReader {
    tensors: BTreeMap<String, Tensor>,
    json: serde_json::Map<String, serde_json::Value>,
    tensor_path: PathBuf,
    json_path: PathBuf,
}

fn bad(path: &Path, message: String) -> LearnError {
    LearnError::Parse { path: path.to_path_buf(), line: 1, message }
}

impl StateReader {
    /// Opens `dir`'s train state, which must belong to `request`'s env and algorithm.
    pub(crate) fn open(dir: &Path, request: &TrainRequest) -> Result<Self, LearnError> {
        let json_path = dir.join("train_state.json");
        let text = std::fs::read_to_string(&json_path).map_err(io_error(&json_path))?;
        let json: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&text)
            .map_err(|e| LearnError::Parse { path: json_path.clone(), line: e.line(), message: e.to_string() })?;
        let (env, algo) = (json.get("env").and_then(|v| v.as_str()), json.get("algo").and_then(|v| v.as_str()));
        if env != Some(request.env.as_str()) || algo != Some(request.algo.as_str()) {
            return Err(bad(
                &json_path,
                format!(
                    "the train state is {} {}; cannot resume it as {} {}",
                    env.unwrap_or("?"),
                    algo.unwrap_or("?"),
                    request.env,
                    request.algo
                ),
            ));
        }
        let tensor_path = dir.join("train_state.safetensors");
        let bytes = std::fs::read(&tensor_path).map_err(io_error(&tensor_path))?;
        let tensors = from_safetensors(&bytes, &tensor_path)?.0;
        Ok(Self { tensors, json, tensor_path, json_path })
    }

    /// Loads weights and Adam moments into `network`, which has the run's layer sizes and
    /// activations.
    pub(crate) fn network(&self, prefix: &str, network: &mut Mlp) -> Result<(), LearnError> {
        self.weights(prefix, network)?;
        let mut moments = Vec::new();
        for i in 0..network.sizes().len() - 1 {
            let name = format!("{prefix}.{}", 2 * i);
            let get = |suffix: &str| self.f32s(&format!("{name}.{suffix}"), None);
            moments.push([
                get("weight.exp_avg")?,
                get("weight.exp_avg_sq")?,
                get("bias.exp_avg")?,
                get("bias.exp_avg_sq")?,
            ]);
        }
        if network.set_moments(&moments) {
            Ok(())
        } else {
            Err(bad(&self.tensor_path, format!("the optimizer moments of `{prefix}` do not fit the network")))
        }
    }

    /// Loads weights into `network` (its activations kept; layer sizes must match).
    pub(crate) fn weights(&self, prefix: &str, network: &mut Mlp) -> Result<(), LearnError> {
        let loaded = read_network(&self.tensors, prefix, &self.tensor_path)?;
        if loaded.sizes() != network.sizes() {
            return Err(bad(
                &self.tensor_path,
                format!("`{prefix}` has layer sizes {:?}; the run needs {:?}", loaded.sizes(), network.sizes()),
            ));
        }
        network.set_parameters_from(&loaded);
        Ok(())
    }

    /// An F32 tensor, of `len` values when given.
    pub(crate) fn f32s(&self, name: &str, len: Option<usize>) -> Result<Vec<f32>, LearnError> {
        match self.tensors.get(name).map(|t| &t.data) {
            Some(TensorData::F32(values)) if len.is_none_or(|n| n == values.len()) => Ok(values.clone()),
            Some(TensorData::F32(values)) => Err(bad(
                &self.tensor_path,
                format!("tensor `{name}` has {} values; the run needs {}", values.len(), len.unwrap_or(0)),
            )),
            _ => Err(bad(&self.tensor_path, format!("no F32 tensor `{name}`"))),
        }
    }

    pub(crate) fn flags(&self, name: &str, len: usize) -> Result<Vec<bool>, LearnError> {
        Ok(self.f32s(name, Some(len))?.iter().map(|v| *v != 0.0).collect())
    }

    pub(crate) fn value<T: serde::de::DeserializeOwned>(&self, name: &str) -> Result<T, LearnError> {
        let value = self.json.get(name).ok_or_else(|| bad(&self.json_path, format!("no `{name}`")))?;
        serde_json::from_value(value.clone()).map_err(|e| bad(&self.json_path, format!("`{name}`: {e}")))
    }

    pub(crate) fn adam(&self, name: &str) -> Result<Adam, LearnError> {
        self.value(name)
    }

    pub(crate) fn rng(&self, name: &str) -> Result<ChaCha8Rng, LearnError> {
        let state: RngState = self.value(name)?;
        let wrong = || bad(&self.json_path, format!("`{name}.seed` must be 64 hex digits"));
        if state.seed.len() != 64 || !state.seed.is_ascii() {
            return Err(wrong());
        }
        let mut seed = [0u8; 32];
        for (byte, i) in seed.iter_mut().zip((0..64).step_by(2)) {
            *byte = u8::from_str_radix(&state.seed[i..i + 2], 16).map_err(|_| wrong())?;
        }
        let word_pos: u128 = state
            .word_pos
            .parse()
            .map_err(|_| bad(&self.json_path, format!("`{name}.word_pos` must be a decimal integer")))?;
        let mut rng = <ChaCha8Rng as rand::SeedableRng>::from_seed(seed);
        rng.set_stream(state.stream);
        rng.set_word_pos(word_pos);
        Ok(rng)
    }

    /// Restores an environment from its saved words.
    pub(crate) fn env(&self, name: &str, env: &mut (impl EnvState + ?Sized)) -> Result<(), LearnError> {
        let words: Vec<u64> = self.value(name)?;
        if env.load_state(&words) {
            Ok(())
        } else {
            Err(bad(&self.json_path, format!("`{name}` does not fit this environment")))
        }
    }

    fn curve(&self) -> Result<LearningCurve, LearnError> {
        let steps = match self.tensors.get("curve.step").map(|t| &t.data) {
            Some(TensorData::F64(values)) => values.clone(),
            _ => return Err(bad(&self.tensor_path, "no F64 tensor `curve.step`".into())),
        };
        let returns = match self.tensors.get("curve.return").map(|t| &t.data) {
            Some(TensorData::F64(values)) if values.len() == steps.len() => values.clone(),
            _ => return Err(bad(&self.tensor_path, "no F64 tensor `curve.return` as long as `curve.step`".into())),
        };
        Ok(LearningCurve { points: steps.iter().map(|s| *s as usize).zip(returns).collect() })
    }

    /// The JSON file's path (for errors of the caller's own checks).
    pub(crate) fn json_path(&self) -> &Path {
        &self.json_path
    }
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
    let Some(dir) = &options.resume else { return Ok(None) };
    let path = dir.join("checkpoint.json");
    let text = std::fs::read_to_string(&path).map_err(io_error(&path))?;
    let info: CheckpointInfo = serde_json::from_str(&text).map_err(|e| LearnError::Parse {
        path: path.clone(),
        line: e.line(),
        message: e.to_string(),
    })?;
    if info.request.env != request.env || info.request.algo != request.algo {
        return Err(bad(
            &path,
            format!(
                "the checkpoint is {} {}; cannot resume it as {} {}",
                info.request.env, info.request.algo, request.env, request.algo
            ),
        ));
    }
    Ok(Some(info))
}

/// What [`drive`] leaves besides the trained trainer.
pub(crate) struct Driven {
    pub(crate) curve: LearningCurve,
    /// The step the run resumed at, if it did.
    pub(crate) resumed_at: Option<usize>,
}

fn save(run: &impl Resumable, info: &CheckpointInfo, curve: &LearningCurve, out_dir: &Path) -> Result<(), LearnError> {
    write_deep_run(out_dir, info, &run.policy_tensors(), curve)?;
    let mut state = StateWriter::new(&info.request, run.steps());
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
    show_progress: bool,
    window: usize,
) -> Result<Driven, LearnError> {
    let mut curve = LearningCurve::default();
    let mut resumed_at = None;
    if let Some(dir) = &options.resume {
        let state = StateReader::open(dir, &info.request)?;
        run.load_state(&state)?;
        curve = state.curve()?;
        resumed_at = Some(run.steps());
    }
    let every = options.checkpoint_every.filter(|e| *e > 0);
    let stop = options.stop_after.unwrap_or(usize::MAX);
    let bar = progress_bar(info.request.steps, show_progress);
    bar.set_position(run.steps() as u64);
    while !run.finished() && run.steps() < stop {
        let before = run.steps();
        let until = every.map_or(usize::MAX, |e| (before / e + 1) * e).min(stop);
        run.advance(until, &mut |step, episode_return| {
            curve.push(step, episode_return);
            bar.set_position(step as u64);
            bar.set_message(format!("return (last {window}) {:.1}", curve.recent_mean(window)));
        })?;
        let crossed = every.is_some_and(|e| run.steps() / e > before / e);
        if crossed && run.steps() < stop && !run.finished() {
            save(run, info, &curve, out_dir)?;
        }
    }
    bar.finish_and_clear();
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
        CheckpointInfo {
            request: TrainRequest { env: env.into(), algo: algo.into(), steps, seed: 1, eval_episodes: 1 },
            tabular: None,
            dqn: None,
            td3: None,
            ppo: None,
            sac: None,
            reinforce: None,
            max_episode_steps: 0,
        }
    }

    /// An uninterrupted run, a run stopped at `k` and resumed by a fresh trainer, and one
    /// checkpointing every `every` steps leave the same files.
    fn resumes_exactly<R: Resumable>(make: impl Fn() -> R, info: &CheckpointInfo, k: usize, every: usize) {
        let name = &info.request.algo;
        let (whole, stopped, marked) =
            (scratch(&format!("{name}_w")), scratch(&format!("{name}_s")), scratch(&format!("{name}_m")));
        let mut run = make();
        drive(&mut run, info, &TrainOptions::default(), &whole, false, 10).unwrap();
        let stop = TrainOptions { stop_after: Some(k), ..TrainOptions::default() };
        drive(&mut make(), info, &stop, &stopped, false, 10).unwrap();
        let resume = TrainOptions { resume: Some(stopped.clone()), ..TrainOptions::default() };
        let mut resumed = make();
        let driven = drive(&mut resumed, info, &resume, &stopped, false, 10).unwrap();
        assert!(driven.resumed_at.is_some_and(|at| at >= k));
        assert_eq!(run.policy_tensors(), resumed.policy_tensors(), "{name}");
        let every = TrainOptions { checkpoint_every: Some(every), ..TrainOptions::default() };
        drive(&mut make(), info, &every, &marked, false, 10).unwrap();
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
