//! Formation: optimal assignment (brute force and `pathfinding::kuhn_munkres`), the auction's
//! ε-optimality, shapes, the bus, and the leader–follower protocol end to end.

use crate::data;
use ferrobot_swarm::{
    AssignmentMethod, CostMatrix, FormationConfig, InProcessBus, Message, MessageBus, Shape, auction, hungarian,
    read_point_set, run_formation,
};
use rand::Rng;

fn permutations(n: usize) -> Vec<Vec<usize>> {
    if n == 0 {
        return vec![Vec::new()];
    }
    let mut out = Vec::new();
    for p in permutations(n - 1) {
        for i in 0..=p.len() {
            let mut q = p.clone();
            q.insert(i, n - 1);
            out.push(q);
        }
    }
    out
}

#[test]
fn hungarian_matches_brute_force_on_small_problems() {
    let mut rng = ferrobot_core::seeded_rng(1);
    for n in 1..=7 {
        for _ in 0..10 {
            let data: Vec<f64> = (0..n * n).map(|_| rng.random_range(0.0..100.0)).collect();
            let costs = CostMatrix::new(n, n, data).unwrap();
            let best = permutations(n).iter().map(|p| costs.total(p)).fold(f64::INFINITY, f64::min);
            let slot_of = hungarian(&costs);
            let mut sorted = slot_of.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, (0..n).collect::<Vec<_>>(), "a permutation");
            assert!((costs.total(&slot_of) - best).abs() < 1e-9, "n = {n}");
        }
    }
}

#[test]
fn hungarian_matches_pathfinding_kuhn_munkres() {
    use pathfinding::kuhn_munkres::kuhn_munkres_min;
    use pathfinding::matrix::Matrix;
    let mut rng = ferrobot_core::seeded_rng(2);
    for n in [5, 20, 64, 128] {
        let ints: Vec<i64> = (0..n * n).map(|_| rng.random_range(0..10_000)).collect();
        let costs = CostMatrix::new(n, n, ints.iter().map(|&c| c as f64).collect()).unwrap();
        let matrix = Matrix::from_vec(n, n, ints).unwrap();
        let (theirs, _) = kuhn_munkres_min(&matrix);
        assert_eq!(costs.total(&hungarian(&costs)), theirs as f64, "n = {n}");
    }
}

#[test]
fn auction_is_within_n_epsilon_of_the_optimum() {
    let mut rng = ferrobot_core::seeded_rng(3);
    for n in [3, 10, 40] {
        let robots: Vec<(f64, f64)> =
            (0..n).map(|_| (rng.random_range(0.0..10.0), rng.random_range(0.0..10.0))).collect();
        let slots: Vec<(f64, f64)> =
            (0..n).map(|_| (rng.random_range(0.0..10.0), rng.random_range(0.0..10.0))).collect();
        let costs = CostMatrix::from_distances(&robots, &slots, true).unwrap();
        let optimum = costs.total(&hungarian(&costs));
        let (slot_of, bids) = auction(&costs);
        let mut sorted = slot_of.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..n).collect::<Vec<_>>());
        assert!(bids >= n);
        assert!(costs.total(&slot_of) - optimum <= 1e-6 * optimum.max(1.0), "n = {n}");
    }
}

#[test]
fn shapes_have_the_requested_slots_and_spacing() {
    for (shape, n) in
        [(Shape::Line, 7), (Shape::Circle, 12), (Shape::Square, 16), (Shape::Triangle, 9), (Shape::Polygon(5), 10)]
    {
        let slots = shape.slots(n, 0.8);
        assert_eq!(slots.len(), n, "{shape:?}");
        let mut closest = f64::INFINITY;
        for i in 0..n {
            for j in i + 1..n {
                closest = closest.min(((slots[i].0 - slots[j].0).powi(2) + (slots[i].1 - slots[j].1).powi(2)).sqrt());
            }
        }
        assert!(closest >= 0.8 * 0.99, "{shape:?}: closest slots {closest}");
    }
    // A square with 16 slots has its 4 corners among them.
    let square = Shape::Square.slots(16, 1.0);
    let corner = square.iter().map(|p| p.0.abs().min(p.1.abs())).fold(0.0f64, f64::max);
    assert!(
        square.iter().filter(|p| (p.0.abs() - corner).abs() < 1e-9 && (p.1.abs() - corner).abs() < 1e-9).count() == 4
    );
}

#[test]
fn point_sets_load_from_text_and_png_with_located_errors() {
    let star = read_point_set(&data("star.txt")).unwrap();
    assert_eq!(star.len(), 10);
    let slots = Shape::Points(star).slots(10, 0.8);
    assert_eq!(slots.len(), 10);
    let dir = std::env::temp_dir().join(format!("ferrobot-swarm-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.txt");
    std::fs::write(&bad, "0 0\n1 x\n").unwrap();
    let e = read_point_set(&bad).unwrap_err().to_string();
    assert_eq!(e, format!("{}:2: expected two numbers `x y` (m), found `1 x`", bad.display()));
    let png = dir.join("t.png");
    let mut img = image::GrayImage::from_pixel(8, 8, image::Luma([255]));
    for i in 0..8 {
        img.put_pixel(i, 7 - i, image::Luma([0]));
    }
    img.save(&png).unwrap();
    let points = read_point_set(&png).unwrap();
    assert_eq!(points.len(), 8);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn in_process_bus_broadcasts_to_everyone_but_the_sender() {
    let mut bus = InProcessBus::new(3);
    bus.publish(1, Message::Arrived { robot: 1, plan: 4 });
    assert_eq!(bus.receive(0), vec![Message::Arrived { robot: 1, plan: 4 }]);
    assert!(bus.receive(1).is_empty());
    assert_eq!(bus.receive(2).len(), 1);
    assert!(bus.receive(2).is_empty(), "receiving drains the mailbox");
    assert_eq!(bus.published(), 1);
}

#[test]
fn four_shapes_form_from_random_starts_without_collisions() {
    for shape in [Shape::Circle, Shape::Line, Shape::Square, Shape::Triangle] {
        for (robots, seed) in [(5, 1), (20, 2), (50, 3)] {
            let report = run_formation(&FormationConfig::new(shape.clone(), robots, seed)).unwrap();
            assert!(report.converged, "{shape:?} × {robots}: {report:?}");
            assert!(report.formation_error_m <= 0.05, "{shape:?} × {robots}: {report:?}");
            assert_eq!(report.collisions, 0, "{shape:?} × {robots}: {report:?}");
            assert_eq!(report.plans, 1);
        }
    }
}

#[test]
fn a_star_point_set_and_the_auction_also_converge() {
    let star = Shape::parse(data("star.txt").to_str().unwrap()).unwrap();
    let mut config = FormationConfig::new(star, 11, 4);
    config.assignment = AssignmentMethod::Auction;
    let report = run_formation(&config).unwrap();
    assert!(report.converged && report.collisions == 0, "{report:?}");
}

#[test]
fn leader_reassigns_when_a_follower_goes_silent() {
    for (shape, robots, silent_at) in [(Shape::Circle, 20, 7.0), (Shape::Square, 30, 6.0), (Shape::Line, 12, 5.0)] {
        let mut config = FormationConfig::new(shape.clone(), robots, 1);
        config.silent_robot = Some((3, silent_at));
        let report = run_formation(&config).unwrap();
        assert_eq!(report.lost, vec![3], "{shape:?}: {report:?}");
        assert_eq!(report.plans, 2, "the silent robot's slot was reassigned: {report:?}");
        assert!(report.converged && report.formation_error_m <= 0.05, "{shape:?}: {report:?}");
        assert_eq!(report.collisions, 0, "{shape:?}: {report:?}");
    }
}

#[test]
fn formation_is_deterministic_and_rejects_bad_input() {
    let a = run_formation(&FormationConfig::new(Shape::Triangle, 9, 5)).unwrap();
    let b = run_formation(&FormationConfig::new(Shape::Triangle, 9, 5)).unwrap();
    assert_eq!(a, b);
    let e = run_formation(&FormationConfig::new(Shape::Circle, 1, 0)).unwrap_err();
    assert_eq!(e.to_string(), "invalid robots: a formation needs a leader and at least one follower, got 1");
    assert_eq!(
        Shape::parse("polygon:2").unwrap_err().to_string(),
        "invalid shape: `polygon:2`: polygon needs an integer side count ≥ 3, as in polygon:5"
    );
}

/// Issue 17: `--shape hexagon` answered "hexagon: No such file or directory"; a name that is
/// neither a shape nor a path says so and lists the shapes, and `polygon:K` has a stated limit.
#[test]
fn issue_17_unknown_shapes_list_the_known_ones() {
    let message = |text: &str| Shape::parse(text).unwrap_err().to_string();
    assert_eq!(
        message("hexagon"),
        "invalid shape: unknown shape `hexagon`; known: line, circle, square, triangle, polygon:K, or a point-set file (.png or `x y` text); did you mean `polygon:6`?"
    );
    assert!(message("cirle").ends_with("; did you mean `circle`?"), "{}", message("cirle"));
    assert!(message("blob").ends_with("(.png or `x y` text)"), "{}", message("blob"));
    assert_eq!(
        message("shapes/star.txt"),
        "invalid shape: `shapes/star.txt`: no such point-set file (shapes: line, circle, square, triangle, polygon:K, or an existing .png or `x y` text file)"
    );
    assert_eq!(
        message("polygon:10001"),
        "invalid shape: `polygon:10001`: 10001 sides is more than the 10000 supported"
    );
}
