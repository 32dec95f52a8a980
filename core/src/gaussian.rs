//! The diagonal Gaussian policy head for continuous actions (`Space::Box`).
//!
//! `a ~ N(mu(obs), diag(sigma^2))` with `mu` the categorical policy's MLP
//! ([`PolicyShape::mlp_forward_unchecked`], the same layers and the same bits) with
//! `action_dim` linear outputs, and `sigma = exp(log_std)` from state-independent
//! parameters, one per action dimension, as rllab and Stable-Baselines3 use.
//!
//! Parameters, in order: the mean network's three dense layers (laid out as
//! [`crate::layers`] documents), then `log_std` (`action_dim` values).
//! Scratch layout (length [`GaussianShape::scratch_len`]): `[h1 outputs | h2 outputs | mean]`.
//!
//! Actions: [`GaussianShape::mean`] is the deterministic action; [`GaussianShape::sample`]
//! is `mean + exp(log_std) * z` from standard-normal draws `z` the caller supplies (the
//! core holds no random state, as with the uniform of [`crate::policy::sample`]).
//!
//! Clipping: the head itself never clips or squashes; its actions are unbounded and
//! [`GaussianShape::log_prob`] is the density of the unclipped action, as in rllab and SB3
//! (whose rollouts store the unclipped action and clip only what the environment gets).
//! Gymnasium's Pendulum-v1 and MountainCarContinuous-v0 clip inside `step`, so the raw
//! action may be passed straight to them; hardware that must never see an out-of-range
//! command clips with [`clip_action`] to the space's bounds first.
//!
//! ```
//! use gairl_core::gaussian::{GaussianShape, clip_action};
//! use gairl_core::math::Activation;
//!
//! // Pendulum: 3 observations, two hidden layers of 8 tanh units, 1 torque.
//! let shape = GaussianShape { obs_dim: 3, hidden: [8, 8], action_dim: 1, activation: Activation::Tanh };
//! let mut params = [0.01f32; 3 * 8 + 8 + 8 * 8 + 8 + 8 + 1 + 1];
//! assert_eq!(params.len(), shape.param_count());
//! params[shape.log_std_offset()] = -0.5; // sigma = exp(-0.5)
//! let mut scratch = [0.0f32; 8 + 8 + 1];
//! let obs = [0.9, 0.1, -0.3];
//!
//! let mean = shape.mean(&params[..], &obs, &mut scratch)?[0];
//! let mut action = [0.0f32; 1];
//! shape.sample(&params[..], &obs, &[1.5], &mut scratch, &mut action)?;
//! assert_eq!(action[0], mean + libm::expf(-0.5) * 1.5);
//! let logp = shape.log_prob(&params[..], &obs, &action, &mut scratch)?;
//! // -z^2 / 2 - log_std - ln(2 pi) / 2 with z = 1.5
//! assert!((logp - (-1.125 + 0.5 - 0.918_938_533)).abs() < 1e-6);
//!
//! clip_action(&mut action, &[-2.0], &[2.0])?;
//! assert!(action[0] <= 2.0);
//! // Wrong lengths are errors, never panics.
//! assert!(shape.sample(&params[..], &obs, &[1.0, 2.0], &mut scratch, &mut action).is_err());
//! # Ok::<(), gairl_core::Error>(())
//! ```

use crate::error::{self, Error, check_dim};
use crate::math::Activation;
use crate::params::Params;
use crate::policy::PolicyShape;

/// `ln(2 pi) / 2`, the normal density's constant per dimension.
pub const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// Sizes and activation of a diagonal Gaussian policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GaussianShape {
    /// Observation size.
    pub obs_dim: usize,
    /// Units of the two hidden layers.
    pub hidden: [usize; 2],
    /// Dimensions of the action (1 for Pendulum and MountainCarContinuous).
    pub action_dim: usize,
    /// Hidden activation.
    pub activation: Activation,
}

impl GaussianShape {
    /// The paper's network (two hidden layers of 100 tanh units) for `action_dim` actions.
    pub const fn paper(obs_dim: usize, action_dim: usize) -> Self {
        GaussianShape {
            obs_dim,
            hidden: [100, 100],
            action_dim,
            activation: Activation::Tanh,
        }
    }

    /// The mean network as a [`PolicyShape`] whose `n_actions` outputs are the action's
    /// dimensions: its layers, offsets and MLP pass are the mean's. (It is not a valid
    /// categorical policy for one dimension; use it for the layout and the MLP only.)
    pub const fn mean_net(&self) -> PolicyShape {
        PolicyShape {
            obs_dim: self.obs_dim,
            hidden: self.hidden,
            n_actions: self.action_dim,
            activation: self.activation,
        }
    }

    /// Checks every size (one action dimension is enough).
    pub fn validate(&self) -> Result<(), Error> {
        check_dim(self.obs_dim, "gaussian obs_dim")?;
        check_dim(self.hidden[0], "gaussian hidden[0]")?;
        check_dim(self.hidden[1], "gaussian hidden[1]")?;
        check_dim(self.action_dim, "gaussian action_dim")?;
        let (o, h1, h2, a) = (
            self.obs_dim as u64,
            self.hidden[0] as u64,
            self.hidden[1] as u64,
            self.action_dim as u64,
        );
        if (o + 1) * h1 + (h1 + 1) * h2 + (h2 + 1) * a + a > error::MAX_PARAMS {
            return Err(Error::BadShape("gaussian policy has too many parameters"));
        }
        Ok(())
    }

    /// Offset of the `log_std` parameters: right after the mean network's.
    pub const fn log_std_offset(&self) -> usize {
        self.mean_net().param_count()
    }

    /// Total parameters (valid after [`GaussianShape::validate`]).
    pub const fn param_count(&self) -> usize {
        self.log_std_offset() + self.action_dim
    }

    /// Scratch values a forward pass needs.
    pub const fn scratch_len(&self) -> usize {
        self.hidden[0] + self.hidden[1] + self.action_dim
    }

    /// Checks a parameter source and scratch buffer against the shape.
    pub fn check<P: Params + ?Sized>(&self, p: &P, scratch_len: usize) -> Result<(), Error> {
        self.validate()?;
        error::expect_len(self.param_count(), p.len(), error::param_len)?;
        error::check_scratch(self.scratch_len(), scratch_len)
    }

    /// `log_std[i]` of the parameters (valid after [`GaussianShape::check`]).
    pub fn log_std<P: Params + ?Sized>(&self, p: &P, i: usize) -> f32 {
        p.get(self.log_std_offset() + i)
    }

    /// The deterministic action: the mean, a slice of `scratch` (filled as the module docs
    /// say).
    pub fn mean<'s, P: Params + ?Sized>(
        &self,
        p: &P,
        obs: &[f32],
        scratch: &'s mut [f32],
    ) -> Result<&'s [f32], Error> {
        self.check(p, scratch.len())?;
        error::expect_len(self.obs_dim, obs.len(), error::input_len)?;
        self.mean_net().mlp_forward_unchecked(p, obs, scratch);
        let start = self.hidden[0] + self.hidden[1];
        scratch
            .get(start..start + self.action_dim)
            .ok_or(Error::ScratchLen {
                expected: self.scratch_len(),
                got: 0,
            })
    }

    /// A sampled action into `action_out`: `mean[i] + expf(log_std[i]) * z[i]` in f32 (one
    /// rounding per operation), for standard-normal draws `z` (one per dimension) from the
    /// caller.
    pub fn sample<P: Params + ?Sized>(
        &self,
        p: &P,
        obs: &[f32],
        z: &[f32],
        scratch: &mut [f32],
        action_out: &mut [f32],
    ) -> Result<(), Error> {
        error::expect_len(self.action_dim, z.len(), error::input_len)?;
        error::expect_len(self.action_dim, action_out.len(), error::output_len)?;
        let mean = self.mean(p, obs, scratch)?;
        for (i, ((a, &m), &zi)) in action_out.iter_mut().zip(mean).zip(z).enumerate() {
            *a = m + libm::expf(self.log_std(p, i)) * zi;
        }
        Ok(())
    }

    /// `log N(action; mean(obs), diag(exp(log_std)^2))`, in f64 from the f32 mean and
    /// `log_std`: `sum_i (-(d_i * d_i) / 2 - log_std_i - ln(2 pi) / 2)` with
    /// `d_i = (action_i - mean_i) * exp(-log_std_i)`, dimensions in ascending order. A
    /// non-finite `action` or `log_std` gives a non-finite result, not an error.
    pub fn log_prob<P: Params + ?Sized>(
        &self,
        p: &P,
        obs: &[f32],
        action: &[f32],
        scratch: &mut [f32],
    ) -> Result<f64, Error> {
        error::expect_len(self.action_dim, action.len(), error::input_len)?;
        let mean = self.mean(p, obs, scratch)?;
        let log_std = (0..self.action_dim).map(|i| self.log_std(p, i));
        Ok(log_density(action, mean, log_std))
    }
}

/// The density of [`GaussianShape::log_prob`] from a mean and log-stds already at hand (the
/// trainer's batched passes use it, so their log-probabilities are the core's bits):
/// `sum_i (-(d_i * d_i) / 2 - log_std_i - ln(2 pi) / 2)` in f64 with
/// `d_i = (action_i - mean_i) * exp(-log_std_i)`, over the shortest of the three inputs,
/// dimensions ascending.
pub fn log_density(action: &[f32], mean: &[f32], log_std: impl IntoIterator<Item = f32>) -> f64 {
    let mut total = 0.0f64;
    for ((&a, &m), ls) in action.iter().zip(mean).zip(log_std) {
        let ls = f64::from(ls);
        let d = (f64::from(a) - f64::from(m)) * libm::exp(-ls);
        total += -(d * d) / 2.0 - ls - HALF_LN_2PI;
    }
    total
}

/// Clips each action dimension into `[low[i], high[i]]` (a space's bounds), as `np.clip`
/// does: a NaN action stays NaN (callers that drive hardware check `is_finite` first).
/// Refuses bounds of another length than the action.
pub fn clip_action(action: &mut [f32], low: &[f32], high: &[f32]) -> Result<(), Error> {
    error::expect_len(action.len(), low.len(), error::input_len)?;
    error::expect_len(action.len(), high.len(), error::input_len)?;
    for ((a, &lo), &hi) in action.iter_mut().zip(low).zip(high) {
        *a = clip_value(*a, lo, hi);
    }
    Ok(())
}

/// One dimension of [`clip_action`]: `lo` below `lo`, `hi` above `hi`, else `a` (a NaN
/// stays NaN). The runtime clips with it, value by value, from bounds read in a file.
pub fn clip_value(a: f32, lo: f32, hi: f32) -> f32 {
    if a < lo {
        lo
    } else if a > hi {
        hi
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> GaussianShape {
        GaussianShape {
            obs_dim: 2,
            hidden: [2, 1],
            action_dim: 2,
            activation: Activation::Identity,
        }
    }

    #[rustfmt::skip]
    const PARAMS: [f32; 15] = [
        // layer 1: W (2x2, input-major), b
        1.0, 0.0,
        0.0, 2.0,
        0.5, -0.5,
        // layer 2: W (2x1), b
        1.0,
        1.0,
        0.0,
        // layer 3: W (1x2), b
        1.0, -1.0,
        0.0, 0.25,
        // log_std
        0.0, -1.0,
    ];

    #[test]
    fn hand_computed_mean_sample_and_log_prob() {
        let s = tiny();
        assert_eq!(s.param_count(), PARAMS.len());
        let mut scratch = [0.0; 5];
        // h1 = [1.5, 1.5]; h2 = 3; mean = [3, -2.75]
        let mean = s.mean(&PARAMS[..], &[1.0, 1.0], &mut scratch).unwrap();
        assert_eq!(mean, &[3.0, -2.75]);
        let mut a = [0.0; 2];
        s.sample(&PARAMS[..], &[1.0, 1.0], &[0.5, 2.0], &mut scratch, &mut a)
            .unwrap();
        assert_eq!(a, [3.5, -2.75 + libm::expf(-1.0) * 2.0]);
        let lp = s
            .log_prob(&PARAMS[..], &[1.0, 1.0], &a, &mut scratch)
            .unwrap();
        // z = [0.5, 2.0]: -(0.125 + 2) - (0 - 1) - 2 * ln(2 pi) / 2
        let want = -(0.125 + 2.0) + 1.0 - 2.0 * HALF_LN_2PI;
        // The f32 action carries rounding of ~1e-7 into d.
        assert!((lp - want).abs() < 1e-5, "{lp} vs {want}");
        assert!((HALF_LN_2PI - 0.5 * libm::log(2.0 * core::f64::consts::PI)).abs() < 1e-15);
    }

    #[test]
    fn mean_is_the_policy_mlp_bit_for_bit() {
        // The same layers as a categorical policy: its logits are the Gaussian's mean.
        let s = tiny();
        let policy = s.mean_net();
        let mut ps = [0.0; 2 + 1 + 2 * 2];
        policy
            .forward(&PARAMS[..13], &[0.3, -0.7], &mut ps)
            .unwrap();
        let logits = policy.split_scratch(&ps).unwrap().logits.to_vec();
        let mut gs = [0.0; 5];
        let mean = s.mean(&PARAMS[..], &[0.3, -0.7], &mut gs).unwrap();
        assert_eq!(mean, &logits[..]);
    }

    #[test]
    fn errors_instead_of_panics() {
        let s = tiny();
        let mut scratch = [0.0; 5];
        let obs = [1.0, 1.0];
        let mut a = [0.0; 2];
        assert_eq!(
            s.mean(&PARAMS[..14], &obs, &mut scratch),
            Err(Error::ParamLen {
                expected: 15,
                got: 14
            })
        );
        assert!(matches!(
            s.mean(&PARAMS[..], &obs, &mut scratch[..4]),
            Err(Error::ScratchLen { .. })
        ));
        assert_eq!(
            s.mean(&PARAMS[..], &[1.0], &mut scratch),
            Err(Error::InputLen {
                expected: 2,
                got: 1
            })
        );
        assert!(
            s.sample(&PARAMS[..], &obs, &[0.0], &mut scratch, &mut a)
                .is_err()
        );
        assert!(
            s.sample(&PARAMS[..], &obs, &[0.0; 2], &mut scratch, &mut a[..1])
                .is_err()
        );
        assert!(
            s.log_prob(&PARAMS[..], &obs, &[0.0; 3], &mut scratch)
                .is_err()
        );
        assert!(clip_action(&mut a, &[0.0], &[1.0, 1.0]).is_err());
        let mut bad = s;
        bad.action_dim = 0;
        assert!(matches!(bad.validate(), Err(Error::BadShape(_))));
        bad.action_dim = usize::MAX;
        assert!(bad.validate().is_err());
        // Non-finite values are numbers, not errors.
        let mut p = PARAMS;
        p[13] = f32::NAN;
        assert!(
            s.log_prob(&p[..], &obs, &[0.0; 2], &mut scratch)
                .unwrap()
                .is_nan()
        );
        assert!(
            s.log_prob(&PARAMS[..], &obs, &[f32::INFINITY, 0.0], &mut scratch)
                .unwrap()
                .is_infinite()
        );
    }

    #[test]
    fn clip_action_is_numpys_clip() {
        let mut a = [-3.0, 0.5, 9.0, f32::NAN];
        clip_action(&mut a, &[-2.0; 4], &[2.0; 4]).unwrap();
        assert_eq!(a[..3], [-2.0, 0.5, 2.0]);
        assert!(a[3].is_nan());
    }

    #[test]
    fn paper_shape_sizes() {
        let s = GaussianShape::paper(3, 1);
        s.validate().unwrap();
        assert_eq!(
            s.param_count(),
            3 * 100 + 100 + 100 * 100 + 100 + 100 + 1 + 1
        );
        assert_eq!(s.log_std_offset(), s.param_count() - 1);
        assert_eq!(s.scratch_len(), 201);
    }
}
