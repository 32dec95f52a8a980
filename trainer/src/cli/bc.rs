//! `gairl bc`: behavioural cloning from demonstrations.

use super::{check_run_inputs, read_config, validated};
use crate::bc::{self, BcConfig, BcLoss};
use crate::data::demos::Demos;
use crate::data::eval;
use crate::env::parse as parse_env;
use crate::formats::fsio;
use crate::formats::model;
use crate::limits;
use crate::run;
use anyhow::{Result, bail};
use clap::Args;
use std::fmt::Write as _;
use std::path::PathBuf;

/// `gairl bc`.
#[derive(Args, Debug)]
pub struct BcArgs {
    /// Demonstrations (.json or .npz).
    #[arg(long)]
    pub demos: PathBuf,
    /// Environment to evaluate on (defaults to the demonstrations').
    #[arg(long)]
    pub env: Option<String>,
    /// Use only this many demonstrations, chosen at random with --seed.
    #[arg(long)]
    pub n_demos: Option<usize>,
    /// Seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Gradient steps.
    #[arg(long)]
    pub steps: Option<usize>,
    /// Loss: cross-entropy or mse-one-hot (the authors').
    #[arg(long, value_parser = ["cross-entropy", "mse-one-hot"])]
    pub loss: Option<String>,
    /// Evaluation episodes (at most 1000000).
    #[arg(long, default_value_t = 20)]
    pub eval_episodes: usize,
    /// TOML file with any of the settings (flags override it).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `gairl bc`.
pub fn bc(a: BcArgs) -> Result<()> {
    let file: BcConfig = read_config(a.config.as_deref())?;
    let mut c = file.clone();
    if let Some(v) = a.seed {
        c.seed = v;
    }
    if let Some(v) = a.steps {
        c.steps = v;
    }
    if let Some(l) = &a.loss {
        c.loss = if l == "mse-one-hot" {
            BcLoss::MseOneHot
        } else {
            BcLoss::CrossEntropy
        };
    }
    validated(
        &c,
        a.config.as_deref().map(|p| (p, &file)),
        BcConfig::validate,
    )?;
    limits::check_count(
        "--eval-episodes",
        a.eval_episodes,
        limits::MAX_EVAL_EPISODES,
    )?;
    check_run_inputs(&a.demos, &a.out, &["policy.gairl"])?;
    let mut d = Demos::load(&a.demos)?;
    let env = match &a.env {
        Some(e) => parse_env(e)?,
        None => d.env,
    };
    if env.obs_dim() != d.env.obs_dim() || env.n_actions() != d.env.n_actions() {
        bail!(
            "{}: demonstrations of {} do not fit {}",
            a.demos.display(),
            d.env.name(),
            env.name()
        );
    }
    d.env = env;
    if let Some(n) = a.n_demos {
        d = d.choose(n, c.seed)?.0;
    }
    let _lock = run::lock(&a.out)?;
    if ["config.toml", "policy.gairl"]
        .iter()
        .any(|f| a.out.join(f).exists())
    {
        return Err(run::holds_a_run(&a.out, false));
    }
    let r = bc::train(&d, &c)?;
    let ev = eval::evaluate(
        env,
        &r.shape,
        &r.params,
        a.eval_episodes.max(1),
        c.seed,
        true,
    )?;
    model::save_policy(
        &a.out.join("policy.gairl"),
        env,
        r.shape,
        &r.params,
        model::meta("bc", c.seed, c.steps as u64),
    )?;
    fsio::write_atomic(&a.out.join("config.toml"), toml::to_string(&c)?.as_bytes())?;
    let mut csv = String::from("step,loss\n");
    for (s, l) in &r.curve {
        let _ = writeln!(csv, "{s},{l}");
    }
    fsio::write_atomic(&a.out.join("log.csv"), csv.as_bytes())?;
    fsio::write_json(
        &a.out.join("summary.json"),
        &serde_json::json!({ "eval": ev, "train_accuracy": r.train_accuracy, "demos": d.episodes.len() }),
    )?;
    println!("{ev}");
    println!(
        "train accuracy {:.4} on {} demonstrations; wrote {}/policy.gairl",
        r.train_accuracy,
        d.episodes.len(),
        a.out.display()
    );
    Ok(())
}
