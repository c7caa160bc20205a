//! Fleets in the 2-D simulator's worlds: as many robots as asked for (copies of the world's
//! first robot on free floor), what each robot knows beforehand, and seeded tasks.

use ferrobot_core::scene::{Scene, SceneData};
use ferrobot_core::seeded_stream;
use ferrobot_core::{Pose2, Vec2};
use ferrobot_sim::{Scenario, World};
use rand::Rng;

use crate::error::{FleetError, Result};

/// Robots stand at least this far apart at the start (centre to centre, m).
const START_SPACING_M: f64 = 0.45;

/// `scenario` with exactly `count` robots named `robot_0` … : the world's own robots first
/// (renamed), then copies of its first robot at free floor drawn from `seed`, clear of walls,
/// obstacles, objects, bins and each other. Fleet robots carry no camera (no fleet task looks
/// through one, and 50 of them would cost the world process more than their physics).
pub fn with_robots(mut scenario: Scenario, count: usize, seed: u64) -> Result<Scenario> {
    if count == 0 {
        return Err(FleetError::Parameter { name: "robots", message: "a fleet needs at least one robot".into() });
    }
    let Some(template) = scenario.robots.first().cloned() else {
        return Err(FleetError::Parameter {
            name: "robots",
            message: format!("world `{}` has no robot to copy", scenario.name),
        });
    };
    let radius = template.radius_m;
    scenario.robots.truncate(count);
    let mut bare = scenario.clone();
    bare.robots.clear();
    let bare = World::new(bare, seed)?;
    let mut taken: Vec<Vec2> = scenario.robots.iter().map(|r| Vec2::new(r.pose.x, r.pose.y)).collect();
    let mut rng = seeded_stream(seed, 0xf1ee7);
    let b = scenario.bounds;
    let mut attempts = 0;
    while scenario.robots.len() < count {
        attempts += 1;
        if attempts > 200_000 {
            return Err(FleetError::Parameter {
                name: "robots",
                message: format!(
                    "only {} robots fit in world `{}` {START_SPACING_M} m apart; asked for {count}",
                    scenario.robots.len(),
                    scenario.name
                ),
            });
        }
        let p = Vec2::new(
            b.min.x + radius + (b.max.x - b.min.x - 2.0 * radius) * rng.random::<f64>(),
            b.min.y + radius + (b.max.y - b.min.y - 2.0 * radius) * rng.random::<f64>(),
        );
        let clear_of_bins = bare.bins().iter().all(|bin| Vec2::new(bin.pose.x, bin.pose.y).distance(p) > 0.45);
        if !bare.is_free(p, radius + 0.1) || !clear_of_bins || taken.iter().any(|t| t.distance(p) < START_SPACING_M) {
            continue;
        }
        let mut robot = template.clone();
        robot.pose = Pose2::new(p.x, p.y, rng.random_range(-std::f64::consts::PI..std::f64::consts::PI));
        taken.push(p);
        scenario.robots.push(robot);
    }
    for (i, robot) in scenario.robots.iter_mut().enumerate() {
        robot.name = format!("robot_{i}");
        robot.camera = None;
    }
    Ok(scenario)
}

/// What a robot of `world` knows before it moves: its map, obstacles, places, bins and objects,
/// and no robots.
pub fn prior_scene(world: &World) -> SceneData {
    SceneData {
        name: world.name.clone(),
        bounds: world.bounds,
        walls: true,
        map: world.map.clone(),
        obstacles: world.obstacles.clone(),
        objects: world.objects.clone(),
        bins: world.bins.clone(),
        line_graph: world.line_graph.clone(),
        robots: Vec::new(),
    }
}

/// `count` go-to tasks at free floor points of `scene` drawn from `seed` (at least 0.3 m from
/// anything, 0.5 m from each other's neighbours in the list), as a person would type them.
pub fn point_tasks(scene: &dyn Scene, count: usize, radius_m: f64, seed: u64) -> Vec<(String, Vec2)> {
    let mut rng = seeded_stream(seed, 0x7a5c);
    let b = scene.bounds();
    let mut out: Vec<(String, Vec2)> = Vec::with_capacity(count);
    let mut guard = 0;
    while out.len() < count && guard < 1_000_000 {
        guard += 1;
        let p = Vec2::new(
            b.min.x + 0.3 + (b.max.x - b.min.x - 0.6) * rng.random::<f64>(),
            b.min.y + 0.3 + (b.max.y - b.min.y - 0.6) * rng.random::<f64>(),
        );
        let p = Vec2::new((p.x * 20.0).round() / 20.0, (p.y * 20.0).round() / 20.0);
        let clear_of_bins = scene.bins().iter().all(|bin| Vec2::new(bin.pose.x, bin.pose.y).distance(p) > 0.45);
        if !scene.is_free(p, radius_m + 0.2) || !clear_of_bins || out.last().is_some_and(|(_, q)| q.distance(p) < 0.5) {
            continue;
        }
        out.push((format!("go to ({:.2}, {:.2})", p.x, p.y), p));
    }
    out
}
