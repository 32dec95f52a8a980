//! `gairl expert`: its flags, its settings (the environment's recipe under the file), the run.

use super::flags::{self, Overlay, flag_fields};
use super::run_flags::RunFlags;
use super::{read_config_bytes, recipe_config, validated};
use crate::rl::expert::{self, ExpertConfig};
use anyhow::Result;
use clap::Args;
use gairl_core::env::EnvId;
use std::path::Path;

/// The expert's settings: the defaults of its environment ([`ExpertConfig::for_env`]; the
/// environment from `env_flag`, else the file's `env`, else CartPole-v0) with the TOML file
/// at `path`, if any, laid over them.
fn read_expert_config(path: Option<&Path>, env_flag: Option<&str>) -> Result<ExpertConfig> {
    match path {
        Some(path) => expert_config_from_bytes(&read_config_bytes(path)?, path, env_flag),
        None => recipe_config(None, env_flag, |e, _| ExpertConfig::for_env(e), env_of),
    }
}

/// `read_expert_config` of a file held in `bytes`; `path` names it in errors.
pub fn expert_config_from_bytes(
    bytes: &[u8],
    path: &Path,
    env_flag: Option<&str>,
) -> Result<ExpertConfig> {
    recipe_config(
        Some((bytes, path)),
        env_flag,
        |e, _| ExpertConfig::for_env(e),
        env_of,
    )
}

/// The environment an expert config names.
fn env_of(c: &ExpertConfig) -> EnvId {
    c.env.id()
}

/// `gairl expert`.
#[derive(Args, Debug)]
pub struct ExpertArgs {
    /// The flags every TRPO run has.
    #[command(flatten)]
    pub run: RunFlags,
    /// Episodes of the final evaluation (at most 1000000).
    #[arg(long)]
    pub eval_episodes: Option<usize>,
}

flag_fields!(ExpertArgs => ExpertConfig {
    eval_episodes => eval_episodes,
} + run: RunFlags);

impl ExpertArgs {
    /// The resolved configuration.
    pub fn config(&self) -> Result<ExpertConfig> {
        let path = self.run.config.as_deref();
        let file = read_expert_config(
            path,
            self.run.env.as_ref().map(crate::env::EnvSetting::as_str),
        )?;
        let mut c = file.clone();
        self.overlay(&mut c);
        validated(&c, path.map(|p| (p, &file)), ExpertConfig::validate)?;
        Ok(c)
    }

    /// Each flag's default as `--help` shows it: the default recipe's, and each other
    /// environment's where it differs.
    pub(crate) fn defaults() -> Vec<(&'static str, String)> {
        let recipes: Vec<(&str, ExpertConfig)> = EnvId::ALL
            .iter()
            .map(|&e| (e.name(), ExpertConfig::for_env(e)))
            .collect();
        flags::defaults::<ExpertArgs, _>(&recipes, "env")
    }
}

/// Runs `gairl expert`.
pub fn expert(a: ExpertArgs) -> Result<()> {
    let c = a.config()?;
    let s = expert::run(&a.run.out, &c, a.run.resume)?;
    println!("{}", s.eval);
    if let Some(m) = &s.eval_mean_action {
        println!("{m} (mean action)");
    }
    if let Some(t) = &s.target {
        println!("{}", super::target_line(t));
    }
    println!(
        "kept the policy of iteration {} (see `keep` in the config)",
        s.kept_iteration
    );
    println!(
        "trained {} iterations in {:.1} s; wrote {}/policy.gairl, log.csv, log.jsonl, curve.svg, summary.json",
        s.iterations,
        s.train_time_s,
        a.run.out.display()
    );
    Ok(())
}
