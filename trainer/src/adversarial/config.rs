//! The settings of an adversarial run (`gairl train`): the method, the reward model's shape
//! and form, the discriminator's loss and schedule, and their validation.

use crate::adversarial::schedule::Schedule;
use crate::env_source::EnvSource;
use crate::grad::reward_loss::{LossKind, RewardLoss};
use crate::limits;
use crate::rl::adam::AdamConfig;
use crate::rl::pg::{BaselineKind, PolicyConfig};
use anyhow::{Context, Result, bail};
use gairl_core::discriminator::DiscShape;
use gairl_core::env::EnvId;
use gairl_core::math::Activation;
use gairl_core::policy_options::Layout;
use gairl_core::reward::{Combine, RewardForm, RewardShape};
use serde::{Deserialize, Serialize};

/// The three methods of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Algo {
    /// One discriminator; its output is the reward.
    Gairl,
    /// Ω discriminators and a softmax gate; the reward is the gate-weighted mixture.
    Mixgan,
    /// The same, rewarded by the option the gate ranks first.
    Optiongan,
}

impl Algo {
    /// The three, in the paper's order.
    pub const ALL: [Algo; 3] = [Algo::Gairl, Algo::Mixgan, Algo::Optiongan];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Algo::Gairl => "gairl",
            Algo::Mixgan => "mixgan",
            Algo::Optiongan => "optiongan",
        }
    }

    /// The name as the paper writes it, for figures and messages.
    pub fn title(self) -> &'static str {
        match self {
            Algo::Gairl => "GAIRL",
            Algo::Mixgan => "MixGan",
            Algo::Optiongan => "OptionGan",
        }
    }
}

/// Settings of `gairl train`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// Method.
    pub algo: Algo,
    /// Environment (a registered one's name in the file).
    pub env: crate::env::EnvSetting,
    /// Run seed.
    pub seed: u64,
    /// TRPO iterations.
    pub iterations: u64,
    /// Whole episodes per iteration until at least this many steps.
    pub batch_steps: usize,
    /// Expert demonstrations used, chosen at random with the seed.
    pub n_demos: usize,
    /// Window length `n`.
    pub window: usize,
    /// Reward options Ω (MixGan and OptionGan).
    pub options: usize,
    /// Filters of the two convolutions.
    pub filters: [usize; 2],
    /// Activation after each convolution (identity in the authors' code).
    pub conv_activation: Activation,
    /// Dense hidden units.
    pub disc_hidden: usize,
    /// Reward form; by default `d` on CartPole (a survival bonus fits a task where
    /// surviving is the goal) and `d-minus-one` on MountainCar (a cost per step, so that
    /// ending the episode early pays, as the true reward does).
    pub reward_form: Option<RewardForm>,
    /// Discriminator loss (data term, importance weight, mutual-information penalty).
    pub loss: RewardLoss,
    /// Discriminator optimiser.
    pub disc_adam: AdamConfig,
    /// Discriminator minibatch size.
    pub minibatch: usize,
    /// When the discriminator and the policy update.
    pub schedule: Schedule,
    /// Uniform-random paths added to the novice data at each discriminator update.
    pub noise_paths: usize,
    /// Weight expert terms by `n_novice / n_expert`.
    pub class_weighting: bool,
    /// Repeat expert windows `max(floor(n_novice / n_expert), 1)` times.
    pub oversample: bool,
    /// Policy and TRPO settings.
    pub policy: PolicyConfig,
    /// Episodes of the final evaluation.
    pub eval_episodes: usize,
    /// Stop after the first iteration whose batch mean true return reaches this (none: run
    /// every iteration); see [`crate::run::target`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<f64>,
    /// Let the policy see its observations normalised by their running mean and variance
    /// ([`crate::rl::obs_norm`]); the discriminator and the reward see them raw. The
    /// written policy is still a plain MLP (the normalisation folded into its first layer).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub obs_norm: bool,
    /// Policy options (OptionGan only): one policy head per reward option, the reward's
    /// gate picking the head, `separate` networks or a `shared` trunk (none: one policy;
    /// `docs/policy-options.md`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub policy_options: Option<PolicyOptions>,
}

/// How the heads of an options policy share parameters (the core's [`Layout`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum PolicyOptions {
    /// Ω whole policy networks.
    Separate,
    /// One trunk (both hidden layers), Ω output layers.
    Shared,
}

impl PolicyOptions {
    /// Its name in configurations and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            PolicyOptions::Separate => "separate",
            PolicyOptions::Shared => "shared",
        }
    }

    /// The core's layout.
    pub fn layout(self) -> Layout {
        match self {
            PolicyOptions::Separate => Layout::Separate,
            PolicyOptions::Shared => Layout::Shared,
        }
    }
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            algo: Algo::Gairl,
            env: EnvId::CartPoleV0.into(),
            seed: 1,
            iterations: 30,
            batch_steps: 4000,
            n_demos: 10,
            window: 4,
            options: 4,
            filters: [5, 5],
            conv_activation: Activation::Identity,
            disc_hidden: 128,
            reward_form: None,
            loss: RewardLoss::default(),
            disc_adam: AdamConfig::default(),
            minibatch: 20,
            schedule: Schedule::default(),
            noise_paths: 5,
            class_weighting: true,
            oversample: false,
            policy: PolicyConfig::default(),
            eval_episodes: 20,
            target: None,
            obs_norm: false,
            policy_options: None,
        }
    }
}

impl TrainConfig {
    /// GAIRL's defaults for `env` ([`TrainConfig::recipe`] with [`Algo::Gairl`]); the
    /// policy side, which every method shares, is the one to read for the task's policy.
    pub fn for_env(env: EnvId) -> TrainConfig {
        TrainConfig::recipe(env, Algo::Gairl)
    }

    /// The defaults of `algo` on `env`: [`TrainConfig::default`] on CartPole and
    /// MountainCar-v0; on Acrobot-v1 and the continuous tasks the policy side of their
    /// expert recipe ([`ExpertConfig::for_env`](crate::rl::expert::ExpertConfig::for_env)),
    /// since the policy learns the same task, only from a learned reward:
    /// - Acrobot-v1: the MLP value function, GAE 0.95 and the entropy bonus 0.01 of its
    ///   expert (the paper's linear baseline and GAE 1 on the other discrete tasks), and
    ///   its budget: 200 iterations of 5000 steps.
    /// - Pendulum-v1: batches of 2000 steps (10 episodes of 200), zoo TRPO's discount 0.9
    ///   and GAE 0.95, and 100 iterations (the expert's 50 twice over: the reward moves
    ///   under the policy); the MLP baseline comes from `auto` ([`BaselineKind::for_adversarial`](crate::rl::pg::BaselineKind::for_adversarial)).
    ///   Windows of 2 states for GAIRL and MixGan, 4 for OptionGan: on fresh seeds GAIRL
    ///   and MixGan came within 10% of their experts on 4 of 5 each with 2 (1 and 3 with
    ///   4), OptionGan on 3 of 5 with either, and on 5 of 5 reported seeds with 4 (2 with
    ///   2); `results/issue13/pendulum-recipes/`.
    /// - MountainCarContinuous-v0: 100 iterations of 10000 steps (10 episodes of 999) and
    ///   an initial log-std of 0 (sigma 1, as wide as the force range, so that early
    ///   episodes swing); the expert's energy shaping is a true-reward device it cannot
    ///   use, so the reward form `d-minus-one` ([`TrainConfig::effective_form`]) is what
    ///   pays for ending episodes at the flag.
    pub fn recipe(env: EnvId, algo: Algo) -> TrainConfig {
        let mut c = TrainConfig {
            algo,
            env: env.into(),
            ..TrainConfig::default()
        };
        match env {
            EnvId::PendulumV1 => {
                c.iterations = 100;
                c.batch_steps = 2_000;
                c.policy.gamma = 0.9;
                c.policy.gae_lambda = 0.95;
                if algo != Algo::Optiongan {
                    c.window = 2;
                }
            }
            EnvId::MountainCarContinuousV0 => {
                c.iterations = 100;
                c.batch_steps = 10_000;
                c.policy.init_log_std = Some(0.0);
            }
            // The expert recipe's critic side and entropy bonus, as for the continuous
            // tasks: on fresh seeds 6-10 the three methods came within 10% of their
            // experts over 100 episodes in 14 of 15 runs with them, 11 of 15 with the
            // paper's linear baseline and GAE 1; and in 15 of 15 with the expert's budget
            // of 200 iterations of 5000 steps (results/acrobot-v1/methods-recipe/).
            EnvId::AcrobotV1 => {
                c.iterations = 200;
                c.batch_steps = 5_000;
                c.policy.baseline = BaselineKind::Mlp;
                c.policy.gae_lambda = 0.95;
                c.policy.trpo.entropy_coef = 0.01;
            }
            EnvId::CartPoleV0 | EnvId::CartPoleV1 | EnvId::MountainCarV0 => {}
        }
        c
    }

    /// The heads and layout of the options policy, if `policy_options` is set.
    pub fn options_policy(&self) -> Option<(usize, Layout)> {
        self.policy_options.map(|l| (self.options, l.layout()))
    }

    /// Policy options need OptionGan's top-1 gate, discrete actions and raw observations.
    fn check_policy_options(&self, env: EnvSource) -> Result<()> {
        let Some(layout) = self.policy_options else {
            return Ok(());
        };
        let name = layout.name();
        if self.algo != Algo::Optiongan {
            bail!(
                "policy_options = \"{name}\" needs algo = \"optiongan\" (its heads are picked by OptionGan's top-1 gate), got {}",
                self.algo.name()
            );
        }
        if env.is_continuous() {
            bail!("policy_options are categorical heads; {env} has continuous actions");
        }
        if self.obs_norm {
            bail!("policy_options and obs_norm cannot be combined yet");
        }
        Ok(())
    }

    /// Parses the environment and checks every setting.
    pub fn validate(&self) -> Result<EnvId> {
        let env = self.env.id();
        self.validate_for(env.into())?;
        Ok(env)
    }

    /// Checks every setting for a run on `env` (whatever the `env` setting names).
    pub fn validate_for(&self, env: EnvSource) -> Result<()> {
        if self.obs_norm && env.is_continuous() {
            bail!(
                "obs_norm is for categorical policies; {env} has continuous actions (its policy file has no input scaling)"
            );
        }
        if self.iterations == 0
            || self.batch_steps == 0
            || self.n_demos == 0
            || self.minibatch == 0
            || self.eval_episodes == 0
        {
            bail!(
                "iterations, batch_steps, n_demos, minibatch and eval_episodes must all be at least 1"
            );
        }
        if !(1..=64).contains(&self.window) {
            bail!("window must be in 1..=64, got {}", self.window);
        }
        if self.algo != Algo::Gairl && !(2..=64).contains(&self.options) {
            bail!(
                "options must be in 2..=64 for {}, got {}",
                self.algo.name(),
                self.options
            );
        }
        if !(self.loss.importance_weight >= 0.0 && self.loss.importance_weight.is_finite()) {
            bail!(
                "loss.importance-weight must be >= 0, got {}",
                self.loss.importance_weight
            );
        }
        if !(self.loss.mi_weight >= 0.0 && self.loss.mi_weight.is_finite()) {
            bail!("loss.mi-weight must be >= 0, got {}", self.loss.mi_weight);
        }
        if !(self.disc_adam.lr > 0.0 && self.disc_adam.lr.is_finite()) {
            bail!("disc_adam.lr must be positive, got {}", self.disc_adam.lr);
        }
        self.schedule.validate().map_err(anyhow::Error::msg)?;
        self.check_policy_options(env)?;
        self.policy.validate().map_err(anyhow::Error::msg)?;
        crate::run::target::validate(self.target).map_err(anyhow::Error::msg)?;
        self.reward_shape(env)
            .validate()
            .map_err(|e| anyhow::anyhow!("reward model: {e}"))?;
        limits::check_count(
            "eval_episodes",
            self.eval_episodes,
            limits::MAX_EVAL_EPISODES,
        )?;
        let step = limits::policy_step_bytes(&self.policy.shape(env))
            + limits::reward_step_bytes(&self.reward_shape(env));
        limits::check_batch(env, self.batch_steps, self.noise_paths, step)
            .context("batch_steps, noise_paths")?;
        Ok(())
    }

    /// The reward form in force.
    pub(crate) fn effective_form(&self, env: impl Into<EnvSource>) -> RewardForm {
        self.reward_form.unwrap_or(match env.into().id() {
            // Tasks paying -1 per step until the goal: a reward below 0 keeps the policy
            // from lingering (D >= 0 would pay it to keep the episode going).
            // MountainCarContinuous's stand-still trap likewise: standing still must cost.
            Some(EnvId::MountainCarV0 | EnvId::AcrobotV1 | EnvId::MountainCarContinuousV0) => {
                RewardForm::DMinusOne
            }
            _ => RewardForm::D,
        })
    }

    /// The reward model's shape.
    pub fn reward_shape(&self, env: impl Into<EnvSource>) -> RewardShape {
        let env = env.into();
        let disc = DiscShape {
            window: self.window,
            obs_dim: env.obs_dim(),
            filters: self.filters,
            conv_activation: self.conv_activation,
            hidden: self.disc_hidden,
            outputs: 1,
        };
        let form = self.effective_form(env);
        match self.algo {
            Algo::Gairl => RewardShape::single(disc, form),
            Algo::Mixgan => RewardShape {
                disc,
                options: self.options,
                combine: if self.loss.kind == LossKind::MixedLogit {
                    Combine::MixedLogit
                } else {
                    Combine::Mixture
                },
                form,
            },
            Algo::Optiongan => RewardShape {
                disc,
                options: self.options,
                combine: Combine::Top1,
                form,
            },
        }
    }
}
