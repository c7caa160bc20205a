//! Training runs as the command line drives them: pick an environment and algorithm by name,
//! train for a step budget reporting to a [`Progress`](crate::Progress), evaluate deterministically, and write the
//! checkpoint, hyperparameters, learning-curve CSV and PNG to a folder.

use crate::checkpoint::{check_bounds, check_network, f32_tensor, io_error, read_network};
use crate::curve::{LearningCurve, write_file};
use crate::dqn::{DqnAgent, DqnConfig, DqnTrainer, evaluate_dqn};
use crate::error::LearnError;
use crate::ppo::{PpoAgent, PpoConfig, PpoTrainer, evaluate_ppo};
use crate::progress::Progress;
use crate::reinforce::{
    PolicyAction, PolicyHead, ReinforceAgent, ReinforceConfig, ReinforceTrainer, evaluate_reinforce,
};
use crate::request::{Algorithm, CheckpointInfo, RUN_ENVS, TrainRequest, unknown};
use crate::sac::{SacAgent, SacConfig, SacTrainer};
use crate::tabular::{TabularAlgorithm, evaluate_greedy, train_tabular, value_iteration};
use crate::td3::{Td3Agent, Td3Config, Td3Trainer};
use crate::train_state::{
    Driven, EnvRun, Resumable, StatefulEnv, TrainOptions, drive, load_reinforce, resumed_info, save_reinforce,
    saved_config,
};
use ferrobot_env::{
    CartPole, Env, GridWorld, MountainCarContinuous, Pendulum, PickAndSort, QTable, TwoLinkReach, evaluate_policy,
};
use ferrobot_nn::{LrSchedule, Tensor, TensorData, from_safetensors, to_safetensors};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// The figures of a finished run (the CLI prints them as JSON).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunSummary {
    /// Environment name.
    pub env: String,
    /// Algorithm name.
    pub algo: String,
    /// Training steps.
    pub steps: usize,
    /// Mean undiscounted return of the evaluation episodes.
    pub eval_mean_return: f64,
    /// Their standard deviation (population).
    pub eval_std_return: f64,
    /// Number of evaluation episodes.
    pub eval_episodes: usize,
    /// Wall-clock seconds of training and evaluation.
    pub wall_s: f64,
    /// Task-specific figures: the known optimum, the learned path or order.
    #[serde(flatten)]
    pub extra: BTreeMap<String, serde_json::Value>,
}

fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len().max(1) as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// The episode time limit of the tabular tasks.
fn tabular_episode_limit(env: &str) -> usize {
    if env == "gridworld" { 100 } else { 64 }
}

/// A tabular task behind one interface: the grid world or the pick-and-sort robot.
enum TabularTask {
    Grid(GridWorld),
    Sort(PickAndSort),
}

impl TabularTask {
    fn new(env: &str) -> Result<Self, LearnError> {
        match env {
            "gridworld" => Ok(Self::Grid(GridWorld::exercise())),
            "pick-and-sort" => Ok(Self::Sort(PickAndSort::example())),
            _ => Err(unknown("env", env, RUN_ENVS)),
        }
    }

    /// `(states, actions)` of the task's Q-table.
    fn table_size(&self) -> (usize, usize) {
        use ferrobot_env::Env;
        let (observations, actions) = match self {
            Self::Grid(world) => (world.observation_space(), world.action_space()),
            Self::Sort(task) => (task.observation_space(), task.action_space()),
        };
        (observations.n().unwrap_or(0), actions.n().unwrap_or(0))
    }

    fn evaluate(&self, q: &QTable, episodes: usize, seed: u64, max_steps: usize) -> Vec<f64> {
        match self {
            Self::Grid(world) => evaluate_greedy(&mut world.clone().with_time_limit(max_steps), q, episodes, seed),
            Self::Sort(task) => {
                evaluate_greedy(&mut ferrobot_env::TimeLimit::new(task.clone(), max_steps), q, episodes, seed)
            }
        }
    }

    fn extra(&self, q: &QTable) -> BTreeMap<String, serde_json::Value> {
        let mut extra = BTreeMap::new();
        match self {
            Self::Grid(world) => {
                let optimum = value_iteration(world, 1.0, 1e-12, 10_000);
                extra.insert("optimal_return".into(), serde_json::json!(optimum.values[world.index(world.start())]));
                extra.insert("greedy_path".into(), serde_json::json!(world.greedy_path(q)));
            }
            Self::Sort(task) => {
                let (best_order, best_return) = task.brute_force();
                let order = task.greedy_order(q);
                extra.insert("optimal_return".into(), serde_json::json!(best_return));
                extra.insert("optimal_order".into(), serde_json::json!(best_order));
                extra.insert("action_sequence".into(), serde_json::json!(order));
                extra.insert("node_sequence".into(), serde_json::json!(task.node_sequence(&order)));
            }
        }
        extra
    }
}

/// Trains as `request` says, evaluates the greedy policy, and writes `out_dir/checkpoint.safetensors`,
/// `checkpoint.json`, `curve.csv` and `curve.png`. It reports to `progress` (the CLI draws a bar with it; [`NoProgress`](crate::NoProgress) reports nothing).
pub fn train_run(request: &TrainRequest, out_dir: &Path, progress: &dyn Progress) -> Result<RunSummary, LearnError> {
    train_run_with(request, &TrainOptions::default(), out_dir, progress)
}

/// [`train_run`] with checkpointing, resuming and a learning-rate schedule: see
/// [`TrainOptions`]. Checkpointing and resuming are implemented for the deep algorithms
/// (`dqn`, `double-dqn`, `ppo`, `td3`, `ddpg`, `sac`, `reinforce`); the tabular ones reject
/// those options.
pub fn train_run_with(
    request: &TrainRequest,
    options: &TrainOptions,
    out_dir: &Path,
    progress: &dyn Progress,
) -> Result<RunSummary, LearnError> {
    let started = Instant::now();
    if request.eval_episodes == 0 {
        return Err(LearnError::Parameter { name: "eval_episodes", message: "must be at least 1".into() });
    }
    let (algo, config) = match &request.algorithm {
        Algorithm::Reinforce(config) => {
            return train_reinforce_run(request, config, options, out_dir, progress, started);
        }
        Algorithm::Dqn(config) => return train_deep(request, config, options, out_dir, progress, started),
        Algorithm::Td3(config) | Algorithm::Ddpg(config) => {
            return train_continuous(request, config, options, out_dir, progress, started);
        }
        Algorithm::Ppo(config) => {
            return train_policy_gradient(request, config, options, out_dir, progress, started);
        }
        Algorithm::Sac(config) => {
            return train_soft_actor_critic(request, config, options, out_dir, progress, started);
        }
        Algorithm::QLearning(config) => (TabularAlgorithm::QLearning, config),
        Algorithm::Sarsa(config) => (TabularAlgorithm::Sarsa, config),
    };
    if options.checkpoint_every.is_some() || options.resume.is_some() || options.stop_after.is_some() {
        return Err(LearnError::Parameter {
            name: "resume",
            message: format!(
                "checkpoint-every, resume and stop-after are implemented for the deep algorithms, not {}",
                request.algorithm.name()
            ),
        });
    }
    if options.lr_schedule.is_some() {
        return Err(LearnError::Parameter {
            name: "lr_schedule",
            message: format!("{} is tabular: its step size follows the alpha schedule", request.algorithm.name()),
        });
    }
    let task = TabularTask::new(&request.env)?;
    let max_steps = tabular_episode_limit(&request.env);
    progress.start(request.steps, 0);
    let mut curve = LearningCurve::default();
    let mut on_episode = |step: usize, episode_return: f64| {
        curve.push(step, episode_return);
        progress.advance(step);
        if curve.points.len() % 64 == 0 {
            progress.message(format!("return (last 100) {:.2}", curve.recent_mean(100)));
        }
    };
    let outcome = match &task {
        TabularTask::Grid(world) => {
            train_tabular(&mut world.clone().with_time_limit(max_steps), algo, config, &mut on_episode)?
        }
        TabularTask::Sort(sort) => {
            train_tabular(&mut ferrobot_env::TimeLimit::new(sort.clone(), max_steps), algo, config, &mut on_episode)?
        }
    };
    progress.finish();
    let returns = task.evaluate(&outcome.q, request.eval_episodes, request.seed.wrapping_add(1_000_000), max_steps);
    let (mean, std) = mean_std(&returns);
    std::fs::create_dir_all(out_dir).map_err(io_error(out_dir))?;
    let info = CheckpointInfo { request: request.clone(), max_episode_steps: max_steps };
    save_q(out_dir, &outcome.q, &info)?;
    curve.write_csv(&out_dir.join("curve.csv"))?;
    curve.write_png(&out_dir.join("curve.png"), 640, 360)?;
    Ok(RunSummary {
        env: request.env.clone(),
        algo: request.algorithm.name().to_string(),
        steps: request.steps,
        eval_mean_return: mean,
        eval_std_return: std,
        eval_episodes: request.eval_episodes,
        wall_s: started.elapsed().as_secs_f64(),
        extra: task.extra(&outcome.q),
    })
}

fn save_q(dir: &Path, q: &QTable, info: &CheckpointInfo) -> Result<(), LearnError> {
    let tensor = Tensor {
        shape: vec![q.n_states(), q.n_actions()],
        data: TensorData::F64((0..q.n_states()).flat_map(|s| q.row(s).to_vec()).collect()),
    };
    let tensors = BTreeMap::from([("q".to_string(), tensor)]);
    let metadata = BTreeMap::from([
        ("env".to_string(), info.request.env.clone()),
        ("algo".to_string(), info.request.algorithm.name().to_string()),
    ]);
    write_file(&dir.join("checkpoint.safetensors"), &to_safetensors(&tensors, &metadata))?;
    let json = serde_json::to_string_pretty(info)
        .map_err(|e| LearnError::Parameter { name: "checkpoint", message: e.to_string() })?;
    write_file(&dir.join("checkpoint.json"), json.as_bytes())
}

/// Loads a checkpoint folder written by [`train_run`] and evaluates its greedy policy for
/// `episodes` episodes.
pub fn evaluate_run(dir: &Path, episodes: usize) -> Result<RunSummary, LearnError> {
    let started = Instant::now();
    let info_path = dir.join("checkpoint.json");
    let text = std::fs::read_to_string(&info_path).map_err(io_error(&info_path))?;
    let info: CheckpointInfo = serde_json::from_str(&text).map_err(|e| LearnError::Parse {
        path: info_path.clone(),
        line: e.line(),
        message: e.to_string(),
    })?;
    let tensor_path = dir.join("checkpoint.safetensors");
    let bytes = std::fs::read(&tensor_path).map_err(io_error(&tensor_path))?;
    let (tensors, _) = from_safetensors(&bytes, &tensor_path)?;
    match &info.request.algorithm {
        Algorithm::Dqn(_) => return evaluate_deep(&info, &tensors, &tensor_path, episodes, started),
        Algorithm::Td3(_) | Algorithm::Ddpg(_) | Algorithm::Sac(_) => {
            return evaluate_continuous(&info, &tensors, &tensor_path, episodes, started);
        }
        Algorithm::Ppo(_) => return evaluate_policy_gradient(&info, &tensors, &tensor_path, episodes, started),
        Algorithm::Reinforce(_) => return evaluate_reinforce_run(&info, &tensors, &tensor_path, episodes, started),
        Algorithm::QLearning(_) | Algorithm::Sarsa(_) => {}
    }
    let bad = |message: &str| LearnError::Parse { path: tensor_path.clone(), line: 1, message: message.to_string() };
    let tensor = tensors.get("q").ok_or_else(|| bad("no tensor `q`"))?;
    let (TensorData::F64(values), [n_states, n_actions]) = (&tensor.data, tensor.shape.as_slice()) else {
        return Err(bad("tensor `q` must be F64 of shape [states, actions]"));
    };
    let mut q = QTable::new(*n_states, *n_actions);
    for (i, value) in values.iter().enumerate() {
        q.set(i / n_actions, i % n_actions, *value);
    }
    let task = TabularTask::new(&info.request.env)?;
    if task.table_size() != (*n_states, *n_actions) {
        return Err(bad(&format!(
            "tensor `q` is {n_states}×{n_actions}; {} needs {:?}",
            info.request.env,
            task.table_size()
        )));
    }
    let returns = task.evaluate(&q, episodes.max(1), info.request.seed.wrapping_add(2_000_000), info.max_episode_steps);
    let (mean, std) = mean_std(&returns);
    Ok(RunSummary {
        env: info.request.env.clone(),
        algo: info.request.algorithm.name().to_string(),
        steps: info.request.steps,
        eval_mean_return: mean,
        eval_std_return: std,
        eval_episodes: episodes.max(1),
        wall_s: started.elapsed().as_secs_f64(),
        extra: task.extra(&q),
    })
}

fn deep_env(env: &str) -> Result<ferrobot_env::TimeLimit<CartPole>, LearnError> {
    match env {
        "CartPole-v1" => Ok(CartPole::make()),
        _ => Err(LearnError::Parameter { name: "env", message: format!("`{env}` has no DQN setup; use CartPole-v1") }),
    }
}

fn summary(
    info: &CheckpointInfo,
    returns: &[f64],
    started: Instant,
    extra: BTreeMap<String, serde_json::Value>,
) -> RunSummary {
    let (mean, std) = mean_std(returns);
    RunSummary {
        env: info.request.env.clone(),
        algo: info.request.algorithm.name().to_string(),
        steps: info.request.steps,
        eval_mean_return: mean,
        eval_std_return: std,
        eval_episodes: returns.len(),
        wall_s: started.elapsed().as_secs_f64(),
        extra,
    }
}

fn train_deep(
    request: &TrainRequest,
    fresh: &DqnConfig,
    options: &TrainOptions,
    out_dir: &Path,
    progress: &dyn Progress,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    let mut env = deep_env(&request.env)?;
    let saved = |a: &Algorithm| if let Algorithm::Dqn(c) = a { Some(c.clone()) } else { None };
    let config = run_config(options, request, "dqn", saved, fresh.clone(), |c| &mut c.lr_schedule)?;
    let trainer = DqnTrainer::new(&mut env, &config, request.steps)?;
    // A resumed run keeps its seed.
    let request = TrainRequest { seed: config.seed, algorithm: Algorithm::Dqn(config), ..request.clone() };
    let info = CheckpointInfo { request: request.clone(), max_episode_steps: CartPole::MAX_EPISODE_STEPS };
    let mut run = EnvRun { trainer, env };
    let driven = drive(&mut run, &info, options, out_dir, progress, 20)?;
    let agent = run.trainer.agent();
    let returns = evaluate_dqn(&mut run.env, &agent, request.eval_episodes, request.seed.wrapping_add(1_000_000));
    let extra = run_extra(&driven, run.trainer.steps(), BTreeMap::new());
    Ok(summary(&info, &returns, started, extra))
}

/// The figures every deep run reports besides the evaluation.
fn run_extra(
    driven: &Driven,
    trained_steps: usize,
    mut extra: BTreeMap<String, serde_json::Value>,
) -> BTreeMap<String, serde_json::Value> {
    extra.insert("train_episodes".to_string(), serde_json::json!(driven.curve.points.len()));
    extra.insert("trained_steps".to_string(), serde_json::json!(trained_steps));
    if let Some(step) = driven.resumed_at {
        extra.insert("resumed_at_step".to_string(), serde_json::json!(step));
    }
    extra
}

fn evaluate_deep(
    info: &CheckpointInfo,
    tensors: &BTreeMap<String, Tensor>,
    path: &Path,
    episodes: usize,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    let q_net = read_network(tensors, "q_net.q_net", path)?;
    check_network(&q_net, 4, 2, "q_net.q_net", path)?;
    let mut env = deep_env(&info.request.env)?;
    let returns =
        evaluate_dqn(&mut env, &DqnAgent { q_net }, episodes.max(1), info.request.seed.wrapping_add(2_000_000));
    Ok(summary(info, &returns, started, BTreeMap::new()))
}

/// A continuous-control env by name, with its time limit.
enum ContinuousEnv {
    Pendulum(ferrobot_env::TimeLimit<Pendulum>),
    MountainCar(ferrobot_env::TimeLimit<MountainCarContinuous>),
    Reach(Box<ferrobot_env::TimeLimit<TwoLinkReach>>),
}

impl ContinuousEnv {
    fn new(env: &str) -> Result<Self, LearnError> {
        match env {
            "Pendulum-v1" => Ok(Self::Pendulum(Pendulum::make())),
            "MountainCarContinuous-v0" => Ok(Self::MountainCar(MountainCarContinuous::make())),
            "two-link-reach" => Ok(Self::Reach(Box::new(TwoLinkReach::make()))),
            _ => Err(LearnError::Parameter {
                name: "env",
                message: format!(
                    "`{env}` has no TD3/SAC setup; use Pendulum-v1, MountainCarContinuous-v0 or two-link-reach"
                ),
            }),
        }
    }

    /// The env behind the crate's state-saving interface.
    fn boxed(self) -> Box<dyn StatefulEnv<Vec<f32>>> {
        match self {
            Self::Pendulum(env) => Box::new(env),
            Self::MountainCar(env) => Box::new(env),
            Self::Reach(env) => env,
        }
    }

    fn max_episode_steps(&self) -> usize {
        match self {
            Self::Pendulum(_) => Pendulum::MAX_EPISODE_STEPS,
            Self::MountainCar(_) => MountainCarContinuous::MAX_EPISODE_STEPS,
            Self::Reach(_) => TwoLinkReach::MAX_EPISODE_STEPS,
        }
    }
}

fn train_continuous(
    request: &TrainRequest,
    fresh: &Td3Config,
    options: &TrainOptions,
    out_dir: &Path,
    progress: &dyn Progress,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    let env = ContinuousEnv::new(&request.env)?;
    let max_episode_steps = env.max_episode_steps();
    let mut env = env.boxed();
    let saved = |a: &Algorithm| if let Algorithm::Td3(c) | Algorithm::Ddpg(c) = a { Some(c.clone()) } else { None };
    let config = run_config(options, request, "td3", saved, fresh.clone(), |c| &mut c.lr_schedule)?;
    let trainer = Td3Trainer::new(&mut env, &config, request.steps)?;
    let seed = config.seed;
    let algorithm =
        if matches!(request.algorithm, Algorithm::Ddpg(_)) { Algorithm::Ddpg(config) } else { Algorithm::Td3(config) };
    let request = TrainRequest { seed, algorithm, ..request.clone() };
    let info = CheckpointInfo { request, max_episode_steps };
    let run = EnvRun { trainer, env };
    finish_continuous(run, &info, options, out_dir, progress, started, Td3Trainer::agent, Td3Agent::act)
}

/// Trains a TD3/DDPG or SAC run to its budget, then evaluates the policy `agent` takes from the
/// trainer (acting with `act`) deterministically, with the arm's reach figures where they apply.
#[allow(clippy::too_many_arguments)]
fn finish_continuous<T, A>(
    mut run: EnvRun<T, Box<dyn StatefulEnv<Vec<f32>>>>,
    info: &CheckpointInfo,
    options: &TrainOptions,
    out_dir: &Path,
    progress: &dyn Progress,
    started: Instant,
    agent: impl FnOnce(&T) -> A,
    act: impl Fn(&A, &[f32]) -> Vec<f32>,
) -> Result<RunSummary, LearnError>
where
    EnvRun<T, Box<dyn StatefulEnv<Vec<f32>>>>: Resumable,
{
    let driven = drive(&mut run, info, options, out_dir, progress, 10)?;
    let agent = agent(&run.trainer);
    let (episodes, seed) = (info.request.eval_episodes, info.request.seed.wrapping_add(1_000_000));
    let returns = evaluate_policy(&mut run.env, |obs| act(&agent, obs), episodes, seed);
    let reach = reach_extra(&info.request.env, |obs| act(&agent, obs), episodes, seed);
    Ok(summary(info, &returns, started, run_extra(&driven, run.steps(), reach)))
}

/// A continuous-control policy: observation to action.
type ContinuousPolicy = Box<dyn Fn(&[f32]) -> Vec<f32>>;

/// Evaluates a TD3/DDPG (actor `actor.mu`, tanh output) or SAC (actor `actor.net`, mean and
/// log-σ per action) policy checkpoint.
fn evaluate_continuous(
    info: &CheckpointInfo,
    tensors: &BTreeMap<String, Tensor>,
    path: &Path,
    episodes: usize,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    let sac = matches!(info.request.algorithm, Algorithm::Sac(_));
    let (prefix, outputs_per_action) = if sac { ("actor.net", 2) } else { ("actor.mu", 1) };
    let actor = read_network(tensors, prefix, path)?;
    let bound = |name: &str| match tensors.get(name).map(|t| &t.data) {
        Some(TensorData::F32(values)) => Ok(values.clone()),
        _ => Err(LearnError::Parse { path: path.to_path_buf(), line: 1, message: format!("no F32 tensor `{name}`") }),
    };
    let (low, high) = (bound("action_low")?, bound("action_high")?);
    let mut env = ContinuousEnv::new(&info.request.env)?.boxed();
    let act_dim = env.action_space().flat_dim();
    check_network(&actor, env.observation_space().flat_dim(), outputs_per_action * act_dim, prefix, path)?;
    check_bounds(&low, &high, act_dim, path)?;
    let (episodes, seed) = (episodes.max(1), info.request.seed.wrapping_add(2_000_000));
    let act: ContinuousPolicy = if sac {
        let agent = SacAgent { actor, low, high };
        Box::new(move |obs| agent.act(obs))
    } else {
        let agent = Td3Agent { actor: actor.with_tanh_output(), low, high };
        Box::new(move |obs| agent.act(obs))
    };
    let returns = evaluate_policy(&mut env, |obs| act(obs), episodes, seed);
    Ok(summary(info, &returns, started, reach_extra(&info.request.env, act, episodes, seed)))
}

fn train_policy_gradient(
    request: &TrainRequest,
    fresh: &PpoConfig,
    options: &TrainOptions,
    out_dir: &Path,
    progress: &dyn Progress,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    deep_env(&request.env)?;
    let saved = |a: &Algorithm| if let Algorithm::Ppo(c) = a { Some(c.clone()) } else { None };
    let config = run_config(options, request, "ppo", saved, fresh.clone(), |c| &mut c.lr_schedule)?;
    let mut trainer = PpoTrainer::new(CartPole::make, &config, request.steps)?;
    let request = TrainRequest { seed: config.seed, algorithm: Algorithm::Ppo(config), ..request.clone() };
    let info = CheckpointInfo { request: request.clone(), max_episode_steps: CartPole::MAX_EPISODE_STEPS };
    let driven = drive(&mut trainer, &info, options, out_dir, progress, 20)?;
    let agent = trainer.agent();
    let returns =
        evaluate_ppo(&mut CartPole::make(), &agent, request.eval_episodes, request.seed.wrapping_add(1_000_000));
    Ok(summary(&info, &returns, started, run_extra(&driven, trainer.steps(), BTreeMap::new())))
}

fn evaluate_policy_gradient(
    info: &CheckpointInfo,
    tensors: &BTreeMap<String, Tensor>,
    path: &Path,
    episodes: usize,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    let actor = read_network(tensors, "actor", path)?.with_tanh_hidden();
    let critic = read_network(tensors, "critic", path)?.with_tanh_hidden();
    check_network(&actor, 4, 2, "actor", path)?;
    check_network(&critic, 4, 1, "critic", path)?;
    let mut env = deep_env(&info.request.env)?;
    let returns =
        evaluate_ppo(&mut env, &PpoAgent { actor, critic }, episodes.max(1), info.request.seed.wrapping_add(2_000_000));
    Ok(summary(info, &returns, started, BTreeMap::new()))
}

fn train_soft_actor_critic(
    request: &TrainRequest,
    fresh: &SacConfig,
    options: &TrainOptions,
    out_dir: &Path,
    progress: &dyn Progress,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    let env = ContinuousEnv::new(&request.env)?;
    let max_episode_steps = env.max_episode_steps();
    let mut env = env.boxed();
    let saved = |a: &Algorithm| if let Algorithm::Sac(c) = a { Some(c.clone()) } else { None };
    let config = run_config(options, request, "sac", saved, fresh.clone(), |c| &mut c.lr_schedule)?;
    let trainer = SacTrainer::new(&mut env, &config, request.steps)?;
    let request = TrainRequest { seed: config.seed, algorithm: Algorithm::Sac(config), ..request.clone() };
    let info = CheckpointInfo { request, max_episode_steps };
    let run = EnvRun { trainer, env };
    finish_continuous(run, &info, options, out_dir, progress, started, SacTrainer::agent, SacAgent::act)
}

/// This run's hyperparameters: a resumed checkpoint's set `name` (read by `saved`), else `fresh`
/// with the `--lr-schedule` override written through `schedule`.
fn run_config<C: Clone>(
    options: &TrainOptions,
    request: &TrainRequest,
    name: &str,
    saved: impl FnOnce(&Algorithm) -> Option<C>,
    mut fresh: C,
    schedule: impl FnOnce(&mut C) -> &mut LrSchedule,
) -> Result<C, LearnError> {
    match resumed_info(options, request)? {
        Some(info) => saved_config(options, saved(&info.request.algorithm).as_ref(), name),
        None => {
            if let Some(chosen) = options.lr_schedule {
                *schedule(&mut fresh) = chosen;
            }
            Ok(fresh)
        }
    }
}

/// On the arm, the final fingertip distances of a deterministic evaluation (the same episodes as
/// the returns) next to the inverse-kinematics optimum; nothing for other envs.
fn reach_extra(
    env: &str,
    act: impl Fn(&[f32]) -> Vec<f32>,
    episodes: usize,
    seed: u64,
) -> BTreeMap<String, serde_json::Value> {
    if env == TwoLinkReach::ID { reach_figures_with(act, episodes, seed).1 } else { BTreeMap::new() }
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
fn reach_figures_with(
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

/// Trains (or resumes) REINFORCE on `env` to the request's budget, checkpointing as `options` say,
/// then evaluates it.
#[allow(clippy::too_many_arguments)]
fn reinforce_run<E>(
    env: &mut E,
    request: &TrainRequest,
    fresh: &ReinforceConfig,
    options: &TrainOptions,
    out_dir: &Path,
    progress: &dyn Progress,
    started: Instant,
    max_episode_steps: usize,
) -> Result<RunSummary, LearnError>
where
    E: Env<Observation = Vec<f32>>,
    E::Action: PolicyAction,
{
    let (mut trainer, mut curve) = match &options.resume {
        Some(dir) => load_reinforce(dir, request, env)?,
        None => {
            let mut config = fresh.clone();
            if let Some(schedule) = options.lr_schedule {
                config.lr_schedule = schedule;
            }
            (ReinforceTrainer::new(env, &config)?, LearningCurve::default())
        }
    };
    let resumed_at = options.resume.as_ref().map(|_| trainer.steps());
    // The effective request: a resumed run keeps its seed.
    let config = trainer.config().clone();
    let request = TrainRequest { seed: config.seed, algorithm: Algorithm::Reinforce(config), ..request.clone() };
    let info = CheckpointInfo { request: request.clone(), max_episode_steps };
    let every = options.checkpoint_every.filter(|e| *e > 0);
    let stop = options.stop_after.unwrap_or(usize::MAX).min(request.steps);
    progress.start(request.steps, trainer.steps());
    while trainer.steps() < stop {
        let before = trainer.steps();
        trainer.update(env, request.steps, |step, episode_return| {
            curve.push(step, episode_return);
            progress.advance(step);
            progress.message(format!("return (last 20) {:.2}", curve.recent_mean(20)));
        })?;
        if every.is_some_and(|e| trainer.steps() / e > before / e) && trainer.steps() < stop {
            save_reinforce(out_dir, &info, &trainer, &curve)?;
        }
    }
    progress.finish();
    save_reinforce(out_dir, &info, &trainer, &curve)?;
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
fn train_reinforce_run(
    request: &TrainRequest,
    config: &ReinforceConfig,
    options: &TrainOptions,
    out_dir: &Path,
    progress: &dyn Progress,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    match request.env.as_str() {
        "CartPole-v1" => reinforce_run(
            &mut ferrobot_env::CartPole::make(),
            request,
            config,
            options,
            out_dir,
            progress,
            started,
            ferrobot_env::CartPole::MAX_EPISODE_STEPS,
        ),
        TwoLinkReach::ID => reinforce_run(
            &mut TwoLinkReach::make(),
            request,
            config,
            options,
            out_dir,
            progress,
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
fn evaluate_reinforce_run(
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
            let squash = matches!(&info.request.algorithm, Algorithm::Reinforce(config) if config.squash_mean);
            let actor = if squash { actor.with_tanh_output() } else { actor };
            let low = f32_tensor(tensors, "action_low", path)?;
            let high = f32_tensor(tensors, "action_high", path)?;
            check_bounds(&low, &high, 2, path)?;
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
