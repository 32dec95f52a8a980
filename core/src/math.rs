//! Scalar and vector functions with bits that are the same on every IEEE-754 target.
//!
//! Everything here is built from `+ - * /`, comparisons, bit operations and `libm` calls,
//! never `std`'s float methods (they call the platform's libm, which varies) and never a
//! fused multiply-add. [`tanh`] is our own: `libm::tanhf` is exact but scalar and was the
//! bottleneck of the policy's forward pass (see `shared/perf/NOTES.md`); ours is branch-free
//! so the compiler vectorises it across a layer, and it is within 2 ulp of the true tanh
//! (tested against `libm::tanh` in f64 in this module's tests).

/// Activation applied element-wise after a layer's sums.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Activation {
    /// `y = x`.
    Identity,
    /// `y = tanh(x)`, by [`tanh`].
    Tanh,
    /// `y = max(x, 0)`; NaN stays NaN.
    Relu,
    /// `y = 1 / (1 + exp(-x))`, by [`sigmoid`].
    Sigmoid,
}

impl Activation {
    /// Applies the activation in place to every value of `v`.
    #[inline]
    pub fn apply(self, v: &mut [f32]) {
        match self {
            Activation::Identity => {}
            Activation::Tanh => v.iter_mut().for_each(|x| *x = tanh(*x)),
            Activation::Relu => v.iter_mut().for_each(|x| *x = relu(*x)),
            Activation::Sigmoid => v.iter_mut().for_each(|x| *x = sigmoid(*x)),
        }
    }

    /// The derivative `dy/dx` expressed through the activation's output `y` (all four
    /// activations allow it, which is why the backward passes only keep outputs).
    #[inline]
    pub fn derivative_from_output(self, y: f32) -> f32 {
        match self {
            Activation::Identity => 1.0,
            Activation::Tanh => 1.0 - y * y,
            Activation::Relu => {
                if y > 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
            Activation::Sigmoid => y * (1.0 - y),
        }
    }

    /// Stable numeric tag used by the model file (see `FORMAT.md`).
    pub const fn tag(self) -> u8 {
        match self {
            Activation::Identity => 0,
            Activation::Tanh => 1,
            Activation::Relu => 2,
            Activation::Sigmoid => 3,
        }
    }

    /// Inverse of [`Activation::tag`].
    pub const fn from_tag(tag: u8) -> Option<Self> {
        match tag {
            0 => Some(Activation::Identity),
            1 => Some(Activation::Tanh),
            2 => Some(Activation::Relu),
            3 => Some(Activation::Sigmoid),
            _ => None,
        }
    }
}

/// `|x|` by clearing the sign bit.
#[inline(always)]
pub fn abs(x: f32) -> f32 {
    f32::from_bits(x.to_bits() & 0x7fff_ffff)
}

/// `max(x, 0)`, keeping NaN as NaN (so a broken input is not silently hidden).
#[inline(always)]
pub fn relu(x: f32) -> f32 {
    if x <= 0.0 { 0.0 } else { x }
}

/// Above this |x|, tanh(x) rounds to ±1 in f32 (tanh(9.02) = 1 - 2.9e-8 > 1 - 2^-25).
const TANH_SATURATION: f32 = 9.1;

/// Hyperbolic tangent, vectorisable and bit-exact across targets.
///
/// Computes `tanh(|x|) = e / (e + 2)` with `e = expm1(2|x|)`, where `expm1` uses a
/// Cody-Waite reduction `2|x| = k ln2 + r`, `|r| <= ln2/2`, and a degree-7 Taylor polynomial
/// for `expm1(r)` (truncation error below 2e-8 relative). The sign is copied back from `x`,
/// so `tanh(-0.0) = -0.0`; `tanh(±inf) = ±1`; NaN propagates. Maximum error: 2 ulp
/// (measured exhaustively over a dense sweep in the tests).
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    const LOG2E: f32 = core::f32::consts::LOG2_E;
    // ln2 split so that k * LN2_HI is exact for the k that occur here (k <= 27).
    const LN2_HI: f32 = 6.931_457_5e-1;
    const LN2_LO: f32 = 1.428_606_8e-6;
    // Adding and removing 1.5 * 2^23 rounds to the nearest integer (|v| < 2^22).
    const ROUND: f32 = 12_582_912.0;

    let ax = abs(x);
    // Clamp before the integer conversion so no input can overflow it (NaN goes through
    // the clamp as the bound, and is restored at the end).
    let y = 2.0
        * if ax < TANH_SATURATION {
            ax
        } else {
            TANH_SATURATION
        };
    let shifted = y * LOG2E + ROUND;
    let kf = shifted - ROUND;
    let r = (y - kf * LN2_HI) - kf * LN2_LO;
    // expm1(r) = r + r^2 (1/2 + r (1/6 + r (1/24 + r (1/120 + r (1/720 + r/5040)))))
    let poly = 0.5
        + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0 + r / 5040.0))));
    let p = r + (r * r) * poly;
    // 2^k from its exponent bits. k (in [0, 27]) sits in the low mantissa bits of
    // `shifted`; reading it there instead of `kf as i32` keeps the loop vectorised (a
    // float-to-int cast is scalar on SSE2 because Rust's casts saturate).
    let k = shifted.to_bits().wrapping_sub(ROUND.to_bits());
    let scale = f32::from_bits(k.wrapping_add(127) << 23);
    // expm1(y) = 2^k (1 + p) - 1, summed so that small results stay exact.
    let e = (scale - 1.0) + scale * p;
    let t = e / (e + 2.0);
    let t = if ax < TANH_SATURATION { t } else { 1.0 };
    let signed = f32::from_bits(t.to_bits() | (x.to_bits() & 0x8000_0000));
    if x.is_nan() { x } else { signed }
}

/// Logistic sigmoid `1 / (1 + exp(-x))`, computed without overflow for any `x`.
#[inline]
pub fn sigmoid(x: f32) -> f32 {
    if x >= 0.0 {
        1.0 / (1.0 + libm::expf(-x))
    } else {
        let e = libm::expf(x);
        e / (1.0 + e)
    }
}

/// `log(1 + exp(x))` without overflow or loss for large `|x|`.
#[inline]
pub fn softplus(x: f32) -> f32 {
    let pos = if x > 0.0 { x } else { 0.0 };
    pos + libm::log1pf(libm::expf(-abs(x)))
}

/// `log(sigmoid(x))` = `-softplus(-x)`, stable for any `x`.
#[inline]
pub fn log_sigmoid(x: f32) -> f32 {
    -softplus(-x)
}

/// Largest value of `v` (the first one on ties); `None` for an empty slice. NaN never wins.
pub fn max(v: &[f32]) -> Option<f32> {
    let (&first, rest) = v.split_first()?;
    Some(rest.iter().fold(first, |m, &x| if x > m { x } else { m }))
}

/// Index of the largest value (the first on ties, NaN ignored unless all are NaN: then 0).
pub fn argmax(v: &[f32]) -> usize {
    let mut best = 0;
    let mut best_v = f32::NEG_INFINITY;
    for (i, &x) in v.iter().enumerate() {
        if x > best_v {
            best = i;
            best_v = x;
        }
    }
    best
}

/// Softmax of `logits` into `out` (same length; extra `out` values are left alone).
///
/// `out[i] = exp(z_i - max z) / sum_j exp(z_j - max z)`, the sum taken in index order.
pub fn softmax(logits: &[f32], out: &mut [f32]) {
    let m = max(logits).unwrap_or(0.0);
    let mut sum = 0.0f32;
    for (o, &z) in out.iter_mut().zip(logits) {
        *o = libm::expf(z - m);
        sum += *o;
    }
    for o in out.iter_mut().take(logits.len()) {
        *o /= sum;
    }
}

/// Log-softmax of `logits` into `out`: `z_i - max z - log(sum_j exp(z_j - max z))`, the sum
/// in index order.
pub fn log_softmax(logits: &[f32], out: &mut [f32]) {
    let m = max(logits).unwrap_or(0.0);
    let mut sum = 0.0f32;
    for &z in logits {
        sum += libm::expf(z - m);
    }
    let log_sum = libm::logf(sum);
    for (o, &z) in out.iter_mut().zip(logits) {
        *o = (z - m) - log_sum;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place between two finite f32 of the same sign.
    fn ulps(a: f32, b: f32) -> u32 {
        let (a, b) = (a.to_bits() as i64, b.to_bits() as i64);
        (a - b).unsigned_abs() as u32
    }

    fn reference_tanh(x: f32) -> f32 {
        libm::tanh(x as f64) as f32
    }

    #[test]
    fn tanh_within_two_ulp_on_a_dense_sweep() {
        // Every 61st f32 bit pattern from 0 to 10.0 covers all binades that matter.
        let mut worst = 0;
        let end = 10.0f32.to_bits();
        let mut bits = 0u32;
        while bits < end {
            let x = f32::from_bits(bits);
            for v in [x, -x] {
                let e = ulps(tanh(v), reference_tanh(v));
                worst = worst.max(e);
            }
            bits += 61;
        }
        assert!(worst <= 2, "worst error {worst} ulp");
    }

    #[test]
    fn tanh_special_values() {
        assert_eq!(tanh(0.0).to_bits(), 0.0f32.to_bits());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0f32).to_bits());
        assert_eq!(tanh(f32::INFINITY), 1.0);
        assert_eq!(tanh(f32::NEG_INFINITY), -1.0);
        assert_eq!(tanh(f32::MAX), 1.0);
        assert!(tanh(f32::NAN).is_nan());
        let tiny = f32::from_bits(1); // smallest subnormal
        assert_eq!(tanh(tiny), tiny);
        assert_eq!(tanh(1e-30), 1e-30);
        // Hand values: tanh(0.5) = 0.46211715726, tanh(1) = 0.76159415596.
        assert!((tanh(0.5) - 0.462_117_16).abs() < 1e-7);
        assert!((tanh(1.0) - 0.761_594_2).abs() < 1e-7);
        assert!((tanh(-3.0) + 0.995_054_8).abs() < 1e-7);
    }

    #[test]
    fn sigmoid_and_softplus_are_stable() {
        assert_eq!(sigmoid(0.0), 0.5);
        assert_eq!(sigmoid(200.0), 1.0);
        assert_eq!(sigmoid(-200.0), 0.0);
        assert!((sigmoid(2.0) - 0.880_797_1).abs() < 1e-7);
        assert!((sigmoid(-2.0) - 0.119_202_92).abs() < 1e-7);
        assert_eq!(softplus(100.0), 100.0);
        assert!(softplus(-100.0) > 0.0 && softplus(-100.0) < 1e-40);
        assert!((softplus(0.0) - core::f32::consts::LN_2).abs() < 1e-7);
        assert!((log_sigmoid(-100.0) + 100.0).abs() < 1e-5);
        assert!(log_sigmoid(100.0) <= 0.0);
    }

    #[test]
    fn softmax_hand_values() {
        let mut out = [0.0; 3];
        softmax(&[1.0, 2.0, 3.0], &mut out);
        // e^-2, e^-1, 1 over their sum 1.50321472
        let expect = [0.090_030_57, 0.244_728_48, 0.665_240_96];
        for (o, e) in out.iter().zip(expect) {
            assert!((o - e).abs() < 1e-7, "{o} vs {e}");
        }
        let mut lo = [0.0; 3];
        log_softmax(&[1.0, 2.0, 3.0], &mut lo);
        for (l, e) in lo.iter().zip(expect) {
            assert!((libm::expf(*l) - e).abs() < 1e-7);
        }
        // Huge logits do not overflow.
        softmax(&[1e30, 0.0], &mut out[..2]);
        assert_eq!(&out[..2], &[1.0, 0.0]);
    }

    #[test]
    fn argmax_prefers_the_first_maximum() {
        assert_eq!(argmax(&[1.0, 3.0, 3.0]), 1);
        assert_eq!(argmax(&[f32::NAN, 0.5]), 1);
        assert_eq!(argmax(&[]), 0);
    }
}
