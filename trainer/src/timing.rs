//! Where an iteration's wall time goes: seconds per part (rollouts, advantages, the TRPO
//! step's parts, the baseline fit, the discriminator, reward scoring, the checkpoint).
//!
//! These are wall times, so they differ from run to run: they live in their own `time`
//! field of each log row and summary, which every bit comparison leaves out (as it leaves
//! out `wall_time_s`). Measuring reads a clock only, it never changes what is computed.

use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Seconds spent in each part of one iteration (or, summed, of a whole run).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct IterTimes {
    /// Rolling out the batch.
    pub rollout_s: f64,
    /// Discriminator epochs (adversarial runs).
    pub disc_s: f64,
    /// Scoring the batch with the learned reward (adversarial runs).
    pub reward_s: f64,
    /// Baseline predictions, advantages and returns.
    pub advantages_s: f64,
    /// TRPO: the forward passes of the batch and the surrogate gradient.
    pub policy_grad_s: f64,
    /// TRPO: conjugate gradient and the step size `x^T F x`, their Fisher-vector products
    /// included.
    pub cg_s: f64,
    /// TRPO: the Fisher-vector products alone (part of `cg_s`).
    pub fvp_s: f64,
    /// Fisher-vector products computed.
    pub fvps: u64,
    /// TRPO: the backtracking line search.
    pub line_search_s: f64,
    /// Refitting the baseline (linear or MLP) on the batch. The fit runs beside the TRPO
    /// step when a second thread is free, so on more than one thread its time overlaps the
    /// step's parts (which then add up to more than the iteration took).
    pub baseline_s: f64,
    /// Writing the checkpoint after the iteration.
    pub checkpoint_s: f64,
}

impl IterTimes {
    /// Adds `other`'s times and counts to these.
    pub fn add(&mut self, other: &IterTimes) {
        self.rollout_s += other.rollout_s;
        self.disc_s += other.disc_s;
        self.reward_s += other.reward_s;
        self.advantages_s += other.advantages_s;
        self.policy_grad_s += other.policy_grad_s;
        self.cg_s += other.cg_s;
        self.fvp_s += other.fvp_s;
        self.fvps += other.fvps;
        self.line_search_s += other.line_search_s;
        self.baseline_s += other.baseline_s;
        self.checkpoint_s += other.checkpoint_s;
    }

    /// The parts' sum (the Fisher-vector products are inside `cg_s`, so they are not added
    /// again): the iteration's time on one thread; on more, the baseline's fit overlaps the
    /// TRPO step (see `baseline_s`).
    pub fn total_s(&self) -> f64 {
        self.rollout_s
            + self.disc_s
            + self.reward_s
            + self.advantages_s
            + self.policy_grad_s
            + self.cg_s
            + self.line_search_s
            + self.baseline_s
            + self.checkpoint_s
    }

    /// The sum over `rows`.
    pub fn sum<'a>(rows: impl IntoIterator<Item = &'a IterTimes>) -> IterTimes {
        let mut total = IterTimes::default();
        for r in rows {
            total.add(r);
        }
        total
    }
}

/// A run's time totals for its summary: the parts summed over every iteration, the final
/// log writing and evaluation, and what the target stop decided.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunTimes {
    /// The iterations' parts, summed.
    pub iterations: IterTimes,
    /// Writing the logs and curves at the end.
    pub logs_s: f64,
    /// The final evaluation.
    pub eval_s: f64,
    /// The instruction set the batched kernels ran on (`null` in summaries written before
    /// it was recorded). Both paths give the same bits, so it sits here with the times,
    /// outside every bit comparison.
    pub cpu: Option<crate::grad::cpu::CpuPath>,
}

/// Seconds since the last lap (or the start): one clock read per call.
#[derive(Debug)]
pub struct Laps(Instant);

impl Laps {
    /// Starts timing now.
    pub fn start() -> Laps {
        Laps(Instant::now())
    }

    /// Seconds since the previous call (or [`Laps::start`]); restarts the lap.
    pub fn lap(&mut self) -> f64 {
        let now = Instant::now();
        let s = now.duration_since(self.0).as_secs_f64();
        self.0 = now;
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_add_every_part_and_the_total_leaves_fvps_inside_cg() {
        let one = IterTimes {
            rollout_s: 1.0,
            cg_s: 2.0,
            fvp_s: 1.5,
            fvps: 11,
            checkpoint_s: 0.25,
            ..IterTimes::default()
        };
        let two = IterTimes::sum([&one, &one]);
        assert_eq!(two.rollout_s, 2.0);
        assert_eq!(two.fvps, 22);
        assert_eq!(two.fvp_s, 3.0);
        assert_eq!(one.total_s(), 3.25);
        let mut l = Laps::start();
        assert!(l.lap() >= 0.0);
    }
}
