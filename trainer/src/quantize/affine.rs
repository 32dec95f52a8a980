//! Scales, zero points, weights, multipliers and activation tables from float values: the
//! arithmetic of quantisation (f64 on the workstation; only its results go in the file).

use gairl_core::math::Activation;

/// Smallest and largest value seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Smallest.
    pub lo: f64,
    /// Largest.
    pub hi: f64,
}

impl Default for Range {
    fn default() -> Self {
        Range {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        }
    }
}

impl Range {
    /// Widens the range to hold `v`.
    pub fn add(&mut self, v: f32) {
        let v = f64::from(v);
        self.lo = self.lo.min(v);
        self.hi = self.hi.max(v);
    }
}

/// An int8 affine code: `real = scale * (q - zp)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    /// Real value of one step.
    pub scale: f64,
    /// The code of real 0.
    pub zp: i8,
}

impl Affine {
    /// The code covering `[lo, hi]` widened to hold 0; an empty or one-point range gets
    /// scale 1 (its values are all 0, any scale codes them).
    pub fn of(r: Range) -> Affine {
        let (lo, hi) = (r.lo.min(0.0), r.hi.max(0.0));
        if hi - lo <= 0.0 || !(hi - lo).is_finite() {
            return Affine { scale: 1.0, zp: 0 };
        }
        let scale = (hi - lo) / 255.0;
        let zp = (-128.0 - lo / scale).round().clamp(-128.0, 127.0) as i8;
        Affine { scale, zp }
    }
}

/// Pre-activation range actually coded: tanh and sigmoid saturate, so their inputs are
/// clipped at ±3 (tanh) and ±6 (sigmoid), which keeps the input step fine where the curve
/// bends; the cost is the last output step (127 tanh(3) = 126.4 codes to 126, one below
/// full scale). ReLU needs no negative codes.
pub(crate) fn coded_range(act: Activation, r: Range) -> Range {
    match act {
        Activation::Tanh => Range {
            lo: r.lo.max(-3.0),
            hi: r.hi.min(3.0),
        },
        Activation::Sigmoid => Range {
            lo: r.lo.max(-6.0),
            hi: r.hi.min(6.0),
        },
        Activation::Relu => Range { lo: 0.0, hi: r.hi },
        Activation::Identity => r,
    }
}

/// The code of an activation's output: tanh `q = round(127 y)`, sigmoid `q = round(255 y) -
/// 128`, identity and ReLU the pre-activation's own.
pub fn output_code(act: Activation, pre: Affine) -> Affine {
    match act {
        Activation::Tanh => Affine {
            scale: 1.0 / 127.0,
            zp: 0,
        },
        Activation::Sigmoid => Affine {
            scale: 1.0 / 255.0,
            zp: -128,
        },
        Activation::Identity | Activation::Relu => pre,
    }
}

/// The 256-entry table of `act` from the pre-activation code `pre` to [`output_code`]
/// (empty for identity and ReLU).
pub fn table(act: Activation, pre: Affine) -> Vec<u8> {
    let out = output_code(act, pre);
    let f: fn(f64) -> f64 = match act {
        Activation::Tanh => libm::tanh,
        Activation::Sigmoid => |x| 1.0 / (1.0 + libm::exp(-x)),
        _ => return Vec::new(),
    };
    (-128i32..128)
        .map(|q| {
            let y = f(pre.scale * f64::from(q - i32::from(pre.zp)));
            let code = (y / out.scale).round() + f64::from(out.zp);
            code.clamp(-128.0, 127.0) as i8 as u8
        })
        .collect()
}

/// A real multiplier `m > 0` as `(mult, shift)` with `m = mult * 2^(shift - 31)`,
/// `mult` in `[2^30, 2^31)`; `None` when the shift leaves `-31..=30`.
pub fn multiplier(m: f64) -> Option<(i32, i8)> {
    if !(m > 0.0 && m.is_finite()) {
        return None;
    }
    let (frac, exp) = libm::frexp(m);
    let mut q = (frac * 2f64.powi(31)).round() as i64;
    let mut shift = exp;
    if q == 1i64 << 31 {
        q /= 2;
        shift += 1;
    }
    let shift = i8::try_from(shift).ok()?;
    (-31..=30).contains(&shift).then_some((q as i32, shift))
}

/// Quantised weights of one layer: the `rows x out` float matrix (row `r` scaled by
/// `row_scale[r]`, the real step of its input) coded per output column with a symmetric
/// int8 scale, and the biases in each column's accumulator scale.
pub struct Weights {
    /// int8 weights, the float layout.
    pub w: Vec<u8>,
    /// int32 biases, little-endian.
    pub b: Vec<u8>,
    /// Accumulator scale per output (real value of one accumulator step).
    pub acc_scale: Vec<f64>,
}

/// See [`Weights`]; `w` is `row_scale.len() x b.len()`, input-major.
pub fn weights(w: &[f32], b: &[f32], row_scale: &[f64]) -> Weights {
    let out = b.len();
    let mut acc_scale = vec![0.0f64; out];
    for (row, &s) in w.chunks_exact(out).zip(row_scale) {
        for (a, &v) in acc_scale.iter_mut().zip(row) {
            *a = a.max((f64::from(v) * s).abs() / 127.0);
        }
    }
    for a in &mut acc_scale {
        if *a == 0.0 {
            *a = 1.0;
        }
    }
    let mut wq = Vec::with_capacity(w.len());
    for (row, &s) in w.chunks_exact(out).zip(row_scale) {
        for (&v, a) in row.iter().zip(&acc_scale) {
            wq.push((f64::from(v) * s / a).round().clamp(-127.0, 127.0) as i8 as u8);
        }
    }
    let lim = f64::from(1u32 << 30);
    let bq = b
        .iter()
        .zip(&acc_scale)
        .flat_map(|(&v, a)| ((f64::from(v) / a).round().clamp(-lim, lim) as i32).to_le_bytes())
        .collect();
    Weights {
        w: wq,
        b: bq,
        acc_scale,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn affine_codes_zero_exactly_and_spans_the_range() {
        let a = Affine::of(Range { lo: -1.0, hi: 3.0 });
        assert!((a.scale - 4.0 / 255.0).abs() < 1e-12);
        assert_eq!(a.zp, -64);
        assert_eq!(Affine::of(Range { lo: 0.0, hi: 0.0 }).scale, 1.0);
        assert_eq!(Affine::of(Range { lo: 0.5, hi: 2.0 }).zp, -128);
    }

    #[test]
    fn multipliers_are_normalised_and_bounded() {
        for m in [1e-6, 0.001, 0.37, 0.5, 1.0, 3.9, 1000.0] {
            let (q, s) = multiplier(m).unwrap();
            assert!(q >= 1 << 30, "{m}");
            let back = f64::from(q) * 2f64.powi(i32::from(s) - 31);
            assert!((back / m - 1.0).abs() < 1e-9, "{m}");
        }
        assert!(multiplier(0.0).is_none());
        assert!(multiplier(1e-12).is_none());
        assert!(multiplier(1e12).is_none());
    }

    #[test]
    fn tanh_table_is_monotone_and_saturates() {
        let pre = Affine::of(Range { lo: -3.0, hi: 3.0 });
        let t = table(Activation::Tanh, pre);
        assert_eq!(t.len(), 256);
        let v: Vec<i8> = t.iter().map(|&b| b as i8).collect();
        assert!(v.windows(2).all(|w| w[0] <= w[1]));
        // The coded range ends near ±3, where 127 tanh(3) = 126.37: the ends round to ±126.
        assert_eq!((v[0], v[255]), (-126, 126));
        // The zero point's code is tanh(0) = 0.
        assert_eq!(v[(i32::from(pre.zp) + 128) as usize], 0);
        assert!(table(Activation::Relu, pre).is_empty());
    }

    #[test]
    fn weights_are_per_column_symmetric() {
        // 2 rows x 2 outputs; row scales 1 and 0.5.
        let q = weights(&[1.0, -0.5, 2.0, 0.25], &[0.5, 0.0], &[1.0, 0.5]);
        // column 0: |1|, |1| -> scale 1/127; column 1: |0.5|, |0.125| -> 0.5/127
        assert_eq!(
            q.w.iter().map(|&b| b as i8).collect::<Vec<_>>(),
            [127, -127, 127, 32]
        );
        assert!((q.acc_scale[0] - 1.0 / 127.0).abs() < 1e-12);
        assert_eq!(i32::from_le_bytes(q.b[..4].try_into().unwrap()), 64);
    }
}
