//! Evaluating a loaded options policy (format version 5): Ω categorical heads, the one
//! acting in a state picked by the reward's gate on the window ending at that state
//! (`docs/policy-options.md`).
//!
//! [`OptionsPolicy::forward_with`] and [`OptionsRunner`] call
//! [`OptionsShape::forward`] on the file's bytes, the function the trainer's rollouts call
//! on its `&[f32]`, and the runner's window is the core's [`StateWindow`] (the trainer's
//! `path_window`): the selected head and its probabilities are the trainer's bit for bit.

use gairl_core::params::LeBytes;
use gairl_core::policy;
use gairl_core::policy_options::OptionsShape;
use gairl_core::window::StateWindow;

use crate::error::EvalError;
use crate::policy::check_obs;
use crate::reward::Reward;

/// A validated options policy whose weights are borrowed from a model file, with the
/// file's reward model, whose gate selects the heads.
#[derive(Debug, Clone, Copy)]
pub struct OptionsPolicy<'a> {
    shape: OptionsShape,
    weights: LeBytes<'a>,
    reward: Reward<'a>,
}

/// The head the gate picked and that head's action probabilities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadProbs<'s> {
    /// The head `k*` (`argmax` of the gate's probabilities, the first on ties).
    pub head: usize,
    /// Head `k*`'s action probabilities for the current state.
    pub probs: &'s [f32],
}

/// The head the gate picked and the action it chose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HeadAction {
    /// The head `k*`.
    pub head: usize,
    /// The action.
    pub action: usize,
}

impl<'a> OptionsPolicy<'a> {
    /// Only the loader builds one, after checking the shape, the weights and that the
    /// reward selects these heads ([`OptionsShape::check_reward`]).
    pub(crate) fn new(shape: OptionsShape, weights: LeBytes<'a>, reward: Reward<'a>) -> Self {
        OptionsPolicy {
            shape,
            weights,
            reward,
        }
    }

    /// The heads' network, their number and their layout.
    pub fn shape(&self) -> &OptionsShape {
        &self.shape
    }

    /// The weights, in place in the file.
    pub fn weights(&self) -> LeBytes<'a> {
        self.weights
    }

    /// The reward model whose gate picks the head.
    pub fn reward(&self) -> &Reward<'a> {
        &self.reward
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.shape.head.obs_dim
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.shape.head.n_actions
    }

    /// Number of heads Ω.
    pub fn heads(&self) -> usize {
        self.shape.heads
    }

    /// Scratch values one evaluation needs ([`OptionsShape::scratch_len`]).
    pub fn scratch_len(&self) -> usize {
        self.shape.scratch_len(self.reward.shape())
    }

    /// The head for `window` (`[s_{t-n+1} .. s_t]`, the reward's window ending at the
    /// current state) and its probabilities for the current state `s_t` (the window's last
    /// `obs_dim` values), computed in `scratch` (at least [`OptionsPolicy::scratch_len`]).
    pub fn forward_with<'s>(
        &self,
        window: &[f32],
        scratch: &'s mut [f32],
    ) -> Result<HeadProbs<'s>, EvalError> {
        let expected = self.reward.window_len();
        if window.len() != expected {
            return Err(EvalError::WindowLen {
                expected,
                got: window.len(),
            });
        }
        check_obs(window, expected)?;
        let obs = window
            .get(expected.saturating_sub(self.obs_dim())..)
            .unwrap_or(&[]);
        let needed = self.scratch_len();
        let capacity = scratch.len();
        // Exactly `needed` values, as the trainer's rollout gives the core.
        let scratch = scratch
            .get_mut(..needed)
            .ok_or(EvalError::ScratchTooSmall { needed, capacity })?;
        let reward = (self.reward.shape(), &self.reward.weights());
        let (head, probs) = self
            .shape
            .forward(&self.weights, reward, (window, obs), scratch)?;
        Ok(HeadProbs { head, probs })
    }
}

/// An options policy with fixed storage for the reward's window (`WINDOW_CAP` values, at
/// least `n * obs_dim`) and the scratch (`SCRATCH` values).
///
/// The window follows [`crate::RewardRunner`]'s state machine: `reset()` at each episode
/// start, `observe(s_t)` for each state (the first fills the window with `s_0`), then
/// `act`, `act_sampled` or `probs` for the action at `s_t` ([`EvalError::NoObservation`]
/// before the episode's first observation).
#[derive(Debug, Clone)]
pub struct OptionsRunner<'a, const WINDOW_CAP: usize, const SCRATCH: usize> {
    policy: OptionsPolicy<'a>,
    window: StateWindow<WINDOW_CAP>,
    scratch: [f32; SCRATCH],
}

impl<'a, const WINDOW_CAP: usize, const SCRATCH: usize> OptionsRunner<'a, WINDOW_CAP, SCRATCH> {
    /// A runner for `policy`, its window empty; fails if either capacity is too small.
    pub fn new(policy: OptionsPolicy<'a>) -> Result<Self, EvalError> {
        let needed = policy.scratch_len();
        if SCRATCH < needed {
            return Err(EvalError::ScratchTooSmall {
                needed,
                capacity: SCRATCH,
            });
        }
        let r = policy.reward();
        let window =
            StateWindow::new(r.window(), r.obs_dim()).map_err(|_| EvalError::WindowTooSmall {
                needed: r.window_len(),
                capacity: WINDOW_CAP,
            })?;
        Ok(OptionsRunner {
            policy,
            window,
            scratch: [0.0; SCRATCH],
        })
    }

    /// The policy evaluated.
    pub fn policy(&self) -> &OptionsPolicy<'a> {
        &self.policy
    }

    /// Empties the window: call at every episode start.
    pub fn reset(&mut self) {
        self.window.reset();
    }

    /// Appends the newest observation to the window; a refused one changes nothing.
    pub fn observe(&mut self, obs: &[f32]) -> Result<(), EvalError> {
        check_obs(obs, self.policy.obs_dim())?;
        Ok(self.window.push(obs)?)
    }

    /// The head for the current window and its probabilities for the latest state.
    pub fn probs(&mut self) -> Result<HeadProbs<'_>, EvalError> {
        let window = self.window.window().ok_or(EvalError::NoObservation)?;
        self.policy.forward_with(window, &mut self.scratch)
    }

    /// The head and its most likely action ([`gairl_core::policy::greedy`]).
    pub fn act(&mut self) -> Result<HeadAction, EvalError> {
        let p = self.probs()?;
        Ok(HeadAction {
            head: p.head,
            action: policy::greedy(p.probs),
        })
    }

    /// The head and an action drawn from it with the caller's uniform `u` in `[0, 1)`
    /// ([`gairl_core::policy::sample`]).
    pub fn act_sampled(&mut self, u: f32) -> Result<HeadAction, EvalError> {
        if !(0.0..1.0).contains(&u) {
            return Err(EvalError::BadUniform);
        }
        let p = self.probs()?;
        Ok(HeadAction {
            head: p.head,
            action: policy::sample(p.probs, u),
        })
    }
}
