//! Adversarial inverse RL from expert states: GAIRL, MixGan and OptionGan.
//!
//! Each iteration collects a batch with the current policy, runs the discriminator updates
//! the [`Schedule`](schedule::Schedule) asks for, scores every step with the reward model as it is at that
//! point, and takes one TRPO step on those rewards.
//!
//! Windows: step `t` of a path (action `a_t` from `s_t` to `s_{t+1}`) is rewarded with the
//! reward model's value on the backward window ending at `s_{t+1}`; the discriminator is
//! trained on the same windows (ending at `s_1 .. s_T`) of expert and novice paths, built by
//! [`gairl_core::window::path_window`], which repeats `s_0` at the start of a path exactly as
//! the runtime's `StateWindow` does. (The authors' code trained on forward windows and
//! rewarded `n` copies of one state.)
//!
//! By concern: `config` the settings ([`TrainConfig`]), `reward` the reward learner and its
//! data, `disc_phase` the discriminator's updates within one iteration, `train` the run
//! (its state and iteration step, driven by [`crate::run::driver`]), `logs` what a run
//! records. [`schedule`] decides when each side learns. [`frozen`] trains a fresh policy
//! on a finished run's reward, frozen (`gairl train-on-reward`).

mod config;
mod disc_phase;
pub mod frozen;
mod logs;
mod reward;
pub mod schedule;
mod train;

pub use config::{Algo, PolicyOptions, TrainConfig};
pub use logs::TrainLogRow;
pub(crate) use logs::write_logs;
pub use reward::{DiscData, EpochStats, RewardLearner};
pub(crate) use reward::{path_windows, score_paths};
pub use train::{TrainState, TrainSummary, run, run_in, run_until};
