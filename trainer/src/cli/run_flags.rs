//! The flags `gairl expert` and `gairl train` share: a TRPO run's environment, seed and
//! budget, its policy's baseline, entropy bonus and observation normalisation, and where it
//! reads and writes.

use super::flags::flag_fields;
use crate::adversarial::TrainConfig;
use crate::rl::expert::ExpertConfig;
use clap::Args;
use std::path::PathBuf;

/// Flags of every TRPO run (`#[command(flatten)]` into a command's arguments).
#[derive(Args, Debug)]
pub struct RunFlags {
    /// Environment: cartpole-v0, cartpole-v1, mountaincar-v0, acrobot-v1, or (expert only,
    /// continuous actions) pendulum-v1 or mountaincar-continuous-v0 (defaults that depend
    /// on it say so).
    #[arg(long)]
    pub env: Option<crate::env::EnvSetting>,
    /// Run seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// TRPO iterations.
    #[arg(long)]
    pub iterations: Option<u64>,
    /// Minimum steps per batch (whole episodes). A batch must fit a 4 GiB memory budget:
    /// about 800000 steps with the default networks (870000 for an expert).
    #[arg(long)]
    pub batch_steps: Option<usize>,
    /// Baseline of the policy's advantages: auto (an MLP for the adversarial methods on
    /// MountainCar and the continuous tasks, linear otherwise), linear or mlp.
    #[arg(long, value_enum)]
    pub baseline: Option<crate::rl::pg::BaselineKind>,
    /// Entropy bonus: weight of the policy's mean entropy in TRPO's surrogate (0 = none).
    #[arg(long)]
    pub entropy_coef: Option<f64>,
    /// Stop after the first iteration whose batch mean true return is at least this
    /// (default none: every iteration runs); the summary says where it stopped.
    #[arg(long, allow_negative_numbers = true)]
    pub target: Option<f64>,
    /// TRPO trust region, the largest mean KL of a step.
    #[arg(long)]
    pub max_kl: Option<f64>,
    /// TRPO conjugate-gradient iterations.
    #[arg(long)]
    pub cg_iters: Option<usize>,
    /// Fisher-vector products on every k-th sample (1 = all; rllab's subsample_factor 0.2
    /// is 5).
    #[arg(long)]
    pub fvp_subsample: Option<usize>,
    /// Normalise the policy's observations by their running mean and variance, updated
    /// after each batch (the discriminator and reward see them raw); the written policy is a
    /// plain MLP with it folded into its first layer. `--obs-norm` alone is `--obs-norm true`.
    #[arg(long, num_args = 0..=1, default_missing_value = "true")]
    pub obs_norm: Option<bool>,
    /// TOML file with any of the settings (flags override it).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Continue an interrupted run in --out, with the settings it was started with. With a
    /// larger --iterations it also continues a finished run: the same bits as a run started
    /// with that many iterations.
    #[arg(long)]
    pub resume: bool,
}

flag_fields!(RunFlags => [ExpertConfig, TrainConfig] {
    env => env,
    seed => seed,
    iterations => iterations,
    batch_steps => batch_steps,
    baseline => policy.baseline,
    entropy_coef => policy.trpo.entropy_coef,
    target => target with Some,
    max_kl => policy.trpo.max_kl,
    cg_iters => policy.trpo.cg_iters,
    fvp_subsample => policy.trpo.fvp_subsample,
    obs_norm => obs_norm,
});
