//! `gairl expert`: its flags, its settings (the environment's recipe under the file), the run.

use super::flags::{self, Overlay, flag_fields};
use super::run_flags::RunFlags;
use super::{config_from_bytes, overlay, read_config_bytes, validated};
use crate::rl::expert::{self, ExpertConfig};
use anyhow::Result;
use clap::Args;
use gairl_core::env::EnvId;
use std::path::Path;

/// The expert's settings: the defaults of its environment ([`ExpertConfig::for_env`]; the
/// environment from `env_flag`, else the file's `env`, else CartPole-v0) with the TOML file
/// at `path`, if any, laid over them.
fn read_expert_config(path: Option<&Path>, env_flag: Option<&str>) -> Result<ExpertConfig> {
    let Some(path) = path else {
        let env = env_flag.and_then(EnvId::parse);
        // An unknown environment is named by `validate` once the flag is applied.
        return Ok(env.map_or_else(ExpertConfig::default, ExpertConfig::for_env));
    };
    expert_config_from_bytes(&read_config_bytes(path)?, path, env_flag)
}

/// `read_expert_config` of a file held in `bytes`; `path` names it in errors.
pub fn expert_config_from_bytes(
    bytes: &[u8],
    path: &Path,
    env_flag: Option<&str>,
) -> Result<ExpertConfig> {
    // Parsing into the type first keeps its error messages (line, unknown key) for bad files.
    let file: ExpertConfig = config_from_bytes(bytes, path)?;
    let Some(env) = env_flag.map_or(Some(file.env.id()), EnvId::parse) else {
        return Ok(file);
    };
    let user: toml::Table = config_from_bytes(bytes, path)?;
    let mut merged = toml::Table::try_from(ExpertConfig::for_env(env))?;
    overlay(&mut merged, user);
    Ok(merged.try_into()?)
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
