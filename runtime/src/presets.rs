//! Fixed buffer sizes that fit the paper's networks, and runner types built from them.
//!
//! * Policy: `obs_dim <= 6`, two hidden layers of 100, up to 3 actions (4-100-100-2 for
//!   CartPole, 2-100-100-3 for MountainCar, 6-100-100-3 for Acrobot).
//! * Gaussian policy: `obs_dim <= 6`, two hidden layers of 100, up to 6 action dimensions.
//! * Reward model: the paper's discriminator (filters 5 and 5, 128 hidden units), window
//!   up to 8 states of up to 6 values (Acrobot's), up to 8 options.
//!
//! Larger networks need a [`PolicyRunner`] or [`RewardRunner`] with larger constants (the
//! runners refuse a network that does not fit, with [`crate::EvalError::ScratchTooSmall`]
//! or [`crate::EvalError::WindowTooSmall`]), or the slice APIs
//! [`crate::Policy::probs_with`] and [`crate::Reward::value_of_window`].

use gairl_core::discriminator::DiscShape;
use gairl_core::env::MAX_OBS;
use gairl_core::gaussian::GaussianShape;
use gairl_core::policy::PolicyShape;
use gairl_core::reward::{Combine, RewardForm, RewardShape};

#[cfg(feature = "gaussian")]
use crate::gaussian::GaussianRunner;
use crate::policy::PolicyRunner;
use crate::reward::RewardRunner;

/// Longest window of the paper's experiments that the presets hold.
pub const PAPER_MAX_WINDOW: usize = 8;

/// Most options the presets hold.
pub const PAPER_MAX_OPTIONS: usize = 8;

/// Scratch of the paper's policy with the most actions (3): 100 + 100 + 2 * 3 = 206.
pub const PAPER_POLICY_SCRATCH: usize = PolicyShape::paper(MAX_OBS, 3).scratch_len();

/// Window storage for [`PAPER_MAX_WINDOW`] states of [`MAX_OBS`] values.
pub const PAPER_WINDOW_CAP: usize = PAPER_MAX_WINDOW * MAX_OBS;

/// Scratch of the paper's reward model at the largest window and option count: the gate's
/// network (8 * 5 + 8 * 5 + 128 + 8 = 216) plus 2 * 8 for logits and gate = 232.
pub const PAPER_REWARD_SCRATCH: usize = RewardShape {
    disc: DiscShape::paper(PAPER_MAX_WINDOW, MAX_OBS),
    options: PAPER_MAX_OPTIONS,
    combine: Combine::Mixture,
    form: RewardForm::D,
}
.scratch_len();

/// A policy runner for the paper's policies (824 bytes of scratch).
pub type PaperPolicyRunner<'a> = PolicyRunner<'a, PAPER_POLICY_SCRATCH>;

/// Most action dimensions the Gaussian preset holds.
pub const PAPER_MAX_ACTION_DIM: usize = 6;

/// Scratch of the paper's Gaussian policy with [`PAPER_MAX_ACTION_DIM`] dimensions:
/// 100 + 100 + 6 = 206, the categorical preset's size.
pub const PAPER_GAUSSIAN_SCRATCH: usize =
    GaussianShape::paper(MAX_OBS, PAPER_MAX_ACTION_DIM).scratch_len();

/// A Gaussian policy runner for the paper's networks (824 bytes of scratch; Pendulum-v1
/// and MountainCarContinuous-v0 use 201 of its 206 values).
#[cfg(feature = "gaussian")]
#[cfg_attr(docsrs, doc(cfg(feature = "gaussian")))]
pub type PaperGaussianRunner<'a> = GaussianRunner<'a, PAPER_GAUSSIAN_SCRATCH>;

/// A reward runner for the paper's reward models (1312 bytes of window and scratch: the
/// mirrored window of 2 x 48 f32, then 232 f32; 1184 before Acrobot's 6 values).
pub type PaperRewardRunner<'a> = RewardRunner<'a, PAPER_WINDOW_CAP, PAPER_REWARD_SCRATCH>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preset_sizes() {
        assert_eq!(PAPER_POLICY_SCRATCH, 206);
        assert_eq!(PAPER_GAUSSIAN_SCRATCH, 206);
        assert_eq!(PAPER_WINDOW_CAP, 48);
        assert_eq!(PAPER_REWARD_SCRATCH, 232);
    }
}
