//! Evaluating a loaded policy: with a caller's scratch buffer ([`Policy::probs_with`]) or
//! with a fixed-size one inside a [`PolicyRunner`].
//!
//! Both call [`PolicyShape::forward`] on the file's bytes ([`LeBytes`]), the same function
//! the trainer calls on its `&[f32]`, so the probabilities are bit-identical.

use gairl_core::params::LeBytes;
use gairl_core::policy::{self, PolicyShape};

use crate::error::EvalError;

/// A validated policy whose weights are borrowed from a model file.
#[derive(Debug, Clone, Copy)]
pub struct Policy<'a> {
    shape: PolicyShape,
    weights: LeBytes<'a>,
}

impl<'a> Policy<'a> {
    /// Only the loader builds one, after checking the shape and the weights against it.
    pub(crate) fn new(shape: PolicyShape, weights: LeBytes<'a>) -> Self {
        Policy { shape, weights }
    }

    /// The network's sizes and activation.
    pub fn shape(&self) -> &PolicyShape {
        &self.shape
    }

    /// The weights, in place in the file.
    pub fn weights(&self) -> LeBytes<'a> {
        self.weights
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.shape.obs_dim
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.shape.n_actions
    }

    /// Scratch values one evaluation needs ([`PolicyShape::scratch_len`]).
    pub fn scratch_len(&self) -> usize {
        self.shape.scratch_len()
    }

    /// The action probabilities for `obs`, computed in `scratch` (at least
    /// [`Policy::scratch_len`] values) and returned as a slice of it.
    pub fn probs_with<'s>(
        &self,
        obs: &[f32],
        scratch: &'s mut [f32],
    ) -> Result<&'s [f32], EvalError> {
        check_obs(obs, self.shape.obs_dim)?;
        let needed = self.scratch_len();
        let capacity = scratch.len();
        // The core gets exactly the scratch its shape needs, as the trainer gives it.
        let scratch = scratch
            .get_mut(..needed)
            .ok_or(EvalError::ScratchTooSmall { needed, capacity })?;
        Ok(self.shape.forward(&self.weights, obs, scratch)?)
    }
}

/// Refuses an observation of the wrong length or with a NaN or infinite value: a broken
/// sensor should stop the controller, not steer it.
pub(crate) fn check_obs(obs: &[f32], obs_dim: usize) -> Result<(), EvalError> {
    if obs.len() != obs_dim {
        return Err(EvalError::ObsLen {
            expected: obs_dim,
            got: obs.len(),
        });
    }
    match obs.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(EvalError::NonFiniteObs { index }),
        None => Ok(()),
    }
}

/// A policy with its own scratch buffer of `SCRATCH` values: no allocation, no buffer to
/// pass. [`crate::PaperPolicyRunner`] fits the paper's networks.
///
/// Stateless between calls: every call evaluates the observation it is given.
#[derive(Debug, Clone)]
pub struct PolicyRunner<'a, const SCRATCH: usize> {
    policy: Policy<'a>,
    scratch: [f32; SCRATCH],
}

impl<'a, const SCRATCH: usize> PolicyRunner<'a, SCRATCH> {
    /// A runner for `policy`; fails if `SCRATCH` is below [`Policy::scratch_len`].
    pub fn new(policy: Policy<'a>) -> Result<Self, EvalError> {
        Self::check(&policy)?;
        Ok(PolicyRunner {
            policy,
            scratch: [0.0; SCRATCH],
        })
    }

    /// [`PolicyRunner::new`] built in `slot` (any runner there is replaced; on an error
    /// the slot is left as it was). The buffers are written where they stay: a runner
    /// returned by value is copied on its way (at opt-level "z" through `memcpy`, whose
    /// code is 1 KB of a firmware), and firmware keeps runners in a static or `main`'s
    /// frame anyway.
    pub fn new_in<'s>(
        slot: &'s mut Option<Self>,
        policy: Policy<'a>,
    ) -> Result<&'s mut Self, EvalError> {
        Self::check(&policy)?;
        Ok(slot.insert(PolicyRunner {
            policy,
            scratch: [0.0; SCRATCH],
        }))
    }

    fn check(policy: &Policy<'a>) -> Result<(), EvalError> {
        let needed = policy.scratch_len();
        if SCRATCH < needed {
            return Err(EvalError::ScratchTooSmall {
                needed,
                capacity: SCRATCH,
            });
        }
        Ok(())
    }

    /// The policy evaluated.
    pub fn policy(&self) -> &Policy<'a> {
        &self.policy
    }

    /// The action probabilities for `obs` (a slice of the runner's scratch).
    pub fn probs(&mut self, obs: &[f32]) -> Result<&[f32], EvalError> {
        self.policy.probs_with(obs, &mut self.scratch)
    }

    /// The most likely action ([`gairl_core::policy::greedy`]: the first on ties).
    pub fn act(&mut self, obs: &[f32]) -> Result<usize, EvalError> {
        Ok(policy::greedy(self.probs(obs)?))
    }

    /// An action drawn with the caller's uniform number `u` in `[0, 1)`
    /// ([`gairl_core::policy::sample`]: inverse CDF in action order).
    pub fn act_sampled(&mut self, obs: &[f32], u: f32) -> Result<usize, EvalError> {
        // A NaN `u` is outside the range too.
        if !(0.0..1.0).contains(&u) {
            return Err(EvalError::BadUniform);
        }
        Ok(policy::sample(self.probs(obs)?, u))
    }
}
