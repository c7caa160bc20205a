//! Training runs as the command line drives them: pick an environment and algorithm by name,
//! train for a step budget with a progress bar, evaluate deterministically, and write the
//! checkpoint, hyperparameters, learning-curve CSV and PNG to a folder.

use crate::checkpoint::{check_bounds, check_network, f32_tensor, io_error, read_network};
use crate::curve::{LearningCurve, write_file};
use crate::dqn::{DqnAgent, DqnConfig, DqnTrainer, evaluate_dqn};
use crate::error::LearnError;
use crate::ppo::{PpoAgent, PpoConfig, PpoTrainer, evaluate_ppo};
use crate::progress::progress_bar;
use crate::reinforce::{
    PolicyAction, PolicyHead, ReinforceAgent, ReinforceConfig, ReinforceTrainer, evaluate_reinforce,
};
use crate::request::{CheckpointInfo, RUN_ALGOS, RUN_ENVS, TrainRequest, unknown};
use crate::sac::{SacAgent, SacConfig, SacTrainer};
use crate::tabular::{Schedule, TabularAlgorithm, TabularConfig, evaluate_greedy, train_tabular, value_iteration};
use crate::td3::{ActionNoise, Td3Agent, Td3Config, Td3Trainer};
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

fn algorithm(name: &str) -> Result<TabularAlgorithm, LearnError> {
    match name {
        "q-learning" => Ok(TabularAlgorithm::QLearning),
        "sarsa" => Ok(TabularAlgorithm::Sarsa),
        _ => Err(unknown("algo", name, RUN_ALGOS)),
    }
}

pub(crate) fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len().max(1) as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

fn tabular_defaults(env: &str, steps: usize, seed: u64) -> (TabularConfig, usize) {
    match env {
        // Undiscounted, so the greedy policy minimizes total terrain cost exactly.
        "gridworld" => (
            TabularConfig {
                total_steps: steps,
                alpha: Schedule::Constant(0.2),
                gamma: 1.0,
                epsilon: Schedule::Linear { start: 0.5, end: 0.01, fraction: 0.8 },
                seed,
            },
            100,
        ),
        // Deterministic transitions: alpha = 1 makes every update exact.
        _ => (
            TabularConfig {
                total_steps: steps,
                alpha: Schedule::Constant(1.0),
                gamma: 1.0,
                epsilon: Schedule::Linear { start: 1.0, end: 0.05, fraction: 0.8 },
                seed,
            },
            64,
        ),
    }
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
/// `checkpoint.json`, `curve.csv` and `curve.png`. `show_progress` draws a progress bar on stderr.
pub fn train_run(request: &TrainRequest, out_dir: &Path, show_progress: bool) -> Result<RunSummary, LearnError> {
    train_run_with(request, &TrainOptions::default(), out_dir, show_progress)
}

/// [`train_run`] with checkpointing, resuming and a learning-rate schedule: see
/// [`TrainOptions`]. Checkpointing and resuming are implemented for the deep algorithms
/// (`dqn`, `double-dqn`, `ppo`, `td3`, `ddpg`, `sac`, `reinforce`); the tabular ones reject
/// those options.
pub fn train_run_with(
    request: &TrainRequest,
    options: &TrainOptions,
    out_dir: &Path,
    show_progress: bool,
) -> Result<RunSummary, LearnError> {
    let started = Instant::now();
    if request.eval_episodes == 0 {
        return Err(LearnError::Parameter { name: "eval_episodes", message: "must be at least 1".into() });
    }
    if request.algo == "reinforce" {
        return train_reinforce_run(request, options, out_dir, show_progress, started);
    }
    if request.algo == "dqn" || request.algo == "double-dqn" {
        return train_deep(request, options, out_dir, show_progress, started);
    }
    if request.algo == "td3" || request.algo == "ddpg" {
        return train_continuous(request, options, out_dir, show_progress, started);
    }
    if request.algo == "ppo" {
        return train_policy_gradient(request, options, out_dir, show_progress, started);
    }
    if request.algo == "sac" {
        return train_soft_actor_critic(request, options, out_dir, show_progress, started);
    }
    if options.checkpoint_every.is_some() || options.resume.is_some() || options.stop_after.is_some() {
        return Err(LearnError::Parameter {
            name: "resume",
            message: format!(
                "checkpoint-every, resume and stop-after are implemented for the deep algorithms, not {}",
                request.algo
            ),
        });
    }
    if options.lr_schedule.is_some() {
        return Err(LearnError::Parameter {
            name: "lr_schedule",
            message: format!("{} is tabular: its step size follows the alpha schedule", request.algo),
        });
    }
    let task = TabularTask::new(&request.env)?;
    let algo = algorithm(&request.algo)?;
    let (config, max_steps) = tabular_defaults(&request.env, request.steps, request.seed);
    let bar = progress_bar(request.steps, show_progress);
    let mut curve = LearningCurve::default();
    let mut on_episode = |step: usize, episode_return: f64| {
        curve.push(step, episode_return);
        bar.set_position(step as u64);
        if curve.points.len() % 64 == 0 {
            bar.set_message(format!("return (last 100) {:.2}", curve.recent_mean(100)));
        }
    };
    let outcome = match &task {
        TabularTask::Grid(world) => {
            train_tabular(&mut world.clone().with_time_limit(max_steps), algo, &config, &mut on_episode)?
        }
        TabularTask::Sort(sort) => {
            train_tabular(&mut ferrobot_env::TimeLimit::new(sort.clone(), max_steps), algo, &config, &mut on_episode)?
        }
    };
    bar.finish_and_clear();
    let returns = task.evaluate(&outcome.q, request.eval_episodes, request.seed.wrapping_add(1_000_000), max_steps);
    let (mean, std) = mean_std(&returns);
    std::fs::create_dir_all(out_dir).map_err(io_error(out_dir))?;
    let info = CheckpointInfo { tabular: Some(config), ..CheckpointInfo::for_request(request.clone(), max_steps) };
    save_q(out_dir, &outcome.q, &info)?;
    curve.write_csv(&out_dir.join("curve.csv"))?;
    curve.write_png(&out_dir.join("curve.png"), 640, 360)?;
    Ok(RunSummary {
        env: request.env.clone(),
        algo: request.algo.clone(),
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
        ("algo".to_string(), info.request.algo.clone()),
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
    if info.dqn.is_some() {
        return evaluate_deep(&info, &tensors, &tensor_path, episodes, started);
    }
    if info.td3.is_some() || info.sac.is_some() {
        return evaluate_continuous(&info, &tensors, &tensor_path, episodes, started);
    }
    if info.ppo.is_some() {
        return evaluate_policy_gradient(&info, &tensors, &tensor_path, episodes, started);
    }
    if info.reinforce.is_some() {
        return evaluate_reinforce_run(&info, &tensors, &tensor_path, episodes, started);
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
        algo: info.request.algo.clone(),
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

pub(crate) fn summary(
    info: &CheckpointInfo,
    returns: &[f64],
    started: Instant,
    extra: BTreeMap<String, serde_json::Value>,
) -> RunSummary {
    let (mean, std) = mean_std(returns);
    RunSummary {
        env: info.request.env.clone(),
        algo: info.request.algo.clone(),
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
    options: &TrainOptions,
    out_dir: &Path,
    show_progress: bool,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    let mut env = deep_env(&request.env)?;
    let fresh = DqnConfig { double: request.algo == "double-dqn", seed: request.seed, ..DqnConfig::default() };
    let config = run_config(options, request, "dqn", |info| info.dqn.as_ref(), fresh, |c| &mut c.lr_schedule)?;
    // A resumed run keeps its seed.
    let request = TrainRequest { seed: config.seed, ..request.clone() };
    let trainer = DqnTrainer::new(&mut env, &config, request.steps)?;
    let info = CheckpointInfo {
        dqn: Some(config),
        ..CheckpointInfo::for_request(request.clone(), CartPole::MAX_EPISODE_STEPS)
    };
    let mut run = EnvRun { trainer, env };
    let driven = drive(&mut run, &info, options, out_dir, show_progress, 20)?;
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

/// The RL-Zoo's settings per env: Pendulum-v1 with Gaussian noise σ = 0.1 after 10 k random
/// steps; MountainCarContinuous-v0 as the zoo's td3.yml and ddpg.yml give it (Ornstein–Uhlenbeck
/// noise σ = 0.5, the exploration that finds the goal; learning rate 1e-3, batch 256, net
/// [400, 300], one gradient step per env step) with SB3's defaults for the rest (buffer 1 M,
/// learning starts 100, γ = 0.99, τ = 0.005; TD3's delay 2 and smoothing 0.2 clipped at 0.5).
fn continuous_config(env: &str, algo: &str, seed: u64) -> Td3Config {
    let base = match env {
        "MountainCarContinuous-v0" => Td3Config {
            learning_rate: 1e-3,
            batch_size: 256,
            hidden: vec![400, 300],
            gamma: 0.99,
            tau: 0.005,
            learning_starts: 100,
            buffer_size: 1_000_000,
            action_noise: ActionNoise::ornstein_uhlenbeck(0.5),
            ..Td3Config::default()
        },
        _ => Td3Config::default(),
    };
    let mut config = Td3Config { seed, ..base };
    if algo == "ddpg" {
        // As Td3Config::ddpg: one critic, no delay, no target smoothing.
        config.twin_critics = false;
        config.policy_delay = 1;
        config.target_policy_noise = 0.0;
    }
    config
}

fn train_continuous(
    request: &TrainRequest,
    options: &TrainOptions,
    out_dir: &Path,
    show_progress: bool,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    let env = ContinuousEnv::new(&request.env)?;
    let max_episode_steps = env.max_episode_steps();
    let mut env = env.boxed();
    let fresh = continuous_config(&request.env, &request.algo, request.seed);
    let config = run_config(options, request, "td3", |info| info.td3.as_ref(), fresh, |c| &mut c.lr_schedule)?;
    let request = TrainRequest { seed: config.seed, ..request.clone() };
    let trainer = Td3Trainer::new(&mut env, &config, request.steps)?;
    let info = CheckpointInfo { td3: Some(config), ..CheckpointInfo::for_request(request, max_episode_steps) };
    let run = EnvRun { trainer, env };
    finish_continuous(run, &info, options, out_dir, show_progress, started, Td3Trainer::agent, Td3Agent::act)
}

/// Trains a TD3/DDPG or SAC run to its budget, then evaluates the policy `agent` takes from the
/// trainer (acting with `act`) deterministically, with the arm's reach figures where they apply.
#[allow(clippy::too_many_arguments)]
fn finish_continuous<T, A>(
    mut run: EnvRun<T, Box<dyn StatefulEnv<Vec<f32>>>>,
    info: &CheckpointInfo,
    options: &TrainOptions,
    out_dir: &Path,
    show_progress: bool,
    started: Instant,
    agent: impl FnOnce(&T) -> A,
    act: impl Fn(&A, &[f32]) -> Vec<f32>,
) -> Result<RunSummary, LearnError>
where
    EnvRun<T, Box<dyn StatefulEnv<Vec<f32>>>>: Resumable,
{
    let driven = drive(&mut run, info, options, out_dir, show_progress, 10)?;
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
    let sac = info.sac.is_some();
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
    options: &TrainOptions,
    out_dir: &Path,
    show_progress: bool,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    deep_env(&request.env)?;
    let fresh = PpoConfig { seed: request.seed, ..PpoConfig::default() };
    let config = run_config(options, request, "ppo", |info| info.ppo.as_ref(), fresh, |c| &mut c.lr_schedule)?;
    let request = TrainRequest { seed: config.seed, ..request.clone() };
    let mut trainer = PpoTrainer::new(CartPole::make, &config, request.steps)?;
    let info = CheckpointInfo {
        ppo: Some(config),
        ..CheckpointInfo::for_request(request.clone(), CartPole::MAX_EPISODE_STEPS)
    };
    let driven = drive(&mut trainer, &info, options, out_dir, show_progress, 20)?;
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
    options: &TrainOptions,
    out_dir: &Path,
    show_progress: bool,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    let env = ContinuousEnv::new(&request.env)?;
    let max_episode_steps = env.max_episode_steps();
    let mut env = env.boxed();
    let fresh = SacConfig { seed: request.seed, ..SacConfig::default() };
    let config = run_config(options, request, "sac", |info| info.sac.as_ref(), fresh, |c| &mut c.lr_schedule)?;
    let request = TrainRequest { seed: config.seed, ..request.clone() };
    let trainer = SacTrainer::new(&mut env, &config, request.steps)?;
    let info = CheckpointInfo { sac: Some(config), ..CheckpointInfo::for_request(request, max_episode_steps) };
    let run = EnvRun { trainer, env };
    finish_continuous(run, &info, options, out_dir, show_progress, started, SacTrainer::agent, SacAgent::act)
}

/// This run's hyperparameters: a resumed checkpoint's set `name` (read by `saved`), else `fresh`
/// with the `--lr-schedule` override written through `schedule`.
fn run_config<C: Clone>(
    options: &TrainOptions,
    request: &TrainRequest,
    name: &str,
    saved: impl FnOnce(&CheckpointInfo) -> Option<&C>,
    mut fresh: C,
    schedule: impl FnOnce(&mut C) -> &mut LrSchedule,
) -> Result<C, LearnError> {
    match resumed_info(options, request)? {
        Some(info) => saved_config(options, saved(&info), name),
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

/// Trains (or resumes) REINFORCE on `env` to the request's budget, checkpointing as `options` say,
/// then evaluates it.
fn reinforce_run<E>(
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
        Some(dir) => load_reinforce(dir, request, env)?,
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
            save_reinforce(out_dir, &info, &trainer, &curve)?;
        }
    }
    bar.finish_and_clear();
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
pub(crate) fn train_reinforce_run(
    request: &TrainRequest,
    options: &TrainOptions,
    out_dir: &Path,
    show_progress: bool,
    started: Instant,
) -> Result<RunSummary, LearnError> {
    match request.env.as_str() {
        "CartPole-v1" => reinforce_run(
            &mut ferrobot_env::CartPole::make(),
            request,
            options,
            out_dir,
            show_progress,
            started,
            ferrobot_env::CartPole::MAX_EPISODE_STEPS,
        ),
        TwoLinkReach::ID => reinforce_run(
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
