//! Dense and 1-D convolution layers over a flat parameter array.
//!
//! ## Weight layout (the trainer's gradients and `FORMAT.md` depend on it)
//! * [`Dense`] `input -> output`: the weight matrix **input-major**, `W[i][j]` at
//!   `i * output + j`, then the `output` biases. Input-major puts the values one input
//!   contributes to all outputs side by side, so the inner loop runs over outputs.
//! * [`Conv1d`] along the time axis, kernel [`KERNEL`] = 3, stride 1, "same" zero padding:
//!   `K[k][c][o]` at `(k * in_ch + c) * out_ch + o`, then the `out_ch` biases. Inputs and
//!   outputs are time-major: `x[t][c]` at `t * in_ch + c`.
//!
//! ## Summation order
//! * Dense: `y[j] = b[j] + x[0] W[0][j] + x[1] W[1][j] + ...`, left to right.
//! * Conv: `y[t][o] = b[o] + sum over k = 0, 1, 2 (tap at time t + k - 1), then over c`,
//!   left to right; taps that fall in the padding are skipped (they would add `0 * w`).
//!
//! Both are exactly the order of a naive double loop; the code only batches independent
//! outputs (see [`Params::gemv`]) so it vectorises.

use crate::params::Params;

/// Kernel width of every convolution (the paper's).
pub const KERNEL: usize = 3;

/// A fully connected layer `input -> output`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dense {
    /// Inputs.
    pub input: usize,
    /// Outputs.
    pub output: usize,
}

impl Dense {
    /// Parameters: `input * output` weights then `output` biases.
    pub const fn param_count(&self) -> usize {
        self.input * self.output + self.output
    }

    /// Offset of the biases within the layer's parameters.
    pub const fn bias_offset(&self) -> usize {
        self.input * self.output
    }

    /// `y = b + x W` for the layer whose parameters start at `offset` in `p`.
    /// `x` must have `input` values and `y` `output` values (the networks check this).
    #[inline]
    pub fn forward<P: Params + ?Sized>(&self, p: &P, offset: usize, x: &[f32], y: &mut [f32]) {
        let out = self.output;
        let Some(y) = y.get_mut(..out) else { return };
        let bias = offset.saturating_add(self.bias_offset());
        p.gemv_bias(offset, bias, x.get(..self.input).unwrap_or(x), y);
    }
}

/// A 1-D convolution along time: `length` steps, `in_ch -> out_ch` channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Conv1d {
    /// Time steps (the window length `n`).
    pub length: usize,
    /// Input channels.
    pub in_ch: usize,
    /// Output channels (filters).
    pub out_ch: usize,
}

impl Conv1d {
    /// Parameters: `KERNEL * in_ch * out_ch` weights then `out_ch` biases.
    pub const fn param_count(&self) -> usize {
        KERNEL * self.in_ch * self.out_ch + self.out_ch
    }

    /// Offset of the biases within the layer's parameters.
    pub const fn bias_offset(&self) -> usize {
        KERNEL * self.in_ch * self.out_ch
    }

    /// Input time step read by output step `t` through tap `k`, or `None` in the padding.
    #[inline]
    pub const fn tap(&self, t: usize, k: usize) -> Option<usize> {
        let src = t + k;
        if src == 0 || src > self.length {
            None
        } else {
            Some(src - 1)
        }
    }

    /// The convolution for the layer whose parameters start at `offset` in `p`.
    /// `x` holds `length * in_ch` values, `y` `length * out_ch` (the networks check this).
    ///
    /// For each output step the taps inside the input are consecutive, and so are both
    /// their kernel rows `K[k][c]` (row `k * in_ch + c`) and their inputs `x[t + k - 1][c]`
    /// (time-major): the step is one [`Params::gemv_bias`] over those rows, which adds them in
    /// exactly the documented order (`k`, then `c`, ascending).
    pub fn forward<P: Params + ?Sized>(&self, p: &P, offset: usize, x: &[f32], y: &mut [f32]) {
        let (ic, oc) = (self.in_ch, self.out_ch);
        if oc == 0 {
            return;
        }
        let bias = offset.saturating_add(self.bias_offset());
        for (t, yt) in y.chunks_exact_mut(oc).take(self.length).enumerate() {
            // Taps k_lo..k_hi are inside: k >= 1 - t and t + k <= length.
            let k_lo = if t == 0 { 1 } else { 0 };
            let k_hi = KERNEL.min(self.length.saturating_add(1).saturating_sub(t));
            let src = (t + k_lo).saturating_sub(1);
            let taps = k_hi.saturating_sub(k_lo);
            let xs = x
                .get(src.saturating_mul(ic)..(src + taps).saturating_mul(ic))
                .unwrap_or(&[]);
            let rows = offset.saturating_add(k_lo.saturating_mul(ic).saturating_mul(oc));
            p.gemv_bias(rows, bias, xs, yt);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::params::LeBytes;

    /// Values over a wide range of magnitudes and both signs, so that any change in the
    /// order of a sum changes its bits.
    fn wild(n: usize, seed: f32) -> [f32; 4096] {
        let mut v = [0.0f32; 4096];
        for (i, x) in v.iter_mut().enumerate().take(n) {
            let f = i as f32;
            *x = libm::sinf(f * 0.917 + seed) * libm::expf(3.0 * libm::cosf(f * 2.3 + seed));
        }
        v
    }

    fn bits(v: &[f32]) -> [u32; 160] {
        let mut b = [0u32; 160];
        for (o, x) in b.iter_mut().zip(v) {
            *o = x.to_bits();
        }
        b
    }

    #[test]
    fn dense_equals_the_naive_loop_bit_for_bit() {
        // Output counts on both sides of every kernel boundary (scalar < 8, passes of
        // 8..32 with and without an overlapping last pass), odd input counts.
        for &(input, output) in &[
            (1, 1),
            (3, 2),
            (5, 3),
            (7, 4),
            (9, 5),
            (2, 7),
            (11, 8),
            (4, 9),
            (13, 13),
            (6, 20),
            (17, 21),
            (20, 33),
            (23, 37),
            (31, 100),
            (5, 101),
            (19, 128),
            (3, 130),
            (25, 150),
        ] {
            let d = Dense { input, output };
            let p = wild(d.param_count() + 3, 0.3);
            let p = &p[..d.param_count() + 3];
            let x = wild(input, 1.7);
            let x = &x[..input];
            // Offset 3 into the parameters: a layer inside a larger network.
            let mut fast = [0.0f32; 160];
            d.forward(p, 3, x, &mut fast[..output]);
            let mut le_out = [0.0f32; 160];
            let mut bytes = [0u8; 4 * 4096];
            for (c, v) in bytes.chunks_exact_mut(4).zip(p) {
                c.copy_from_slice(&v.to_le_bytes());
            }
            let le = LeBytes::new(&bytes[..4 * p.len()]).unwrap();
            d.forward(&le, 3, x, &mut le_out[..output]);
            let mut slow = [0.0f32; 160];
            for (j, y) in slow.iter_mut().enumerate().take(output) {
                let mut s = p[3 + d.bias_offset() + j];
                for (i, &xi) in x.iter().enumerate() {
                    s += xi * p[3 + i * output + j];
                }
                *y = s;
            }
            assert_eq!(bits(&fast), bits(&slow), "{input} -> {output}");
            assert_eq!(bits(&le_out), bits(&slow), "{input} -> {output} (bytes)");
        }
    }

    #[test]
    fn conv_equals_the_naive_loop_bit_for_bit() {
        for &(length, in_ch, out_ch) in &[(1, 1, 1), (2, 3, 5), (4, 4, 5), (5, 5, 5), (7, 3, 9)] {
            let c = Conv1d {
                length,
                in_ch,
                out_ch,
            };
            let p = wild(c.param_count(), 0.9);
            let p = &p[..c.param_count()];
            let x = wild(length * in_ch, 2.1);
            let x = &x[..length * in_ch];
            let mut fast = [0.0f32; 160];
            c.forward(p, 0, x, &mut fast[..length * out_ch]);
            let mut slow = [0.0f32; 160];
            for t in 0..length {
                for o in 0..out_ch {
                    let mut s = p[c.bias_offset() + o];
                    for k in 0..KERNEL {
                        let Some(src) = c.tap(t, k) else { continue };
                        for ch in 0..in_ch {
                            s += x[src * in_ch + ch] * p[(k * in_ch + ch) * out_ch + o];
                        }
                    }
                    slow[t * out_ch + o] = s;
                }
            }
            assert_eq!(bits(&fast), bits(&slow), "{length} {in_ch} {out_ch}");
        }
    }

    #[test]
    fn dense_hand_values() {
        // 5 inputs -> 2 outputs exercises the 4-row block and the remainder.
        let d = Dense {
            input: 5,
            output: 2,
        };
        #[rustfmt::skip]
        let p = [
            1.0, 2.0,   // W[0]
            3.0, 4.0,   // W[1]
            -1.0, 0.5,  // W[2]
            0.0, 1.0,   // W[3]
            2.0, -2.0,  // W[4]
            0.5, -0.5,  // b
        ];
        assert_eq!(d.param_count(), p.len());
        let x = [1.0, 1.0, 2.0, 3.0, 0.5];
        let mut y = [0.0; 2];
        d.forward(&p[..], 0, &x, &mut y);
        // y0 = 0.5 + 1 + 3 - 2 + 0 + 1 = 3.5; y1 = -0.5 + 2 + 4 + 1 + 3 - 1 = 8.5
        assert_eq!(y, [3.5, 8.5]);
    }

    #[test]
    fn conv_hand_values_with_same_padding() {
        // length 3, 1 channel -> 1 filter, kernel [1, 10, 100], bias 0.5
        let c = Conv1d {
            length: 3,
            in_ch: 1,
            out_ch: 1,
        };
        let p = [1.0, 10.0, 100.0, 0.5];
        assert_eq!(c.param_count(), 4);
        let x = [1.0, 2.0, 3.0];
        let mut y = [0.0; 3];
        c.forward(&p[..], 0, &x, &mut y);
        // y[t] = 0.5 + 1*x[t-1] + 10*x[t] + 100*x[t+1]
        assert_eq!(
            y,
            [
                0.5 + 10.0 + 200.0,
                0.5 + 1.0 + 20.0 + 300.0,
                0.5 + 2.0 + 30.0
            ]
        );
    }

    #[test]
    fn conv_two_channels_layout() {
        // length 1: only the centre tap (k = 1) is inside; K[1][c][o] at (1*2 + c)*2 + o.
        let c = Conv1d {
            length: 1,
            in_ch: 2,
            out_ch: 2,
        };
        let mut p = [0.0f32; 14];
        p[(2) * 2] = 1.0; // K[1][0][0]
        p[(2) * 2 + 1] = 2.0; // K[1][0][1]
        p[(3) * 2] = 3.0; // K[1][1][0]
        p[(3) * 2 + 1] = 4.0; // K[1][1][1]
        p[12] = 0.25;
        p[13] = -0.25;
        // Taps k = 0 and 2 are padding; fill them with garbage that must be ignored.
        for v in &mut p[..4] {
            *v = 1e9;
        }
        for v in &mut p[8..12] {
            *v = 1e9;
        }
        let mut y = [0.0; 2];
        c.forward(&p[..], 0, &[1.0, 2.0], &mut y);
        assert_eq!(y, [0.25 + 1.0 + 6.0, -0.25 + 2.0 + 8.0]);
    }
}
