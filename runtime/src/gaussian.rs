//! Evaluating a loaded diagonal Gaussian policy (format version 4, continuous actions):
//! with a caller's scratch buffer ([`GaussianPolicy::act_with`],
//! [`GaussianPolicy::sample_with`]) or with a fixed-size one inside a [`GaussianRunner`].
//!
//! The mean is [`GaussianShape::mean`] and the sample [`GaussianShape::sample`] on the
//! file's bytes, the functions the trainer calls, so the actions are the trainer's bit for
//! bit. Both are then clipped to the bounds the file holds ([`clip_value`] per dimension,
//! `numpy.clip`'s rule, which is what Pendulum-v1 and MountainCarContinuous-v0 apply inside
//! `step`): a controller gets a command inside the action space. The standard-normal draws
//! of a sampled action come from the caller, as the uniform of a categorical policy does.
//!
//! ```
//! use gairl_core::env::EnvId;
//! use gairl_core::gaussian::GaussianShape;
//! use gairl_runtime::{GaussianSpec, MetaSpec, ModelSpec, PaperGaussianRunner, encode, load};
//!
//! // The trainer's side (feature `alloc`): a Pendulum-v1 policy, written as version 4.
//! let shape = GaussianShape::paper(3, 1);
//! let mut weights = vec![0.02f32; shape.param_count()];
//! weights[shape.log_std_offset()] = -0.5;
//! let file = encode(&ModelSpec {
//!     env: EnvId::PendulumV1.into(),
//!     policy: None,
//!     gaussian: GaussianSpec::for_env(EnvId::PendulumV1, shape, weights),
//!     options: None,
//!     reward: None,
//!     meta: MetaSpec::default(),
//! })?;
//!
//! // The firmware's side: no allocation, the file borrowed in place.
//! let model = load(&file)?;
//! let policy = model.gaussian().ok_or("no Gaussian policy in the file")?;
//! let mut pi = PaperGaussianRunner::new(policy)?;
//! let obs = [0.6, 0.8, -1.5];
//! let mut torque = [0.0f32; 1];
//! pi.act(&obs, &mut torque)?; // the mean, clipped to [-2, 2]
//! assert_eq!(torque[0], pi.mean(&obs)?[0].clamp(-2.0, 2.0));
//! let mut explored = [0.0f32; 1];
//! pi.act_sampled(&obs, &[40.0], &mut explored)?; // mean + exp(-0.5) * 40, clipped
//! assert_eq!(explored[0], 2.0);
//! // A NaN draw is refused, not turned into a NaN command.
//! assert!(pi.act_sampled(&obs, &[f32::NAN], &mut explored).is_err());
//! # Ok::<(), Box<dyn core::error::Error>>(())
//! ```

use gairl_core::gaussian::{GaussianShape, clip_value};
use gairl_core::params::{LeBytes, Params};

use crate::error::EvalError;
use crate::policy::check_obs;

/// A validated Gaussian policy whose weights and bounds are borrowed from a model file.
#[derive(Debug, Clone, Copy)]
pub struct GaussianPolicy<'a> {
    shape: GaussianShape,
    weights: LeBytes<'a>,
    low: LeBytes<'a>,
    high: LeBytes<'a>,
}

impl<'a> GaussianPolicy<'a> {
    /// Only the loader builds one, after checking the shape, weights and bounds.
    pub(crate) fn new(
        shape: GaussianShape,
        weights: LeBytes<'a>,
        low: LeBytes<'a>,
        high: LeBytes<'a>,
    ) -> Self {
        GaussianPolicy {
            shape,
            weights,
            low,
            high,
        }
    }

    /// The mean network's sizes, activation and action dimension.
    pub fn shape(&self) -> &GaussianShape {
        &self.shape
    }

    /// The parameters (mean network, then `log_std`), in place in the file.
    pub fn weights(&self) -> LeBytes<'a> {
        self.weights
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.shape.obs_dim
    }

    /// Action dimensions.
    pub fn action_dim(&self) -> usize {
        self.shape.action_dim
    }

    /// `log_std[i]` (`None` past the last dimension).
    pub fn log_std(&self, i: usize) -> Option<f32> {
        (i < self.shape.action_dim).then(|| self.shape.log_std(&self.weights, i))
    }

    /// The bounds `(low[i], high[i])` of action dimension `i` (`None` past the last).
    pub fn bounds(&self, i: usize) -> Option<(f32, f32)> {
        (i < self.shape.action_dim).then(|| (self.low.get(i), self.high.get(i)))
    }

    /// Scratch values one evaluation needs ([`GaussianShape::scratch_len`]).
    pub fn scratch_len(&self) -> usize {
        self.shape.scratch_len()
    }

    /// The unclipped mean for `obs`, computed in `scratch` (at least
    /// [`GaussianPolicy::scratch_len`] values) and returned as a slice of it.
    pub fn mean_with<'s>(
        &self,
        obs: &[f32],
        scratch: &'s mut [f32],
    ) -> Result<&'s [f32], EvalError> {
        check_obs(obs, self.shape.obs_dim)?;
        let scratch = self.fit(scratch)?;
        Ok(self.shape.mean(&self.weights, obs, scratch)?)
    }

    /// The deterministic action into `out` (`action_dim` values): the mean, clipped.
    pub fn act_with(
        &self,
        obs: &[f32],
        scratch: &mut [f32],
        out: &mut [f32],
    ) -> Result<(), EvalError> {
        self.check_len(out.len())?;
        let mean = self.mean_with(obs, scratch)?;
        out.copy_from_slice(mean);
        self.clip(out);
        Ok(())
    }

    /// A sampled action into `out`: `mean + expf(log_std) * z` per dimension for the
    /// caller's standard-normal draws `z` (`action_dim` finite values), then clipped.
    pub fn sample_with(
        &self,
        obs: &[f32],
        z: &[f32],
        scratch: &mut [f32],
        out: &mut [f32],
    ) -> Result<(), EvalError> {
        self.check_len(out.len())?;
        self.check_len(z.len())?;
        if let Some(index) = z.iter().position(|v| !v.is_finite()) {
            return Err(EvalError::NonFiniteNormal { index });
        }
        check_obs(obs, self.shape.obs_dim)?;
        let scratch = self.fit(scratch)?;
        self.shape.sample(&self.weights, obs, z, scratch, out)?;
        self.clip(out);
        Ok(())
    }

    /// The first [`GaussianPolicy::scratch_len`] values of `scratch`: the core gets exactly
    /// the scratch its shape needs, as the trainer gives it.
    fn fit<'s>(&self, scratch: &'s mut [f32]) -> Result<&'s mut [f32], EvalError> {
        let needed = self.scratch_len();
        let capacity = scratch.len();
        scratch
            .get_mut(..needed)
            .ok_or(EvalError::ScratchTooSmall { needed, capacity })
    }

    fn check_len(&self, got: usize) -> Result<(), EvalError> {
        if got == self.shape.action_dim {
            Ok(())
        } else {
            Err(EvalError::ActionLen {
                expected: self.shape.action_dim,
                got,
            })
        }
    }

    /// Clips `action` (of `action_dim` values) to the file's bounds.
    fn clip(&self, action: &mut [f32]) {
        for (i, a) in action.iter_mut().enumerate() {
            *a = clip_value(*a, self.low.get(i), self.high.get(i));
        }
    }
}

/// A Gaussian policy with its own scratch buffer of `SCRATCH` values: no allocation, no
/// buffer to pass but the action's. [`crate::PaperGaussianRunner`] fits the paper's
/// networks. Stateless between calls.
#[derive(Debug, Clone)]
pub struct GaussianRunner<'a, const SCRATCH: usize> {
    policy: GaussianPolicy<'a>,
    scratch: [f32; SCRATCH],
}

impl<'a, const SCRATCH: usize> GaussianRunner<'a, SCRATCH> {
    /// A runner for `policy`; fails if `SCRATCH` is below [`GaussianPolicy::scratch_len`].
    pub fn new(policy: GaussianPolicy<'a>) -> Result<Self, EvalError> {
        let needed = policy.scratch_len();
        if SCRATCH < needed {
            return Err(EvalError::ScratchTooSmall {
                needed,
                capacity: SCRATCH,
            });
        }
        Ok(GaussianRunner {
            policy,
            scratch: [0.0; SCRATCH],
        })
    }

    /// The policy evaluated.
    pub fn policy(&self) -> &GaussianPolicy<'a> {
        &self.policy
    }

    /// The unclipped mean for `obs` (a slice of the runner's scratch).
    pub fn mean(&mut self, obs: &[f32]) -> Result<&[f32], EvalError> {
        self.policy.mean_with(obs, &mut self.scratch)
    }

    /// The deterministic action (the mean, clipped) into `out`.
    pub fn act(&mut self, obs: &[f32], out: &mut [f32]) -> Result<(), EvalError> {
        self.policy.act_with(obs, &mut self.scratch, out)
    }

    /// A sampled action from the caller's standard-normal draws `z`, clipped, into `out`.
    pub fn act_sampled(
        &mut self,
        obs: &[f32],
        z: &[f32],
        out: &mut [f32],
    ) -> Result<(), EvalError> {
        self.policy.sample_with(obs, z, &mut self.scratch, out)
    }
}
