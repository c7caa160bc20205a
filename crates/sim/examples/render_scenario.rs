//! Runs a scenario and draws it: `cargo run --release -p ferrobot-sim --example render_scenario --
//! SCENARIO.yaml STEPS OUT.png [OUT.gif]` (the CLI's `ferrobot sim run` does the same with options).
use ferrobot_sim::{EpisodeRecorder, RenderOptions, load_world, write_png};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [scenario, steps, png, rest @ ..] = args.as_slice() else {
        return Err("usage: render_scenario SCENARIO.yaml STEPS OUT.png [OUT.gif]".into());
    };
    let steps: u64 = steps.parse()?;
    let mut world = load_world(scenario, 0)?;
    world.record_trails = true;
    let options = RenderOptions { pixels_per_m: 60.0, ..Default::default() };
    let mut recorder = EpisodeRecorder::new(&world, options.clone())?;
    for step in 1..=steps {
        world.step();
        if step % (steps / 100).max(1) == 0 {
            recorder.capture(&world);
        }
    }
    write_png(&world, &options, png)?;
    if let Some(gif) = rest.first() {
        recorder.write_gif(gif)?;
    }
    println!("collisions {} hash {:016x}", world.collisions(), world.trajectory_hash());
    Ok(())
}
