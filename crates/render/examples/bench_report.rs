//! Prints [`ferrobot_render::run_bench`]'s report as one JSON object, and with `--png DIR` writes
//! each view's RGB, 16-bit depth and id PNGs there:
//! `cargo run --release -p ferrobot-render --example bench_report -- [FRAMES] [--png DIR]`.

use ferrobot_render::{BenchConfig, Renderer, shelf_scene};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut config = BenchConfig::default();
    let mut png_dir = None;
    let mut i = 0;
    while i < args.len() {
        if args[i] == "--png" {
            png_dir = Some(args.get(i + 1).ok_or("--png needs a directory")?.clone());
            i += 2;
        } else {
            config.frames = args[i].parse().map_err(|e| format!("frames {:?}: {e}", args[i]))?;
            i += 1;
        }
    }
    if let Some(dir) = png_dir {
        std::fs::create_dir_all(&dir)?;
        let bench = shelf_scene(config.width, config.height)?;
        for (name, camera) in &bench.cameras {
            let image = Renderer::new().render(&bench.scene, camera)?;
            std::fs::write(format!("{dir}/{name}_rgb.png"), image.rgb_png()?)?;
            std::fs::write(format!("{dir}/{name}_depth_mm.png"), image.depth_png_mm16()?)?;
            std::fs::write(format!("{dir}/{name}_id.png"), image.id_png16()?)?;
        }
    }
    let report = ferrobot_render::run_bench(&config)?;
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}
