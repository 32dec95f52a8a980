//! A behavioural-cloning run of an experiment: the categorical policy of the discrete
//! tasks ([`bc::train`]) or the Gaussian one of the continuous tasks
//! ([`bc::train_gaussian`], as `gairl bc` clones them: the same streams, the same
//! `policy.gairl`), evaluated with the most likely (mean) action and with sampled ones.

use super::{BcJob, BcSummary};
use crate::bc;
use crate::data::demos::Demos;
use crate::data::eval::{self, EvalResult};
use crate::formats::fsio;
use crate::formats::model;
use crate::run;
use anyhow::{Context, Result};
use gairl_core::env::EnvId;
use std::path::Path;
use std::time::Instant;

/// The trained policy's evaluations and its fit to the demonstrations.
struct Trained {
    greedy: EvalResult,
    sampled: EvalResult,
    /// Discrete actions: the share of demonstrated actions reproduced.
    accuracy: Option<f64>,
    /// Continuous actions: the mean-action MSE.
    mse: Option<f64>,
}

/// Trains BC run `b` on `env` from `n_demos` of `demos` into `dir`; returns its greedy
/// (mean-action) evaluation.
pub fn run(dir: &Path, env: EnvId, b: &BcJob, demos: &Demos) -> Result<EvalResult> {
    let t = Instant::now();
    let (chosen, idx) = demos.choose(b.n_demos, b.bc.seed)?;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("{}: cannot create folder", dir.display()))?;
    fsio::write_atomic(&dir.join("config.toml"), toml::to_string(b)?.as_bytes())?;
    let policy = dir.join("policy.gairl");
    let meta = model::meta("bc", b.bc.seed, b.bc.steps as u64);
    let (episodes, seed) = (b.eval_episodes, b.bc.seed);
    let trained = if env.is_continuous() {
        let r = bc::train_gaussian(&chosen, &b.bc)?;
        model::save_gaussian(&policy, env, r.shape, &r.params, meta)?;
        let ev = |mean| {
            eval::evaluate_gaussian(env, &r.shape, &r.params, episodes, seed, mean)
                .with_context(|| policy.display().to_string())
        };
        Trained {
            greedy: ev(true)?,
            sampled: ev(false)?,
            accuracy: None,
            mse: Some(r.train_mse),
        }
    } else {
        let r = bc::train(&chosen, &b.bc)?;
        model::save_policy(&policy, env, r.shape, &r.params, meta)?;
        let ev = |greedy| {
            eval::evaluate(env, &r.shape, &r.params, episodes, seed, greedy)
                .with_context(|| policy.display().to_string())
        };
        Trained {
            greedy: ev(true)?,
            sampled: ev(false)?,
            accuracy: Some(r.train_accuracy),
            mse: None,
        }
    };
    let s = BcSummary {
        eval_greedy: trained.greedy,
        eval_sampled: trained.sampled,
        train_accuracy: trained.accuracy,
        train_mse: trained.mse,
        demo_indices: idx,
        train_time_s: t.elapsed().as_secs_f64(),
    };
    fsio::write_json(&dir.join(run::SUMMARY), &s)?;
    Ok(s.eval_greedy)
}
