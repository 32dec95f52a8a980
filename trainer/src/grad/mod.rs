//! Hand-written gradients for the core's networks and the trainer's losses.
//!
//! Conventions shared by every function here:
//! * parameters are the core's flat `f32` arrays, laid out as `gairl_core::layers` says;
//! * gradients are flat `f64` arrays of the same layout and length, and functions *add*
//!   into them (callers zero them), so per-chunk sums can be combined with
//!   [`crate::par::chunked_sum`] in a fixed order;
//! * samples are processed in index order.
//!
//! [`cpu`] chooses the instruction set the batched kernels run on (the same bits on each).
//! [`policy`] is the categorical policy's, [`gaussian`] the diagonal Gaussian policy's (on
//! the same MLP passes). [`linalg`] holds the batched matrix products in one fixed summation
//! order and [`init`] the networks' initial parameters. Depends only on the core and
//! [`crate::par`]/[`crate::rng`].

// The one module with `unsafe`: the calls into the AVX2 builds of the kernels.
#[allow(unsafe_code)]
pub mod cpu;
pub mod disc;
pub mod gaussian;
pub mod init;
pub mod linalg;
pub(crate) mod net_passes;
pub mod policy;
pub mod reward_loss;
