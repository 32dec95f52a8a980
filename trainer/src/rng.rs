//! Seeded random streams: one explicit ChaCha stream per purpose, iteration and index.
//!
//! A run has one seed. Every consumer asks for its own stream by name, e.g.
//! `streams.get(Purpose::Rollout, iteration, episode)`, so that the draws an episode sees
//! do not depend on how many episodes ran before it, on which thread it ran, or on
//! whether the run was resumed from a checkpoint.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;

/// What a stream is for (part of its identity).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Purpose {
    /// Network initialisation.
    Init = 1,
    /// Policy rollouts (reset states and action sampling).
    Rollout = 2,
    /// Minibatch shuffling.
    Shuffle = 3,
    /// Random-policy noise paths.
    Noise = 4,
    /// Choosing which demonstrations a run uses.
    DemoChoice = 5,
    /// Evaluation episodes.
    Eval = 6,
    /// Anything else a test or tool needs.
    Other = 7,
    /// The MLP value function's initialisation and minibatch shuffles.
    ValueFit = 8,
}

/// The source of every random stream of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Streams {
    seed: u64,
}

/// SplitMix64 finaliser: spreads nearby inputs over the whole 64-bit range.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Streams {
    /// Streams of the run with this seed.
    pub fn new(seed: u64) -> Self {
        Streams { seed }
    }

    /// The run seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The stream for `(purpose, major, minor)`: a ChaCha20 key from the seed and purpose,
    /// and a ChaCha stream number from `(major, minor)`.
    pub fn get(&self, purpose: Purpose, major: u64, minor: u64) -> Rng32 {
        let mut key = [0u8; 32];
        let mut h = self.seed ^ ((purpose as u64) << 56);
        for chunk in key.chunks_exact_mut(8) {
            h = mix(h);
            chunk.copy_from_slice(&h.to_le_bytes());
        }
        let mut rng = ChaCha20Rng::from_seed(key);
        rng.set_stream(mix(major) ^ minor);
        Rng32(rng)
    }
}

/// A random stream with the few draws the trainer needs, each defined exactly (no
/// library-version-dependent sampling algorithms).
#[derive(Debug, Clone)]
pub struct Rng32(ChaCha20Rng);

impl Rng32 {
    /// Next raw 32 bits.
    pub fn next_u32(&mut self) -> u32 {
        self.0.next_u32()
    }

    /// Next raw 64 bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform f32 in `[0, 1)`: the top 24 bits of a draw times 2^-24.
    pub fn uniform_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    /// Uniform f64 in `[0, 1)`: the top 53 bits of a draw times 2^-53 (numpy's `random()`).
    pub fn uniform_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform_range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform_f64()
    }

    /// Standard normal by Box-Muller with `libm` (bit-exact across targets).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform_f64(); // (0, 1]: log is finite
        let u2 = self.uniform_f64();
        libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * core::f64::consts::PI * u2)
    }

    /// Uniform integer in `[0, n)` by rejection (no modulo bias); 0 when `n == 0`.
    pub fn below(&mut self, n: u64) -> u64 {
        if n == 0 {
            return 0;
        }
        let zone = u64::MAX - (u64::MAX % n);
        loop {
            let v = self.next_u64();
            if v < zone {
                return v % n;
            }
        }
    }

    /// Fisher-Yates shuffle.
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i as u64 + 1) as usize;
            v.swap(i, j);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let s = Streams::new(7);
        let a: Vec<u32> = (0..4)
            .map(|_| 0)
            .scan(s.get(Purpose::Rollout, 3, 9), |r, _| Some(r.next_u32()))
            .collect();
        let b: Vec<u32> = (0..4)
            .map(|_| 0)
            .scan(s.get(Purpose::Rollout, 3, 9), |r, _| Some(r.next_u32()))
            .collect();
        assert_eq!(a, b);
        let c = s.get(Purpose::Rollout, 3, 10).next_u32();
        let d = s.get(Purpose::Rollout, 4, 9).next_u32();
        let e = s.get(Purpose::Init, 3, 9).next_u32();
        let f = Streams::new(8).get(Purpose::Rollout, 3, 9).next_u32();
        for x in [c, d, e, f] {
            assert_ne!(x, a[0]);
        }
    }

    #[test]
    fn draws_have_the_right_ranges() {
        let mut r = Streams::new(1).get(Purpose::Other, 0, 0);
        let mut sum = 0.0;
        for _ in 0..10_000 {
            let u = r.uniform_f32();
            assert!((0.0..1.0).contains(&u));
            let x = r.normal();
            assert!(x.is_finite());
            sum += x;
            assert!(r.below(3) < 3);
        }
        assert!((sum / 10_000.0f64).abs() < 0.05);
        let mut v: Vec<u32> = (0..10).collect();
        r.shuffle(&mut v);
        let mut sorted = v.clone();
        sorted.sort();
        assert_eq!(sorted, (0..10).collect::<Vec<_>>());
    }
}
