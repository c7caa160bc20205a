//! Gymnasium 1.4's classic-control environments, reproduced bit for bit.
//!
//! Each environment follows its Python source operation by operation, because floating-point
//! results depend on the order and the precision of every operation:
//! * Python's `x**2` on a float calls libm `pow(x, 2.0)`, which differs from `x * x` in the last
//!   bit for about 0.1 % of inputs; `np.square(x)` is `x * x`. [`pow2`] keeps pow semantics
//!   (LLVM would otherwise rewrite `powf(x, 2.0)` into a multiplication).
//! * NumPy 2 (NEP 50) computes `np.float32 <op> python float` in float32, with the Python float
//!   rounded to float32 first; `np.float32 <op> np.float64` in float64.
//!
//! The environments carry no time limit: each one's `make()` wraps it in
//! [`TimeLimit`](crate::TimeLimit) with Gymnasium's registered `max_episode_steps`.

mod acrobot;
mod cartpole;
mod mountain_car;
mod pendulum;

pub use acrobot::Acrobot;
pub use cartpole::CartPole;
pub use mountain_car::MountainCarContinuous;
pub use pendulum::Pendulum;

use crate::numpy_random::NumpyRng;

/// libm `pow(x, 2.0)`, as Python evaluates `x**2` for floats.
#[inline]
pub(crate) fn pow2(x: f64) -> f64 {
    // black_box hides the constant exponent from LLVM, which would turn pow into x * x.
    x.powf(std::hint::black_box(2.0))
}

/// libm `powf(x, 2.0f)`, as NumPy evaluates `np.float32 ** 2`.
#[inline]
pub(crate) fn pow2_f32(x: f32) -> f32 {
    x.powf(std::hint::black_box(2.0))
}

/// The generator a Gymnasium env holds in `self.np_random`: reseeded on `reset(Some(seed))`,
/// continued on `reset(None)`. Gymnasium draws OS entropy when never seeded; we use seed 0
/// instead, so every run is reproducible.
#[derive(Debug, Clone)]
pub(crate) struct EnvRng(Option<NumpyRng>);

impl EnvRng {
    pub(crate) fn new() -> Self {
        Self(None)
    }

    pub(crate) fn reseed(&mut self, seed: Option<u64>) -> &mut NumpyRng {
        if let Some(seed) = seed {
            self.0 = Some(NumpyRng::new(seed));
        }
        self.0.get_or_insert_with(|| NumpyRng::new(0))
    }

    /// Five words: whether it was ever seeded, then the generator's state (zeros if not).
    pub(crate) fn to_words(&self) -> [u64; 5] {
        match &self.0 {
            None => [0; 5],
            Some(rng) => {
                let [a, b, c, d] = rng.to_words();
                [1, a, b, c, d]
            }
        }
    }

    /// The generator [`to_words`](Self::to_words) saved.
    pub(crate) fn from_words(words: &[u64]) -> Option<Self> {
        match *words {
            [0, 0, 0, 0, 0] => Some(Self(None)),
            [1, a, b, c, d] => Some(Self(Some(NumpyRng::from_words([a, b, c, d])))),
            _ => None,
        }
    }
}
