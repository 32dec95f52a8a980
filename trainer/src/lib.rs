//! # gairl-trainer
//!
//! Everything that runs on the workstation: gradients written by hand for the core's
//! networks, Adam, TRPO, rollouts, experts, demonstrations, behavioural cloning and the
//! adversarial methods (GAIRL, MixGan, OptionGan).
//!
//! Determinism: every random draw comes from a [`rng::Streams`] stream named by what it is
//! for; every parallel reduction goes through [`par`], which fixes the order of the sums
//! whatever the thread count.
#![forbid(unsafe_code)]

pub mod par;
pub mod rng;
