//! Reinforcement learning on a given reward: the policy learner (advantages, TRPO step,
//! baseline refit), the optimisers and value baselines it uses, and the expert, which is
//! this learner on the environment's true reward.
//!
//! Depends on [`crate::grad`] (policy gradients, Fisher-vector products) and
//! [`crate::data::rollout`] (the batches it learns from).

pub mod adam;
pub mod baseline;
pub mod expert;
pub mod obs_norm;
pub mod pg;
pub mod trpo;
pub mod trpo_gaussian;
pub mod trpo_options;
pub mod value;
pub mod written;
