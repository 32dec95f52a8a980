//! Quantised dense and convolution layers: int8 weights and inputs, int32 biases and
//! accumulators, then either an int8 output (requantised, with the activation) or f32
//! values (dequantised, the network's last layer).
//!
//! Tensors are little-endian bytes read in place (flash on firmware): int8 as one byte
//! each, int32 and f32 as four. Weight layouts are the float layers' ([`crate::layers`]):
//! dense `W[i][j]` at `i * out + j`, conv `K[k][c][o]` at `(k * in + c) * out + o`.
//!
//! Accumulation: `acc[j] = bias[j] + sum_i (x[i] - in_zp[c(i)]) * w[i][j]` in wrapping
//! int32 arithmetic (exact: the model's sizes keep it far from overflow, and wrapping
//! makes even a hostile file well defined). Integer sums are exact in any order.

use super::requant::requantize_i8;
use crate::layers::Conv1d;
use crate::math::Activation;

/// Byte `i` of `b` as an int8 (0 out of range).
#[inline(always)]
pub fn i8_at(b: &[u8], i: usize) -> i8 {
    b.get(i).map_or(0, |&v| v as i8)
}

/// Little-endian 4-byte value `i` of `b` (0 out of range).
#[inline(always)]
pub fn u32_at(b: &[u8], i: usize) -> u32 {
    match b.get(4 * i..4 * i + 4) {
        Some([a, c, d, e]) => u32::from_le_bytes([*a, *c, *d, *e]),
        _ => 0,
    }
}

/// The weights, zero points and biases of one layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QLinear<'a> {
    /// Input zero points (int8): one per input of a dense layer, one per input channel of
    /// a convolution.
    pub in_zp: &'a [u8],
    /// Weights (int8), the float layer's layout.
    pub weights: &'a [u8],
    /// Biases (int32 LE), one per output, in the accumulator's scale.
    pub bias: &'a [u8],
}

impl QLinear<'_> {
    fn init(&self, acc: &mut [i32]) {
        for (j, a) in acc.iter_mut().enumerate() {
            *a = u32_at(self.bias, j) as i32;
        }
    }

    /// Adds rows `row0..row0 + x.len()` of the weights times `x - zp` to `acc` (`zp` holds
    /// the zero point of each value of `x`). Outputs go in blocks of 10, then at most one
    /// each of 8, 5 and 4 (the conv layers' 5 filters in one pass), then 1, each block's
    /// sums kept in registers over all rows (integer sums: any order gives the same bits).
    #[inline(always)]
    fn rows(&self, row0: usize, x: &[i8], zp: &[u8], acc: &mut [i32]) {
        let n = acc.len();
        let Some(w) = self.weights.get(row0 * n..(row0 + x.len()) * n) else {
            return;
        };
        let mut j0 = 0;
        while j0 + 10 <= n {
            block::<10>(w, n, j0, x, zp, acc);
            j0 += 10;
        }
        if j0 + 8 <= n {
            block::<8>(w, n, j0, x, zp, acc);
            j0 += 8;
        }
        if j0 + 5 <= n {
            block::<5>(w, n, j0, x, zp, acc);
            j0 += 5;
        }
        if j0 + 4 <= n {
            block::<4>(w, n, j0, x, zp, acc);
            j0 += 4;
        }
        while j0 < n {
            block::<1>(w, n, j0, x, zp, acc);
            j0 += 1;
        }
    }

    /// Dense layer: `acc = bias + (x - in_zp) W` (`acc.len()` outputs; `in_zp` holds one
    /// zero point per input).
    pub fn dense(&self, x: &[i8], acc: &mut [i32]) {
        self.init(acc);
        self.rows(0, x, self.in_zp, acc);
    }

    /// Convolution step `t` of `conv` (its `out_ch` outputs in `acc`): the taps inside the
    /// input, `k` then `c` ascending, as the float [`Conv1d`].
    pub fn conv_step(&self, conv: &Conv1d, t: usize, x: &[i8], acc: &mut [i32]) {
        self.init(acc);
        let ic = conv.in_ch;
        for k in 0..crate::layers::KERNEL {
            if let Some(src) = conv.tap(t, k) {
                if let Some(xs) = x.get(src * ic..(src + 1) * ic) {
                    self.rows(k * ic, xs, self.in_zp, acc);
                }
            }
        }
    }
}

/// Outputs `j0..j0 + W` of `acc += (x - zp) w` over all rows of `w` (`n` values each).
#[inline(always)]
fn block<const W: usize>(w: &[u8], n: usize, j0: usize, x: &[i8], zp: &[u8], acc: &mut [i32]) {
    let Some(Ok(a)) = acc.get_mut(j0..j0 + W).map(<&mut [i32; W]>::try_from) else {
        return;
    };
    let mut s = *a;
    for ((row, &xi), &z) in w.chunks_exact(n).zip(x).zip(zp) {
        let v = i32::from(xi) - i32::from(z as i8);
        if let Some(r) = row.get(j0..j0 + W) {
            for j in 0..W {
                s[j] = s[j].wrapping_add(v.wrapping_mul(i32::from(r[j] as i8)));
            }
        }
    }
    *a = s;
}

/// A hidden layer's output stage: requantise each accumulator with its multiplier and
/// shift, add the zero point, clamp (at the zero point for ReLU), then look up the
/// activation table for tanh and sigmoid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QOutput<'a> {
    /// Multiplier per output (int32 LE, `1..=i32::MAX`).
    pub mult: &'a [u8],
    /// Shift per output (int8, `-31..=30`).
    pub shift: &'a [u8],
    /// Zero point of the requantised pre-activation.
    pub zp: i8,
    /// The activation: identity and ReLU use no table; tanh and sigmoid map the
    /// pre-activation `q` to `table[q + 128]`.
    pub activation: Activation,
    /// 256 int8 entries for tanh and sigmoid, empty otherwise.
    pub table: &'a [u8],
}

impl QOutput<'_> {
    /// `out[j]` from `acc[j]`.
    pub fn apply(&self, acc: &[i32], out: &mut [i8]) {
        let floor = match self.activation {
            Activation::Relu => self.zp,
            _ => -128,
        };
        let table = match self.activation {
            Activation::Tanh | Activation::Sigmoid => <&[u8; 256]>::try_from(self.table).ok(),
            _ => None,
        };
        let per_out = out.iter_mut().zip(acc).zip(self.mult.chunks_exact(4));
        for (((o, &a), m), &sh) in per_out.zip(self.shift) {
            let m = i32::from_le_bytes([m[0], m[1], m[2], m[3]]);
            let q = requantize_i8(a, m, sh as i8, self.zp, floor);
            // `q + 128` as an index: the byte of `q` with its sign bit flipped.
            *o = table.map_or(q, |t| t[usize::from(q as u8 ^ 0x80)] as i8);
        }
    }
}

/// The last layer's output stage: `y[j] = (acc[j] as f32) * scale[j]` (the int32 rounded
/// to the nearest f32, then one IEEE f32 multiply).
pub fn dequantize(acc: &[i32], scale: &[u8], out: &mut [f32]) {
    for (j, (o, &a)) in out.iter_mut().zip(acc).enumerate() {
        *o = a as f32 * f32::from_bits(u32_at(scale, j));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dense_hand_values() {
        // 2 inputs -> 2 outputs, input zero points 1 and -2.
        let w = [2u8, (-1i8) as u8, 3, 4];
        let mut bias = [0u8; 8];
        bias[..4].copy_from_slice(&10i32.to_le_bytes());
        bias[4..].copy_from_slice(&(-5i32).to_le_bytes());
        let l = QLinear {
            in_zp: &[1, (-2i8) as u8],
            weights: &w,
            bias: &bias,
        };
        let mut acc = [0i32; 2];
        l.dense(&[4, 0], &mut acc);
        // x - zp = [3, 2]: acc0 = 10 + 3*2 + 2*3 = 22; acc1 = -5 - 3 + 8 = 0
        assert_eq!(acc, [22, 0]);
    }

    #[test]
    fn blocked_dense_equals_the_naive_loop() {
        let mut w = [0u8; 7 * 27];
        for (i, v) in w.iter_mut().enumerate() {
            *v = (i as u32).wrapping_mul(2_654_435_761).to_le_bytes()[3];
        }
        let x = [127i8, -128, 5, -7, 0, 99, -1];
        let zp = [3u8, 250, 0, 1, 128, 7, 127];
        for n in [1, 3, 4, 5, 8, 9, 10, 11, 13, 14, 15, 18, 20, 23, 24, 27] {
            let w = &w[..7 * n];
            let mut bias = [0u8; 4 * 27];
            bias[..4].copy_from_slice(&(-1000i32).to_le_bytes());
            let l = QLinear {
                in_zp: &zp,
                weights: w,
                bias: &bias[..4 * n],
            };
            let mut acc = [0i32; 27];
            l.dense(&x, &mut acc[..n]);
            for j in 0..n {
                let mut want = if j == 0 { -1000 } else { 0 };
                for i in 0..7 {
                    want +=
                        (i32::from(x[i]) - i32::from(zp[i] as i8)) * i32::from(w[i * n + j] as i8);
                }
                assert_eq!(acc[j], want, "{n} outputs, output {j}");
            }
        }
    }

    #[test]
    fn conv_skips_the_padding() {
        // length 2, 1 channel -> 1 filter, kernel [1, 10, 100], bias 0, zp 0.
        let c = Conv1d {
            length: 2,
            in_ch: 1,
            out_ch: 1,
        };
        let l = QLinear {
            in_zp: &[0],
            weights: &[1, 10, 100],
            bias: &[0; 4],
        };
        let x = [1i8, 2];
        let mut acc = [0i32; 1];
        l.conv_step(&c, 0, &x, &mut acc);
        assert_eq!(acc, [10 + 200]);
        l.conv_step(&c, 1, &x, &mut acc);
        assert_eq!(acc, [1 + 20]);
    }

    #[test]
    fn output_stage_relu_table_and_dequantisation() {
        let mut mult = [0u8; 8];
        mult[..4].copy_from_slice(&(1i32 << 30).to_le_bytes()); // x 1/2
        mult[4..].copy_from_slice(&(1i32 << 30).to_le_bytes());
        let mut table = [0u8; 256];
        for (i, t) in table.iter_mut().enumerate() {
            *t = ((i as i32 - 128) / 2) as i8 as u8;
        }
        let mut s = QOutput {
            mult: &mult,
            shift: &[0, 0],
            zp: 3,
            activation: Activation::Relu,
            table: &[],
        };
        let mut out = [0i8; 2];
        s.apply(&[10, -20], &mut out);
        assert_eq!(out, [8, 3]);
        s.activation = Activation::Tanh;
        s.table = &table;
        s.apply(&[10, -20], &mut out);
        // q = [8, -7] -> table: [4, -3]
        assert_eq!(out, [4, -3]);
        let mut y = [0.0f32; 2];
        let mut scale = [0u8; 8];
        scale[..4].copy_from_slice(&0.5f32.to_le_bytes());
        scale[4..].copy_from_slice(&(-2.0f32).to_le_bytes());
        dequantize(&[3, 7], &scale, &mut y);
        assert_eq!(y, [1.5, -14.0]);
    }
}
