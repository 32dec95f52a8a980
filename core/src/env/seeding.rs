//! numpy's `SeedSequence` and `PCG64`, as used by Gymnasium's `env.reset(seed=S)`.
//!
//! Gymnasium seeds an environment with `Generator(PCG64(SeedSequence(S)))` and draws its
//! reset state with `Generator.uniform`, whose doubles are [`Pcg64::next_f64`]. Only the
//! pieces needed for an integer seed are here: the entropy pool of four `u32` words,
//! `generate_state`, the 128-bit LCG with XSL-RR output and its `srandom` seeding.

/// Words in numpy's default entropy pool (`DEFAULT_POOL_SIZE`).
const POOL_SIZE: usize = 4;
/// Starting constant of the hash used while mixing entropy into the pool.
const INIT_A: u32 = 0x43b0_d7e5;
/// Multiplier that advances the mixing hash constant.
const MULT_A: u32 = 0x931e_8875;
/// Starting constant of the hash used while drawing words out of the pool.
const INIT_B: u32 = 0x8b51_f9dd;
/// Multiplier that advances the output hash constant.
const MULT_B: u32 = 0x58f3_8ded;
/// Left multiplier of the two-word `mix` function.
const MIX_MULT_L: u32 = 0xca01_f9dd;
/// Right multiplier of the two-word `mix` function.
const MIX_MULT_R: u32 = 0x4973_f715;
/// Shift of the xorshift step that follows every multiply.
const XSHIFT: u32 = 16;

/// numpy's `hashmix`: hashes `value` and advances the shared hash constant.
fn hashmix(value: u32, hash_const: &mut u32) -> u32 {
    let mut v = value ^ *hash_const;
    *hash_const = hash_const.wrapping_mul(MULT_A);
    v = v.wrapping_mul(*hash_const);
    v ^ (v >> XSHIFT)
}

/// numpy's `mix`: combines two words, all arithmetic modulo 2^32.
fn mix(x: u32, y: u32) -> u32 {
    let r = MIX_MULT_L
        .wrapping_mul(x)
        .wrapping_sub(MIX_MULT_R.wrapping_mul(y));
    r ^ (r >> XSHIFT)
}

/// numpy's `SeedSequence(seed)` (no spawn key), reduced to its mixed entropy pool.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SeedSequence {
    pool: [u32; POOL_SIZE],
}

impl SeedSequence {
    /// Mixes an integer seed into the pool exactly as `numpy.random.SeedSequence(seed)`.
    pub fn new(seed: u64) -> SeedSequence {
        // numpy splits the int into little-endian u32 words ([0] for 0). Pool slots past the
        // end of the entropy are hashed as 0, so [lo] and [lo, 0] mix identically.
        let entropy = [seed as u32, (seed >> 32) as u32];
        let mut hash_const = INIT_A;
        let mut pool = [0u32; POOL_SIZE];
        for (i, slot) in pool.iter_mut().enumerate() {
            let word = entropy.get(i).copied().unwrap_or(0);
            *slot = hashmix(word, &mut hash_const);
        }
        for src in 0..POOL_SIZE {
            for dst in 0..POOL_SIZE {
                if src != dst {
                    // Indices are < POOL_SIZE, so `get` never misses; the fallback keeps it total.
                    let s = pool.get(src).copied().unwrap_or(0);
                    let h = hashmix(s, &mut hash_const);
                    if let Some(d) = pool.get_mut(dst) {
                        *d = mix(*d, h);
                    }
                }
            }
        }
        SeedSequence { pool }
    }

    /// `generate_state(N, np.uint32)`: `N` words drawn by cycling over the pool.
    pub fn generate_state_u32<const N: usize>(&self) -> [u32; N] {
        let mut hash_const = INIT_B;
        let mut out = [0u32; N];
        for (o, &word) in out.iter_mut().zip(self.pool.iter().cycle()) {
            let mut v = word ^ hash_const;
            hash_const = hash_const.wrapping_mul(MULT_B);
            v = v.wrapping_mul(hash_const);
            *o = v ^ (v >> XSHIFT);
        }
        out
    }

    /// `generate_state(4, np.uint64)`: eight `u32` words paired little-endian into `u64`s.
    pub fn generate_state_u64x4(&self) -> [u64; 4] {
        let w: [u32; 8] = self.generate_state_u32();
        let mut out = [0u64; 4];
        for (o, pair) in out.iter_mut().zip(w.chunks_exact(2)) {
            let lo = pair.first().copied().unwrap_or(0);
            let hi = pair.get(1).copied().unwrap_or(0);
            *o = u64::from(lo) | (u64::from(hi) << 32);
        }
        out
    }
}

/// PCG's default 128-bit LCG multiplier (`PCG_DEFAULT_MULTIPLIER_128`).
const PCG_MULT: u128 = 0x2360_ed05_1fc6_5da4_4385_df64_9fcc_f645;

/// numpy's `PCG64` bit generator: 128-bit LCG, XSL-RR 64-bit output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pcg64 {
    state: u128,
    inc: u128,
}

impl Pcg64 {
    /// `pcg64_srandom(initstate, initseq)`: PCG's standard two-step seeding.
    pub fn new(initstate: u128, initseq: u128) -> Pcg64 {
        let mut rng = Pcg64 {
            state: 0,
            inc: (initseq << 1) | 1,
        };
        rng.advance();
        rng.state = rng.state.wrapping_add(initstate);
        rng.advance();
        rng
    }

    /// `PCG64(SeedSequence(seed))`, i.e. the generator of Gymnasium's `reset(seed=seed)`.
    pub fn from_seed_sequence(seed: u64) -> Pcg64 {
        let [s_hi, s_lo, i_hi, i_lo] = SeedSequence::new(seed).generate_state_u64x4();
        // numpy builds each 128-bit value as (word[0] << 64) + word[1].
        let initstate = (u128::from(s_hi) << 64) | u128::from(s_lo);
        let initseq = (u128::from(i_hi) << 64) | u128::from(i_lo);
        Pcg64::new(initstate, initseq)
    }

    /// One LCG step.
    fn advance(&mut self) {
        self.state = self.state.wrapping_mul(PCG_MULT).wrapping_add(self.inc);
    }

    /// Next raw output (`random_raw`): step first, then XSL-RR of the new state.
    pub fn next_u64(&mut self) -> u64 {
        self.advance();
        let xored = ((self.state >> 64) as u64) ^ (self.state as u64);
        xored.rotate_right((self.state >> 122) as u32)
    }

    /// Next double in [0, 1) as numpy's `Generator.random()`: `(u64 >> 11) * 2^-53`.
    pub fn next_f64(&mut self) -> f64 {
        // The top 53 bits convert to f64 exactly; scaling by a power of two is exact too.
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed0_first_outputs_match_numpy() {
        // First two values of `pcg64_seeds.json` for seed 0.
        let mut rng = Pcg64::from_seed_sequence(0);
        assert_eq!(rng.next_u64(), 0xa30f_ebcf_d9c2_825f);
        assert_eq!(rng.next_f64().to_bits(), 0x3fd1_442f_7e20_b674);
    }

    #[test]
    fn high_seed_words_are_mixed() {
        // A seed above 2^32 must differ from its low word alone.
        assert_ne!(SeedSequence::new(1 << 32), SeedSequence::new(0));
        assert_ne!(SeedSequence::new((1 << 32) | 5), SeedSequence::new(5));
    }
}
