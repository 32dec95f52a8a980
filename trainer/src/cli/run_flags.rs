//! The flags `gairl expert` and `gairl train` share: a TRPO run's environment, seed and
//! budget, its policy's baseline and entropy bonus, and where it reads and writes.

use super::flags::flag_fields;
use crate::adversarial::TrainConfig;
use crate::rl::expert::ExpertConfig;
use clap::Args;
use std::path::PathBuf;

/// Flags of every TRPO run (`#[command(flatten)]` into a command's arguments).
#[derive(Args, Debug)]
pub struct RunFlags {
    /// Environment: cartpole-v0, cartpole-v1, mountaincar-v0 or acrobot-v1 (defaults that
    /// depend on it say so).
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
    /// MountainCar, linear otherwise), linear or mlp.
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

flag_fields!(RunFlags => [ExpertConfig, TrainConfig] {
    env => env,
    seed => seed,
    iterations => iterations,
    batch_steps => batch_steps,
    baseline => policy.baseline,
    entropy_coef => policy.trpo.entropy_coef,
});
