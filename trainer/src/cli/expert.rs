//! `gairl expert`: its flags, its settings (the environment's recipe under the file), the run.

use super::{config_from_bytes, overlay, read_config_bytes, validated};
use crate::rl::expert::{self, ExpertConfig};
use anyhow::Result;
use clap::Args;
use gairl_core::env::EnvId;
use std::path::{Path, PathBuf};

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
    let Some(env) = EnvId::parse(env_flag.unwrap_or(&file.env)) else {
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
    /// Environment: cartpole-v0, cartpole-v1 or mountaincar-v0. Settings not given default
    /// to the environment's recipe (MountainCar: 200 iterations of 10000 steps, entropy
    /// bonus 0.01).
    #[arg(long)]
    pub env: Option<String>,
    /// Run seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// TRPO iterations (default 60; 200 on MountainCar).
    #[arg(long)]
    pub iterations: Option<u64>,
    /// Minimum steps per batch, whole episodes (default 4000; 10000 on MountainCar). A
    /// batch must fit a 4 GiB memory budget: about 870000 steps with the default network.
    #[arg(long)]
    pub batch_steps: Option<usize>,
    /// Episodes of the final evaluation (at most 1000000).
    #[arg(long)]
    pub eval_episodes: Option<usize>,
    /// Baseline of the advantages: auto (= linear for experts), linear or mlp.
    #[arg(long, value_enum)]
    pub baseline: Option<crate::rl::pg::BaselineKind>,
    /// Entropy bonus: weight of the policy's mean entropy in TRPO's surrogate (0 = none).
    #[arg(long)]
    pub entropy_coef: Option<f64>,
    /// Stop after the first iteration whose batch mean true return is at least this
    /// (default: run every iteration); the summary says where it stopped.
    #[arg(long, allow_negative_numbers = true)]
    pub target: Option<f64>,
    /// TRPO trust region, the largest mean KL of a step (default 0.01).
    #[arg(long)]
    pub max_kl: Option<f64>,
    /// TRPO conjugate-gradient iterations (default 10).
    #[arg(long)]
    pub cg_iters: Option<usize>,
    /// Fisher-vector products on every k-th sample (default 1 = all; rllab's
    /// subsample_factor 0.2 is 5).
    #[arg(long)]
    pub fvp_subsample: Option<usize>,
    /// TOML file with any of the settings (flags override it).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Continue an interrupted run in --out.
    #[arg(long)]
    pub resume: bool,
}

impl ExpertArgs {
    /// The resolved configuration.
    pub fn config(&self) -> Result<ExpertConfig> {
        let file = read_expert_config(self.config.as_deref(), self.env.as_deref())?;
        let mut c = file.clone();
        if let Some(v) = &self.env {
            c.env = v.clone();
        }
        if let Some(v) = self.seed {
            c.seed = v;
        }
        if let Some(v) = self.iterations {
            c.iterations = v;
        }
        if let Some(v) = self.batch_steps {
            c.batch_steps = v;
        }
        if let Some(v) = self.eval_episodes {
            c.eval_episodes = v;
        }
        if let Some(b) = self.baseline {
            c.policy.baseline = b;
        }
        if let Some(v) = self.entropy_coef {
            c.policy.trpo.entropy_coef = v;
        }
        c.target = self.target.or(c.target);
        let trpo = &mut c.policy.trpo;
        trpo.max_kl = self.max_kl.unwrap_or(trpo.max_kl);
        trpo.cg_iters = self.cg_iters.unwrap_or(trpo.cg_iters);
        trpo.fvp_subsample = self.fvp_subsample.unwrap_or(trpo.fvp_subsample);
        let file = self.config.as_deref().map(|p| (p, &file));
        validated(&c, file, ExpertConfig::validate)?;
        Ok(c)
    }
}

/// Runs `gairl expert`.
pub fn expert(a: ExpertArgs) -> Result<()> {
    let c = a.config()?;
    let s = expert::run(&a.out, &c, a.resume)?;
    println!("{}", s.eval);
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
        a.out.display()
    );
    Ok(())
}
