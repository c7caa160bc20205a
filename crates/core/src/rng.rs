//! Seeded randomness: every random process in ferrobot takes a seed, so the same seed gives the
//! same bytes on every machine (ChaCha8 is portable and fast; `StdRng` may change between releases).

use rand::SeedableRng;
pub use rand_chacha::ChaCha8Rng;

/// A deterministic random generator from a 64-bit seed.
///
/// ```
/// use rand::Rng;
/// let a: u64 = ferrobot_core::seeded_rng(7).random();
/// let b: u64 = ferrobot_core::seeded_rng(7).random();
/// assert_eq!(a, b);
/// ```
pub fn seeded_rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// An independent stream derived from `seed` for worker `stream` (e.g. one per parallel env),
/// so parallel runs are reproducible regardless of scheduling.
pub fn seeded_stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}
