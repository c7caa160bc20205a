//! Collision-free motion of a UR-style arm to a pose: closed-form IK, RRT-Connect in joint
//! space with shortcutting, time parameterization under the joint limits, and a check of the
//! result by sampling; plus the 100-random-targets benchmark built on it.

use std::sync::Arc;
use std::time::{Duration, Instant};

use ferrobot_core::stats::quantile_nearest;
use ferrobot_plan::sampling::{ConfigSpace, PlannerLimits, Problem, RealVectorSpace, RrtConnect, shortcut};
use ferrobot_plan::trajectory::{JointTrajectory, Limits, time_parameterize_path};
use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::chain::Chain;
use crate::collision::{Aabb, ArmCollisionModel};
use crate::error::KinError;
use crate::ur::UrKinematics;

/// How [`ArmPlanner`] searches, smooths, times and checks.
#[derive(Debug, Clone, Serialize)]
pub struct ArmPlannerSettings {
    /// Motion-check step in joint space (rad, Euclidean over all joints); capsules are padded by
    /// [`ArmCollisionModel::motion_margin`] for it, so checked motions are collision-free
    /// everywhere in between, not only at the checks.
    pub resolution_rad: f64,
    /// RRT-Connect iterations per goal configuration tried.
    pub max_iterations: usize,
    /// Wall-clock limit per goal configuration tried (s); a safety net, the iteration limit is
    /// what keeps runs reproducible.
    pub time_limit_s: f64,
    /// RRT-Connect's extension range (rad); `None` is OMPL's 0.2 × the space's extent.
    pub range_rad: Option<f64>,
    /// Goal configurations tried per target at most (IK solutions and their ±2π copies,
    /// nearest first).
    pub max_goals: usize,
    /// Random shortcut attempts after the search.
    pub shortcut_attempts: usize,
    /// Acceleration limit of every joint (rad/s²): URDF has no acceleration limits, so this is
    /// the one stated assumption of the timing.
    pub max_acceleration_rad_s2: f64,
    /// Time step (s) at which the timed trajectory is sampled and checked.
    pub check_dt_s: f64,
}

impl Default for ArmPlannerSettings {
    fn default() -> Self {
        ArmPlannerSettings {
            resolution_rad: 0.01,
            max_iterations: 20_000,
            time_limit_s: 10.0,
            range_rad: None,
            max_goals: 8,
            shortcut_attempts: 200,
            max_acceleration_rad_s2: 5.0,
            check_dt_s: 0.001,
        }
    }
}

/// What sampling a timed trajectory found.
#[derive(Debug, Clone, Default, Serialize)]
pub struct TrajectoryCheck {
    /// States sampled (every `check_dt_s`, plus the end).
    pub samples: usize,
    /// Samples where a joint is outside its position limits or exceeds its velocity or
    /// acceleration limit (relative tolerance 1e-9).
    pub limit_violations: usize,
    /// Samples where the arm (capsules without margin) touches an obstacle or itself.
    pub collisions: usize,
    /// Largest |velocity| / limit over all joints and samples.
    pub max_velocity_ratio: f64,
    /// Largest |acceleration| / limit over all joints and samples.
    pub max_acceleration_ratio: f64,
    /// Largest |q(duration) − goal| over the joints (rad).
    pub endpoint_error_rad: f64,
}

/// One planned motion.
#[derive(Debug, Clone)]
pub struct ArmPlan {
    /// The goal configuration reached (one of the IK solutions).
    pub goal: Vec<f64>,
    /// Its closed-form branch (shoulder·4 + wrist·2 + elbow).
    pub branch: u8,
    /// IK solutions within the joint limits.
    pub ik_solutions: usize,
    /// Of those, collision-free ones.
    pub collision_free_solutions: usize,
    /// Goal configurations the search was run for (1 when the nearest one worked); goals
    /// include the ±2π copies of joints whose limits allow them.
    pub goals_tried: usize,
    /// The shortcut joint-space path, start to goal.
    pub path: Vec<Vec<f64>>,
    /// Length of the search's path before shortcutting (rad, joint-space Euclidean).
    pub raw_length_rad: f64,
    /// Length after shortcutting (rad).
    pub length_rad: f64,
    /// The timed path.
    pub trajectory: JointTrajectory,
    /// What sampling the trajectory found.
    pub check: TrajectoryCheck,
    /// Time for IK, search and shortcutting.
    pub planning_time: Duration,
}

/// Plans collision-free, time-parameterized joint motions of a UR-style arm to tip poses.
#[derive(Debug, Clone)]
pub struct ArmPlanner {
    /// Padded model used for planning.
    model: Arc<ArmCollisionModel>,
    /// The same capsules without margin, for verifying trajectories.
    exact: ArmCollisionModel,
    ur: UrKinematics,
    space: RealVectorSpace,
    limits: Vec<Limits>,
    settings: ArmPlannerSettings,
}

impl ArmPlanner {
    /// A planner for the arm whose capsules have radius `radius_m` (every link) among
    /// `obstacles`; the chain must be UR-style and every joint needs a finite velocity limit.
    pub fn new(
        chain: &Chain,
        radius_m: f64,
        obstacles: &[Aabb],
        settings: ArmPlannerSettings,
    ) -> Result<ArmPlanner, KinError> {
        ArmPlanner::with_radii(chain, &[radius_m], obstacles, settings)
    }

    /// As [`ArmPlanner::new`] with one radius per capsule of
    /// [`ArmCollisionModel::capsule_links`] (or a single one for all): a gripper and what it
    /// holds are fatter than the wrist.
    pub fn with_radii(
        chain: &Chain,
        radii_m: &[f64],
        obstacles: &[Aabb],
        settings: ArmPlannerSettings,
    ) -> Result<ArmPlanner, KinError> {
        let positive = |name: &str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(KinError::InvalidParameter { name: name.into(), value, reason: "must be a finite number > 0" })
            }
        };
        positive("resolution (rad)", settings.resolution_rad)?;
        positive("time limit (s)", settings.time_limit_s)?;
        positive("max acceleration (rad/s^2)", settings.max_acceleration_rad_s2)?;
        positive("check dt (s)", settings.check_dt_s)?;
        if let Some(range) = settings.range_rad {
            positive("range (rad)", range)?;
        }
        let ur = UrKinematics::from_chain(chain)?;
        let margin = ArmCollisionModel::motion_margin(chain, settings.resolution_rad);
        let model = ArmCollisionModel::new(chain, radii_m, obstacles, margin)?;
        let exact = model.with_margin(0.0)?;
        let (lower, upper): (Vec<f64>, Vec<f64>) = chain.limits().iter().map(|l| l.sampling_interval()).unzip();
        let space = RealVectorSpace::new(lower, upper)
            .map_err(|e| KinError::PlanFailed { stage: "planning", message: e.to_string() })?;
        let mut limits = Vec::with_capacity(chain.dof());
        for (joint, velocity) in chain.joint_names().into_iter().zip(chain.velocity_limits()) {
            if !(velocity.is_finite() && velocity > 0.0) {
                return Err(KinError::InvalidParameter {
                    name: format!("velocity limit of joint `{joint}` (rad/s)"),
                    value: velocity,
                    reason: "timing needs a finite <limit velocity> > 0 on every joint",
                });
            }
            limits.push(Limits::new(velocity, settings.max_acceleration_rad_s2));
        }
        Ok(ArmPlanner { model: Arc::new(model), exact, ur, space, limits, settings })
    }

    /// The padded collision model the planner searches with.
    pub fn model(&self) -> &ArmCollisionModel {
        &self.model
    }

    /// The settings.
    pub fn settings(&self) -> &ArmPlannerSettings {
        &self.settings
    }

    /// Per-joint velocity and acceleration limits the timing respects.
    pub fn joint_limits(&self) -> &[Limits] {
        &self.limits
    }

    /// Whether `q` is within the joint limits and collision-free in the padded model.
    pub fn is_valid(&self, q: &[f64]) -> bool {
        self.space.contains(&q.to_vec()) && self.model.is_valid(q)
    }

    /// Plans from `start` to any collision-free IK solution for `target`, nearest (joint-space
    /// Euclidean) first, then shortcuts, times and checks the motion.
    pub fn plan_to_pose(&self, start: &[f64], target: &Isometry3<f64>, seed: u64) -> Result<ArmPlan, KinError> {
        let began = Instant::now();
        if !self.is_valid(start) {
            return Err(KinError::PlanFailed {
                stage: "planning",
                message: format!("start {start:?} is outside the limits or in collision"),
            });
        }
        let solutions = self.ur.solve(target);
        let free: Vec<([f64; 6], u8)> =
            solutions.iter().filter(|s| self.is_valid(&s.joints)).map(|s| (s.joints, s.branch)).collect();
        let collision_free = free.len();
        // A joint whose limits span more than one turn reaches the same angle as q ± 2π, and
        // the two are different places in C-space: an obstacle that blocks turning one way
        // round may leave the other open. Every such copy is a goal; nearest ones are tried first.
        let chain_limits = self.model.chain().limits();
        let mut goals: Vec<([f64; 6], u8)> = Vec::new();
        for (joints, branch) in &free {
            let mut copies = vec![*joints];
            for (i, limit) in chain_limits.iter().enumerate() {
                let mut more = Vec::new();
                for copy in &copies {
                    for shift in [-std::f64::consts::TAU, std::f64::consts::TAU] {
                        let mut shifted = *copy;
                        shifted[i] += shift;
                        if limit.contains(shifted[i]) && self.space.contains(&shifted.to_vec()) {
                            more.push(shifted);
                        }
                    }
                }
                copies.extend(more);
            }
            goals.extend(copies.into_iter().map(|q| (q, *branch)));
        }
        let distance = |q: &[f64; 6]| q.iter().zip(start).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
        goals.sort_by(|a, b| distance(&a.0).total_cmp(&distance(&b.0)).then(a.1.cmp(&b.1)));
        // Near-singular poses repeat solutions; plan to each distinct goal once.
        goals.dedup_by(|a, b| a.0.iter().zip(&b.0).all(|(x, y)| (x - y).abs() < 1e-12));
        goals.truncate(self.settings.max_goals);
        if goals.is_empty() {
            return Err(KinError::PlanFailed {
                stage: "ik",
                message: format!("{} IK solutions within the limits, none collision-free", solutions.len()),
            });
        }
        let limits = PlannerLimits {
            max_iterations: Some(self.settings.max_iterations),
            time_limit: Some(Duration::from_secs_f64(self.settings.time_limit_s)),
        };
        let planner = RrtConnect { range: self.settings.range_rad };
        let mut last_error = String::new();
        for (tried, (goal, branch)) in goals.iter().enumerate() {
            let problem = self.problem(start, goal)?;
            let solution = match planner.solve(&problem, &limits, seed.wrapping_add(tried as u64)) {
                Ok(solution) => solution,
                Err(error) => {
                    last_error = error.to_string();
                    continue;
                }
            };
            let path = shortcut(&problem, &solution.path, self.settings.shortcut_attempts, seed);
            let planning_time = began.elapsed();
            let length_rad = problem.path_length(&path);
            let trajectory = time_parameterize_path(&path, &self.limits)
                .map_err(|e| KinError::PlanFailed { stage: "trajectory", message: e.to_string() })?;
            let check = self.check_trajectory(&trajectory, goal);
            return Ok(ArmPlan {
                goal: goal.to_vec(),
                branch: *branch,
                ik_solutions: solutions.len(),
                collision_free_solutions: collision_free,
                goals_tried: tried + 1,
                path,
                raw_length_rad: solution.length,
                length_rad,
                trajectory,
                check,
                planning_time,
            });
        }
        Err(KinError::PlanFailed {
            stage: "planning",
            message: format!(
                "none of the {} nearest collision-free goal configurations reached: {last_error}",
                goals.len()
            ),
        })
    }

    fn problem(&self, start: &[f64], goal: &[f64; 6]) -> Result<Problem<RealVectorSpace>, KinError> {
        let model = Arc::clone(&self.model);
        let resolution = self.settings.resolution_rad / self.space.maximum_extent();
        Problem::new(self.space.clone(), start.to_vec(), goal.to_vec(), resolution, move |q: &Vec<f64>| {
            !model.in_collision(q)
        })
        .map_err(|e| KinError::PlanFailed { stage: "planning", message: e.to_string() })
    }

    /// Samples `trajectory` every `check_dt_s` (and at its end) against the joint limits, the
    /// velocity and acceleration limits and the exact (unpadded) collision model.
    pub fn check_trajectory(&self, trajectory: &JointTrajectory, goal: &[f64]) -> TrajectoryCheck {
        let chain = self.model.chain();
        let dt = self.settings.check_dt_s;
        let steps = (trajectory.duration() / dt).ceil() as usize;
        let mut check = TrajectoryCheck::default();
        let tolerance = |limit: f64| limit * (1.0 + 1e-9) + 1e-12;
        for k in 0..=steps {
            let t = (k as f64 * dt).min(trajectory.duration());
            let state = trajectory.sample(t);
            check.samples += 1;
            let mut violated = !chain.within_limits(&state.positions);
            for ((v, a), l) in state.velocities.iter().zip(&state.accelerations).zip(&self.limits) {
                check.max_velocity_ratio = check.max_velocity_ratio.max(v.abs() / l.max_velocity);
                check.max_acceleration_ratio = check.max_acceleration_ratio.max(a.abs() / l.max_acceleration);
                violated |= v.abs() > tolerance(l.max_velocity) || a.abs() > tolerance(l.max_acceleration);
            }
            if violated {
                check.limit_violations += 1;
            }
            if self.exact.in_collision(&state.positions) {
                check.collisions += 1;
            }
        }
        let end = trajectory.sample(trajectory.duration());
        check.endpoint_error_rad = end.positions.iter().zip(goal).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        check
    }
}

/// The benchmark's fixed work cell around a UR5 on a table (base frame, m): the table top
/// (z ≤ 0), a pillar, a wall segment, an overhead beam and a block on the table.
pub fn workcell_obstacles() -> Vec<Aabb> {
    vec![
        Aabb { min: [-1.2, -1.2, -0.30], max: [1.2, 1.2, 0.0] },  // table
        Aabb { min: [0.40, 0.25, 0.0], max: [0.55, 0.40, 0.60] }, // pillar
        Aabb { min: [-0.60, -0.50, 0.0], max: [-0.45, 0.10, 0.45] }, // wall
        Aabb { min: [-0.20, -0.55, 0.50], max: [0.60, -0.45, 0.65] }, // overhead beam
        Aabb { min: [0.25, -0.35, 0.0], max: [0.45, -0.15, 0.15] }, // block
    ]
}

/// The UR arms' upright "home" configuration (rad): shoulder lift and wrist 1 at −π/2.
pub const UR_HOME: [f64; 6] = [0.0, -std::f64::consts::FRAC_PI_2, 0.0, -std::f64::consts::FRAC_PI_2, 0.0, 0.0];

/// Settings of [`run_arm_bench`].
#[derive(Debug, Clone, Serialize)]
pub struct ArmBenchSettings {
    /// Random target poses.
    pub targets: usize,
    /// Seed of the target stream and of every search.
    pub seed: u64,
    /// Capsule radius of every link (m).
    pub radius_m: f64,
    /// Where every motion starts (rad).
    pub home: Vec<f64>,
    /// Planner settings.
    pub planner: ArmPlannerSettings,
}

impl Default for ArmBenchSettings {
    fn default() -> Self {
        ArmBenchSettings {
            targets: 100,
            seed: 1,
            radius_m: 0.05,
            home: UR_HOME.to_vec(),
            planner: ArmPlannerSettings::default(),
        }
    }
}

/// One target the benchmark could not plan to.
#[derive(Debug, Clone, Serialize)]
pub struct ArmBenchFailure {
    /// Index of the target (0-based).
    pub target: usize,
    /// Why.
    pub reason: String,
}

/// What [`run_arm_bench`] measured.
#[derive(Debug, Clone, Serialize)]
pub struct ArmBenchReport {
    /// Targets tried.
    pub targets: usize,
    /// Targets with a collision-free, timed and checked motion.
    pub planned: usize,
    /// `planned / targets`.
    pub success_rate: f64,
    /// Median time of IK + search + shortcutting per planned target (ms).
    pub median_plan_ms: f64,
    /// 95th-percentile planning time (ms).
    pub p95_plan_ms: f64,
    /// Trajectory samples over all planned targets that break a position, velocity or
    /// acceleration limit.
    pub limit_violations: usize,
    /// Trajectory samples where the unpadded arm touches something.
    pub trajectory_collisions: usize,
    /// Trajectory samples checked.
    pub trajectory_samples: usize,
    /// Largest |velocity| / limit seen.
    pub max_velocity_ratio: f64,
    /// Largest |acceleration| / limit seen.
    pub max_acceleration_ratio: f64,
    /// Largest end-of-trajectory joint error (rad).
    pub max_endpoint_error_rad: f64,
    /// Mean IK solutions within the limits, over the targets a motion was found for.
    pub mean_ik_solutions: f64,
    /// Mean collision-free IK solutions, over the same targets.
    pub mean_collision_free_solutions: f64,
    /// Targets whose nearest goal configuration was not reached and a farther one was used.
    pub fell_back_to_other_goal: usize,
    /// Median joint-space path length of the search, before shortcutting (rad).
    pub median_raw_length_rad: f64,
    /// Median joint-space path length after shortcutting (rad).
    pub median_length_rad: f64,
    /// Median trajectory duration (s).
    pub median_duration_s: f64,
    /// Random configurations drawn to find `targets` collision-free ones.
    pub configurations_drawn: usize,
    /// Capsule padding used for the guarantee between checks (m).
    pub collision_margin_m: f64,
    /// Self-collision pairs checked.
    pub self_collision_pairs_checked: usize,
    /// The obstacle boxes.
    pub obstacles: Vec<Aabb>,
    /// Settings.
    pub settings: ArmBenchSettings,
    /// Targets not planned, with the reason.
    pub failures: Vec<ArmBenchFailure>,
}

/// A measured value (not an interpolation) at quantile `q`; 0 for no values.
fn percentile(values: &[f64], q: f64) -> f64 {
    quantile_nearest(values, q).unwrap_or(0.0)
}

/// The benchmark: `targets` poses from FK of random collision-free configurations (so each is
/// reachable), IK + RRT-Connect + shortcutting from `home` to each, timing, and sampling checks.
pub fn run_arm_bench(
    chain: &Chain,
    obstacles: &[Aabb],
    settings: &ArmBenchSettings,
) -> Result<ArmBenchReport, KinError> {
    let planner = ArmPlanner::new(chain, settings.radius_m, obstacles, settings.planner.clone())?;
    if !planner.is_valid(&settings.home) {
        return Err(KinError::PlanFailed {
            stage: "planning",
            message: format!("home {:?} is outside the limits or in collision", settings.home),
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let mut targets = Vec::with_capacity(settings.targets);
    let mut drawn = 0;
    while targets.len() < settings.targets {
        drawn += 1;
        if drawn > 1000 * settings.targets.max(1) {
            return Err(KinError::PlanFailed {
                stage: "planning",
                message: format!("only {} collision-free configurations in {drawn} draws", targets.len()),
            });
        }
        let q = chain.random_configuration(&mut rng);
        if planner.is_valid(&q) {
            targets.push(chain.fk(&q)?);
        }
    }
    let mut report = ArmBenchReport {
        targets: settings.targets,
        planned: 0,
        success_rate: 0.0,
        median_plan_ms: 0.0,
        p95_plan_ms: 0.0,
        limit_violations: 0,
        trajectory_collisions: 0,
        trajectory_samples: 0,
        max_velocity_ratio: 0.0,
        max_acceleration_ratio: 0.0,
        max_endpoint_error_rad: 0.0,
        mean_ik_solutions: 0.0,
        mean_collision_free_solutions: 0.0,
        fell_back_to_other_goal: 0,
        median_raw_length_rad: 0.0,
        median_length_rad: 0.0,
        median_duration_s: 0.0,
        configurations_drawn: drawn,
        collision_margin_m: planner.model().margin_m(),
        self_collision_pairs_checked: planner.model().checked_pairs().len(),
        obstacles: obstacles.to_vec(),
        settings: settings.clone(),
        failures: Vec::new(),
    };
    let (mut times, mut raw, mut lengths, mut durations) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut ik_total, mut free_total) = (0usize, 0usize);
    for (index, target) in targets.iter().enumerate() {
        let seed = settings.seed.wrapping_mul(1_000_003).wrapping_add(index as u64 * 7919);
        match planner.plan_to_pose(&settings.home, target, seed) {
            Ok(plan) => {
                ik_total += plan.ik_solutions;
                free_total += plan.collision_free_solutions;
                let check = &plan.check;
                report.trajectory_samples += check.samples;
                report.limit_violations += check.limit_violations;
                report.trajectory_collisions += check.collisions;
                report.max_velocity_ratio = report.max_velocity_ratio.max(check.max_velocity_ratio);
                report.max_acceleration_ratio = report.max_acceleration_ratio.max(check.max_acceleration_ratio);
                report.max_endpoint_error_rad = report.max_endpoint_error_rad.max(check.endpoint_error_rad);
                if plan.goals_tried > 1 {
                    report.fell_back_to_other_goal += 1;
                }
                if check.collisions == 0 && check.limit_violations == 0 && check.endpoint_error_rad < 1e-9 {
                    report.planned += 1;
                } else {
                    report.failures.push(ArmBenchFailure {
                        target: index,
                        reason: format!(
                            "trajectory check: {} limit violations, {} collisions, endpoint error {:.3e} rad",
                            check.limit_violations, check.collisions, check.endpoint_error_rad
                        ),
                    });
                }
                times.push(plan.planning_time.as_secs_f64() * 1e3);
                raw.push(plan.raw_length_rad);
                lengths.push(plan.length_rad);
                durations.push(plan.trajectory.duration());
            }
            Err(error) => report.failures.push(ArmBenchFailure { target: index, reason: error.to_string() }),
        }
    }
    if settings.targets > 0 {
        report.success_rate = report.planned as f64 / settings.targets as f64;
    }
    if !times.is_empty() {
        report.mean_ik_solutions = ik_total as f64 / times.len() as f64;
        report.mean_collision_free_solutions = free_total as f64 / times.len() as f64;
    }
    report.median_plan_ms = percentile(&times, 0.5);
    report.p95_plan_ms = percentile(&times, 0.95);
    report.median_raw_length_rad = percentile(&raw, 0.5);
    report.median_length_rad = percentile(&lengths, 0.5);
    report.median_duration_s = percentile(&durations, 0.5);
    Ok(report)
}
