//! The C-space roadmap of a 2-link arm: valid roadmap, exact queries, disconnected regions,
//! determinism and the picture.

use std::collections::VecDeque;

use ferrobot_kin::{
    CSpaceMap, CSpacePrmSettings, CSpaceRoadmap, Rect, TwoLinkArm, densify_path, draw_cspace_prm, load_obstacles,
    torus_distance,
};

use crate::data;

fn scene() -> (TwoLinkArm, Vec<Rect>) {
    (TwoLinkArm::new(1.0, 0.8).unwrap(), load_obstacles(data("three_rects.json")).unwrap())
}

/// Connected free region (4-neighbour flood fill with wrap-around) of the cell holding `q`.
fn region(map: &CSpaceMap, q: [f64; 2]) -> Vec<bool> {
    let n = map.cells_per_axis();
    let mut seen = vec![false; n * n];
    let (i1, i2) = map.cell_of(q);
    let mut queue = VecDeque::from([(i1, i2)]);
    seen[i2 * n + i1] = true;
    while let Some((a, b)) = queue.pop_front() {
        for (da, db) in [(1, 0), (n - 1, 0), (0, 1), (0, n - 1)] {
            let (x, y) = ((a + da) % n, (b + db) % n);
            if !seen[y * n + x] && !map.is_occupied_cell(x, y) {
                seen[y * n + x] = true;
                queue.push_back((x, y));
            }
        }
    }
    seen
}

#[test]
fn roadmap_nodes_and_edges_are_collision_free_and_deterministic() {
    let (arm, obstacles) = scene();
    let settings = CSpacePrmSettings { nodes: 150, k: 8, ..CSpacePrmSettings::default() };
    let roadmap = CSpaceRoadmap::build(&arm, &obstacles, &settings).unwrap();
    assert_eq!(roadmap.nodes().len(), 150);
    assert!(roadmap.samples_drawn() > 150, "about a quarter of C-space is occupied");
    assert!(roadmap.nodes().iter().all(|&q| !arm.in_collision(q, &obstacles)));
    for &(a, b, d) in roadmap.edges() {
        assert!(a < b);
        let (qa, qb) = (roadmap.nodes()[a], roadmap.nodes()[b]);
        assert_eq!(d, torus_distance(qa, qb));
        assert!(arm.motion_is_free(&obstacles, qa, qb, 0.002).unwrap(), "edge {a}-{b} at a finer step");
    }
    let again = CSpaceRoadmap::build(&arm, &obstacles, &settings).unwrap();
    assert_eq!(again.nodes(), roadmap.nodes());
    assert_eq!(again.edges(), roadmap.edges());
    // The three obstacles each cut a wall right across q2 (link 1 alone reaches them), so the
    // torus falls apart into three free regions.
    assert_eq!(roadmap.components(), 3);
}

#[test]
fn query_follows_free_edges_and_is_no_shorter_than_the_geodesic() {
    let (arm, obstacles) = scene();
    let roadmap = CSpaceRoadmap::build(&arm, &obstacles, &CSpacePrmSettings::default()).unwrap();
    let (start, goal) = ([2.09, -0.15], [0.86, -2.17]);
    let path = roadmap.query(start, goal).unwrap().expect("same region");
    assert_eq!(path.configurations.first(), Some(&start));
    assert_eq!(path.configurations.last(), Some(&goal));
    for w in path.configurations.windows(2) {
        assert!(arm.motion_is_free(&obstacles, w[0], w[1], 0.002).unwrap());
    }
    let sum: f64 = path.configurations.windows(2).map(|w| torus_distance(w[0], w[1])).sum();
    assert!((sum - path.length_rad).abs() < 1e-12);
    // The straight motion is blocked, so the roadmap path is strictly longer than it.
    assert!(!arm.motion_is_free(&obstacles, start, goal, 0.01).unwrap());
    assert!(path.length_rad > torus_distance(start, goal) + 0.1);
    let dense = densify_path(&path, 0.01);
    assert!(dense.windows(2).all(|w| (w[1][0] - w[0][0]).abs() <= 0.01 + 1e-12));
    assert!(dense.iter().all(|&q| !arm.in_collision(q, &obstacles)));
}

#[test]
fn free_workspace_gives_the_direct_motion() {
    let arm = TwoLinkArm::new(1.0, 0.8).unwrap();
    let roadmap = CSpaceRoadmap::build(&arm, &[], &CSpacePrmSettings { nodes: 50, ..Default::default() }).unwrap();
    // Across the ±π seam on q2: the short way is 2π − 5.7 ≈ 0.583 rad, not 5.7.
    let path = roadmap.query([0.5, 3.0], [0.5, -2.7]).unwrap().unwrap();
    assert_eq!(path.configurations.len(), 2);
    assert!((path.length_rad - torus_distance([0.5, 3.0], [0.5, -2.7])).abs() < 1e-12);
    assert!(path.length_rad < 0.6);
}

#[test]
fn separate_regions_have_no_path_and_a_flood_fill_agrees() {
    let (arm, obstacles) = scene();
    let roadmap = CSpaceRoadmap::build(&arm, &obstacles, &CSpacePrmSettings::default()).unwrap();
    let (a, b) = ([2.09, -0.15], [-0.6, 0.3]);
    assert!(roadmap.query(a, b).unwrap().is_none());
    let map = CSpaceMap::compute(&arm, &obstacles, 180).unwrap();
    let reached = region(&map, a);
    let (i1, i2) = map.cell_of(b);
    assert!(!reached[i2 * 180 + i1]);
    let (j1, j2) = map.cell_of([0.86, -2.17]);
    assert!(reached[j2 * 180 + j1]);
}

#[test]
fn bad_requests_are_errors() {
    let (arm, obstacles) = scene();
    let roadmap =
        CSpaceRoadmap::build(&arm, &obstacles, &CSpacePrmSettings { nodes: 20, ..Default::default() }).unwrap();
    // Stretched to the right through the first rectangle's corner region.
    let blocked = [0.55, 0.0];
    assert!(arm.in_collision(blocked, &obstacles));
    let error = roadmap.query(blocked, [2.09, -0.15]).unwrap_err().to_string();
    assert!(error.contains("start configuration") && error.contains("collision"), "{error}");
    let error = CSpaceRoadmap::build(&arm, &obstacles, &CSpacePrmSettings { nodes: 0, ..Default::default() })
        .unwrap_err()
        .to_string();
    assert!(error.contains("at least 1"), "{error}");
}

#[test]
fn picture_is_written() {
    let (arm, obstacles) = scene();
    let roadmap =
        CSpaceRoadmap::build(&arm, &obstacles, &CSpacePrmSettings { nodes: 100, ..Default::default() }).unwrap();
    let (start, goal) = ([2.09, -0.15], [0.86, -2.17]);
    let path = roadmap.query(start, goal).unwrap();
    let map = CSpaceMap::compute(&arm, &obstacles, 64).unwrap();
    let out = std::env::temp_dir().join(format!("ferrobot-kin-cspace-prm-{}.png", std::process::id()));
    draw_cspace_prm(&map, &roadmap, path.as_ref(), start, goal, &out).unwrap();
    let image = image::open(&out).unwrap().to_rgb8();
    std::fs::remove_file(&out).unwrap();
    assert_eq!(image.dimensions(), (1100, 560));
    // The start marker is green at its C-space position: q1 = 2.09 → x, q2 = −0.15 → y.
    let x = 20.0 + (2.09 + std::f64::consts::PI) / std::f64::consts::TAU * 520.0;
    let y = 20.0 + (std::f64::consts::PI + 0.15) / std::f64::consts::TAU * 520.0;
    let pixel = image.get_pixel(x as u32, y as u32).0;
    assert!(pixel[1] > 120 && pixel[0] < 80 && pixel[2] < 100, "{pixel:?}");
}
