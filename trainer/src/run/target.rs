//! Stopping a run once it reaches a target return (`--target R`), so a user does not pay for
//! the iterations after the expert level.
//!
//! The criterion is the batch's mean true return: the episodes each iteration samples
//! anyway, from the policy being trained (with sampled actions), so judging costs nothing.
//! The run stops after the first iteration whose batch mean is at least the target; that
//! iteration's checkpoint and logs are written as usual, and the summary says where it
//! stopped and on what it was judged.

use crate::timing::{IterTimes, RunTimes};
use serde::{Deserialize, Serialize};

/// What the target stop is judged on (stated in every summary that has a target).
pub const JUDGED_ON: &str = "batch mean true return (sampled actions of the policy being trained)";

/// What a run with a target did, for its summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetStop {
    /// The target return.
    pub target: f64,
    /// What was compared with the target ([`JUDGED_ON`]).
    pub judged_on: String,
    /// The iteration (0-based) whose batch first reached the target, if one did.
    pub reached_at: Option<u64>,
}

impl TargetStop {
    /// The stop of a run with `target` whose batch means, in iteration order, are `means`.
    pub fn new(target: f64, means: impl IntoIterator<Item = f64>) -> TargetStop {
        TargetStop {
            target,
            judged_on: JUDGED_ON.into(),
            reached_at: means
                .into_iter()
                .position(|m| m >= target)
                .map(|i| i as u64),
        }
    }
}

/// What a run's summary says of its time and its target, from its log rows (`row` gives a
/// row's wall-time parts and batch mean true return): the parts summed over the
/// iterations, the final log writing and evaluation (`logs_s`, `eval_s`), and, for a run
/// with a target, where the batch mean first reached it.
pub fn summary_parts<R>(
    rows: &[R],
    row: impl Fn(&R) -> (&IterTimes, f64),
    (logs_s, eval_s): (f64, f64),
    target: Option<f64>,
) -> (RunTimes, Option<TargetStop>) {
    let time = RunTimes {
        iterations: IterTimes::sum(rows.iter().map(|r| row(r).0)),
        logs_s,
        eval_s,
        cpu: Some(crate::grad::cpu::chosen()),
    };
    let stop = target.map(|t| TargetStop::new(t, rows.iter().map(|r| row(r).1)));
    (time, stop)
}

/// Whether a run with `target` (none: never) whose latest batch mean is `last` is done.
pub fn reached(target: Option<f64>, last: Option<f64>) -> bool {
    matches!((target, last), (Some(t), Some(m)) if m >= t)
}

/// Checks a target from a configuration or the command line.
pub fn validate(target: Option<f64>) -> Result<(), String> {
    match target {
        Some(t) if !t.is_finite() => Err(format!("target must be a finite return, got {t}")),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_stops_at_its_first_batch_at_the_target() {
        assert!(!reached(None, Some(500.0)));
        assert!(!reached(Some(475.0), None));
        assert!(!reached(Some(475.0), Some(474.9)));
        assert!(reached(Some(475.0), Some(475.0)));
        let s = TargetStop::new(475.0, [20.0, 480.0, 490.0]);
        assert_eq!(s.reached_at, Some(1));
        assert_eq!(TargetStop::new(475.0, [20.0]).reached_at, None);
        assert!(validate(Some(f64::NAN)).is_err());
        assert!(validate(Some(-110.0)).is_ok() && validate(None).is_ok());
    }
}
