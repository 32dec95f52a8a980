//! # gairl-core
//!
//! The `no_std`, allocation-free heart of gairl. Everything whose bits are compared across
//! targets lives here: network forward passes, the classic-control dynamics and the
//! reward-option gate. The trainer (std) and the runtime (firmware) both call these exact
//! functions, so a policy or reward evaluated on a workstation and on a microcontroller gives
//! the same bits.
//!
//! ## Example: a policy from a slice of weights
//! No allocation: the weights are any [`params::Params`] (here a `[f32]` array; on firmware
//! little-endian bytes read in place from flash) and the caller owns the scratch buffer.
//! ```
//! use gairl_core::math::Activation;
//! use gairl_core::policy::{self, PolicyShape};
//!
//! // CartPole: 4 observations, two hidden layers of 8 tanh units, 2 actions.
//! let shape = PolicyShape { obs_dim: 4, hidden: [8, 8], n_actions: 2, activation: Activation::Tanh };
//! let weights = [0.01f32; 4 * 8 + 8 + 8 * 8 + 8 + 8 * 2 + 2];
//! assert_eq!(weights.len(), shape.param_count());
//! let mut scratch = [0.0f32; 8 + 8 + 2 + 2];
//! assert_eq!(scratch.len(), shape.scratch_len());
//!
//! let probs = shape.forward(&weights[..], &[0.01, 0.0, -0.02, 0.1], &mut scratch)?;
//! assert!((probs[0] + probs[1] - 1.0).abs() < 1e-6);
//! let action = policy::greedy(probs);       // or policy::sample(probs, u) with u in [0, 1)
//! assert!(action < 2);
//! # Ok::<(), gairl_core::Error>(())
//! ```
//!
//! ## Determinism rules
//! * Transcendental functions go through [`libm`] or through the functions in [`math`], which
//!   are built only from `+ - * /`, comparisons and bit operations.
//! * No fused multiply-add anywhere (Rust never contracts `a * b + c` on its own).
//! * Every sum runs in one documented order; loops run over independent outputs so that the
//!   compiler can vectorise *across* sums without reordering any of them.
//!
//! ## Layout
//! * [`math`]: activations (tanh, sigmoid, softplus, softmax, ...).
//! * [`params`]: where weights come from: `&[f32]` in RAM or little-endian bytes in flash.
//! * [`layers`]: dense and 1-D convolution layers, with the weight layout they read.
//! * [`policy`]: the categorical MLP policy.
//! * [`policy_options`]: Ω policy heads chosen by a reward gate (OptionGan policy options).
//! * [`gaussian`]: the diagonal Gaussian head for continuous actions, on the same MLP.
//! * [`discriminator`]: the windowed conv discriminator and its multi-output gate.
//! * [`reward`]: reward forms and the option gate (single, mixture, top-1).
//! * [`window`]: the backward window of the last `n` states.
//! * [`env`](mod@env): the [`env::Environment`] interface, and CartPole, MountainCar, Acrobot,
//!   Pendulum and MountainCarContinuous, bit-identical to Gymnasium.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![cfg_attr(docsrs, feature(doc_cfg))]

pub mod discriminator;
pub mod env;
pub mod error;
pub mod gaussian;
pub mod int8;
pub mod layers;
pub mod math;
pub mod params;
pub mod policy;
pub mod policy_options;
pub mod reward;
pub mod window;

pub use error::Error;
