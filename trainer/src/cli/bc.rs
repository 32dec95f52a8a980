//! `gairl bc`: behavioural cloning from demonstrations.

use super::flags::{self, Overlay, flag_fields};
use super::{check_run_inputs, read_config, validated};
use crate::bc::{self, BcConfig, BcLoss};
use crate::data::demos::Demos;
use crate::data::eval::{self, EvalResult};
use crate::env::EnvSetting;
use crate::formats::csvlog;
use crate::formats::fsio;
use crate::formats::model;
use crate::limits;
use crate::run;
use anyhow::{Context, Result, bail};
use clap::Args;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// `gairl bc`.
#[derive(Args, Debug)]
pub struct BcArgs {
    /// Demonstrations (.json or .npz).
    #[arg(long)]
    pub demos: PathBuf,
    /// Environment to evaluate on (defaults to the demonstrations').
    #[arg(long)]
    pub env: Option<EnvSetting>,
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
    #[arg(long, value_enum)]
    pub loss: Option<BcLoss>,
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

flag_fields!(BcArgs => BcConfig {
    seed => seed,
    steps => steps,
    loss => loss,
});

impl BcArgs {
    /// The resolved configuration: the file's (or the defaults) with the flags laid over.
    pub fn config(&self) -> Result<BcConfig> {
        let path = self.config.as_deref();
        let file: BcConfig = read_config(path)?;
        let mut c = file.clone();
        self.overlay(&mut c);
        validated(&c, path.map(|p| (p, &file)), BcConfig::validate)?;
        Ok(c)
    }

    /// Each flag's default as `--help` shows it.
    pub(crate) fn defaults() -> Vec<(&'static str, String)> {
        flags::defaults::<BcArgs, _>(&[("", BcConfig::default())], "")
    }
}

/// One line of `log.csv`: the training loss after a step.
#[derive(Serialize)]
struct BcLogRow {
    step: usize,
    #[serde(serialize_with = "csvlog::display")]
    loss: f64,
}

/// Runs `gairl bc`.
pub fn bc(a: BcArgs) -> Result<()> {
    let c = a.config()?;
    limits::check_count(
        "--eval-episodes",
        a.eval_episodes,
        limits::MAX_EVAL_EPISODES,
    )?;
    check_run_inputs(&a.demos, &a.out, &["policy.gairl"])?;
    let d = demos_for(&a, c.seed)?;
    let _lock = run::lock(&a.out)?;
    if ["config.toml", "policy.gairl"]
        .iter()
        .any(|f| a.out.join(f).exists())
    {
        return Err(run::holds_a_run(&a.out, false));
    }
    if d.env.is_continuous() {
        return bc_gaussian(&a, &c, &d);
    }
    let r = bc::train(&d, &c)?;
    let ev = eval::evaluate(
        d.env,
        &r.shape,
        &r.params,
        a.eval_episodes.max(1),
        c.seed,
        true,
    )?;
    write_run(&a.out, &c, &d, &r, &ev)?;
    println!("{ev}");
    println!(
        "train accuracy {:.4} on {} demonstrations; wrote {}/policy.gairl",
        r.train_accuracy,
        d.episodes.len(),
        a.out.display()
    );
    Ok(())
}

/// `gairl bc` on continuous actions: a Gaussian policy by its negative log-likelihood,
/// evaluated with its mean action, written as a version-4 `policy.gairl`.
fn bc_gaussian(a: &BcArgs, c: &BcConfig, d: &Demos) -> Result<()> {
    let r = bc::train_gaussian(d, c)?;
    let env = d
        .env
        .id()
        .context("continuous actions are registered tasks only")?;
    let episodes = a.eval_episodes.max(1);
    let ev = eval::evaluate_gaussian(env, &r.shape, &r.params, episodes, c.seed, true)?;
    let meta = model::meta("bc", c.seed, c.steps as u64);
    model::save_gaussian(&a.out.join("policy.gairl"), env, r.shape, &r.params, meta)?;
    let summary =
        serde_json::json!({ "eval": ev, "train_mse": r.train_mse, "demos": d.episodes.len() });
    write_logs(&a.out, c, &r.curve, &summary)?;
    println!("{ev}");
    println!(
        "mean-action MSE {:.4} on {} demonstrations; wrote {}/policy.gairl",
        r.train_mse,
        d.episodes.len(),
        a.out.display()
    );
    Ok(())
}

/// The demonstrations of `--demos` on the environment of `--env` (which must fit them),
/// `--n-demos` of them chosen with `seed`.
fn demos_for(a: &BcArgs, seed: u64) -> Result<Demos> {
    let mut d = Demos::load(&a.demos)?;
    let env = match &a.env {
        Some(e) => e.id().into(),
        None => d.env,
    };
    if env.obs_dim() != d.env.obs_dim()
        || env.n_actions() != d.env.n_actions()
        || env.action_dim() != d.env.action_dim()
    {
        bail!(
            "{}: demonstrations of {} do not fit {}",
            a.demos.display(),
            d.env.name(),
            env.name()
        );
    }
    d.env = env;
    if let Some(n) = a.n_demos {
        d = d.choose(n, seed)?.0;
    }
    Ok(d)
}

/// Writes the run into `out`: the policy, the config, the loss curve and the summary.
fn write_run(out: &Path, c: &BcConfig, d: &Demos, r: &bc::BcResult, ev: &EvalResult) -> Result<()> {
    model::save_policy(
        &out.join("policy.gairl"),
        d.env,
        r.shape,
        &r.params,
        model::meta("bc", c.seed, c.steps as u64),
    )?;
    let summary = serde_json::json!({ "eval": ev, "train_accuracy": r.train_accuracy, "demos": d.episodes.len() });
    write_logs(out, c, &r.curve, &summary)
}

/// The config, the loss curve (`log.csv`) and `summary` of a run into `out`.
fn write_logs(
    out: &Path,
    c: &BcConfig,
    curve: &[(usize, f64)],
    summary: &serde_json::Value,
) -> Result<()> {
    fsio::write_atomic(&out.join("config.toml"), toml::to_string(c)?.as_bytes())?;
    let rows: Vec<BcLogRow> = curve
        .iter()
        .map(|&(step, loss)| BcLogRow { step, loss })
        .collect();
    let blank = BcLogRow { step: 0, loss: 0.0 };
    let csv = csvlog::to_csv(&rows, &blank)?;
    fsio::write_atomic(&out.join("log.csv"), csv.as_bytes())?;
    fsio::write_json(&out.join(run::SUMMARY), summary)
}
