//! One formation-policy training run with DDPG settings from the command line, and its figures
//! in the training environment (goals anywhere): the ablations behind the DDPG set-up.
//!
//! `cargo run --release -p ferrobot-swarm --example ddpg_ablation -- ALGO STEPS SEED [key=value…]`
//! with keys `noise` (`ou:σ:dt` or `gauss:σ`), `tau`, `actor_lr`, `lr`, `wd` (critic L2),
//! `batch`, `hidden` (`64x64`) and `episodes` (evaluation episodes, default 100). Keys override
//! `FormationTrainConfig::new`'s set-up; `actor_lr=1e-3 wd=0` is DDPG as it was before the
//! paper's actor rate and critic penalty. The figures are in `train_formation_policy`'s docs.

use ferrobot_learn::ActionNoise;
use ferrobot_swarm::{FORMATION_EPISODE_STEPS, FormationAlgorithm, FormationTrainConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "ALGO STEPS SEED [key=value…]";
    let algo = FormationAlgorithm::parse(args.first().ok_or(usage)?)?;
    let steps: usize = args.get(1).ok_or(usage)?.parse()?;
    let seed: u64 = args.get(2).ok_or(usage)?.parse()?;
    let mut config = FormationTrainConfig::new(algo, steps, seed);
    let mut episodes = 100;
    for pair in &args[3..] {
        let (key, value) = pair.split_once('=').ok_or("key=value")?;
        match key {
            "noise" => {
                let parts: Vec<&str> = value.split(':').collect();
                config.ddpg.noise = match parts.as_slice() {
                    ["ou", sigma, dt] => {
                        ActionNoise::OrnsteinUhlenbeck { sigma: sigma.parse()?, theta: 0.15, dt: dt.parse()? }
                    }
                    ["gauss", std] => ActionNoise::Gaussian { std: std.parse()? },
                    _ => return Err(format!("bad noise `{value}`").into()),
                }
            }
            "tau" => config.ddpg.tau = value.parse()?,
            "actor_lr" => config.ddpg.actor_learning_rate = value.parse()?,
            "lr" => config.learning_rate = value.parse()?,
            "wd" => config.ddpg.critic_weight_decay = value.parse()?,
            "batch" => config.batch_size = value.parse()?,
            "hidden" => config.hidden = value.split('x').map(str::parse).collect::<Result<_, _>>()?,
            "episodes" => episodes = value.parse()?,
            other => return Err(format!("unknown key `{other}`").into()),
        }
    }
    let start = std::time::Instant::now();
    let (policy, training) = ferrobot_swarm::train_formation_policy(&config)?;
    let seconds = start.elapsed().as_secs_f64();
    // Actions at a bound of their range (the actor's tanh saturated): a share near 1 is a robot
    // turning on the spot at full rate.
    let (acted, saturated) = (std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
    let eval = ferrobot_swarm::evaluate_formation_env(
        &|obs: &[f32]| {
            let action = policy.act(obs);
            acted.set(acted.get() + 1);
            saturated.set(saturated.get() + usize::from(action[1].abs() > 0.99 * std::f32::consts::PI));
            action
        },
        &config.env,
        episodes,
        1_000_000,
        FORMATION_EPISODE_STEPS,
    )?;
    println!(
        "{} steps={steps} seed={seed} {} | env success {:.1} % crash {:.1} % timeout {:.1} % t_goal {:.2} s | |ω| at its bound in {:.0} % of steps | \
         train(last 50) success {:.0} % crash {:.0} % episodes {} | {seconds:.0} s",
        algo.name(),
        args[3..].join(" "),
        100.0 * eval.success_rate,
        100.0 * eval.crash_rate,
        100.0 * eval.timeout_rate,
        eval.mean_time_to_goal_s,
        100.0 * saturated.get() as f64 / acted.get().max(1) as f64,
        100.0 * training.final_success_rate,
        100.0 * training.final_crash_rate,
        training.episodes,
    );
    Ok(())
}
