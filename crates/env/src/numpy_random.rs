//! NumPy's default generator, bit for bit: `SeedSequence` → `PCG64` → `Generator.uniform`.
//!
//! Gymnasium seeds every environment with `np.random.Generator(np.random.PCG64(SeedSequence(seed)))`
//! (`gymnasium.utils.seeding.np_random`), so reproducing its initial states for a given seed needs
//! exactly this stream. The algorithms follow NumPy's `bit_generator.pyx` (SeedSequence, after
//! O'Neill's `seed_seq_fe`), `pcg64.h` (PCG XSL-RR 128/64) and `distributions.c`
//! (`random_standard_uniform`, `random_uniform`).

const INIT_A: u32 = 0x43b0_d7e5;
const MULT_A: u32 = 0x931e_8875;
const INIT_B: u32 = 0x8b51_f9dd;
const MULT_B: u32 = 0x58f3_8ded;
const MIX_MULT_L: u32 = 0xca01_f9dd;
const MIX_MULT_R: u32 = 0x4973_f715;
const XSHIFT: u32 = 16;
const POOL_SIZE: usize = 4;
const PCG_MULTIPLIER: u128 = (2_549_297_995_355_413_924u128 << 64) + 4_865_540_595_714_422_341u128;

fn hashmix(value: u32, hash_const: &mut u32) -> u32 {
    let mut value = value ^ *hash_const;
    *hash_const = hash_const.wrapping_mul(MULT_A);
    value = value.wrapping_mul(*hash_const);
    value ^ (value >> XSHIFT)
}

fn mix(x: u32, y: u32) -> u32 {
    let result = MIX_MULT_L.wrapping_mul(x).wrapping_sub(MIX_MULT_R.wrapping_mul(y));
    result ^ (result >> XSHIFT)
}

/// NumPy's `SeedSequence(seed)` entropy pool for a non-negative integer seed (no spawn key).
fn seed_sequence_pool(seed: u64) -> [u32; POOL_SIZE] {
    // `_int_to_uint32_array`: little-endian 32-bit words, `[0]` for zero.
    let entropy: Vec<u32> = if seed == 0 {
        vec![0]
    } else if seed >> 32 == 0 {
        vec![seed as u32]
    } else {
        vec![seed as u32, (seed >> 32) as u32]
    };
    let mut hash_const = INIT_A;
    let mut pool = [0u32; POOL_SIZE];
    for (i, slot) in pool.iter_mut().enumerate() {
        *slot = hashmix(entropy.get(i).copied().unwrap_or(0), &mut hash_const);
    }
    for i_src in 0..POOL_SIZE {
        for i_dst in 0..POOL_SIZE {
            if i_src != i_dst {
                let h = hashmix(pool[i_src], &mut hash_const);
                pool[i_dst] = mix(pool[i_dst], h);
            }
        }
    }
    // Entropy longer than the pool is folded in afterwards (never the case for a u64 seed).
    for &word in entropy.iter().skip(POOL_SIZE) {
        for slot in pool.iter_mut() {
            let h = hashmix(word, &mut hash_const);
            *slot = mix(*slot, h);
        }
    }
    pool
}

/// `SeedSequence.generate_state(n_words64, np.uint64)`.
fn generate_state_u64(pool: &[u32; POOL_SIZE], n_words64: usize) -> Vec<u64> {
    let mut hash_const = INIT_B;
    let words32: Vec<u32> = (0..2 * n_words64)
        .map(|i| {
            let mut data = pool[i % POOL_SIZE] ^ hash_const;
            hash_const = hash_const.wrapping_mul(MULT_B);
            data = data.wrapping_mul(hash_const);
            data ^ (data >> XSHIFT)
        })
        .collect();
    // `.view(np.uint64)` on a little-endian machine: the first word is the low half.
    words32.chunks(2).map(|pair| u64::from(pair[0]) | (u64::from(pair[1]) << 32)).collect()
}

/// NumPy's `Generator(PCG64(seed))`, reduced to what Gymnasium's classic-control resets draw.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NumpyRng {
    state: u128,
    increment: u128,
}

impl NumpyRng {
    /// The generator `np.random.default_rng(seed)` / `gymnasium.utils.seeding.np_random(seed)`.
    pub fn new(seed: u64) -> Self {
        let pool = seed_sequence_pool(seed);
        let words = generate_state_u64(&pool, 4);
        let init_state = (u128::from(words[0]) << 64) | u128::from(words[1]);
        let init_seq = (u128::from(words[2]) << 64) | u128::from(words[3]);
        let mut rng = Self { state: 0, increment: (init_seq << 1) | 1 };
        rng.step();
        rng.state = rng.state.wrapping_add(init_state);
        rng.step();
        rng
    }

    fn step(&mut self) {
        self.state = self.state.wrapping_mul(PCG_MULTIPLIER).wrapping_add(self.increment);
    }

    /// The next 64 random bits (`bit_generator.random_raw()`).
    pub fn next_u64(&mut self) -> u64 {
        self.step();
        // XSL-RR: xor the halves, rotate by the top 6 bits.
        let folded = ((self.state >> 64) as u64) ^ (self.state as u64);
        folded.rotate_right((self.state >> 122) as u32)
    }

    /// The generator's whole state, `[state high, state low, increment high, increment low]`,
    /// for resumable checkpoints.
    pub(crate) fn to_words(&self) -> [u64; 4] {
        let split = |v: u128| [(v >> 64) as u64, v as u64];
        let [a, b] = split(self.state);
        let [c, d] = split(self.increment);
        [a, b, c, d]
    }

    /// The generator [`to_words`](Self::to_words) saved.
    pub(crate) fn from_words(words: [u64; 4]) -> Self {
        let join = |hi: u64, lo: u64| (u128::from(hi) << 64) | u128::from(lo);
        Self { state: join(words[0], words[1]), increment: join(words[2], words[3]) }
    }

    /// A double in `[0, 1)` with 53 random bits (`Generator.random()`).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// `Generator.uniform(low, high)`: `low + (high - low) * random()`.
    pub fn uniform(&mut self, low: f64, high: f64) -> f64 {
        let range = high - low;
        low + range * self.next_f64()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream() {
        let mut a = NumpyRng::new(7);
        let mut b = NumpyRng::new(7);
        for _ in 0..10 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
        assert_ne!(NumpyRng::new(7).next_u64(), NumpyRng::new(8).next_u64());
    }
}
