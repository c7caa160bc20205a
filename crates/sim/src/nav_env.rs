//! Reinforcement-learning hooks: a navigation task with ferrobot-env's `Env` contract (step many
//! of them in parallel with `ferrobot_env::VecEnv::par_step`), and many worlds stepped in parallel
//! with rayon.

use crate::control::Controller;
use crate::geometry::{Shape, Vec2};
use crate::robot::{Command, LidarSpec, RobotSpec};
use crate::world::{Obstacle, Scenario, World};
use ferrobot_core::{ChaCha8Rng, Pose2, angle_difference, seeded_rng};
use ferrobot_env::{Env, Info, Space, Step};
use rand::Rng;
use rayon::prelude::*;

/// Settings of the navigation task.
#[derive(Clone, Debug, PartialEq)]
pub struct NavigationConfig {
    /// LiDAR beams in the observation (spread over 360°).
    pub beams: usize,
    /// World steps per action (the control period is `step_repeat · step_s`).
    pub step_repeat: usize,
    /// Distance to the goal that counts as reached (m).
    pub goal_tolerance_m: f64,
    /// Smallest start-to-goal distance drawn at reset (m).
    pub min_goal_distance_m: f64,
    /// Reward per metre of progress towards the goal.
    pub progress_reward: f64,
    /// Reward for reaching the goal.
    pub goal_reward: f64,
    /// Reward (negative) for a collision, which ends the episode.
    pub collision_reward: f64,
    /// Reward added every step (negative: hurry up).
    pub step_reward: f64,
}

impl Default for NavigationConfig {
    fn default() -> Self {
        Self {
            beams: 24,
            step_repeat: 4,
            goal_tolerance_m: 0.2,
            min_goal_distance_m: 1.0,
            progress_reward: 10.0,
            goal_reward: 10.0,
            collision_reward: -10.0,
            step_reward: -0.01,
        }
    }
}

/// Reach a goal among obstacles. Robot 0 of the scenario is the agent.
///
/// * Observation (`Box`, `beams + 2` values): LiDAR ranges divided by the maximum range (1 = no
///   return), then the goal distance divided by the world's diagonal and the goal bearing in the
///   robot frame divided by π.
/// * Action (`Box [-1, 1]²`): forward speed `(a₀ + 1)/2 · v_max` and yaw rate `a₁ · ω_max`.
/// * Reward: `progress_reward` per metre closer, `step_reward` every step, `goal_reward` on
///   arrival and `collision_reward` on contact; both end the episode (`terminated`).
///
/// Episodes have no time limit of their own: wrap in `ferrobot_env::TimeLimit`.
#[derive(Clone, Debug)]
pub struct NavigationEnv {
    template: Scenario,
    config: NavigationConfig,
    world: World,
    goal: Vec2,
    previous_distance: f64,
    rng: ChaCha8Rng,
}

impl NavigationEnv {
    /// A task in `scenario` (which needs at least one robot; robot 0 gets a `beams`-beam LiDAR).
    pub fn new(mut scenario: Scenario, config: NavigationConfig) -> crate::Result<Self> {
        if scenario.robots.is_empty() {
            scenario.robots.push(RobotSpec::turtlebot3_burger("agent", Pose2::new(0.0, 0.0, 0.0)));
        }
        let agent = &mut scenario.robots[0];
        agent.lidar = Some(LidarSpec { beams: config.beams.max(1), ..agent.lidar.unwrap_or(LidarSpec::LDS01) });
        agent.controller = Controller::Idle;
        let mut env = Self {
            world: World::new(Scenario { robots: Vec::new(), ..scenario.clone() }, 0)?,
            template: scenario,
            config,
            goal: Vec2::default(),
            previous_distance: 0.0,
            rng: seeded_rng(0),
        };
        env.reset(Some(0));
        Ok(env)
    }

    /// The default task: a 5 m × 5 m room with eight obstacles.
    pub fn cluttered_room() -> Self {
        let mut scenario = Scenario::empty(Vec2::new(0.0, 0.0), Vec2::new(5.0, 5.0));
        scenario.name = "navigation".into();
        let blocks = [(1.5, 1.5, 0.3), (3.5, 1.2, 0.25), (2.5, 2.5, 0.35), (1.0, 3.6, 0.3), (3.8, 3.5, 0.3)];
        for (x, y, r) in blocks {
            scenario.obstacles.push(Obstacle {
                name: None,
                shape: Shape::Circle { radius: r },
                pose: Pose2::new(x, y, 0.0),
                colour: [90, 90, 100],
            });
        }
        for (x, y, w, h) in [(0.8, 2.4, 0.6, 0.2), (4.2, 2.3, 0.2, 0.8), (2.6, 4.3, 0.8, 0.2)] {
            scenario.obstacles.push(Obstacle {
                name: None,
                shape: Shape::Box { width: w, height: h },
                pose: Pose2::new(x, y, 0.0),
                colour: [90, 90, 100],
            });
        }
        // The scenario is built above and has free space by construction.
        match Self::new(scenario, NavigationConfig::default()) {
            Ok(env) => env,
            Err(e) => unreachable!("the built-in navigation room is valid: {e}"),
        }
    }

    /// The world as it is now (for pictures).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The current goal (m).
    pub fn goal(&self) -> Vec2 {
        self.goal
    }

    fn agent_max(&self) -> (f64, f64) {
        let d = self.template.robots[0].drive;
        (d.max_speed_mps(), d.max_angular_radps())
    }

    fn observation(&self) -> Vec<f32> {
        let r = &self.world.robots[0];
        let range = r.spec.lidar.map_or(1.0, |l| l.range_max_m);
        let mut obs: Vec<f32> = r.scan.iter().map(|&d| (d.min(range) / range) as f32).collect();
        let p = Vec2::new(r.pose.x, r.pose.y);
        let to_goal = self.goal - p;
        let b = self.world.bounds;
        let diagonal = (b.max - b.min).length();
        obs.push((to_goal.length() / diagonal).min(1.0) as f32);
        obs.push((angle_difference(r.pose.theta, to_goal.y.atan2(to_goal.x)) / std::f64::consts::PI) as f32);
        obs
    }
}

/// A uniformly drawn point where a disc of `radius` (plus 5 cm) touches nothing static.
fn draw_free(rng: &mut ChaCha8Rng, probe: &World, radius: f64) -> Vec2 {
    let b = probe.bounds;
    let m = radius + 0.1;
    for _ in 0..10_000 {
        let p = Vec2::new(rng.random_range(b.min.x + m..b.max.x - m), rng.random_range(b.min.y + m..b.max.y - m));
        if probe.is_free(p, radius + 0.05) {
            return p;
        }
    }
    b.center()
}

impl Env for NavigationEnv {
    type Observation = Vec<f32>;
    type Action = Vec<f32>;

    fn reset(&mut self, seed: Option<u64>) -> (Vec<f32>, Info) {
        if let Some(s) = seed {
            self.rng = seeded_rng(s);
        }
        let radius = self.template.robots[0].radius_m;
        let mut start;
        let mut goal;
        loop {
            start = draw_free(&mut self.rng, &self.world, radius);
            goal = draw_free(&mut self.rng, &self.world, radius);
            if start.distance(goal) >= self.config.min_goal_distance_m {
                break;
            }
        }
        let mut scenario = self.template.clone();
        scenario.robots[0].pose =
            Pose2::new(start.x, start.y, self.rng.random_range(-std::f64::consts::PI..std::f64::consts::PI));
        let world_seed = self.rng.random();
        // Other robots of the template keep their poses; drop the agent's start if it overlaps one.
        self.world = match World::new(scenario, world_seed) {
            Ok(w) => w,
            Err(_) => {
                let mut s = self.template.clone();
                s.robots.truncate(1);
                s.robots[0].pose = Pose2::new(start.x, start.y, 0.0);
                World::new(s, world_seed).unwrap_or_else(|_| self.world.clone())
            }
        };
        self.goal = goal;
        self.previous_distance = start.distance(goal);
        (self.observation(), Info::new())
    }

    fn step(&mut self, action: &Vec<f32>) -> Step<Vec<f32>> {
        let (v_max, w_max) = self.agent_max();
        let a0 = f64::from(action.first().copied().unwrap_or(0.0)).clamp(-1.0, 1.0);
        let a1 = f64::from(action.get(1).copied().unwrap_or(0.0)).clamp(-1.0, 1.0);
        self.world.set_command(0, Command::new((a0 + 1.0) / 2.0 * v_max, a1 * w_max));
        let mut collided = false;
        for _ in 0..self.config.step_repeat.max(1) {
            self.world.step();
            if self.world.contacts.iter().any(|c| c.robot == 0) {
                collided = true;
                break;
            }
        }
        let r = &self.world.robots[0];
        let distance = Vec2::new(r.pose.x, r.pose.y).distance(self.goal);
        let reached = distance <= self.config.goal_tolerance_m;
        let mut reward = self.config.progress_reward * (self.previous_distance - distance) + self.config.step_reward;
        if reached {
            reward += self.config.goal_reward;
        }
        if collided {
            reward += self.config.collision_reward;
        }
        self.previous_distance = distance;
        let mut info = Info::new();
        info.insert("distance_to_goal".into(), distance);
        info.insert("collision".into(), f64::from(u8::from(collided)));
        info.insert("reached".into(), f64::from(u8::from(reached)));
        Step { obs: self.observation(), reward, terminated: reached || collided, truncated: false, info }
    }

    fn observation_space(&self) -> Space {
        let n = self.config.beams.max(1);
        let mut low = vec![0.0f32; n];
        let mut high = vec![1.0f32; n];
        low.extend([0.0, -1.0]);
        high.extend([1.0, 1.0]);
        Space::box1(low, high)
    }

    fn action_space(&self) -> Space {
        Space::box1(vec![-1.0, -1.0], vec![1.0, 1.0])
    }
}

/// Steps many worlds in parallel, `steps` steps each; returns their trajectory hashes.
pub fn step_worlds_parallel(worlds: &mut [World], steps: u64) -> Vec<u64> {
    worlds
        .par_iter_mut()
        .map(|w| {
            w.run(steps);
            w.trajectory_hash()
        })
        .collect()
}
