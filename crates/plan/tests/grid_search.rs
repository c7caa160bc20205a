//! Grid planners against MovingAI's known optima and each other.

use ferrobot_core::{Cell, GridMap, movingai};
use ferrobot_plan::PlanError;
use ferrobot_plan::grid::{
    AStar, Algorithm, Connectivity, DStarLite, GridPlanner, JumpPointSearch, SearchGrid, SearchLimits, ThetaStar,
    plan_batch,
};
use rand::Rng;
use std::path::PathBuf;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

fn load(name: &str) -> (GridMap, movingai::ScenarioFile) {
    let map = movingai::read_map(data(&format!("{name}.map"))).unwrap();
    let scen = movingai::read_scenarios(data(&format!("{name}.map.scen"))).unwrap();
    scen.validate(&map).unwrap();
    (map, scen)
}

/// Every scenario of a file, solved by `planner`, must match the known optimum and be a legal path.
fn assert_optimal_on(name: &str, algorithm: Algorithm) {
    let (map, scen) = load(name);
    let grid = SearchGrid::new(&map, Connectivity::Eight);
    let mut planner = algorithm.planner(&grid).unwrap();
    for s in &scen.scenarios {
        let path = planner.plan(s.start, s.goal, &SearchLimits::NONE).unwrap();
        let error = (path.length - s.optimal_length).abs();
        assert!(
            error <= s.tolerance,
            "{name} line {}: {:?} found {} vs optimum {}",
            s.line,
            algorithm,
            path.length,
            s.optimal_length
        );
        let verified = grid.verify_path(&path.cells).unwrap();
        assert!((verified - path.length).abs() < 1e-9, "{name} line {}: reported length differs from the path", s.line);
        assert_eq!(path.cells.first(), Some(&s.start));
        assert_eq!(path.cells.last(), Some(&s.goal));
    }
}

#[test]
fn astar_is_optimal_on_every_arena_scenario() {
    assert_optimal_on("arena", Algorithm::AStar);
}

#[test]
fn dijkstra_is_optimal_on_every_arena_scenario() {
    assert_optimal_on("arena", Algorithm::Dijkstra);
}

#[test]
fn jps_is_optimal_on_every_arena_scenario() {
    assert_optimal_on("arena", Algorithm::Jps);
}

#[test]
fn all_exact_planners_are_optimal_on_den312d() {
    for algorithm in [Algorithm::AStar, Algorithm::Jps, Algorithm::Dijkstra, Algorithm::DStarLite] {
        assert_optimal_on("den312d", algorithm);
    }
}

#[test]
fn theta_star_is_never_longer_than_the_grid_optimum_and_sees_every_segment() {
    let (map, scen) = load("den312d");
    let grid = SearchGrid::new(&map, Connectivity::Eight);
    let mut theta = ThetaStar::new(&grid).unwrap();
    let mut shorter = 0;
    for s in &scen.scenarios {
        let path = theta.plan(s.start, s.goal, &SearchLimits::NONE).unwrap();
        assert!(path.length <= s.optimal_length + 1e-4, "line {}: {} > {}", s.line, path.length, s.optimal_length);
        let verified = grid.verify_any_angle_path(&path.cells).unwrap();
        assert!((verified - path.length).abs() < 1e-9);
        if path.length < s.optimal_length - 1e-3 {
            shorter += 1;
        }
    }
    // Any-angle paths must actually cut corners on a real map, or Theta* is just A*.
    assert!(shorter > scen.scenarios.len() / 2, "only {shorter} of {} shorter", scen.scenarios.len());
}

#[test]
fn weighted_astar_stays_within_its_bound() {
    let (map, scen) = load("den312d");
    let grid = SearchGrid::new(&map, Connectivity::Eight);
    let mut planner = AStar::weighted(&grid, 1.5);
    for s in &scen.scenarios {
        let path = planner.plan(s.start, s.goal, &SearchLimits::NONE).unwrap();
        assert!(path.length <= 1.5 * s.optimal_length + s.tolerance);
        assert!(path.length >= s.optimal_length - s.tolerance);
    }
}

#[test]
fn no_corner_cutting_is_enforced() {
    // (0,1) → (1,0) would be one diagonal, but (0,0) is a wall: the legal path is two steps.
    let map = GridMap::from_ascii("@.\n..").unwrap();
    let grid = SearchGrid::new(&map, Connectivity::Eight);
    for algorithm in [Algorithm::AStar, Algorithm::Jps, Algorithm::Dijkstra, Algorithm::DStarLite, Algorithm::ThetaStar]
    {
        let path = algorithm.planner(&grid).unwrap().plan((0, 1), (1, 0), &SearchLimits::NONE).unwrap();
        assert_eq!(path.length, 2.0, "{algorithm:?}");
    }
}

#[test]
fn four_connected_grids_use_manhattan_moves() {
    let map = GridMap::from_ascii("....\n....\n....").unwrap();
    let grid = SearchGrid::new(&map, Connectivity::Four);
    let path = AStar::new(&grid).plan((0, 0), (3, 2), &SearchLimits::NONE).unwrap();
    assert_eq!(path.length, 5.0);
    assert_eq!(path.cells.len(), 6);
    assert!(matches!(JumpPointSearch::new(&grid), Err(PlanError::Unsupported { .. })));
}

#[test]
fn terrain_costs_route_around_expensive_cells() {
    // Straight across costs 1 + 5 + 5 + 1 (entering each cell); around the sand it is cheaper.
    let map = GridMap::from_ascii("......\n.5555.\n......").unwrap();
    let grid = SearchGrid::new(&map, Connectivity::Four);
    let path = AStar::new(&grid).plan((0, 1), (5, 1), &SearchLimits::NONE).unwrap();
    assert_eq!(path.length, 7.0);
    let dijkstra = AStar::dijkstra(&grid).plan((0, 1), (5, 1), &SearchLimits::NONE).unwrap();
    assert_eq!(dijkstra.length, 7.0);
    assert!(matches!(
        JumpPointSearch::new(&SearchGrid::new(&map, Connectivity::Eight)),
        Err(PlanError::Unsupported { .. })
    ));
}

#[test]
fn water_connects_only_to_water() {
    let map = GridMap::from_ascii("..WW..\n..WW..").unwrap();
    let grid = SearchGrid::new(&map, Connectivity::Eight);
    for algorithm in [Algorithm::AStar, Algorithm::Jps] {
        let mut planner = algorithm.planner(&grid).unwrap();
        assert!(matches!(planner.plan((0, 0), (5, 0), &SearchLimits::NONE), Err(PlanError::NoPath { .. })));
        assert_eq!(planner.plan((2, 0), (3, 1), &SearchLimits::NONE).unwrap().length, std::f64::consts::SQRT_2);
    }
}

#[test]
fn limits_are_distinct_from_no_path() {
    let (map, scen) = load("arena");
    let grid = SearchGrid::new(&map, Connectivity::Eight);
    let s = scen.scenarios.last().unwrap();
    let mut planner = AStar::new(&grid);
    let limited = planner.plan(s.start, s.goal, &SearchLimits { max_expansions: Some(10), deadline: None });
    assert!(matches!(limited, Err(PlanError::LimitReached { expansions: 10, .. })), "{limited:?}");
    let past = std::time::Instant::now() - std::time::Duration::from_millis(1);
    let deadline = planner.plan(s.start, s.goal, &SearchLimits { max_expansions: None, deadline: Some(past) });
    assert!(matches!(deadline, Err(PlanError::LimitReached { .. })));
    // The same planner still answers fully afterwards: buffers are reset by generation.
    assert!((planner.plan(s.start, s.goal, &SearchLimits::NONE).unwrap().length - s.optimal_length).abs() < 1e-4);
    let walled = GridMap::from_ascii("..@..\n..@..").unwrap();
    let grid = SearchGrid::new(&walled, Connectivity::Eight);
    let err = AStar::new(&grid).plan((0, 0), (4, 1), &SearchLimits::NONE).unwrap_err();
    assert_eq!(err.to_string(), "no path from (0, 0) to (4, 1) after 4 expansions");
}

#[test]
fn bad_endpoints_are_named() {
    let map = GridMap::from_ascii("..@").unwrap();
    let grid = SearchGrid::new(&map, Connectivity::Eight);
    let mut planner = AStar::new(&grid);
    let err = planner.plan((2, 0), (0, 0), &SearchLimits::NONE).unwrap_err();
    assert_eq!(err.to_string(), "start (2, 0) is not traversable");
    let err = planner.plan((0, 0), (9, 0), &SearchLimits::NONE).unwrap_err();
    assert_eq!(err.to_string(), "goal (9, 0) is outside the 3×1 map");
}

#[test]
fn batch_queries_match_sequential_ones_in_order() {
    let (map, scen) = load("arena");
    let grid = SearchGrid::new(&map, Connectivity::Eight);
    let queries: Vec<_> = scen.scenarios.iter().map(|s| (s.start, s.goal)).collect();
    let results = plan_batch(&grid, Algorithm::Jps, &queries, &SearchLimits::NONE).unwrap();
    for (s, result) in scen.scenarios.iter().zip(results) {
        assert!((result.unwrap().length - s.optimal_length).abs() <= s.tolerance);
    }
}

#[test]
fn dstar_lite_repairs_match_fresh_astar_as_cells_close() {
    let (map, _) = load("den312d");
    let mut rng = ferrobot_core::seeded_rng(3);
    let free: Vec<(usize, usize)> = (0..map.height())
        .flat_map(|y| (0..map.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| map.is_traversable(x, y))
        .collect();
    for _ in 0..5 {
        let start = free[rng.random_range(0..free.len())];
        let goal = free[rng.random_range(0..free.len())];
        let mut current = map.clone();
        let mut dstar = DStarLite::new(SearchGrid::new(&current, Connectivity::Eight));
        let mut robot = start;
        for _round in 0..8 {
            let path = match dstar.replan(robot, goal, &SearchLimits::NONE) {
                Ok(path) => path,
                Err(PlanError::NoPath { .. }) => {
                    let grid = SearchGrid::new(&current, Connectivity::Eight);
                    assert!(matches!(
                        AStar::new(&grid).plan(robot, goal, &SearchLimits::NONE),
                        Err(PlanError::NoPath { .. })
                    ));
                    break;
                }
                Err(e) => panic!("{e}"),
            };
            let grid = SearchGrid::new(&current, Connectivity::Eight);
            let fresh = AStar::new(&grid).plan(robot, goal, &SearchLimits::NONE).unwrap();
            assert!((fresh.length - path.length).abs() < 1e-9, "D* Lite {} vs A* {}", path.length, fresh.length);
            assert!((grid.verify_path(&path.cells).unwrap() - path.length).abs() < 1e-9);
            if path.cells.len() < 6 {
                break;
            }
            // Advance the robot a little, then wall off cells just ahead of it.
            robot = path.cells[2];
            let mut changes = Vec::new();
            for &cell in path.cells.iter().skip(4).take(2) {
                if cell != goal {
                    current.set(cell.0, cell.1, Cell::Lethal).unwrap();
                    changes.push((cell, Cell::Lethal));
                }
            }
            dstar.update_cells(&changes);
        }
    }
}
