//! Policy options: Ω categorical policy heads, the one acting chosen by a reward's gate
//! (OptionGAN's joint reward-policy options; design in `docs/policy-options.md`).
//!
//! At a state `s_t` the gate of an OptionGan reward ([`RewardShape`] with a gate and
//! [`Combine::Top1`]) scores the window ending at `s_t`; the head is
//! `k* = argmax softmax(gate)` (the first on ties, as the reward's own `top_option`), and the
//! action probabilities are head `k*`'s.
//!
//! Parameters, by [`Layout`]:
//! * [`Layout::Separate`]: `[head 0 | head 1 | ...]`, each a whole [`PolicyShape`] network.
//! * [`Layout::Shared`]: `[layer 1 | layer 2 | layer 3 of head 0 | layer 3 of head 1 | ...]`.
//!
//! Head `k`'s forward pass is [`PolicyShape::forward_unchecked`] on a view of the
//! parameters ([`OptionsShape::head_params`]), so it is the plain policy's, bit for bit.
//! Scratch (length [`OptionsShape::scratch_len`]): the gate's pass and then the head's
//! reuse one buffer; after [`OptionsShape::forward`] it starts with the head's
//! [`PolicyShape`] scratch.

use crate::error::{self, Error};
use crate::math;
use crate::params::Params;
use crate::policy::PolicyShape;
use crate::reward::{Combine, OffsetParams, RewardShape};

/// How the heads share parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Layout {
    /// Ω whole policy networks.
    Separate,
    /// One trunk (the two hidden layers) and Ω output layers.
    Shared,
}

impl Layout {
    /// Stable numeric tag (for the model file).
    pub const fn tag(self) -> u8 {
        match self {
            Layout::Separate => 0,
            Layout::Shared => 1,
        }
    }

    /// Inverse of [`Layout::tag`].
    pub const fn from_tag(tag: u8) -> Option<Self> {
        match tag {
            0 => Some(Layout::Separate),
            1 => Some(Layout::Shared),
            _ => None,
        }
    }
}

/// Sizes of an options policy: the heads' network, how many, how they share.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct OptionsShape {
    /// Every head's network (for `Shared`, its layers 1 and 2 are the trunk).
    pub head: PolicyShape,
    /// Number of heads Ω (the reward's options).
    pub heads: usize,
    /// Parameter sharing.
    pub layout: Layout,
}

/// A view of an options policy's parameters as head `k`'s plain [`PolicyShape`]
/// parameters ([`OptionsShape::param_index`]).
#[derive(Debug, Clone, Copy)]
pub struct HeadParams<'a, P: ?Sized> {
    p: &'a P,
    shape: OptionsShape,
    k: usize,
}

impl<P: Params + ?Sized> HeadParams<'_, P> {
    fn at(&self, i: usize) -> usize {
        self.shape.param_index(self.k, i)
    }
}

impl<P: Params + ?Sized> Params for HeadParams<'_, P> {
    fn len(&self) -> usize {
        self.shape.head.param_count()
    }
    fn get(&self, i: usize) -> f32 {
        self.p.get(self.at(i))
    }
    fn copy_to(&self, offset: usize, out: &mut [f32]) {
        self.p.copy_to(self.at(offset), out)
    }
    fn axpy(&self, offset: usize, x: f32, acc: &mut [f32]) {
        self.p.axpy(self.at(offset), x, acc)
    }
    fn gemv(&self, offset: usize, x: &[f32], acc: &mut [f32]) {
        self.p.gemv(self.at(offset), x, acc)
    }
    fn gemv_bias(&self, offset: usize, bias: usize, x: &[f32], out: &mut [f32]) {
        self.p.gemv_bias(self.at(offset), self.at(bias), x, out)
    }
}

impl OptionsShape {
    /// Checks every size (Ω in `2..=MAX_DIM`, the head's sizes, the total count).
    pub fn validate(&self) -> Result<(), Error> {
        self.head.validate()?;
        error::check_dim(self.heads, "policy heads")?;
        if self.heads < 2 {
            return Err(Error::BadShape("policy options need at least two heads"));
        }
        let total = (self.heads as u64) * (self.head.param_count() as u64);
        if total > error::MAX_PARAMS {
            return Err(Error::BadShape("options policy has too many parameters"));
        }
        Ok(())
    }

    /// Parameters of the shared trunk (0 for [`Layout::Separate`]).
    pub const fn trunk_len(&self) -> usize {
        match self.layout {
            Layout::Separate => 0,
            Layout::Shared => self.head.layer_offsets()[2],
        }
    }

    /// Parameters each head has of its own.
    pub const fn own_len(&self) -> usize {
        self.head.param_count() - self.trunk_len()
    }

    /// Total parameters (valid after [`OptionsShape::validate`]).
    pub const fn param_count(&self) -> usize {
        self.trunk_len() + self.heads * self.own_len()
    }

    /// Offset of head `k`'s own parameters.
    pub const fn own_offset(&self, k: usize) -> usize {
        self.trunk_len() + k * self.own_len()
    }

    /// Where head `k`'s plain-policy parameter `i` is in the options policy's: the trunk's
    /// in place, the rest moved to head `k`'s own block (for [`Layout::Separate`] the
    /// trunk is empty, so the whole network moves).
    pub const fn param_index(&self, k: usize, i: usize) -> usize {
        if i >= self.trunk_len() {
            i.saturating_add(k.saturating_mul(self.own_len()))
        } else {
            i
        }
    }

    /// Head `k`'s parameters as a plain policy's (`head.param_count()` values).
    pub fn head_params<'a, P: Params + ?Sized>(&self, p: &'a P, k: usize) -> HeadParams<'a, P> {
        HeadParams { p, shape: *self, k }
    }

    /// Scratch values one [`OptionsShape::forward`] with `reward`'s gate needs.
    pub const fn scratch_len(&self, reward: &RewardShape) -> usize {
        let g = reward.gate().scratch_len() + reward.options;
        let h = self.head.scratch_len();
        if g > h { g } else { h }
    }

    /// Checks that `reward` can select this policy's heads: an OptionGan reward (a gate,
    /// top-1 combination) with one option per head, over states of the heads' size.
    pub fn check_reward(&self, reward: &RewardShape) -> Result<(), Error> {
        self.validate()?;
        reward.validate()?;
        if !reward.has_gate() || reward.combine != Combine::Top1 {
            return Err(Error::BadShape(
                "policy options need a gated top-1 (OptionGan) reward",
            ));
        }
        if reward.options != self.heads {
            return Err(Error::BadShape(
                "policy heads must equal the reward's options",
            ));
        }
        if reward.disc.obs_dim != self.head.obs_dim {
            return Err(Error::BadShape(
                "the reward's states and the policy's observations differ in size",
            ));
        }
        Ok(())
    }

    /// The head `k*` the gate of `reward` (parameters `rp`) picks for `window`
    /// (`[s_{t-n+1} .. s_t]`, time-major): `argmax softmax(gate)`, the first on ties.
    pub fn select<R: Params + ?Sized>(
        &self,
        reward: (&RewardShape, &R),
        window: &[f32],
        scratch: &mut [f32],
    ) -> Result<usize, Error> {
        let (shape, rp) = reward;
        self.check_reward(shape)?;
        error::expect_len(shape.param_count(), rp.len(), error::param_len)?;
        error::expect_len(shape.disc.input_len(), window.len(), error::input_len)?;
        error::check_scratch(self.scratch_len(shape), scratch.len())?;
        Ok(self.select_unchecked(shape, rp, window, scratch))
    }

    /// [`OptionsShape::select`] once sizes are checked (nothing can panic).
    fn select_unchecked<R: Params + ?Sized>(
        &self,
        shape: &RewardShape,
        rp: &R,
        window: &[f32],
        scratch: &mut [f32],
    ) -> usize {
        let gate = shape.gate();
        let omega = shape.options;
        let split = gate.scratch_len().min(scratch.len());
        let (net, g) = scratch.split_at_mut(split);
        gate.forward_unchecked(&OffsetParams(rp, shape.gate_offset()), window, net);
        let start = gate.scratch_len() - omega;
        let g = g.get_mut(..omega).unwrap_or(&mut []);
        if let Some(logits) = net.get(start..start + omega) {
            math::softmax(logits, g);
        }
        math::argmax(g)
    }

    /// Gate then head: the head `k*` for `window` (see [`OptionsShape::select`]) and its
    /// action probabilities for `obs` (a slice of `scratch`, which then holds the head's
    /// [`PolicyShape`] scratch).
    pub fn forward<'s, P: Params + ?Sized, R: Params + ?Sized>(
        &self,
        p: &P,
        reward: (&RewardShape, &R),
        (window, obs): (&[f32], &[f32]),
        scratch: &'s mut [f32],
    ) -> Result<(usize, &'s [f32]), Error> {
        self.validate()?;
        error::expect_len(self.param_count(), p.len(), error::param_len)?;
        error::expect_len(self.head.obs_dim, obs.len(), error::input_len)?;
        let k = self.select(reward, window, scratch)?;
        let head = self.head_params(p, k);
        self.head.forward_unchecked(&head, obs, scratch);
        let (a, start) = (
            self.head.n_actions,
            self.head.scratch_len() - self.head.n_actions,
        );
        let probs = scratch.get(start..start + a).ok_or(Error::ScratchLen {
            expected: self.head.scratch_len(),
            got: 0,
        })?;
        Ok((k, probs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discriminator::DiscShape;
    use crate::math::Activation;
    use crate::reward::RewardForm;

    fn head() -> PolicyShape {
        PolicyShape {
            obs_dim: 2,
            hidden: [3, 4],
            n_actions: 3,
            activation: Activation::Tanh,
        }
    }

    fn reward(options: usize) -> RewardShape {
        RewardShape {
            disc: DiscShape {
                window: 3,
                obs_dim: 2,
                filters: [2, 2],
                conv_activation: Activation::Identity,
                hidden: 4,
                outputs: 1,
            },
            options,
            combine: Combine::Top1,
            form: RewardForm::D,
        }
    }

    fn values(n: usize, a: f32) -> [f32; 1024] {
        let mut p = [0.0f32; 1024];
        for (i, v) in p.iter_mut().enumerate().take(n) {
            *v = libm::sinf(i as f32 * a + 0.2) * 0.8;
        }
        p
    }

    #[test]
    fn the_gate_picks_the_rewards_top_option_and_its_heads_probabilities() {
        let r = reward(3);
        let rp = values(r.param_count(), 0.37);
        let rp = &rp[..r.param_count()];
        for layout in [Layout::Separate, Layout::Shared] {
            let s = OptionsShape {
                head: head(),
                heads: 3,
                layout,
            };
            s.validate().unwrap();
            let pp = values(s.param_count(), 0.91);
            let pp = &pp[..s.param_count()];
            let mut seen = [false; 3];
            for t in 0..40 {
                let window: [f32; 6] = core::array::from_fn(|i| libm::sinf((t * 6 + i) as f32));
                let obs = &window[4..];
                let mut scratch = [f32::NAN; 64];
                let (k, probs) = s
                    .forward(pp, (&r, rp), (&window, obs), &mut scratch)
                    .unwrap();
                let probs: [f32; 3] = probs.try_into().unwrap();
                let mut rs = [0.0f32; 64];
                assert_eq!(k, r.forward(rp, &window, &mut rs).unwrap().top_option);
                // Head k alone, laid out as a plain policy, gives the same bits.
                let mut plain = [0.0f32; 64];
                let n = s.head.param_count();
                for (i, v) in plain.iter_mut().enumerate().take(n) {
                    *v = s.head_params(pp, k).get(i);
                }
                let mut hs = [0.0f32; 16];
                let want = s.head.forward(&plain[..n], obs, &mut hs).unwrap();
                let want: [f32; 3] = want.try_into().unwrap();
                assert_eq!(want.map(f32::to_bits), probs.map(f32::to_bits));
                seen[k] = true;
            }
            assert!(seen.iter().filter(|&&v| v).count() >= 2, "{seen:?}");
        }
    }

    #[test]
    fn shared_heads_share_the_trunk_and_separate_ones_do_not() {
        let h = head();
        let sh = OptionsShape {
            head: h,
            heads: 4,
            layout: Layout::Shared,
        };
        let se = OptionsShape {
            layout: Layout::Separate,
            ..sh
        };
        let [_, _, l3] = h.layers();
        assert_eq!(sh.trunk_len(), h.param_count() - l3.param_count());
        assert_eq!(sh.param_count(), sh.trunk_len() + 4 * l3.param_count());
        assert_eq!(se.param_count(), 4 * h.param_count());
        let p: [f32; 256] = core::array::from_fn(|i| i as f32);
        // Shared head 2: trunk values as they are, layer 3 from head 2's block.
        let v = sh.head_params(&p[..sh.param_count()], 2);
        assert_eq!(v.get(0), 0.0);
        assert_eq!(v.get(sh.trunk_len() - 1), (sh.trunk_len() - 1) as f32);
        assert_eq!(v.get(sh.trunk_len()), sh.own_offset(2) as f32);
        let v = se.head_params(&p[..se.param_count()], 3);
        assert_eq!(v.get(0), (3 * h.param_count()) as f32);
    }

    #[test]
    fn ties_go_to_the_lowest_head() {
        // An all-zero gate gives equal probabilities: head 0.
        let r = reward(3);
        let rp = [0.0f32; 1024];
        let s = OptionsShape {
            head: head(),
            heads: 3,
            layout: Layout::Shared,
        };
        let mut scratch = [0.0f32; 64];
        let w = [0.3f32; 6];
        assert_eq!(
            s.select((&r, &rp[..r.param_count()]), &w, &mut scratch),
            Ok(0)
        );
        // Gate output bias 2 == bias 1 > bias 0: the lower of the tied ones.
        let mut rp = rp;
        let out_bias = r.gate_offset() + r.gate().param_count() - 3;
        rp[out_bias + 1] = 1.0;
        rp[out_bias + 2] = 1.0;
        assert_eq!(
            s.select((&r, &rp[..r.param_count()]), &w, &mut scratch),
            Ok(1)
        );
    }

    #[test]
    fn bad_shapes_and_lengths_are_errors_not_panics() {
        let r = reward(3);
        let rp = [0.0f32; 1024];
        let rp = &rp[..r.param_count()];
        let s = OptionsShape {
            head: head(),
            heads: 3,
            layout: Layout::Separate,
        };
        let pp = [0.0f32; 1024];
        let pp = &pp[..s.param_count()];
        let mut sc = [0.0f32; 64];
        let (w, o) = ([0.0f32; 6], [0.0f32; 2]);
        assert!(s.forward(pp, (&r, rp), (&w, &o), &mut sc).is_ok());
        let err = |e: Result<(usize, &[f32]), Error>| e.map(|(k, _)| k);
        assert!(matches!(
            err(s.forward(&pp[1..], (&r, rp), (&w, &o), &mut sc)),
            Err(Error::ParamLen { .. })
        ));
        assert!(matches!(
            err(s.forward(pp, (&r, &rp[1..]), (&w, &o), &mut sc)),
            Err(Error::ParamLen { .. })
        ));
        assert!(matches!(
            err(s.forward(pp, (&r, rp), (&w[1..], &o), &mut sc)),
            Err(Error::InputLen { .. })
        ));
        assert!(matches!(
            err(s.forward(pp, (&r, rp), (&w, &o[1..]), &mut sc)),
            Err(Error::InputLen { .. })
        ));
        let short = s.scratch_len(&r) - 1;
        assert!(matches!(
            err(s.forward(pp, (&r, rp), (&w, &o), &mut sc[..short])),
            Err(Error::ScratchLen { .. })
        ));
        // A reward of another kind or size is refused.
        for bad in [
            RewardShape {
                combine: Combine::Mixture,
                ..r
            },
            reward(2),
            RewardShape::single(r.disc, RewardForm::D),
        ] {
            assert!(s.check_reward(&bad).is_err(), "{bad:?}");
        }
        let one = OptionsShape { heads: 1, ..s };
        assert!(one.validate().is_err());
        let huge = OptionsShape {
            heads: 4096,
            head: PolicyShape {
                hidden: [4096, 4096],
                ..head()
            },
            ..s
        };
        assert!(huge.validate().is_err());
        for l in [Layout::Separate, Layout::Shared] {
            assert_eq!(Layout::from_tag(l.tag()), Some(l));
        }
        assert_eq!(Layout::from_tag(7), None);
    }
}
