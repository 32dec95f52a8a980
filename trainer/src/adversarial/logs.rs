//! The per-iteration log of an adversarial run, written as CSV, JSON Lines and a curve.

use crate::formats::fsio;
use crate::formats::plot;
use crate::timing::IterTimes;
use anyhow::Result;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path as FsPath;

/// One line of the per-iteration log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// A CSV cell: the number, or empty.
fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// Writes the log as CSV and JSON Lines and plots the true return and the learned reward.
pub fn write_logs(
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

/// The log as CSV (one `gate_k` column per reward option) and as JSON Lines.
fn log_text(log: &[TrainLogRow]) -> Result<(String, String)> {
    let omega = log.first().map_or(0, |r| r.gate_load.len());
    let mut csv = String::from(
        "iteration,steps,episodes,return_mean,return_std,reward_mean,reward_std,disc_epochs,disc_loss,acc_expert,acc_novice,policy_shift,disc_shift,kl,surrogate_gain,accepted,entropy,wall_time_s",
    );
    for k in 0..omega {
        let _ = write!(csv, ",gate_{k}");
    }
    csv.push_str(IterTimes::CSV_HEADER);
    csv.push('\n');
    let mut jsonl = String::new();
    for r in log {
        let _ = write!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.3}",
            r.iteration,
            r.steps,
            r.episodes,
            r.return_mean,
            r.return_std,
            r.reward_mean,
            r.reward_std,
            r.disc_epochs,
            opt(r.disc_loss),
            opt(r.acc_expert),
            opt(r.acc_novice),
            r.policy_shift,
            r.disc_shift,
            r.kl,
            r.surrogate_gain,
            r.accepted,
            r.entropy,
            r.wall_time_s
        );
        for g in &r.gate_load {
            let _ = write!(csv, ",{g}");
        }
        csv.push_str(&r.time.csv_cells());
        csv.push('\n');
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
