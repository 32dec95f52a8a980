//! How alike a reward model's options are: the mean squared correlation between their
//! outputs `D` over every window of the expert's demonstrations (what the
//! mutual-information penalty minimises).

use super::super::{Expert, RunResult};
use crate::formats::model;
use anyhow::{Result, bail};

/// The correlation of each run's final reward model (runs without a gate left out).
pub fn per_run(runs: &[&RunResult], expert: &Expert) -> Result<Vec<f64>> {
    let per: Vec<Option<f64>> = runs
        .iter()
        .map(|r| option_correlation(r, expert))
        .collect::<Result<_>>()?;
    Ok(per.into_iter().flatten().collect())
}

/// Mean squared correlation between the reward options' outputs `D` over every window of
/// the expert's demonstrations (option logits collected here, correlated as in training),
/// for the model of run `r` (`None` without a gate).
fn option_correlation(r: &RunResult, expert: &Expert) -> Result<Option<f64>> {
    let spec = model::load(&r.dir.join("model.gairl"))?;
    let Some(reward) = spec.reward else {
        bail!("{}: no reward model", r.dir.display());
    };
    let shape = reward.shape;
    if !shape.has_gate() {
        return Ok(None);
    }
    let (d, n, omega) = (shape.disc.obs_dim, shape.disc.window, shape.options);
    let windows = crate::adversarial::path_windows(&expert.demos.to_paths(), d, n);
    let mut scratch = vec![0.0f32; shape.scratch_len()];
    let mut logits = Vec::new();
    for w in windows.chunks_exact(n * d) {
        shape.forward(&reward.weights[..], w, &mut scratch)?;
        let (z, _) = shape
            .logits_and_gate(&scratch)
            .ok_or_else(|| anyhow::anyhow!("scratch too short"))?;
        logits.extend_from_slice(z);
    }
    Ok(Some(crate::grad::reward_loss::options_mean_sq_correlation(
        &logits, omega,
    )))
}
