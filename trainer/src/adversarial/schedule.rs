//! When to update the discriminator and when the policy.
//!
//! * [`Schedule::Fixed`]: `epochs` discriminator epochs every `every` TRPO iterations (the
//!   paper: 3 epochs to 6 updates; the authors' submitted code: 2 every 6).
//! * [`Schedule::Adaptive`]: the rule the paper proposes in section 3.3.3 but never ran.
//!   The policy phase goes on while the shift its updates cause in the distribution of
//!   rewards (the reward function fixed, the samples moving) stays below
//!   `xi_policy * (the shift of the last discriminator phase)`; then the discriminator phase
//!   goes on, epoch by epoch on the latest samples, while the shift *it* causes (the samples
//!   fixed, the reward function moving) stays below `xi_disc * (the shift of the last policy
//!   phase)`. Each side runs until it has moved the rewards about as much as the other side
//!   last did. The first phases, with no history, use the constants `initial_*`.
//!
//! Shifts are `KL(P || Q)` between Normal fits of the per-step rewards (moment matching), as
//! the authors' later code estimated them: cheap, and defined for any batch.

use serde::{Deserialize, Serialize};

/// Mean and standard deviation of a reward sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RewardDist {
    /// Mean.
    pub mean: f64,
    /// Standard deviation (floored at 1e-6 so every KL is finite).
    pub std: f64,
}

impl RewardDist {
    /// The Normal fit of `rewards`.
    pub fn fit(rewards: &[f64]) -> Self {
        let (mean, std, _, _) = crate::data::eval::stats(rewards);
        RewardDist {
            mean,
            std: std.max(1e-6),
        }
    }

    /// `KL(self || other)` between the two Normals.
    pub fn kl(&self, other: &RewardDist) -> f64 {
        let (m0, s0, m1, s1) = (self.mean, self.std, other.mean, other.std);
        libm::log(s1 / s0) + (s0 * s0 + (m0 - m1) * (m0 - m1)) / (2.0 * s1 * s1) - 0.5
    }
}

/// The update schedule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind", deny_unknown_fields)]
pub enum Schedule {
    /// `epochs` discriminator epochs before every `every`-th TRPO iteration.
    Fixed {
        /// Discriminator epochs per update.
        epochs: usize,
        /// TRPO iterations per discriminator update.
        every: u64,
    },
    /// The paper's proposed adaptive rule (module docs).
    Adaptive {
        /// `ξ̂`: the policy phase's budget as a multiple of the last discriminator shift.
        xi_policy: f64,
        /// `ξ̂'`: the discriminator phase's budget as a multiple of the last policy shift.
        xi_disc: f64,
        /// Budget of the first policy phase.
        initial_policy_kl: f64,
        /// Budget of the first discriminator phase.
        initial_disc_kl: f64,
        /// Most discriminator epochs in one phase.
        max_disc_epochs: usize,
        /// Most TRPO iterations in one phase.
        max_policy_iters: u64,
    },
}

impl Default for Schedule {
    fn default() -> Self {
        Schedule::Fixed {
            epochs: 3,
            every: 6,
        }
    }
}

impl Schedule {
    /// The adaptive schedule with its default constants.
    pub fn adaptive() -> Self {
        Schedule::Adaptive {
            xi_policy: 1.0,
            xi_disc: 1.0,
            initial_policy_kl: 0.05,
            initial_disc_kl: 0.5,
            max_disc_epochs: 10,
            max_policy_iters: 10,
        }
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<(), String> {
        match *self {
            Schedule::Fixed { epochs, every } => {
                if every == 0 {
                    return Err("schedule.every must be at least 1".into());
                }
                if epochs == 0 {
                    return Err("schedule.epochs must be at least 1".into());
                }
            }
            Schedule::Adaptive {
                xi_policy,
                xi_disc,
                initial_policy_kl,
                initial_disc_kl,
                max_disc_epochs,
                max_policy_iters,
            } => {
                for (name, v) in [
                    ("xi_policy", xi_policy),
                    ("xi_disc", xi_disc),
                    ("initial_policy_kl", initial_policy_kl),
                    ("initial_disc_kl", initial_disc_kl),
                ] {
                    if !(v > 0.0 && v.is_finite()) {
                        return Err(format!("schedule.{name} must be positive, got {v}"));
                    }
                }
                if max_disc_epochs == 0 || max_policy_iters == 0 {
                    return Err(
                        "schedule.max_disc_epochs and max_policy_iters must be at least 1".into(),
                    );
                }
            }
        }
        Ok(())
    }
}

/// The adaptive schedule's memory between iterations (part of a checkpoint).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct AdaptiveState {
    /// Rewards of the first batch of the current policy phase, under the current reward.
    pub phase_start: Option<RewardDist>,
    /// TRPO iterations in the current policy phase.
    pub policy_iters: u64,
    /// Shift caused by the last completed policy phase.
    pub last_policy_shift: Option<f64>,
    /// Shift caused by the last discriminator phase.
    pub last_disc_shift: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_kl_hand_values() {
        let a = RewardDist {
            mean: 0.0,
            std: 1.0,
        };
        let b = RewardDist {
            mean: 1.0,
            std: 2.0,
        };
        assert_eq!(a.kl(&a), 0.0);
        // log 2 + (1 + 1) / 8 - 1/2
        assert!((a.kl(&b) - (core::f64::consts::LN_2 + 0.25 - 0.5)).abs() < 1e-12);
        let f = RewardDist::fit(&[1.0, 1.0, 1.0]);
        assert!(f.kl(&f).abs() < 1e-12 && f.std > 0.0);
    }
}
