//! Swarms and robot teams: ORCA collision avoidance for thousands of agents, Reynolds
//! flocking, shape formation with optimal assignment and a leader–follower protocol over a
//! message bus, and multi-agent path finding on grids (prioritized planning, CBS, LaCAM).
//!
//! ```
//! use ferrobot_swarm::{CircleScenario, run_circle};
//! // RVO2's antipodal circle swap with 20 agents: everyone crosses, nobody overlaps.
//! let report = run_circle(&CircleScenario::rvo2(20, 7))?;
//! assert!(report.all_arrived);
//! assert!(report.min_separation_ratio >= 0.95);
//! # Ok::<(), ferrobot_swarm::SwarmError>(())
//! ```
#![deny(missing_docs)]

mod assignment;
mod diff_drive;
mod error;
mod flocking;
mod formation;
mod formation_env;
mod formation_rl;
mod kdtree;
mod mapf;
mod obstacle_tree;
mod orca;
mod render;
mod scenario;
mod shapes;
mod spatial_hash;
mod vec2;

pub use assignment::{CostMatrix, auction, hungarian};
pub use diff_drive::{DiffDriveLimits, diff_drive_command, wheel_speeds};
pub use error::{Result, SwarmError};
pub use flocking::{Flock, FlockParams, FlockReport, run_flock};
pub use formation::{
    AssignmentMethod, FormationConfig, FormationReport, FormationTrace, InProcessBus, Message, MessageBus, TraceFrame,
    run_formation, run_formation_traced, run_formation_with_bus,
};
pub use formation_env::{
    FORMATION_BEAMS, FORMATION_OBS_DIM, FORMATION_V_RANGE, FollowerView, FormationEnv, FormationEnvConfig,
    LIDAR_RANGE_M, PolicyFormationReport, analytic_formation_report, formation_action, formation_beam_angle,
    formation_observation, heading_policy, run_formation_with_policy,
};
pub use formation_rl::{
    DdpgSettings, FORMATION_EPISODE_STEPS, FORMATION_POLICY_FORMAT, FormationAlgorithm, FormationEnvEvaluation,
    FormationPolicy, FormationTrainConfig, FormationTrainingReport, SavedFormationPolicy, evaluate_formation_env,
    train_formation_policy,
};
pub use mapf::{
    CbsResult, Conflict, LacamOptions, LacamResult, MapfGrid, MapfInstance, MapfReport, MapfSolver, MapfSweepRow,
    Paths, Violation, check_solution, find_conflicts, makespan, mapf_sweep, path_cost, random_instance, solve_cbs,
    solve_lacam, solve_lacam_with, solve_mapf, solve_prioritized, sum_of_costs, trim_paths, warehouse_10_20_10_2_1,
};
pub use orca::{Orca, OrcaParams};
pub use render::{RenderOptions, formation_gif, formation_png};
pub use scenario::{
    BenchReport, BenchWorkload, CircleReport, CircleScenario, DEFAULT_SAFETY_MARGIN, DEFAULT_SUBSTEPS, bench_orca,
    run_circle,
};
pub use shapes::{Shape, read_point_set};
pub use spatial_hash::{SpatialHash, min_pair_distance};
pub use vec2::Vec2;
