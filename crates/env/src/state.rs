//! Saving an environment's whole state, so a checkpointed training run continues mid-episode
//! bit for bit: [`EnvState`], implemented by the classic-control envs, the arm, the wrappers and
//! the vector env, and the ChaCha8 helpers of the envs that draw from one.

use rand_chacha::ChaCha8Rng;

/// An environment whose whole state — physics, precision tags, random generator, step counters
/// — can be saved as 64-bit words and restored, so a checkpointed run continues mid-episode
/// bit for bit.
pub trait EnvState {
    /// Everything the environment needs to continue exactly.
    fn save_state(&self) -> Vec<u64>;
    /// Restores [`save_state`](Self::save_state)'s words; `false` if they do not fit.
    fn load_state(&mut self, words: &[u64]) -> bool;
}

impl<E: EnvState + ?Sized> EnvState for Box<E> {
    fn save_state(&self) -> Vec<u64> {
        (**self).save_state()
    }

    fn load_state(&mut self, words: &[u64]) -> bool {
        (**self).load_state(words)
    }
}

/// ChaCha8's position as seven words: the 32-byte key, the stream, the word position's halves.
pub(crate) fn chacha_words(rng: &ChaCha8Rng) -> [u64; 7] {
    let seed = rng.get_seed();
    let key = |i: usize| u64::from_le_bytes(seed[8 * i..8 * i + 8].try_into().unwrap_or([0; 8]));
    let position = rng.get_word_pos();
    [key(0), key(1), key(2), key(3), rng.get_stream(), (position >> 64) as u64, position as u64]
}

/// The generator [`chacha_words`] saved.
pub(crate) fn chacha_from_words(words: &[u64]) -> Option<ChaCha8Rng> {
    let [a, b, c, d, stream, high, low] = words else { return None };
    let mut seed = [0u8; 32];
    for (chunk, key) in seed.chunks_mut(8).zip([a, b, c, d]) {
        chunk.copy_from_slice(&key.to_le_bytes());
    }
    let mut rng = <ChaCha8Rng as rand::SeedableRng>::from_seed(seed);
    rng.set_stream(*stream);
    rng.set_word_pos((u128::from(*high) << 64) | u128::from(*low));
    Some(rng)
}
