//! The int8 policy: `obs -> quantise -> dense (int8) -> act -> dense -> act -> dense ->
//! dequantised f32 logits`. The greedy action is the first largest logit; a sampled action
//! is the float path's: the core's f32 softmax of the logits, then [`crate::policy::sample`].

use super::linear::{QLinear, QOutput, dequantize};
use super::{QInput, Scratch, first};
use crate::error::{self, Error};
use crate::math;
use crate::policy::PolicyShape;

/// A quantised policy: its shape and its tensors (checked by the loader against it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QPolicy<'a> {
    /// Sizes and hidden activation.
    pub shape: PolicyShape,
    /// The observation quantiser.
    pub input: QInput<'a>,
    /// The two hidden layers: weights and output stage.
    pub hidden: [(QLinear<'a>, QOutput<'a>); 2],
    /// The logits layer and its f32 scale per action (int32 LE accumulators times it).
    pub out: (QLinear<'a>, &'a [u8]),
}

/// Scratch sizes `(int8, int32, f32)` of a policy evaluation.
pub const fn scratch_lens(s: &PolicyShape) -> [usize; 3] {
    let [h0, h1] = s.hidden;
    let a = s.n_actions;
    let m = if h0 > h1 { h0 } else { h1 };
    [s.obs_dim + h0 + h1, if m > a { m } else { a }, 2 * a]
}

impl QPolicy<'_> {
    /// The logits for `obs` (the first `n_actions` values of `s.f32s`, also returned).
    pub fn logits<'s>(&self, obs: &[f32], s: Scratch<'s>) -> Result<&'s mut [f32], Error> {
        let sh = &self.shape;
        error::expect_len(sh.obs_dim, obs.len(), error::input_len)?;
        let [ni, na, nf] = scratch_lens(sh);
        error::check_scratch(ni, s.i8s.len())?;
        error::check_scratch(na, s.acc.len())?;
        error::check_scratch(nf, s.f32s.len())?;
        let [h0, h1] = sh.hidden;
        // The lengths were checked: the splits and slices below cannot fail.
        let (xq, rest) = s.i8s.split_at_mut(sh.obs_dim.min(ni));
        let (a1, a2) = rest.split_at_mut(h0.min(rest.len()));
        self.input.quantize(obs, xq);
        let [(l1, o1), (l2, o2)] = &self.hidden;
        l1.dense(xq, first(s.acc, h0));
        o1.apply(first(s.acc, h0), a1);
        l2.dense(a1, first(s.acc, h1));
        o2.apply(first(s.acc, h1), a2);
        let a = sh.n_actions;
        let acc = s.acc.get_mut(..a).unwrap_or(&mut []);
        self.out.0.dense(a2.get(..h1).unwrap_or(&[]), acc);
        let logits = s.f32s.get_mut(..a).unwrap_or(&mut []);
        dequantize(acc, self.out.1, logits);
        Ok(logits)
    }

    /// The greedy action: the first index of the largest logit.
    pub fn greedy(&self, obs: &[f32], s: Scratch<'_>) -> Result<usize, Error> {
        Ok(math::argmax(self.logits(obs, s)?))
    }

    /// The action probabilities (the core's f32 softmax of the logits), in `s.f32s` after
    /// the logits.
    pub fn probs<'s>(&self, obs: &[f32], s: Scratch<'s>) -> Result<&'s [f32], Error> {
        let a = self.shape.n_actions;
        let Scratch { i8s, acc, f32s } = s;
        self.logits(
            obs,
            Scratch {
                i8s,
                acc,
                f32s: &mut *f32s,
            },
        )?;
        let (logits, probs) = f32s.split_at_mut(a.min(f32s.len()));
        let logits = &logits[..];
        math::softmax(logits, probs);
        Ok(probs.get(..a).unwrap_or(&[]))
    }
}
