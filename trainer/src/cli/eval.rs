//! `gairl eval`: a policy on the true reward.

use crate::data::eval;
use crate::env::EnvSetting;
use crate::formats::model;
use crate::limits;
use anyhow::{Context, Result, bail};
use clap::Args;
use std::path::PathBuf;

/// `gairl eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Model file holding a policy.
    #[arg(long)]
    pub model: PathBuf,
    /// Environment (defaults to the model's; must have the same sizes).
    #[arg(long)]
    pub env: Option<EnvSetting>,
    /// Episodes (at most 1000000).
    #[arg(long, default_value_t = 20)]
    pub episodes: usize,
    /// Seed of the evaluation streams.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Most likely actions instead of samples.
    #[arg(long)]
    pub greedy: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gairl eval`.
pub fn eval(a: EvalArgs) -> Result<()> {
    if a.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    limits::check_count("--episodes", a.episodes, limits::MAX_EVAL_EPISODES)?;
    let env = a.env.as_ref().map(EnvSetting::id);
    let (env, p) = model::load_policy(&a.model, env)?;
    let r = eval::evaluate(env, &p.shape, &p.weights, a.episodes, a.seed, a.greedy)
        .with_context(|| a.model.display().to_string())?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!("{r}");
    }
    Ok(())
}
