//! What the learners consume and produce: episodes rolled out from a policy, expert
//! demonstrations (recorded, loaded, validated) and evaluation on the true reward.
//!
//! Depends on the core's environments and forward passes, [`crate::rng`] and
//! [`crate::par`]; the demonstrations' files use [`crate::formats`].

pub mod demos;
pub mod eval;
pub mod rollout;
