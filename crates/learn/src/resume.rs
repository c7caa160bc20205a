//! REINFORCE runs that checkpoint and resume: every so many steps (and at the end) the folder
//! gets the policy (`checkpoint.safetensors` + `checkpoint.json`, as every run writes) plus the
//! rest of the trainer's state — Adam's moments and step counts, the random generator's
//! position, the step / episode / update counters and the learning curve — in
//! `train_state.safetensors` and `train_state.json`. Resuming restores all of it, so an
//! interrupted run continued with the same budget ends with the same bytes as one that never
//! stopped.

use crate::curve::LearningCurve;
use crate::curve::write_file;
use crate::error::LearnError;
use crate::reinforce::{
    PolicyAction, PolicyHead, ReinforceAgent, ReinforceConfig, ReinforceTrainer, evaluate_reinforce,
};
use crate::run::{
    CheckpointInfo, RunSummary, TrainRequest, check_network, insert_network, io_error, progress_bar, read_network,
    summary, write_deep_run,
};
use ferrobot_env::Env;
use ferrobot_env::TwoLinkReach;
use ferrobot_nn::LrSchedule;
use ferrobot_nn::{Adam, Mlp};
use ferrobot_nn::{Tensor, TensorData, from_safetensors, to_safetensors};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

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

/// REINFORCE's defaults per environment: the crate's CartPole settings, and for the arm a wider
/// network, more episodes per step and a smaller rate (continuous actions are noisier).
///
/// The arm's torques (200 N m per unit action on about 1 kg m² with 1 N m s/rad damping) make
/// a unit action spin it at up to 200 rad/s, so useful actions are a few hundredths: the mean
/// starts near 0 (gain 0.01) and stays inside the bounds (tanh), the noise starts at σ = 0.22
/// (log −1.5; at −0.5 the draws spin the arm for whole episodes), and γ = 0.97 shortens the
/// noisy returns to the ~1 s the arm coasts. It needs millions of steps (3 M take 30–45 s).
pub(crate) fn reinforce_defaults(env: &str, seed: u64) -> ReinforceConfig {
    match env {
        TwoLinkReach::ID => ReinforceConfig {
            learning_rate: 1e-3,
            baseline_learning_rate: 3e-3,
            gamma: 0.97,
            episodes_per_update: 16,
            hidden: vec![64, 64],
            initial_log_std: -1.5,
            squash_mean: true,
            mean_init_gain: 0.01,
            seed,
            ..ReinforceConfig::default()
        },
        _ => ReinforceConfig { seed, ..ReinforceConfig::default() },
    }
}

fn flat(values: &[f32]) -> Tensor {
    Tensor { shape: vec![values.len()], data: TensorData::F32(values.to_vec()) }
}

fn insert_moments(tensors: &mut BTreeMap<String, Tensor>, prefix: &str, network: &Mlp) {
    for (i, [mw, vw, mb, vb]) in network.moments().iter().enumerate() {
        let name = format!("{prefix}.{}", 2 * i);
        tensors.insert(format!("{name}.weight.exp_avg"), flat(mw));
        tensors.insert(format!("{name}.weight.exp_avg_sq"), flat(vw));
        tensors.insert(format!("{name}.bias.exp_avg"), flat(mb));
        tensors.insert(format!("{name}.bias.exp_avg_sq"), flat(vb));
    }
}

fn bad(path: &Path, message: String) -> LearnError {
    LearnError::Parse { path: path.to_path_buf(), line: 1, message }
}

fn f32_tensor(tensors: &BTreeMap<String, Tensor>, name: &str, path: &Path) -> Result<Vec<f32>, LearnError> {
    match tensors.get(name).map(|t| &t.data) {
        Some(TensorData::F32(values)) => Ok(values.clone()),
        _ => Err(bad(path, format!("no F32 tensor `{name}`"))),
    }
}

fn read_moments(
    tensors: &BTreeMap<String, Tensor>,
    prefix: &str,
    network: &mut Mlp,
    path: &Path,
) -> Result<(), LearnError> {
    let mut moments = Vec::new();
    for i in 0..network.sizes().len() - 1 {
        let name = format!("{prefix}.{}", 2 * i);
        let get = |suffix: &str| f32_tensor(tensors, &format!("{name}.{suffix}"), path);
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
        Err(bad(path, format!("the optimizer moments of `{prefix}` do not fit the network")))
    }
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

fn save(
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

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, LearnError> {
    let text = std::fs::read_to_string(path).map_err(io_error(path))?;
    serde_json::from_str(&text).map_err(|e| LearnError::Parse {
        path: path.to_path_buf(),
        line: e.line(),
        message: e.to_string(),
    })
}

fn read_tensors(path: &Path) -> Result<BTreeMap<String, Tensor>, LearnError> {
    let bytes = std::fs::read(path).map_err(io_error(path))?;
    Ok(from_safetensors(&bytes, path)?.0)
}

/// Rebuilds the trainer and curve saved in `dir` for `env`.
fn load<E>(dir: &Path, request: &TrainRequest, env: &E) -> Result<(ReinforceTrainer, LearningCurve), LearnError>
where
    E: Env<Observation = Vec<f32>>,
    E::Action: PolicyAction,
{
    let info_path = dir.join("checkpoint.json");
    let info: CheckpointInfo = read_json(&info_path)?;
    if info.request.env != request.env || info.request.algo != request.algo {
        return Err(bad(
            &info_path,
            format!(
                "the checkpoint is {} {}; cannot resume it as {} {}",
                info.request.env, info.request.algo, request.env, request.algo
            ),
        ));
    }
    let config = info.reinforce.ok_or_else(|| bad(&info_path, "no `reinforce` hyperparameters".into()))?;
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

/// Deterministic evaluation on the arm, with the final distance to the target of each episode
/// and what the inverse-kinematics solution would leave.
fn reach_figures(
    agent: &ReinforceAgent,
    episodes: usize,
    seed: u64,
) -> (Vec<f64>, BTreeMap<String, serde_json::Value>) {
    reach_figures_with(|obs| agent.act::<Vec<f32>>(obs), episodes, seed)
}

/// [`reach_figures`] for any deterministic policy `act`.
pub(crate) fn reach_figures_with(
    act: impl Fn(&[f32]) -> Vec<f32>,
    episodes: usize,
    seed: u64,
) -> (Vec<f64>, BTreeMap<String, serde_json::Value>) {
    let mut env = TwoLinkReach::make();
    let (mut returns, mut finals, mut ik) = (Vec::new(), Vec::new(), Vec::new());
    for episode in 0..episodes {
        let (mut obs, _) = env.reset(Some(seed.wrapping_add(episode as u64)));
        ik.push(TwoLinkReach::ik_distance(env.inner().target()));
        let mut total = 0.0;
        loop {
            let step = env.step(&act(&obs));
            total += step.reward;
            if step.done() {
                finals.push(env.inner().distance());
                break;
            }
            obs = step.obs;
        }
        returns.push(total);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let within = finals.iter().filter(|d| **d < 0.02).count() as f64 / finals.len().max(1) as f64;
    let extra = BTreeMap::from([
        ("final_distance_mean_m".to_string(), serde_json::json!(mean(&finals))),
        ("ik_distance_mean_m".to_string(), serde_json::json!(mean(&ik))),
        ("final_within_2cm".to_string(), serde_json::json!(within)),
    ]);
    (returns, extra)
}

fn run<E>(
    env: &mut E,
    request: &TrainRequest,
    options: &TrainOptions,
    out_dir: &Path,
    show_progress: bool,
    started: Instant,
    max_episode_steps: usize,
) -> Result<RunSummary, LearnError>
where
    E: Env<Observation = Vec<f32>>,
    E::Action: PolicyAction,
{
    let (mut trainer, mut curve) = match &options.resume {
        Some(dir) => load(dir, request, env)?,
        None => {
            let mut config = reinforce_defaults(&request.env, request.seed);
            if let Some(schedule) = options.lr_schedule {
                config.lr_schedule = schedule;
            }
            (ReinforceTrainer::new(env, &config)?, LearningCurve::default())
        }
    };
    let resumed_at = options.resume.as_ref().map(|_| trainer.steps());
    // The effective request: a resumed run keeps its seed.
    let request = TrainRequest { seed: trainer.config().seed, ..request.clone() };
    let info = CheckpointInfo {
        reinforce: Some(trainer.config().clone()),
        ..CheckpointInfo::for_request(request.clone(), max_episode_steps)
    };
    let every = options.checkpoint_every.filter(|e| *e > 0);
    let stop = options.stop_after.unwrap_or(usize::MAX).min(request.steps);
    let bar = progress_bar(request.steps, show_progress);
    bar.set_position(trainer.steps() as u64);
    while trainer.steps() < stop {
        let before = trainer.steps();
        trainer.update(env, request.steps, |step, episode_return| {
            curve.push(step, episode_return);
            bar.set_position(step as u64);
            bar.set_message(format!("return (last 20) {:.2}", curve.recent_mean(20)));
        })?;
        if every.is_some_and(|e| trainer.steps() / e > before / e) && trainer.steps() < stop {
            save(out_dir, &info, &trainer, &curve)?;
        }
    }
    bar.finish_and_clear();
    save(out_dir, &info, &trainer, &curve)?;
    let agent = trainer.agent();
    let eval_seed = request.seed.wrapping_add(1_000_000);
    let (returns, mut extra) = if request.env == TwoLinkReach::ID {
        reach_figures(&agent, request.eval_episodes, eval_seed)
    } else {
        (evaluate_reinforce(env, &agent, request.eval_episodes, eval_seed), BTreeMap::new())
    };
    extra.insert("train_episodes".into(), serde_json::json!(curve.points.len()));
    extra.insert("trained_steps".into(), serde_json::json!(trainer.steps()));
    if let Some(step) = resumed_at {
        extra.insert("resumed_at_step".into(), serde_json::json!(step));
    }
    Ok(summary(&info, &returns, started, extra))
}

/// Trains (or resumes) a REINFORCE run on CartPole-v1 or the two-link arm.
pub(crate) fn train_reinforce_run(
    request: &TrainRequest,
    options: &TrainOptions,
    out_dir: &Path,
    show_progress: bool,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    match request.env.as_str() {
        "CartPole-v1" => run(
            &mut ferrobot_env::CartPole::make(),
            request,
            options,
            out_dir,
            show_progress,
            started,
            ferrobot_env::CartPole::MAX_EPISODE_STEPS,
        ),
        TwoLinkReach::ID => run(
            &mut TwoLinkReach::make(),
            request,
            options,
            out_dir,
            show_progress,
            started,
            TwoLinkReach::MAX_EPISODE_STEPS,
        ),
        other => Err(LearnError::Parameter {
            name: "env",
            message: format!("`{other}` has no REINFORCE setup; use CartPole-v1 or two-link-reach"),
        }),
    }
}

/// Evaluates a REINFORCE checkpoint folder.
pub(crate) fn evaluate_reinforce_run(
    info: &CheckpointInfo,
    tensors: &BTreeMap<String, Tensor>,
    path: &Path,
    episodes: usize,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    let actor = read_network(tensors, "actor", path)?.with_tanh_hidden();
    let seed = info.request.seed.wrapping_add(2_000_000);
    let episodes = episodes.max(1);
    match info.request.env.as_str() {
        "CartPole-v1" => {
            check_network(&actor, 4, 2, "actor", path)?;
            let agent =
                ReinforceAgent { actor, baseline: None, log_std: Vec::new(), head: PolicyHead::Categorical { n: 2 } };
            let returns = evaluate_reinforce(&mut ferrobot_env::CartPole::make(), &agent, episodes, seed);
            Ok(summary(info, &returns, started, BTreeMap::new()))
        }
        TwoLinkReach::ID => {
            check_network(&actor, 10, 2, "actor", path)?;
            let squash = info.reinforce.as_ref().is_some_and(|config| config.squash_mean);
            let actor = if squash { actor.with_tanh_output() } else { actor };
            let low = f32_tensor(tensors, "action_low", path)?;
            let high = f32_tensor(tensors, "action_high", path)?;
            crate::run::check_bounds(&low, &high, 2, path)?;
            let log_std = f32_tensor(tensors, "log_std", path)?;
            let agent = ReinforceAgent { actor, baseline: None, log_std, head: PolicyHead::Gaussian { low, high } };
            let (returns, extra) = reach_figures(&agent, episodes, seed);
            Ok(summary(info, &returns, started, extra))
        }
        other => Err(LearnError::Parameter {
            name: "env",
            message: format!("`{other}` has no REINFORCE setup; use CartPole-v1 or two-link-reach"),
        }),
    }
}
