//! `gairl train`: GAIRL, MixGan or OptionGan from demonstrations.

use super::flags::{self, Overlay, flag_fields};
use super::run_flags::RunFlags;
use super::{check_run_inputs, read_config_bytes, recipe_config, validated};
use crate::adversarial::schedule::Schedule;
use crate::adversarial::{Algo, TrainConfig};
use crate::data::demos::Demos;
use anyhow::{Result, bail};
use clap::Args;
use gairl_core::env::EnvId;
use gairl_core::reward::RewardForm;
use std::path::PathBuf;

/// `gairl train`. Its settings are [`TrainConfig`]'s.
#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Method.
    #[arg(long, value_enum)]
    pub algo: Option<crate::adversarial::Algo>,
    /// Expert demonstrations (.json or .npz); only their observations are used.
    #[arg(long)]
    pub demos: PathBuf,
    /// The flags every TRPO run has.
    #[command(flatten)]
    pub run: RunFlags,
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
    #[arg(long, value_enum)]
    pub schedule: Option<ScheduleArg>,
    /// Reward form.
    #[arg(long, value_enum)]
    pub reward_form: Option<RewardFormArg>,
    /// Policy options (OptionGan): one policy head per reward option, picked by the gate;
    /// separate networks or a shared trunk (absent: one policy).
    #[arg(long, value_enum)]
    pub policy_options: Option<crate::adversarial::PolicyOptions>,
}

flag_fields!(TrainArgs => TrainConfig {
    algo => algo,
    n_demos => n_demos,
    window => window,
    options => options,
    importance => loss.importance_weight,
    mi_weight => loss.mi_weight,
    schedule => schedule with ScheduleArg::schedule,
    reward_form => reward_form with |f| Some(RewardForm::from(f)),
    policy_options => policy_options with Some,
} + run: RunFlags);

/// `--schedule`: a schedule by name, with its default settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ScheduleArg {
    /// 3 discriminator epochs every 6 iterations (`Schedule::default`).
    Fixed,
    /// The paper's 3.3.3: as long as the reward moves less than the budget (`Schedule::adaptive`).
    Adaptive,
}

impl ScheduleArg {
    /// The schedule it names.
    pub fn schedule(self) -> Schedule {
        match self {
            ScheduleArg::Fixed => Schedule::default(),
            ScheduleArg::Adaptive => Schedule::adaptive(),
        }
    }
}

/// `--reward-form`: the core's [`RewardForm`], by the names of the config's `reward_form`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RewardFormArg {
    /// `D`.
    D,
    /// `D - 1`.
    DMinusOne,
    /// `log D`.
    LogD,
    /// `-log(1 - D)`.
    NegLogOneMinusD,
}

impl From<RewardFormArg> for RewardForm {
    fn from(f: RewardFormArg) -> RewardForm {
        match f {
            RewardFormArg::D => RewardForm::D,
            RewardFormArg::DMinusOne => RewardForm::DMinusOne,
            RewardFormArg::LogD => RewardForm::LogD,
            RewardFormArg::NegLogOneMinusD => RewardForm::NegLogOneMinusD,
        }
    }
}

impl TrainArgs {
    /// The resolved configuration: the file's (or the defaults) with the flags laid over.
    pub fn config(&self) -> Result<TrainConfig> {
        let path = self.run.config.as_deref();
        let bytes = path.map(read_config_bytes).transpose()?;
        let env_flag = self.run.env.as_ref().map(crate::env::EnvSetting::as_str);
        let file = recipe_config(
            bytes.as_deref().zip(path),
            env_flag,
            // The method (the flag's, else the file's) picks its recipe: some differ.
            |e, file: Option<&TrainConfig>| {
                TrainConfig::recipe(e, self.algo.or(file.map(|f| f.algo)).unwrap_or(Algo::Gairl))
            },
            |c| c.env.id(),
        )?;
        let mut c = file.clone();
        self.overlay(&mut c);
        validated(&c, path.map(|p| (p, &file)), TrainConfig::validate)?;
        Ok(c)
    }

    /// Each flag's default as `--help` shows it: the default's, and each environment's
    /// where its defaults ([`TrainConfig::recipe`]) differ, per method where the methods'
    /// differ; the reward form's, which the config leaves to the environment, for each
    /// environment where it differs.
    pub(crate) fn defaults() -> Vec<(&'static str, String)> {
        let d = TrainConfig::default();
        let recipes: Vec<Vec<TrainConfig>> = EnvId::ALL
            .iter()
            .map(|&e| Algo::ALL.map(|a| TrainConfig::recipe(e, a)).to_vec())
            .collect();
        let groups: Vec<(&str, Vec<(&str, &TrainConfig)>)> = EnvId::ALL
            .iter()
            .zip(&recipes)
            .map(|(e, cs)| (e.name(), cs.iter().map(|c| (c.algo.name(), c)).collect()))
            .collect();
        let mut shown = flags::grouped_defaults::<TrainArgs, _>(&groups, &["env", "algo"]);
        let forms: Vec<(&str, Option<String>)> = EnvId::ALL
            .iter()
            .map(|&e| (e.name(), flags::shown(&d.effective_form(e))))
            .collect();
        shown.extend(flags::default_text(&forms).map(|t| ("reward_form", t)));
        shown
    }
}

/// Runs `gairl train`.
pub fn train(a: TrainArgs) -> Result<()> {
    let c = a.config()?;
    check_run_inputs(&a.demos, &a.run.out, &["model.gairl"])?;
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
    let s = crate::adversarial::run(&a.run.out, &c, &demos, a.run.resume)?;
    println!("{}", s.eval);
    if let Some(m) = &s.eval_mean_action {
        println!("{m} (mean action)");
    }
    if let Some(t) = &s.target {
        println!("{}", super::target_line(t));
    }
    // An options policy is written as format version 5 (runtime/FORMAT.md).
    let model = match c.policy_options {
        None => "model.gairl (policy + reward), ",
        Some(_) => "model.gairl (options policy + reward, format version 5), ",
    };
    println!(
        "{} trained {} iterations in {:.1} s from {} demonstrations; wrote {}/{model}log.csv, log.jsonl, curve.svg, summary.json",
        c.algo.name(),
        c.iterations,
        s.train_time_s,
        c.n_demos,
        a.run.out.display()
    );
    Ok(())
}
