//! The per-iteration log of an adversarial run, written as CSV, JSON Lines and a curve.

use crate::formats::csvlog;
use crate::formats::fsio;
use crate::formats::plot;
use crate::timing::IterTimes;
use anyhow::Result;
use serde::{Deserialize, Serialize};
use std::path::Path as FsPath;

/// One line of the per-iteration log.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainLogRow {
    /// Iteration (0-based).
    pub iteration: u64,
    /// Steps in the batch.
    pub steps: usize,
    /// Episodes in the batch.
    pub episodes: usize,
    /// Mean true return of the batch.
    pub return_mean: f64,
    /// Standard deviation of the true return.
    pub return_std: f64,
    /// Mean learned reward per step.
    pub reward_mean: f64,
    /// Standard deviation of the learned reward per step.
    pub reward_std: f64,
    /// Discriminator epochs run before this iteration's policy update.
    pub disc_epochs: usize,
    /// Mean discriminator loss of those epochs (none if none ran).
    pub disc_loss: Option<f64>,
    /// Accuracy on expert windows after the update (none if none ran).
    pub acc_expert: Option<f64>,
    /// Accuracy on novice windows after the update (none if none ran).
    pub acc_novice: Option<f64>,
    /// Gate load per option on the batch (mean gate probability).
    pub gate_load: Vec<f64>,
    /// KL shift of the reward distribution caused by the policy since its phase began.
    pub policy_shift: f64,
    /// KL shift caused by this iteration's discriminator epochs (0 if none ran).
    pub disc_shift: f64,
    /// Mean KL of the TRPO step.
    pub kl: f64,
    /// Surrogate improvement of the TRPO step.
    pub surrogate_gain: f64,
    /// Whether TRPO accepted its step.
    pub accepted: bool,
    /// Mean entropy (nats) of the policy that sampled the batch (absent in older logs).
    #[serde(default)]
    pub entropy: f64,
    /// Wall time since the start, in seconds.
    pub wall_time_s: f64,
    /// Seconds per part of the iteration (wall times, excluded from determinism checks;
    /// absent in older logs).
    #[serde(default)]
    pub time: IterTimes,
}

/// Writes the log as CSV and JSON Lines and plots the true return and the learned reward.
pub(crate) fn write_logs(
    out: &FsPath,
    log: &[TrainLogRow],
    title: &str,
    expert_level: Option<f64>,
) -> Result<()> {
    let (csv, jsonl) = log_text(log)?;
    fsio::write_atomic(&out.join("log.csv"), csv.as_bytes())?;
    fsio::write_atomic(&out.join("log.jsonl"), jsonl.as_bytes())?;
    let panels = curve_panels(log, title, expert_level);
    plot::write_svg(
        &out.join("curve.svg"),
        &plot::Figure {
            title: String::new(),
            panels,
            columns: 2,
        },
    )?;
    Ok(())
}

/// A line of `log.csv`: a [`TrainLogRow`]'s scalar fields, floats as `Display` writes
/// them and the wall time to the millisecond, then one `gate_k` column per reward option.
#[derive(Serialize)]
struct TrainCsvRow {
    iteration: u64,
    steps: usize,
    episodes: usize,
    #[serde(serialize_with = "csvlog::display")]
    return_mean: f64,
    #[serde(serialize_with = "csvlog::display")]
    return_std: f64,
    #[serde(serialize_with = "csvlog::display")]
    reward_mean: f64,
    #[serde(serialize_with = "csvlog::display")]
    reward_std: f64,
    disc_epochs: usize,
    #[serde(serialize_with = "csvlog::display_or_empty")]
    disc_loss: Option<f64>,
    #[serde(serialize_with = "csvlog::display_or_empty")]
    acc_expert: Option<f64>,
    #[serde(serialize_with = "csvlog::display_or_empty")]
    acc_novice: Option<f64>,
    #[serde(serialize_with = "csvlog::display")]
    policy_shift: f64,
    #[serde(serialize_with = "csvlog::display")]
    disc_shift: f64,
    #[serde(serialize_with = "csvlog::display")]
    kl: f64,
    #[serde(serialize_with = "csvlog::display")]
    surrogate_gain: f64,
    accepted: bool,
    #[serde(serialize_with = "csvlog::display")]
    entropy: f64,
    #[serde(serialize_with = "csvlog::millis")]
    wall_time_s: f64,
}

impl From<&TrainLogRow> for TrainCsvRow {
    fn from(r: &TrainLogRow) -> Self {
        TrainCsvRow {
            iteration: r.iteration,
            steps: r.steps,
            episodes: r.episodes,
            return_mean: r.return_mean,
            return_std: r.return_std,
            reward_mean: r.reward_mean,
            reward_std: r.reward_std,
            disc_epochs: r.disc_epochs,
            disc_loss: r.disc_loss,
            acc_expert: r.acc_expert,
            acc_novice: r.acc_novice,
            policy_shift: r.policy_shift,
            disc_shift: r.disc_shift,
            kl: r.kl,
            surrogate_gain: r.surrogate_gain,
            accepted: r.accepted,
            entropy: r.entropy,
            wall_time_s: r.wall_time_s,
        }
    }
}

/// A [`TrainLogRow`] as a CSV line: its scalars, then its gate loads.
fn csv_row(r: &TrainLogRow) -> (TrainCsvRow, csvlog::Numbered<'_>) {
    let gates = csvlog::Numbered {
        prefix: "gate",
        values: &r.gate_load,
    };
    (TrainCsvRow::from(r), gates)
}

/// The log as CSV (one `gate_k` column per reward option) and as JSON Lines.
fn log_text(log: &[TrainLogRow]) -> Result<(String, String)> {
    let rows: Vec<_> = log.iter().map(csv_row).collect();
    let blank = TrainLogRow::default();
    let csv = csvlog::to_csv(&rows, &csv_row(&blank))?;
    let mut jsonl = String::new();
    for r in log {
        jsonl.push_str(&serde_json::to_string(r)?);
        jsonl.push('\n');
    }
    Ok((csv, jsonl))
}

/// The curve's panels: the true return against the expert's level, and the learned reward
/// with the gate's load per option.
fn curve_panels(log: &[TrainLogRow], title: &str, expert_level: Option<f64>) -> Vec<plot::Panel> {
    let omega = log.first().map_or(0, |r| r.gate_load.len());
    let x: Vec<f64> = log.iter().map(|r| r.iteration as f64).collect();
    let ret = plot::Series::new(
        "true return",
        x.clone(),
        log.iter().map(|r| r.return_mean).collect(),
    )
    .with_band(
        log.iter().map(|r| r.return_mean - r.return_std).collect(),
        log.iter().map(|r| r.return_mean + r.return_std).collect(),
    );
    let mut panels = vec![plot::Panel {
        title: title.into(),
        x_label: "iteration".into(),
        y_label: "true return".into(),
        series: vec![ret],
        hlines: expert_level
            .map(|e| vec![("expert".to_string(), e)])
            .unwrap_or_default(),
        y_range: None,
    }];
    let mut gate = Vec::new();
    for k in 0..omega {
        gate.push(plot::Series::new(
            format!("option {k}"),
            x.clone(),
            log.iter().map(|r| r.gate_load[k]).collect(),
        ));
    }
    panels.push(plot::Panel {
        title: "learned reward and gate load".into(),
        x_label: "iteration".into(),
        y_label: "mean reward per step / gate load".into(),
        series: std::iter::once(plot::Series::new(
            "reward",
            x.clone(),
            log.iter().map(|r| r.reward_mean).collect(),
        ))
        .chain(if omega > 1 { gate } else { Vec::new() })
        .collect(),
        hlines: Vec::new(),
        y_range: None,
    });
    panels
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `log.csv` and `log.jsonl` hold the same rows: each column its field's value.
    #[test]
    fn csv_columns_hold_the_fields_they_name() {
        let row = |i: u64, disc: Option<f64>| TrainLogRow {
            iteration: i,
            steps: 4000 + i as usize,
            episodes: 20,
            return_mean: 0.1 + 0.2,
            return_std: 1.0 / 3.0,
            reward_mean: -2.5e-10,
            reward_std: 7.0,
            disc_epochs: usize::from(disc.is_some()),
            disc_loss: disc,
            acc_expert: disc.map(|d| d / 2.0),
            acc_novice: None,
            gate_load: vec![0.25, 0.75 + i as f64],
            policy_shift: 1e-300,
            disc_shift: 3.5,
            kl: 0.01,
            surrogate_gain: -0.125,
            accepted: i.is_multiple_of(2),
            entropy: 0.693,
            wall_time_s: 12.34567,
            time: IterTimes::default(),
        };
        let (csv, jsonl) = log_text(&[row(0, Some(0.69)), row(1, None)]).unwrap();
        assert!(csv.starts_with("iteration,steps,"), "{csv}");
        csvlog::assert_same_records(&csv, &jsonl, Some(("gate_", "gate_load")));
    }
}
