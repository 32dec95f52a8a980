//! `gairl quickstart`: the whole path on defaults.

use crate::data::demos::{self};
use crate::env::EnvSetting;
use crate::formats::model;
use crate::rl::expert::{self, ExpertConfig};
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;

/// `gairl quickstart`.
#[derive(Args, Debug)]
pub struct QuickstartArgs {
    /// Environment: cartpole-v0, cartpole-v1, mountaincar-v0 or acrobot-v1.
    #[arg(long, default_value = "cartpole-v0")]
    pub env: EnvSetting,
    /// Method.
    #[arg(long, value_enum, default_value = "gairl")]
    pub algo: crate::adversarial::Algo,
    /// Seed of every stage.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder (stages go to expert/, demos.json, train/).
    #[arg(long, default_value = "runs/quickstart")]
    pub out: PathBuf,
}

/// Runs `gairl quickstart`: the whole path with default settings. An expert is trained
/// with TRPO on the true reward, 100 demonstrations are recorded, a reward and a policy
/// are learned from 10 of them (states only), and both policies are evaluated.
pub fn quickstart(a: QuickstartArgs) -> Result<()> {
    let env = a.env.id();
    let expert_cfg = ExpertConfig {
        seed: a.seed,
        ..ExpertConfig::for_env(env)
    };
    let expert_dir = a.out.join("expert");
    let resume = expert_dir.join(crate::run::CHECKPOINT).exists();
    println!(
        "1/3 expert: TRPO on the true reward of {} -> {}",
        env.name(),
        expert_dir.display()
    );
    let es = expert::run(&expert_dir, &expert_cfg, resume)?;
    println!("    {}", es.eval);
    let (_, p) = model::load_policy(&expert_dir.join("policy.gairl"), Some(env))?;
    let demos_path = a.out.join("demos.json");
    let d = demos::record(
        env,
        &p.shape,
        &p.weights,
        100,
        a.seed,
        false,
        "gairl quickstart".into(),
    )
    .with_context(|| expert_dir.join("policy.gairl").display().to_string())?;
    d.save(&demos_path)?;
    let (m, s) = d.return_stats();
    println!(
        "2/3 demos: 100 episodes, return {m:.2} +/- {s:.2} -> {}",
        demos_path.display()
    );
    let train_cfg = crate::adversarial::TrainConfig {
        algo: a.algo,
        env: env.into(),
        seed: a.seed,
        ..Default::default()
    };
    let train_dir = a.out.join("train");
    let resume = train_dir.join(crate::run::CHECKPOINT).exists();
    println!(
        "3/3 {}: reward and policy from {} demonstrations' states -> {}",
        a.algo.name(),
        train_cfg.n_demos,
        train_dir.display()
    );
    let ts = crate::adversarial::run(&train_dir, &train_cfg, &d, resume)?;
    println!("    {}", ts.eval);
    println!();
    println!("| policy | mean return | std | episodes |");
    println!("|---|---|---|---|");
    println!(
        "| expert (TRPO, true reward) | {:.2} | {:.2} | {} |",
        es.eval.mean, es.eval.std, es.eval.episodes
    );
    println!(
        "| {} (learned reward) | {:.2} | {:.2} | {} |",
        a.algo.name(),
        ts.eval.mean,
        ts.eval.std,
        ts.eval.episodes
    );
    println!();
    println!(
        "model with policy and reward: {}/model.gairl (gairl inspect / gairl export)",
        train_dir.display()
    );
    Ok(())
}
