//! Our BVH against parry2d-f64's on the LiDAR workload:
//! `cargo run --release -p ferrobot-sim --example bvh_vs_parry`.
//!
//! The static primitives of the benchmark world (`cluttered_world`: boundary walls and 60 boxes,
//! discs and triangles) go into our [`Bvh`] and into a parry `Compound` (its own BVH over
//! `Segment`s and `Ball`s, f64). The same LiDAR-like rays (origins in free space, uniform
//! directions, 3.5 m range as the LDS-01's) are cast through both; every hit must agree to 1e-9 m
//! before the timings mean anything. Prints one JSON object.

use ferrobot_sim::{Bvh, Owner, Primitive, Vec2, cluttered_world};
use parry2d_f64::math::{Isometry, Point, Vector};
use parry2d_f64::query::{Ray, RayCast};
use parry2d_f64::shape::{Ball, Compound, Segment, SharedShape};
use std::time::Instant;

/// SplitMix64: a fixed ray set without another dependency.
struct SplitMix(u64);

impl SplitMix {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn median(v: Vec<f64>) -> f64 {
    ferrobot_core::stats::median(&v).unwrap_or(f64::NAN)
}

fn main() {
    const RANGE_M: f64 = 3.5;
    const RAYS: usize = 100_000;
    const ROUNDS: usize = 7;
    let world = cluttered_world(1, 360, 1);
    let statics: Vec<(Primitive, Owner)> = world
        .all_primitives()
        .into_iter()
        .filter(|(_, o)| matches!(o.kind(), Owner::WALL | Owner::OBSTACLE | Owner::MAP))
        .collect();
    let to_parry = |statics: &[(Primitive, Owner)]| {
        let shapes = statics
            .iter()
            .map(|(p, _)| match *p {
                Primitive::Segment { a, b } => {
                    (Isometry::identity(), SharedShape::new(Segment::new(Point::new(a.x, a.y), Point::new(b.x, b.y))))
                }
                Primitive::Circle { center, radius } => {
                    (Isometry::translation(center.x, center.y), SharedShape::new(Ball::new(radius)))
                }
            })
            .collect();
        Compound::new(shapes)
    };
    let ours = Bvh::build(statics.clone());
    let parry = to_parry(&statics);

    let mut rng = SplitMix(1);
    let mut rays = Vec::with_capacity(RAYS);
    while rays.len() < RAYS {
        let origin = Vec2::new(0.1 + 9.8 * rng.unit(), 0.1 + 9.8 * rng.unit());
        if !world.is_free(origin, 0.05) {
            continue;
        }
        rays.push((origin, Vec2::from_angle(std::f64::consts::TAU * rng.unit())));
    }

    // Correctness first: the same hit, or the same miss, for every ray.
    let (mut hits, mut mismatched, mut worst) = (0usize, 0usize, 0.0f64);
    for &(o, d) in &rays {
        let a = ours.cast_ray(o, d, RANGE_M, None).map(|h| h.distance_m);
        let b = parry.cast_local_ray(&Ray::new(Point::new(o.x, o.y), Vector::new(d.x, d.y)), RANGE_M, true);
        match (a, b) {
            (Some(x), Some(y)) => {
                hits += 1;
                worst = worst.max((x - y).abs());
                if (x - y).abs() > 1e-9 {
                    mismatched += 1;
                }
            }
            (None, None) => {}
            _ => mismatched += 1,
        }
    }

    // Interleaved rounds; the medians are reported.
    let (mut ours_ns, mut parry_ns) = (Vec::new(), Vec::new());
    let mut sink = 0.0;
    for _ in 0..ROUNDS {
        let start = Instant::now();
        for &(o, d) in &rays {
            sink += ours.cast_ray(o, d, RANGE_M, None).map_or(0.0, |h| h.distance_m);
        }
        ours_ns.push(start.elapsed().as_secs_f64() * 1e9 / RAYS as f64);
        let start = Instant::now();
        for &(o, d) in &rays {
            let ray = Ray::new(Point::new(o.x, o.y), Vector::new(d.x, d.y));
            sink += parry.cast_local_ray(&ray, RANGE_M, true).unwrap_or(0.0);
        }
        parry_ns.push(start.elapsed().as_secs_f64() * 1e9 / RAYS as f64);
    }
    let (mut ours_build, mut parry_build) = (Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        let start = Instant::now();
        std::hint::black_box(Bvh::build(statics.clone()));
        ours_build.push(start.elapsed().as_secs_f64() * 1e6);
        let start = Instant::now();
        std::hint::black_box(to_parry(&statics));
        parry_build.push(start.elapsed().as_secs_f64() * 1e6);
    }
    std::hint::black_box(sink);
    let (ours_ns, parry_ns) = (median(ours_ns), median(parry_ns));
    println!(
        "{{\"primitives\": {}, \"rays\": {RAYS}, \"range_m\": {RANGE_M}, \"hits\": {hits}, \"mismatched\": {mismatched}, \
         \"max_abs_difference_m\": {worst:e}, \"ours_ns_per_ray\": {ours_ns:.1}, \"parry2d_f64_ns_per_ray\": {parry_ns:.1}, \
         \"parry_over_ours\": {:.2}, \"ours_build_us\": {:.1}, \"parry2d_f64_build_us\": {:.1}}}",
        statics.len(),
        parry_ns / ours_ns,
        median(ours_build),
        median(parry_build),
    );
}
