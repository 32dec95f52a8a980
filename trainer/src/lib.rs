//! # gairl-trainer
//!
//! Everything that runs on the workstation: gradients written by hand for the core's
//! networks, Adam, TRPO, rollouts, experts, demonstrations, behavioural cloning and the
//! adversarial methods (GAIRL, MixGan, OptionGan).
//!
//! ## The layers, from the bottom up
//!
//! Each layer uses only the ones above it in this list (and the `gairl-core` crate, whose
//! forward passes are the ones the runtime evaluates on firmware).
//!
//! * **Foundations.** [`rng`]: every random draw comes from a [`rng::Streams`] stream named
//!   by what it is for (seed, purpose, iteration, index). [`par`]: every parallel
//!   reduction fixes the order of its sums whatever the thread count. [`timing`]: wall
//!   seconds per part of an iteration. [`limits`]: the
//!   memory and size budgets checked before anything runs. [`env`](mod@env): environments by
//!   name.
//! * **Gradients** ([`grad`]): hand-written backward passes of the core's policy,
//!   discriminator and reward networks, the trainer's losses, the networks' initial
//!   parameters and the fixed-order matrix products ([`grad::linalg`]) they use.
//! * **Data** ([`data`]): episodes rolled out from a policy in parallel, expert
//!   demonstrations and their validation, evaluation on the true reward; all of it on an
//!   [`env_source::EnvSource`], a registered environment or a user's own, whose episodes
//!   are checked step by step (and which runs them, so it sits in this layer).
//! * **File formats** ([`formats`]): model files (written with the runtime's encoder),
//!   NumPy `.npz`, atomic file output, SVG plots, output-path checks. Used by every layer
//!   below this one to read and write.
//! * **Reinforcement learning** ([`rl`]): the policy learner (advantages, baselines, the
//!   TRPO step, Adam), and the expert, which is that learner on the true reward.
//! * **Methods that learn from demonstrations**: [`bc`] (behavioural cloning, from the
//!   demonstrations' actions) and [`adversarial`] (GAIRL, MixGan, OptionGan: a reward
//!   learned from the demonstrations' states, alternated with the policy learner on the
//!   schedules of [`adversarial::schedule`]).
//! * **Runs** ([`run`]): what every long-running command shares: its locked output
//!   folder, checkpoints, Ctrl-C, the progress bar.
//! * **Front ends**: [`api`] (the library: every command's work on any environment,
//!   a user's crate's own included), [`cli`] (the `gairl` commands), [`experiment`] (the paper's tables and
//!   figures as many resumable runs, in process or on Slurm), [`fixtures`] (the golden
//!   models and expected outputs of `fixtures/`), [`quantize`] (int8 model files calibrated
//!   on demonstration states, and what quantisation costs).
#![deny(unsafe_code)]
#![deny(missing_docs)]

pub mod adversarial;
pub mod api;
pub mod bc;
pub mod cli;
pub mod data;
pub mod env;
pub mod env_source;
pub mod experiment;
pub mod fixtures;
pub mod formats;
#[doc(hidden)]
pub mod fuzzing;
pub mod grad;
pub mod limits;
pub mod par;
pub mod quantize;
pub mod rl;
pub mod rng;
pub mod run;
pub mod timing;
pub mod variants;
