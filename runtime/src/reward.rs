//! Evaluating a loaded reward model: one window with a caller's scratch buffer
//! ([`Reward::value_of_window`]), or step by step in a [`RewardRunner`] that keeps the
//! window of the last `n` states.
//!
//! Both call [`RewardShape::forward`] on the file's bytes ([`LeBytes`]), the function the
//! trainer calls on its `&[f32]`, and the runner's window is the core's [`StateWindow`],
//! which builds the same windows as the trainer's `path_window`: rewards are bit-identical.

use gairl_core::params::LeBytes;
use gairl_core::reward::RewardShape;
use gairl_core::window::StateWindow;

use crate::error::EvalError;
use crate::policy::check_obs;

/// A validated reward model (options, gate, combination, form) whose weights are borrowed
/// from a model file.
#[derive(Debug, Clone, Copy)]
pub struct Reward<'a> {
    shape: RewardShape,
    weights: LeBytes<'a>,
}

/// The reward model's output for one window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardOutput<'s> {
    /// The reward the policy would be given.
    pub reward: f32,
    /// The option the gate ranks first (0 without a gate).
    pub top_option: usize,
    /// The options' discriminator logits `z` (Ω values).
    pub logits: &'s [f32],
    /// The gate's probabilities `g` (Ω values; `[1.0]` without a gate).
    pub gate: &'s [f32],
}

impl<'a> Reward<'a> {
    /// Only the loader builds one, after checking the shape and the weights against it.
    pub(crate) fn new(shape: RewardShape, weights: LeBytes<'a>) -> Self {
        Reward { shape, weights }
    }

    /// The model's sizes, options, combination mode and reward form.
    pub fn shape(&self) -> &RewardShape {
        &self.shape
    }

    /// The weights, in place in the file.
    pub fn weights(&self) -> LeBytes<'a> {
        self.weights
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.shape.disc.obs_dim
    }

    /// Window length `n` (states per evaluation).
    pub fn window(&self) -> usize {
        self.shape.disc.window
    }

    /// Number of options Ω.
    pub fn options(&self) -> usize {
        self.shape.options
    }

    /// Values in one window (`n * obs_dim`).
    pub fn window_len(&self) -> usize {
        self.shape.disc.input_len()
    }

    /// Scratch values one evaluation needs ([`RewardShape::scratch_len`]).
    pub fn scratch_len(&self) -> usize {
        self.shape.scratch_len()
    }

    /// The reward of one window (`[s_{t-n+1} .. s_t]`, oldest first, time-major), computed
    /// in `scratch` (at least [`Reward::scratch_len`] values).
    pub fn value_of_window<'s>(
        &self,
        window: &[f32],
        scratch: &'s mut [f32],
    ) -> Result<RewardOutput<'s>, EvalError> {
        let expected = self.window_len();
        if window.len() != expected {
            return Err(EvalError::WindowLen {
                expected,
                got: window.len(),
            });
        }
        check_obs(window, expected)?;
        let needed = self.scratch_len();
        // Exactly `needed` values: the core's gate argmax reads to the end of the buffer
        // it is given, so a longer one could let stale values rank when the gate is NaN.
        let capacity = scratch.len();
        let scratch = scratch
            .get_mut(..needed)
            .ok_or(EvalError::ScratchTooSmall { needed, capacity })?;
        let v = self.shape.forward(&self.weights, window, scratch)?;
        let (logits, gate) =
            self.shape
                .logits_and_gate(scratch)
                .ok_or(EvalError::ScratchTooSmall {
                    needed,
                    capacity: 0,
                })?;
        Ok(RewardOutput {
            reward: v.reward,
            top_option: v.top_option,
            logits,
            gate,
        })
    }
}

/// A reward model with fixed storage for the window (`WINDOW_CAP` values, at least
/// `n * obs_dim`) and the scratch (`SCRATCH` values). [`crate::PaperRewardRunner`] fits
/// the paper's networks.
///
/// ## State machine
/// * **Empty** (after [`RewardRunner::new`] or [`RewardRunner::reset`]): no state of the
///   current episode yet. [`RewardRunner::value`] fails with [`EvalError::NoObservation`].
/// * [`RewardRunner::observe`] with the episode's first state `s_0` fills the whole window
///   with it (`[s_0, ..., s_0]`, as the trainer pads) and moves to **Ready**.
/// * In **Ready**, each `observe(s_t)` drops the oldest state and appends `s_t`;
///   [`RewardRunner::value`] evaluates the window ending at the latest state (it may be
///   called any number of times; it does not change the window).
/// * `reset()` at every episode start returns to **Empty**.
///
/// A refused `observe` (wrong length, NaN or infinite value) leaves the window unchanged.
/// The reward of step `t` in the trainer is the value after observing `s_t`.
#[derive(Debug, Clone)]
pub struct RewardRunner<'a, const WINDOW_CAP: usize, const SCRATCH: usize> {
    reward: Reward<'a>,
    window: StateWindow<WINDOW_CAP>,
    scratch: [f32; SCRATCH],
}

impl<'a, const WINDOW_CAP: usize, const SCRATCH: usize> RewardRunner<'a, WINDOW_CAP, SCRATCH> {
    /// A runner for `reward`, in the Empty state; fails if either capacity is too small.
    pub fn new(reward: Reward<'a>) -> Result<Self, EvalError> {
        let window = Self::window_for(&reward)?;
        Ok(RewardRunner {
            reward,
            window,
            scratch: [0.0; SCRATCH],
        })
    }

    /// [`RewardRunner::new`] built in `slot` (any runner there is replaced; on an error
    /// the slot is left as it was), as [`crate::PolicyRunner::new_in`] and for the same
    /// reason: no copy of the buffers on the way.
    pub fn new_in<'s>(
        slot: &'s mut Option<Self>,
        reward: Reward<'a>,
    ) -> Result<&'s mut Self, EvalError> {
        let window = Self::window_for(&reward)?;
        Ok(slot.insert(RewardRunner {
            reward,
            window,
            scratch: [0.0; SCRATCH],
        }))
    }

    /// The empty window of `reward`, once both capacities are known to suffice.
    fn window_for(reward: &Reward<'a>) -> Result<StateWindow<WINDOW_CAP>, EvalError> {
        let needed = reward.scratch_len();
        if SCRATCH < needed {
            return Err(EvalError::ScratchTooSmall {
                needed,
                capacity: SCRATCH,
            });
        }
        StateWindow::new(reward.window(), reward.obs_dim()).map_err(|_| EvalError::WindowTooSmall {
            needed: reward.window_len(),
            capacity: WINDOW_CAP,
        })
    }

    /// The reward model evaluated.
    pub fn reward(&self) -> &Reward<'a> {
        &self.reward
    }

    /// Back to the Empty state: call at every episode start.
    pub fn reset(&mut self) {
        self.window.reset();
    }

    /// `true` in the Empty state.
    pub fn is_empty(&self) -> bool {
        self.window.is_empty()
    }

    /// Appends the newest observation to the window (see the state machine above).
    pub fn observe(&mut self, obs: &[f32]) -> Result<(), EvalError> {
        check_obs(obs, self.reward.obs_dim())?;
        Ok(self.window.push(obs)?)
    }

    /// The reward of the current window; [`EvalError::NoObservation`] in the Empty state.
    pub fn value(&mut self) -> Result<RewardOutput<'_>, EvalError> {
        let window = self.window.window().ok_or(EvalError::NoObservation)?;
        self.reward.value_of_window(window, &mut self.scratch)
    }
}
