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

pub mod adam;
pub mod baseline;
pub mod bc;
pub mod cli;
pub mod demos;
pub mod eval;
pub mod experiment;
pub mod expert;
pub mod fixtures;
pub mod fsio;
#[doc(hidden)]
pub mod fuzzing;
pub mod grad;
pub mod init;
pub mod irl;
pub mod limits;
pub mod linalg;
pub mod model;
pub mod npz;
pub mod outputs;
pub mod par;
pub mod pg;
pub mod plot;
pub mod quantize;
pub mod rng;
pub mod rollout;
pub mod run;
pub mod schedule;
pub mod trpo;
pub mod value;
