//! Same-seed fingerprint of a formation training run with the default set-up: the training
//! report, the CLI's figures (200 env episodes from seed 1,000,000; 20 formations of 6 robots)
//! and a hash of the policy's actions on fixed observations, to show a change leaves a learner's
//! run as it was. `cargo run --release -p ferrobot-swarm --example same_seed -- ALGO STEPS SEED`
use ferrobot_swarm::{FORMATION_EPISODE_STEPS, FORMATION_OBS_DIM, FormationAlgorithm, FormationTrainConfig};
use std::hash::{DefaultHasher, Hasher};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let algo = FormationAlgorithm::parse(&args[0])?;
    let (steps, seed): (usize, u64) = (args[1].parse()?, args[2].parse()?);
    let config = FormationTrainConfig::new(algo, steps, seed);
    let (policy, training) = ferrobot_swarm::train_formation_policy(&config)?;
    let eval = ferrobot_swarm::evaluate_formation_env(
        &|o: &[f32]| policy.act(o),
        &config.env,
        200,
        1_000_000,
        FORMATION_EPISODE_STEPS,
    )?;
    let mut h = DefaultHasher::new();
    for k in 0..64u32 {
        let obs: Vec<f32> = (0..FORMATION_OBS_DIM as u32).map(|i| ((k * 31 + i * 17) % 101) as f32 / 100.0).collect();
        for v in policy.act(&obs) {
            h.write_u32(v.to_bits());
        }
    }
    // The CLI's formation figures: 4 shapes × seeds 1..=5, 6 robots, the env's goal tolerance.
    let (mut formed, mut collisions, mut time) = (0u32, 0, 0.0);
    for shape in ["line", "circle", "square", "triangle"] {
        for s in 1..=5 {
            let mut formation = ferrobot_swarm::FormationConfig::new(ferrobot_swarm::Shape::parse(shape)?, 6, s);
            formation.tolerance_m = config.env.goal_tolerance_m;
            let r = ferrobot_swarm::run_formation_with_policy(&formation, &|o: &[f32]| policy.act(o))?;
            collisions += r.collisions;
            if r.converged {
                formed += 1;
                time += r.time_to_form_s;
            }
        }
    }
    println!(
        "  formations formed {formed} of 20, collisions {collisions}, mean time to form {:.1} s",
        time / f64::from(formed.max(1))
    );
    println!(
        "{} {steps} {seed}: actions hash {:016x}\n  training {training:?}\n  env {eval:?}",
        algo.name(),
        h.finish()
    );
    Ok(())
}
