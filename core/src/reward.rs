//! Reward models: one discriminator (GAIRL) or several reward options and a gate
//! (MixGan, OptionGan), and the reward forms computed from a discriminator logit.
//!
//! A discriminator's logit `z` gives `D = sigmoid(z)`, the probability that a window came
//! from the expert. The policy's reward is one of the [`RewardForm`]s of `D`, computed from
//! `z` directly so that no form overflows or loses precision near 0 or 1.
//!
//! With `Ω > 1` options the gate's softmax `g` (over its `Ω` logits) decides how the
//! options' rewards `r_i = form(z_i)` combine ([`Combine`]).
//!
//! Parameters, in order: option 0, option 1, ..., option Ω-1 (each a [`DiscShape`] with one
//! output), then the gate (the same shape with Ω outputs) when Ω > 1.
//! Scratch layout (length [`RewardShape::scratch_len`]): `[discriminator scratch (reused
//! for each network) | option logits z (Ω) | gate probabilities g (Ω)]`.

use crate::discriminator::DiscShape;
use crate::error::{self, Error};
use crate::math::{self, log_sigmoid, sigmoid, softplus};
use crate::params::Params;

/// Which function of the discriminator output `D = sigmoid(z)` is the reward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum RewardForm {
    /// `D` in (0, 1): a survival bonus; the authors' choice, right for CartPole.
    D,
    /// `D - 1` in (-1, 0): a cost per step, so ending early pays (MountainCar).
    DMinusOne,
    /// `log D` in (-inf, 0): GAIL's cost form.
    LogD,
    /// `-log(1 - D)` in (0, inf): GAIL's reward form.
    NegLogOneMinusD,
}

impl RewardForm {
    /// The reward for logit `z`, computed stably.
    #[inline]
    pub fn of_logit(self, z: f32) -> f32 {
        match self {
            RewardForm::D => sigmoid(z),
            // sigmoid(z) - 1 = -sigmoid(-z), without cancellation near 1.
            RewardForm::DMinusOne => -sigmoid(-z),
            RewardForm::LogD => log_sigmoid(z),
            // -log(1 - sigmoid(z)) = softplus(z)
            RewardForm::NegLogOneMinusD => softplus(z),
        }
    }

    /// `d reward / d z`, for the trainer and for tests.
    #[inline]
    pub fn derivative(self, z: f32) -> f32 {
        match self {
            RewardForm::D | RewardForm::DMinusOne => {
                let s = sigmoid(z);
                s * (1.0 - s)
            }
            RewardForm::LogD => sigmoid(-z),
            RewardForm::NegLogOneMinusD => sigmoid(z),
        }
    }

    /// Stable numeric tag used by the model file.
    pub const fn tag(self) -> u8 {
        match self {
            RewardForm::D => 0,
            RewardForm::DMinusOne => 1,
            RewardForm::LogD => 2,
            RewardForm::NegLogOneMinusD => 3,
        }
    }

    /// Inverse of [`RewardForm::tag`].
    pub const fn from_tag(tag: u8) -> Option<Self> {
        match tag {
            0 => Some(RewardForm::D),
            1 => Some(RewardForm::DMinusOne),
            2 => Some(RewardForm::LogD),
            3 => Some(RewardForm::NegLogOneMinusD),
            _ => None,
        }
    }
}

/// How option rewards combine into one reward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Combine {
    /// One discriminator, no gate (GAIRL): `r = form(z_0)`.
    Single,
    /// MixGan: the gate-weighted mixture of option rewards, `r = sum_i g_i form(z_i)`,
    /// summed in option order.
    Mixture,
    /// The authors' MixGan: the form of the gate-mixed logit, `r = form(sum_i g_i z_i)`.
    MixedLogit,
    /// OptionGan: the reward of the option the gate ranks first, `r = form(z_k)`,
    /// `k = argmax g` (the first on ties).
    Top1,
}

impl Combine {
    /// Stable numeric tag used by the model file.
    pub const fn tag(self) -> u8 {
        match self {
            Combine::Single => 0,
            Combine::Mixture => 1,
            Combine::MixedLogit => 2,
            Combine::Top1 => 3,
        }
    }

    /// Inverse of [`Combine::tag`].
    pub const fn from_tag(tag: u8) -> Option<Self> {
        match tag {
            0 => Some(Combine::Single),
            1 => Some(Combine::Mixture),
            2 => Some(Combine::MixedLogit),
            3 => Some(Combine::Top1),
            _ => None,
        }
    }

    /// Combines option logits `z` and gate probabilities `g` (equal lengths; with
    /// [`Combine::Single`] only `z[0]` is read) into the reward.
    pub fn reward(self, form: RewardForm, z: &[f32], g: &[f32]) -> f32 {
        match self {
            Combine::Single => form.of_logit(z.first().copied().unwrap_or(0.0)),
            Combine::Mixture => z
                .iter()
                .zip(g)
                .fold(0.0, |acc, (&zi, &gi)| acc + gi * form.of_logit(zi)),
            Combine::MixedLogit => {
                form.of_logit(z.iter().zip(g).fold(0.0, |acc, (&zi, &gi)| acc + gi * zi))
            }
            Combine::Top1 => form.of_logit(z.get(math::argmax(g)).copied().unwrap_or(0.0)),
        }
    }
}

/// A complete reward model: options, gate, how they combine, the reward form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RewardShape {
    /// Shape of each option's discriminator (with `outputs == 1`).
    pub disc: DiscShape,
    /// Number of options Ω (1 for GAIRL).
    pub options: usize,
    /// How the options combine.
    pub combine: Combine,
    /// The reward form applied to logits.
    pub form: RewardForm,
}

/// A reward model's output for one window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardValue {
    /// The reward given to the policy.
    pub reward: f32,
    /// The option the gate ranks first (0 without a gate).
    pub top_option: usize,
}

impl RewardShape {
    /// A GAIRL reward model: one discriminator.
    pub const fn single(disc: DiscShape, form: RewardForm) -> Self {
        RewardShape {
            disc,
            options: 1,
            combine: Combine::Single,
            form,
        }
    }

    /// Checks every size and that the combination mode fits the number of options.
    pub fn validate(&self) -> Result<(), Error> {
        self.disc.validate()?;
        if self.disc.outputs != 1 {
            return Err(Error::BadShape("reward options must have one output"));
        }
        error::check_dim(self.options, "reward options")?;
        match (self.combine, self.options) {
            (Combine::Single, 1) => Ok(()),
            (Combine::Single, _) => Err(Error::BadShape("single combine needs one option")),
            (_, 1) => Err(Error::BadShape("a gate needs at least two options")),
            _ => self.gate().validate(),
        }?;
        // Ω networks plus the gate must be countable in 32 bits.
        let total = (self.options as u64 + 1) * error::total_params(&self.gate())?;
        if total > error::MAX_PARAMS {
            return Err(Error::BadShape("reward model has too many parameters"));
        }
        Ok(())
    }

    /// Whether the model has a gate.
    pub const fn has_gate(&self) -> bool {
        self.options > 1
    }

    /// Shape of the gate network.
    pub const fn gate(&self) -> DiscShape {
        self.disc.with_outputs(self.options)
    }

    /// Offset of option `i`'s parameters.
    pub const fn option_offset(&self, i: usize) -> usize {
        i * self.disc.param_count()
    }

    /// Offset of the gate's parameters.
    pub const fn gate_offset(&self) -> usize {
        self.options * self.disc.param_count()
    }

    /// Total parameters (valid after [`RewardShape::validate`]).
    pub const fn param_count(&self) -> usize {
        let gate = if self.has_gate() {
            self.gate().param_count()
        } else {
            0
        };
        self.options * self.disc.param_count() + gate
    }

    /// Scratch values one evaluation needs.
    pub const fn scratch_len(&self) -> usize {
        let g = self.gate().scratch_len();
        let d = self.disc.scratch_len();
        (if g > d { g } else { d }) + 2 * self.options
    }

    /// Option logits `z` and gate probabilities `g` in a scratch buffer after
    /// [`RewardShape::forward`].
    pub fn logits_and_gate<'s>(&self, scratch: &'s [f32]) -> Option<(&'s [f32], &'s [f32])> {
        let start = self.scratch_len() - 2 * self.options;
        let z = scratch.get(start..start + self.options)?;
        let g = scratch.get(start + self.options..start + 2 * self.options)?;
        Some((z, g))
    }

    /// Evaluates the reward of one window (`[s_{t-n+1} .. s_t]`, time-major). Without a
    /// gate, `g` in the scratch is set to `[1.0]`.
    pub fn forward<P: Params + ?Sized>(
        &self,
        p: &P,
        window: &[f32],
        scratch: &mut [f32],
    ) -> Result<RewardValue, Error> {
        self.validate()?;
        error::expect_len(self.param_count(), p.len(), error::param_len)?;
        error::check_scratch(self.scratch_len(), scratch.len())?;
        error::expect_len(self.disc.input_len(), window.len(), error::input_len)?;
        Ok(self.forward_unchecked(p, window, scratch))
    }

    /// The evaluation once sizes are known to be right.
    pub fn forward_unchecked<P: Params + ?Sized>(
        &self,
        p: &P,
        window: &[f32],
        scratch: &mut [f32],
    ) -> RewardValue {
        let omega = self.options;
        let split = self.scratch_len() - 2 * omega;
        let (net, tail) = scratch.split_at_mut(split.min(scratch.len()));
        // Exactly Ω values each, whatever the scratch's length beyond `scratch_len()`.
        let tail_len = tail.len().min(2 * omega);
        let (z, g) = tail[..tail_len].split_at_mut(omega.min(tail_len));
        let out_at = self.disc.scratch_len() - 1;
        for (i, zi) in z.iter_mut().enumerate() {
            let at = OffsetParams(p, self.option_offset(i));
            self.disc.forward_unchecked(&at, window, net);
            *zi = net.get(out_at).copied().unwrap_or(0.0);
        }
        if self.has_gate() {
            let gate = self.gate();
            let at = OffsetParams(p, self.gate_offset());
            gate.forward_unchecked(&at, window, net);
            let start = gate.scratch_len() - omega;
            if let Some(gl) = net.get(start..start + omega) {
                math::softmax(gl, g);
            }
        } else if let Some(g0) = g.first_mut() {
            *g0 = 1.0;
        }
        RewardValue {
            reward: self.combine.reward(self.form, z, g),
            top_option: if self.has_gate() { math::argmax(g) } else { 0 },
        }
    }
}

/// A view of a parameter source starting at an offset (one network inside a reward model).
#[derive(Debug, Clone, Copy)]
pub struct OffsetParams<'a, P: ?Sized>(pub &'a P, pub usize);

impl<P: Params + ?Sized> Params for OffsetParams<'_, P> {
    fn len(&self) -> usize {
        self.0.len().saturating_sub(self.1)
    }
    fn get(&self, i: usize) -> f32 {
        self.0.get(self.1.saturating_add(i))
    }
    fn copy_to(&self, offset: usize, out: &mut [f32]) {
        self.0.copy_to(self.1.saturating_add(offset), out)
    }
    fn axpy(&self, offset: usize, x: f32, acc: &mut [f32]) {
        self.0.axpy(self.1.saturating_add(offset), x, acc)
    }
    fn gemv(&self, offset: usize, x: &[f32], acc: &mut [f32]) {
        self.0.gemv(self.1.saturating_add(offset), x, acc)
    }
    fn gemv_bias(&self, offset: usize, bias: usize, x: &[f32], out: &mut [f32]) {
        let (o, b) = (self.1.saturating_add(offset), self.1.saturating_add(bias));
        self.0.gemv_bias(o, b, x, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Activation;

    #[test]
    fn forms_match_their_definitions() {
        for z in [-30.0f32, -3.0, -0.5, 0.0, 0.5, 3.0, 30.0] {
            let d = 1.0 / (1.0 + libm::exp(-(z as f64)));
            let close = |a: f32, b: f64| (a as f64 - b).abs() <= 1e-6 * (1.0 + b.abs());
            assert!(close(RewardForm::D.of_logit(z), d));
            assert!(close(RewardForm::DMinusOne.of_logit(z), d - 1.0));
            assert!(close(RewardForm::LogD.of_logit(z), libm::log(d)));
            // -log(1 - D) = log(1 + e^z), exact in f64 without cancellation
            assert!(close(
                RewardForm::NegLogOneMinusD.of_logit(z),
                libm::log1p(libm::exp(z as f64))
            ));
        }
        // Stable far out: no infinities, no NaN.
        assert_eq!(RewardForm::LogD.of_logit(-200.0), -200.0);
        assert_eq!(RewardForm::NegLogOneMinusD.of_logit(200.0), 200.0);
        assert_eq!(RewardForm::DMinusOne.of_logit(200.0), 0.0);
    }

    #[test]
    fn combine_hand_values() {
        let z = [0.0, 2.0, -2.0];
        let g = [0.2, 0.5, 0.3];
        let f = RewardForm::D;
        let s = |x: f32| f.of_logit(x);
        assert_eq!(Combine::Single.reward(f, &z, &g), 0.5);
        let mix = ((0.0 + 0.2 * s(0.0)) + 0.5 * s(2.0)) + 0.3 * s(-2.0);
        assert_eq!(Combine::Mixture.reward(f, &z, &g), mix);
        assert_eq!(Combine::MixedLogit.reward(f, &z, &g), s(1.0 - 0.6));
        assert_eq!(Combine::Top1.reward(f, &z, &g), s(2.0));
    }

    #[test]
    fn tags_round_trip() {
        for f in [
            RewardForm::D,
            RewardForm::DMinusOne,
            RewardForm::LogD,
            RewardForm::NegLogOneMinusD,
        ] {
            assert_eq!(RewardForm::from_tag(f.tag()), Some(f));
        }
        for c in [
            Combine::Single,
            Combine::Mixture,
            Combine::MixedLogit,
            Combine::Top1,
        ] {
            assert_eq!(Combine::from_tag(c.tag()), Some(c));
        }
        assert_eq!(Combine::from_tag(9), None);
        assert_eq!(
            Activation::from_tag(Activation::Relu.tag()),
            Some(Activation::Relu)
        );
    }

    #[test]
    fn gated_forward_matches_manual_evaluation() {
        let disc = DiscShape {
            window: 2,
            obs_dim: 2,
            filters: [2, 2],
            conv_activation: Activation::Identity,
            hidden: 3,
            outputs: 1,
        };
        let shape = RewardShape {
            disc,
            options: 3,
            combine: Combine::Mixture,
            form: RewardForm::D,
        };
        shape.validate().unwrap();
        let n = shape.param_count();
        let mut p = [0.0f32; 512];
        for (i, v) in p.iter_mut().enumerate().take(n) {
            *v = libm::sinf(i as f32 * 0.37) * 0.5;
        }
        let p = &p[..n];
        let window = [0.1, -0.2, 0.3, 0.05];
        let mut scratch = [0.0f32; 64];
        let v = shape.forward(p, &window, &mut scratch).unwrap();
        // By hand: each option and the gate through DiscShape::forward.
        let mut s = [0.0f32; 64];
        let mut z = [0.0f32; 3];
        for (i, zi) in z.iter_mut().enumerate() {
            let o = shape.option_offset(i);
            *zi = disc
                .forward(&p[o..o + disc.param_count()], &window, &mut s)
                .unwrap()[0];
        }
        let gate = shape.gate();
        let gl = gate
            .forward(&p[shape.gate_offset()..], &window, &mut s)
            .unwrap();
        let mut g = [0.0f32; 3];
        math::softmax(gl, &mut g);
        let (zs, gs) = shape.logits_and_gate(&scratch).unwrap();
        assert_eq!(zs, &z);
        assert_eq!(gs, &g);
        assert_eq!(v.reward, Combine::Mixture.reward(RewardForm::D, &z, &g));
        assert_eq!(v.top_option, math::argmax(&g));
    }

    #[test]
    fn a_longer_scratch_gives_the_same_result() {
        let disc = DiscShape::paper(2, 2);
        let shape = RewardShape {
            disc,
            options: 3,
            combine: Combine::Top1,
            form: RewardForm::D,
        };
        let n = shape.param_count();
        let mut p = [0.0f32; 8192];
        for (i, v) in p.iter_mut().enumerate().take(n) {
            *v = libm::cosf(i as f32 * 0.11) * 0.3;
        }
        let w = [0.1, 0.2, -0.3, 0.4];
        let mut exact = [0.0f32; 512];
        let len = shape.scratch_len();
        let a = shape.forward(&p[..n], &w, &mut exact[..len]).unwrap();
        let mut long = [f32::NAN; 512];
        let b = shape.forward(&p[..n], &w, &mut long).unwrap();
        assert_eq!(a, b);
        assert!(b.top_option < 3);
    }

    #[test]
    fn invalid_combinations_are_refused() {
        let disc = DiscShape::paper(1, 4);
        let mut s = RewardShape::single(disc, RewardForm::D);
        s.validate().unwrap();
        s.options = 4;
        assert!(s.validate().is_err());
        s.combine = Combine::Top1;
        s.validate().unwrap();
        s.options = 1;
        assert!(s.validate().is_err());
    }
}
