//! The experts' training logs in a report: read from each expert's `log.jsonl`, drawn as
//! the first panel of a learning-curve figure (the experiments with one expert per seed:
//! Acrobot-v1 and the continuous tasks).

use super::super::{Expert, RunResult};
use super::curves::{CURVES_HEADER, CurveFigure, curve_lines, curves_csv, panel, references};
use super::stats::curve_of;
use crate::formats::plot::Figure;
use crate::rl::expert::ExpertLogRow;
use anyhow::{Context, Result};
use gairl_core::env::EnvId;

/// An expert with its training log (`log.jsonl` in its folder).
pub struct LoggedExpert<'a> {
    /// The expert.
    pub expert: &'a Expert,
    /// Its training log, one row per iteration.
    pub log: Vec<ExpertLogRow>,
}

/// The experts of `env` among `experts`, with their training logs.
pub fn read(experts: &[Expert], env: EnvId) -> Result<Vec<LoggedExpert<'_>>> {
    experts
        .iter()
        .filter(|e| e.env == env)
        .map(read_log)
        .collect()
}

fn read_log(e: &Expert) -> Result<LoggedExpert<'_>> {
    let path = e.dir.join("log.jsonl");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    let log = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).with_context(|| format!("{}: bad line", path.display())))
        .collect::<Result<_>>()?;
    Ok(LoggedExpert { expert: e, log })
}

/// `figure` drawn with the experts' batch true return (mean over seeds, min-max band) as
/// its first panel, all panels on one y range, and its lines of `curves.csv` (without the
/// header), the experts' named `expert_group`.
pub fn figure_with_experts(
    figure: &CurveFigure,
    logged: &[LoggedExpert<'_>],
    expert_group: &str,
    experts: &[Expert],
    results: &[RunResult],
) -> (Figure, String) {
    let env = figure.panels.first().map_or(EnvId::CartPoleV0, |p| p.env);
    let logs: Vec<Vec<(u64, f64)>> = logged
        .iter()
        .map(|e| e.log.iter().map(|l| (l.iteration, l.return_mean)).collect())
        .collect();
    let expert_curve = curve_of(&logs);
    let csv = curves_csv(std::slice::from_ref(figure), results);
    let lines = csv.strip_prefix(CURVES_HEADER).unwrap_or(&csv).to_string()
        + &curve_lines(expert_group, &expert_curve);
    let mut fig = figure.render(results, experts);
    let title = format!("TRPO expert, true reward ({} seeds)", logged.len());
    let series = vec![("mean over seeds".to_string(), expert_curve)];
    fig.panels
        .insert(0, panel(title, series, references(experts, env)));
    (fig.with_shared_y(), lines)
}
