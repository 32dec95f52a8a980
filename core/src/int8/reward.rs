//! The int8 reward model: each option's discriminator and the gate in int8 (the window
//! quantised once, shared by all networks), their output logits dequantised to f32, then the
//! float path's softmax, reward form and combination ([`crate::reward::Combine::reward`]):
//! the reward's forms stay the core's exact f32 functions of the logits.

use super::linear::{QLinear, QOutput, dequantize};
use super::{QInput, Scratch, first};
use crate::discriminator::DiscShape;
use crate::error::{self, Error};
use crate::math;
use crate::reward::{RewardShape, RewardValue};

/// One quantised discriminator (or gate): conv 1, conv 2 and the dense hidden layer with
/// their output stages, then the output layer and its f32 scales.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QDisc<'a> {
    /// Conv 1, conv 2, dense 1.
    pub hidden: [(QLinear<'a>, QOutput<'a>); 3],
    /// The output layer and its f32 scale per output.
    pub out: (QLinear<'a>, &'a [u8]),
}

/// Scratch sizes `(int8, int32, f32)` of a reward evaluation.
pub const fn scratch_lens(s: &RewardShape) -> [usize; 3] {
    let d = &s.disc;
    let n = d.window;
    let i8s = n * d.obs_dim + n * d.filters[0] + n * d.filters[1] + d.hidden;
    let mut acc = d.filters[0];
    let widths = [d.filters[1], d.hidden, s.options];
    let mut i = 0;
    while i < 3 {
        if widths[i] > acc {
            acc = widths[i];
        }
        i += 1;
    }
    [i8s, acc, 3 * s.options]
}

impl QDisc<'_> {
    /// The network's `out.len()` logits for the quantised window `xq`; `i8s` holds the
    /// three hidden activations, `acc` the widest layer.
    fn forward(&self, d: &DiscShape, xq: &[i8], i8s: &mut [i8], acc: &mut [i32], out: &mut [f32]) {
        let [c1, c2] = d.convs();
        let [n1, n2, _, _] = d.scratch_parts();
        let (a1, rest) = i8s.split_at_mut(n1.min(i8s.len()));
        let (a2, h) = rest.split_at_mut(n2.min(rest.len()));
        let [(l1, o1), (l2, o2), (l3, o3)] = &self.hidden;
        conv_layer(&c1, l1, o1, xq, a1, acc);
        conv_layer(&c2, l2, o2, a1, a2, acc);
        let acc_h = first(acc, d.hidden);
        l3.dense(a2, acc_h);
        o3.apply(acc_h, h);
        let acc_o = first(acc, out.len());
        self.out.0.dense(h.get(..d.hidden).unwrap_or(&[]), acc_o);
        dequantize(acc_o, self.out.1, out);
    }
}

/// A convolution over all time steps into `y` (time-major).
fn conv_layer(
    conv: &crate::layers::Conv1d,
    l: &QLinear<'_>,
    o: &QOutput<'_>,
    x: &[i8],
    y: &mut [i8],
    acc: &mut [i32],
) {
    let acc = first(acc, conv.out_ch);
    for (t, yt) in y
        .chunks_exact_mut(conv.out_ch)
        .take(conv.length)
        .enumerate()
    {
        l.conv_step(conv, t, x, acc);
        o.apply(acc, yt);
    }
}

/// Evaluates a quantised reward model on one window of f32 observations (`[s_{t-n+1} ..
/// s_t]`, time-major): options `0..Ω` then the gate (when Ω > 1) come from `net(i)`.
/// The last `2 Ω` values of `s.f32s` hold the logits `z` and the gate `g` afterwards.
pub fn evaluate<'a>(
    shape: &RewardShape,
    input: &QInput<'_>,
    net: impl Fn(usize) -> QDisc<'a>,
    window: &[f32],
    s: Scratch<'_>,
) -> Result<RewardValue, Error> {
    let d = &shape.disc;
    error::expect_len(d.input_len(), window.len(), error::input_len)?;
    let [ni, na, nf] = scratch_lens(shape);
    error::check_scratch(ni, s.i8s.len())?;
    error::check_scratch(na, s.acc.len())?;
    error::check_scratch(nf, s.f32s.len())?;
    let omega = shape.options;
    let (xq, i8s) = s.i8s.split_at_mut(d.input_len().min(ni));
    input.quantize(window, xq);
    let (gl, zg) = s.f32s.split_at_mut(omega.min(nf));
    let (z, g) = zg.split_at_mut(omega.min(zg.len()));
    for (i, zi) in z.iter_mut().enumerate() {
        net(i).forward(d, xq, i8s, s.acc, core::slice::from_mut(zi));
    }
    let g = g.get_mut(..omega).unwrap_or(&mut []);
    if shape.has_gate() {
        net(omega).forward(d, xq, i8s, s.acc, gl);
        math::softmax(gl, g);
    } else if let Some(g0) = g.first_mut() {
        *g0 = 1.0;
    }
    Ok(RewardValue {
        reward: shape.combine.reward(shape.form, z, g),
        top_option: if shape.has_gate() { math::argmax(g) } else { 0 },
    })
}
