//! Evaluating a policy on the true reward.

use crate::rng::{Purpose, Streams};
use crate::rollout::{self, Actor, BatchSize};
use gairl_core::env::EnvId;
use gairl_core::policy::PolicyShape;
use serde::{Deserialize, Serialize};

/// Mean and spread of the true return over evaluation episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalResult {
    /// Environment.
    pub env: String,
    /// Episodes run.
    pub episodes: usize,
    /// Most likely actions instead of samples.
    pub greedy: bool,
    /// Seed of the evaluation streams.
    pub seed: u64,
    /// Mean true return.
    pub mean: f64,
    /// Population standard deviation of the return.
    pub std: f64,
    /// Smallest return.
    pub min: f64,
    /// Largest return.
    pub max: f64,
    /// Mean episode length.
    pub mean_length: f64,
    /// Every episode's return, in order.
    pub returns: Vec<f64>,
}

/// Summary statistics `(mean, population std, min, max)` of `v` (zeros when empty).
pub fn stats(v: &[f64]) -> (f64, f64, f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0, 0.0, 0.0);
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (mean, libm::sqrt(var), min, max)
}

/// Runs `episodes` episodes of `env` from the `(Eval, 0, k)` streams of `seed`.
pub fn evaluate(
    env: EnvId,
    shape: &PolicyShape,
    params: &[f32],
    episodes: usize,
    seed: u64,
    greedy: bool,
) -> EvalResult {
    let actor = Actor::Policy {
        shape,
        params,
        greedy,
    };
    let paths = rollout::collect(
        env,
        actor,
        &Streams::new(seed),
        Purpose::Eval,
        0,
        BatchSize::Episodes(episodes),
    );
    let returns: Vec<f64> = paths.iter().map(|p| p.true_return()).collect();
    let (mean, std, min, max) = stats(&returns);
    let mean_length = paths.iter().map(|p| p.len() as f64).sum::<f64>() / paths.len().max(1) as f64;
    EvalResult {
        env: env.name().into(),
        episodes,
        greedy,
        seed,
        mean,
        std,
        min,
        max,
        mean_length,
        returns,
    }
}

impl std::fmt::Display for EvalResult {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: mean return {:.2} +/- {:.2} over {} {} episodes (min {}, max {}, mean length {:.1})",
            self.env,
            self.mean,
            self.std,
            self.episodes,
            if self.greedy { "greedy" } else { "sampled" },
            self.min,
            self.max,
            self.mean_length
        )
    }
}
