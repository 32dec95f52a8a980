//! `gairl train`: GAIRL, MixGan or OptionGan from demonstrations.

use super::{check_run_inputs, read_config, validated};
use crate::adversarial::TrainConfig;
use crate::adversarial::schedule::Schedule;
use crate::data::demos::Demos;
use anyhow::{Result, bail};
use clap::Args;
use gairl_core::reward::RewardForm;
use std::path::PathBuf;

/// `gairl train`. Its settings are [`TrainConfig`]'s; [`TrainArgs::KEYS`] says which key
/// each flag sets, for the defaults `--help` shows.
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
    #[arg(long, value_enum)]
    pub schedule: Option<ScheduleArg>,
    /// Reward form [default: d; d-minus-one on MountainCar].
    #[arg(long, value_enum)]
    pub reward_form: Option<RewardFormArg>,
    /// Baseline of the policy's advantages: auto (MLP on MountainCar, linear otherwise),
    /// linear or mlp.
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
    /// Each flag (by its field name) and the [`TrainConfig`] key it sets.
    pub const KEYS: &[(&str, &str)] = &[
        ("algo", "algo"),
        ("env", "env"),
        ("seed", "seed"),
        ("iterations", "iterations"),
        ("batch_steps", "batch_steps"),
        ("n_demos", "n_demos"),
        ("window", "window"),
        ("options", "options"),
        ("importance", "loss.importance-weight"),
        ("mi_weight", "loss.mi-weight"),
        ("schedule", "schedule"),
        ("reward_form", "reward_form"),
        ("baseline", "policy.baseline"),
        ("entropy_coef", "policy.trpo.entropy_coef"),
        ("target", "target"),
        ("max_kl", "policy.trpo.max_kl"),
        ("cg_iters", "policy.trpo.cg_iters"),
        ("fvp_subsample", "policy.trpo.fvp_subsample"),
    ];

    /// The resolved configuration: the file's (or the defaults) with the flags laid over
    /// (field by field: a generic overlay through `toml::Value` would refuse seeds above
    /// `i64::MAX`, which the flags accept).
    pub fn config(&self) -> Result<TrainConfig> {
        let file: TrainConfig = read_config(self.config.as_deref())?;
        let mut c = file.clone();
        let set = |to: &mut usize, v: Option<usize>| *to = v.unwrap_or(*to);
        c.algo = self.algo.unwrap_or(c.algo);
        c.env = self.env.clone().unwrap_or(c.env);
        c.seed = self.seed.unwrap_or(c.seed);
        c.iterations = self.iterations.unwrap_or(c.iterations);
        set(&mut c.batch_steps, self.batch_steps);
        set(&mut c.n_demos, self.n_demos);
        set(&mut c.window, self.window);
        set(&mut c.options, self.options);
        let loss = &mut c.loss;
        loss.importance_weight = self.importance.unwrap_or(loss.importance_weight);
        loss.mi_weight = self.mi_weight.unwrap_or(loss.mi_weight);
        c.schedule = self.schedule.map_or(c.schedule, ScheduleArg::schedule);
        c.reward_form = self.reward_form.map(RewardForm::from).or(c.reward_form);
        c.policy.baseline = self.baseline.unwrap_or(c.policy.baseline);
        let trpo = &mut c.policy.trpo;
        trpo.entropy_coef = self.entropy_coef.unwrap_or(trpo.entropy_coef);
        trpo.max_kl = self.max_kl.unwrap_or(trpo.max_kl);
        trpo.cg_iters = self.cg_iters.unwrap_or(trpo.cg_iters);
        trpo.fvp_subsample = self.fvp_subsample.unwrap_or(trpo.fvp_subsample);
        c.target = self.target.or(c.target);
        let file = self.config.as_deref().map(|p| (p, &file));
        validated(&c, file, TrainConfig::validate)?;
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
    if let Some(t) = &s.target {
        println!("{}", super::target_line(t));
    }
    println!(
        "{} trained {} iterations in {:.1} s from {} demonstrations; wrote {}/model.gairl (policy + reward), log.csv, log.jsonl, curve.svg, summary.json",
        c.algo.name(),
        s.iterations,
        s.train_time_s,
        c.n_demos,
        a.out.display()
    );
    Ok(())
}
