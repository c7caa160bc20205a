use super::{ConfigSpace, Problem};
use ferrobot_core::seeded_rng;
use rand::Rng;

/// Shortens `path` without ever lengthening it, keeping every segment valid at the problem's
/// resolution; the endpoints are kept exactly.
///
/// Three passes, as in OMPL's `PathSimplifier`: drop vertices that a direct valid motion can skip
/// (greedy, farthest first); then `attempts` random shortcuts between two points anywhere on the
/// path (not only vertices), each accepted only if all three new segments validate and the
/// result is strictly shorter; then drop vertices again. A sub-segment of a valid segment is
/// re-validated because discrete checking samples it at different points.
pub fn shortcut<S: ConfigSpace>(problem: &Problem<S>, path: &[S::State], attempts: usize, seed: u64) -> Vec<S::State> {
    if path.len() < 3 {
        return path.to_vec();
    }
    let mut path = reduce_vertices(problem, path);
    let space = problem.space();
    let mut rng = seeded_rng(seed);
    for _ in 0..attempts {
        if path.len() < 2 {
            break;
        }
        let segments = path.len() - 1;
        let (mut a, mut ta) = (rng.random_range(0..segments), rng.random::<f64>());
        let (mut b, mut tb) = (rng.random_range(0..segments), rng.random::<f64>());
        if (a, ta) > (b, tb) {
            std::mem::swap(&mut a, &mut b);
            std::mem::swap(&mut ta, &mut tb);
        }
        if a == b {
            continue; // a shortcut inside one straight segment gains nothing
        }
        let p = space.interpolate(&path[a], &path[a + 1], ta);
        let q = space.interpolate(&path[b], &path[b + 1], tb);
        let old =
            space.distance(&p, &path[a + 1]) + problem.path_length(&path[a + 1..=b]) + space.distance(&path[b], &q);
        let new = space.distance(&p, &q);
        if new >= old - 1e-12 {
            continue;
        }
        if !(problem.motion_valid(&path[a], &p)
            && problem.motion_valid(&p, &q)
            && problem.motion_valid(&q, &path[b + 1]))
        {
            continue;
        }
        let mut next = Vec::with_capacity(path.len());
        next.extend_from_slice(&path[..=a]);
        next.push(p);
        next.push(q);
        next.extend_from_slice(&path[b + 1..]);
        if problem.path_length(&next) < problem.path_length(&path) {
            path = next;
        }
    }
    reduce_vertices(problem, &path)
}

/// From each kept vertex, jumps to the farthest later vertex reachable by one valid motion.
/// Never longer than the input, by the triangle inequality.
fn reduce_vertices<S: ConfigSpace>(problem: &Problem<S>, path: &[S::State]) -> Vec<S::State> {
    let mut out = vec![path[0].clone()];
    let mut i = 0;
    while i + 1 < path.len() {
        let mut j = path.len() - 1;
        while j > i + 1 && !problem.motion_valid(&path[i], &path[j]) {
            j -= 1;
        }
        out.push(path[j].clone());
        i = j;
    }
    out
}
