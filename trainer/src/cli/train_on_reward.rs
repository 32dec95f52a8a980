//! `gairl train-on-reward`: a fresh TRPO policy on a frozen learned reward, in the task
//! the reward was learned on or a variant of it.

use super::flags::{self, Overlay, flag_fields};
use super::{read_config_bytes, recipe_config, validated};
use crate::adversarial::frozen::{self, RewardTrainConfig};
use crate::formats::outputs::Files;
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

/// `gairl train-on-reward`.
#[derive(Args, Debug)]
pub struct TrainOnRewardArgs {
    /// Model file whose reward trains the policy, frozen (GAIRL, MixGan or OptionGan's
    /// `model.gairl`); it must have been learned on the task of --env or one of its variants.
    #[arg(long)]
    pub reward: PathBuf,
    /// Base task: cartpole-v0, cartpole-v1, mountaincar-v0, acrobot-v1, pendulum-v1 or
    /// mountaincar-continuous-v0.
    #[arg(long)]
    pub env: Option<crate::env::EnvSetting>,
    /// Variant of the base task to train in (none: the task itself). The variants (the
    /// model file records `<env>.<variant>`): see `gairl eval --help`.
    #[arg(long)]
    pub variant: Option<String>,
    /// Run seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// TRPO iterations.
    #[arg(long)]
    pub iterations: Option<u64>,
    /// Minimum steps per batch (whole episodes).
    #[arg(long)]
    pub batch_steps: Option<usize>,
    /// Baseline of the policy's advantages: auto (an MLP on MountainCar and its variants and
    /// on the continuous tasks, linear otherwise), linear or mlp.
    #[arg(long, value_enum)]
    pub baseline: Option<crate::rl::pg::BaselineKind>,
    /// Entropy bonus: weight of the policy's mean entropy in TRPO's surrogate.
    #[arg(long)]
    pub entropy_coef: Option<f64>,
    /// Episodes of the final evaluation on the true reward (at most 1000000).
    #[arg(long)]
    pub eval_episodes: Option<usize>,
    /// TOML file with any of the settings (flags override it).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Continue an interrupted run in --out; with a larger --iterations, a finished one.
    #[arg(long)]
    pub resume: bool,
}

flag_fields!(TrainOnRewardArgs => RewardTrainConfig {
    env => env,
    variant => variant with Some,
    seed => seed,
    iterations => iterations,
    batch_steps => batch_steps,
    baseline => policy.baseline,
    entropy_coef => policy.trpo.entropy_coef,
    eval_episodes => eval_episodes,
});

impl TrainOnRewardArgs {
    /// The resolved configuration.
    pub fn config(&self) -> Result<RewardTrainConfig> {
        let path = self.config.as_deref();
        let bytes = path.map(read_config_bytes).transpose()?;
        let env_flag = self.env.as_ref().map(crate::env::EnvSetting::as_str);
        let file = recipe_config(
            bytes.as_deref().zip(path),
            env_flag,
            |e, _| RewardTrainConfig::for_env(e),
            |c| c.env.id(),
        )?;
        let mut c = file.clone();
        self.overlay(&mut c);
        validated(&c, path.map(|p| (p, &file)), RewardTrainConfig::validate)?;
        Ok(c)
    }

    /// Each flag's default as `--help` shows it.
    pub(crate) fn defaults() -> Vec<(&'static str, String)> {
        let recipes: Vec<(&str, RewardTrainConfig)> = gairl_core::env::EnvId::ALL
            .iter()
            .map(|&e| (e.name(), RewardTrainConfig::for_env(e)))
            .collect();
        flags::defaults::<TrainOnRewardArgs, _>(&recipes, "env")
    }
}

/// Runs `gairl train-on-reward`.
pub fn train_on_reward(a: TrainOnRewardArgs) -> Result<()> {
    let c = a.config()?;
    let env = c.validate()?;
    let out = &a.out;
    let model = out.join("model.gairl");
    Files::new()
        .input("--reward", &a.reward)
        .output("--out", &model)
        .check()?;
    let reward = frozen::load_reward(&a.reward, env)?;
    let s = frozen::run_in(out, env, &c, &reward, a.resume)?;
    println!("{}", s.eval);
    if let Some(m) = &s.eval_mean_action {
        println!("{m} (mean action)");
    }
    println!(
        "trained {} iterations in {} on {}'s reward (learned on {}) in {:.1} s; wrote {}/model.gairl, log.csv, log.jsonl, curve.svg, summary.json",
        s.iterations,
        s.env,
        s.reward_algorithm,
        s.reward_learned_on,
        s.train_time_s,
        out.display()
    );
    Ok(())
}
