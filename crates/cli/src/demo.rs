//! `ferrobot demo …`: small runs that produce a picture.

use crate::output::emit;
use anyhow::Context;
use clap::Subcommand;
use ferrobot_core::{GridMap, movingai, render_map};
use ferrobot_plan::grid::{Connectivity, GridPlanner, JumpPointSearch, SearchGrid, SearchLimits};
use image::{Rgb, RgbImage};
use serde::Serialize;
use std::path::{Path, PathBuf};

const ARENA2_MAP: &str = include_str!("../assets/arena2.map");
const ARENA2_SCEN: &str = include_str!("../assets/arena2.map.scen");

/// Demo commands.
#[derive(Subcommand, Debug)]
pub enum DemoCommand {
    /// Plan the longest scenario of the shipped MovingAI map `dao/arena2` with JPS and draw it.
    Grid {
        /// Output PNG.
        #[arg(short, long, default_value = "ferrobot-demo-grid.png")]
        output: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Serialize)]
struct DemoResult {
    map: &'static str,
    start: (usize, usize),
    goal: (usize, usize),
    length: f64,
    optimal_length: f64,
    expansions: usize,
    ms: f64,
    output: String,
}

/// Runs a demo.
pub fn run(command: DemoCommand) -> anyhow::Result<()> {
    match command {
        DemoCommand::Grid { output, json } => {
            let map = movingai::parse_map(ARENA2_MAP, Path::new("dao/arena2.map"))?;
            let scen = movingai::parse_scenarios(ARENA2_SCEN, Path::new("dao/arena2.map.scen"))?;
            let scenario = scen
                .scenarios
                .iter()
                .max_by(|a, b| a.optimal_length.total_cmp(&b.optimal_length))
                .context("the shipped scenario file is empty")?;
            let grid = SearchGrid::new(&map, Connectivity::Eight);
            let path = JumpPointSearch::new(&grid)?.plan(scenario.start, scenario.goal, &SearchLimits::NONE)?;
            let image = draw(&map, Some(&path.cells), 4);
            image.save(&output).with_context(|| format!("writing {}", output.display()))?;
            emit(
                json,
                &DemoResult {
                    map: "dao/arena2",
                    start: scenario.start,
                    goal: scenario.goal,
                    length: path.length,
                    optimal_length: scenario.optimal_length,
                    expansions: path.expansions,
                    ms: path.elapsed.as_secs_f64() * 1e3,
                    output: output.display().to_string(),
                },
            )
        }
    }
}

/// Draws a map with an optional path (cell list; consecutive cells joined by straight lines).
pub fn draw(map: &GridMap, path: Option<&[(usize, usize)]>, scale: u32) -> RgbImage {
    let mut image = render_map(map, scale);
    let centre = |(x, y): (usize, usize)| {
        (x as f64 * scale as f64 + scale as f64 / 2.0, y as f64 * scale as f64 + scale as f64 / 2.0)
    };
    if let Some(cells) = path {
        let thickness = (scale as f64 / 3.0).max(1.0);
        for pair in cells.windows(2) {
            draw_line(&mut image, centre(pair[0]), centre(pair[1]), thickness, Rgb([220, 30, 30]));
        }
        if let (Some(&first), Some(&last)) = (cells.first(), cells.last()) {
            let radius = (scale as f64 * 1.5).max(3.0);
            draw_disc(&mut image, centre(first), radius, Rgb([30, 170, 60]));
            draw_disc(&mut image, centre(last), radius, Rgb([40, 90, 220]));
        }
    }
    image
}

fn draw_disc(image: &mut RgbImage, (cx, cy): (f64, f64), radius: f64, colour: Rgb<u8>) {
    let (w, h) = (image.width() as i64, image.height() as i64);
    let r = radius.ceil() as i64;
    for dy in -r..=r {
        for dx in -r..=r {
            let (x, y) = (cx as i64 + dx, cy as i64 + dy);
            if x >= 0 && y >= 0 && x < w && y < h && ((dx * dx + dy * dy) as f64) <= radius * radius {
                image.put_pixel(x as u32, y as u32, colour);
            }
        }
    }
}

fn draw_line(image: &mut RgbImage, a: (f64, f64), b: (f64, f64), thickness: f64, colour: Rgb<u8>) {
    let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).max(1);
    for i in 0..=steps {
        let t = i as f64 / steps as f64;
        draw_disc(image, (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t), thickness / 2.0, colour);
    }
}
