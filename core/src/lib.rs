//! # gairl-core
//!
//! The `no_std`, allocation-free heart of gairl. Everything whose bits are compared across
//! targets lives here: network forward passes, the classic-control dynamics and the
//! reward-option gate. The trainer (std) and the runtime (firmware) both call these exact
//! functions, so a policy or reward evaluated on a workstation and on a microcontroller gives
//! the same bits.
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
//! * [`discriminator`]: the windowed conv discriminator and its multi-output gate.
//! * [`reward`]: reward forms and the option gate (single, mixture, top-1).
//! * [`window`]: the backward window of the last `n` states.
//! * [`env`](mod@env): the [`env::Environment`] interface, and CartPole, MountainCar and Acrobot,
//!   bit-identical to Gymnasium.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod discriminator;
pub mod env;
pub mod error;
pub mod layers;
pub mod math;
pub mod params;
pub mod policy;
pub mod reward;
pub mod window;

pub use error::Error;
