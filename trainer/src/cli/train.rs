//! `gairl train`: GAIRL, MixGan or OptionGan from demonstrations.

use super::{check_run_inputs, read_config, validated};
use crate::data::demos::Demos;
use anyhow::{Result, bail};
use clap::Args;
use std::path::PathBuf;

/// `gairl train`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Method.
    #[arg(long, value_enum)]
    pub algo: Option<crate::adversarial::Algo>,
    /// Environment: cartpole-v0, cartpole-v1 or mountaincar-v0.
    #[arg(long)]
    pub env: Option<String>,
    /// Expert demonstrations (.json or .npz); only their observations are used.
    #[arg(long)]
    pub demos: PathBuf,
    /// Run seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// TRPO iterations.
    #[arg(long)]
    pub iterations: Option<u64>,
    /// Minimum steps per batch (whole episodes). The batch and the noise paths must fit a
    /// 4 GiB memory budget: about 800000 steps with the default networks.
    #[arg(long)]
    pub batch_steps: Option<usize>,
    /// Demonstrations to use, chosen at random with the seed.
    #[arg(long)]
    pub n_demos: Option<usize>,
    /// Window length n (states per discriminator input).
    #[arg(long)]
    pub window: Option<usize>,
    /// Reward options (MixGan, OptionGan).
    #[arg(long)]
    pub options: Option<usize>,
    /// Importance (load-balancing) weight.
    #[arg(long)]
    pub importance: Option<f64>,
    /// Mutual-information (correlation) penalty weight.
    #[arg(long)]
    pub mi_weight: Option<f64>,
    /// Update schedule: fixed (3 epochs every 6 iterations) or adaptive (the paper's 3.3.3).
    #[arg(long, value_parser = ["fixed", "adaptive"])]
    pub schedule: Option<String>,
    /// Reward form: d, d-minus-one, log-d or neg-log-one-minus-d.
    #[arg(long, value_parser = ["d", "d-minus-one", "log-d", "neg-log-one-minus-d"])]
    pub reward_form: Option<String>,
    /// Baseline of the policy's advantages: auto (MLP on MountainCar, linear otherwise),
    /// linear or mlp.
    #[arg(long, value_enum)]
    pub baseline: Option<crate::rl::pg::BaselineKind>,
    /// Entropy bonus: weight of the policy's mean entropy in TRPO's surrogate (0 = none).
    #[arg(long)]
    pub entropy_coef: Option<f64>,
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

impl TrainArgs {
    /// The resolved configuration.
    pub fn config(&self) -> Result<crate::adversarial::TrainConfig> {
        use gairl_core::reward::RewardForm;
        let file: crate::adversarial::TrainConfig = read_config(self.config.as_deref())?;
        let mut c = file.clone();
        if let Some(v) = self.algo {
            c.algo = v;
        }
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
        if let Some(v) = self.n_demos {
            c.n_demos = v;
        }
        if let Some(v) = self.window {
            c.window = v;
        }
        if let Some(v) = self.options {
            c.options = v;
        }
        if let Some(v) = self.importance {
            c.loss.importance_weight = v;
        }
        if let Some(v) = self.mi_weight {
            c.loss.mi_weight = v;
        }
        if let Some(s) = &self.schedule {
            c.schedule = if s == "adaptive" {
                crate::adversarial::schedule::Schedule::adaptive()
            } else {
                crate::adversarial::schedule::Schedule::default()
            };
        }
        if let Some(b) = self.baseline {
            c.policy.baseline = b;
        }
        if let Some(v) = self.entropy_coef {
            c.policy.trpo.entropy_coef = v;
        }
        if let Some(f) = &self.reward_form {
            c.reward_form = Some(match f.as_str() {
                "d" => RewardForm::D,
                "d-minus-one" => RewardForm::DMinusOne,
                "log-d" => RewardForm::LogD,
                _ => RewardForm::NegLogOneMinusD,
            });
        }
        let file = self.config.as_deref().map(|p| (p, &file));
        validated(&c, file, crate::adversarial::TrainConfig::validate)?;
        Ok(c)
    }
}

/// Runs `gairl train`.
pub fn train(a: TrainArgs) -> Result<()> {
    let c = a.config()?;
    check_run_inputs(&a.demos, &a.out, &["model.gairl"])?;
    let mut demos = Demos::load(&a.demos)?;
    // Where they came from, for the record at the top of config.toml.
    demos.source = match demos.source.as_str() {
        "" => a.demos.display().to_string(),
        s => format!("{} ({s})", a.demos.display()),
    };
    let env = c.validate()?;
    if demos.env.obs_dim() != env.obs_dim() {
        bail!(
            "{}: demonstrations of {} ({} observations) do not fit {}",
            a.demos.display(),
            demos.env.name(),
            demos.env.obs_dim(),
            env.name()
        );
    }
    let s = crate::adversarial::run(&a.out, &c, &demos, a.resume)?;
    println!("{}", s.eval);
    println!(
        "{} trained {} iterations in {:.1} s from {} demonstrations; wrote {}/model.gairl (policy + reward), log.csv, log.jsonl, curve.svg, summary.json",
        c.algo.name(),
        c.iterations,
        s.train_time_s,
        c.n_demos,
        a.out.display()
    );
    Ok(())
}
