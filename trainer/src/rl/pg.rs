//! The policy side of every method: advantages from per-step rewards, a TRPO update, and the
//! baseline refit. The expert trains it on the true reward, GAIRL and friends on a learned
//! one.

use crate::data::rollout::{Actor, Path};
use crate::env_source::EnvSource;
use crate::grad::init;
use crate::par;
use crate::rl::baseline::{LinearBaseline, discounted_returns, gae, normalise};
use crate::rl::obs_norm::{InputMap, ObsNorm};
use crate::rl::trpo::{self, PolicyBatch, TrpoConfig, TrpoStats};
use crate::rl::trpo_gaussian::{self, GaussianBatch};
use crate::rl::trpo_options;
use crate::rl::value::{MlpBaseline, ValueConfig};
use crate::rng::{Rng32, Streams};
use crate::timing::{IterTimes, Laps};
use gairl_core::env::EnvId;
use gairl_core::gaussian::GaussianShape;
use gairl_core::math::Activation;
use gairl_core::policy::PolicyShape;
use gairl_core::policy_options::{Layout, OptionsShape};
use serde::{Deserialize, Serialize};

/// Policy network and policy-optimisation settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PolicyConfig {
    /// Units of the two hidden layers.
    pub hidden: [usize; 2],
    /// Hidden activation.
    pub activation: Activation,
    /// Discount factor.
    pub gamma: f64,
    /// GAE lambda (1 = returns minus baseline, as in the paper).
    pub gae_lambda: f64,
    /// Centre and scale advantages per batch.
    pub normalise_advantages: bool,
    /// Bootstrap paths cut by the time limit with the baseline's value of their last
    /// state, instead of treating the cut as a terminal state (rllab's convention, which
    /// tells the policy that the states before the limit are bad; Pardo et al. 2018).
    pub bootstrap_truncated: bool,
    /// The baseline: rllab's linear feature baseline (the paper's), an MLP value function,
    /// or `auto` (the default): linear, except for adversarial runs on MountainCar and the
    /// continuous tasks.
    pub baseline: BaselineKind,
    /// Settings of the MLP value function (used with `baseline = "mlp"`).
    pub value: ValueConfig,
    /// TRPO settings.
    pub trpo: TrpoConfig,
    /// The Gaussian head's initial `log_std` on continuous-action environments (none:
    /// 0, a standard deviation of 1, rllab's `init_std`); unused on discrete ones.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init_log_std: Option<f64>,
}

/// Which baseline estimates the values behind the advantages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum BaselineKind {
    /// The MLP for adversarial runs on MountainCar and the continuous tasks, the linear
    /// baseline everywhere else (see [`BaselineKind::for_adversarial`]).
    #[default]
    Auto,
    /// rllab's linear feature baseline (`baseline.rs`), as in the paper.
    Linear,
    /// A tanh MLP fitted by Adam (`value.rs`).
    Mlp,
}

impl BaselineKind {
    /// What `Auto` means for an adversarial (GAIRL, MixGan, OptionGan) run on `env`.
    ///
    /// Measured on MountainCar-v0 (GAIRL, seed 1, 50 demos, 10000-step batches): with the
    /// linear baseline the policy never reached the goal in 200 iterations (it swings ever
    /// higher but turns back, although the learned reward rates the expert's paths far above
    /// its own: -30 against -57 discounted); with the MLP it reached -100 by iteration 25.
    /// The linear features `[o, o^2, t]` cannot represent a value that depends on the
    /// car's energy and the time left together. The experts keep the paper's linear baseline:
    /// with energy shaping it solves MountainCar, and the MLP had not after 84 iterations.
    ///
    /// The continuous tasks take the MLP too: Pendulum-v1's expert recipe uses it (a
    /// swing-up's value depends on the angle and speed together), and
    /// MountainCarContinuous-v0 has MountainCar-v0's dynamics and the same reason.
    pub fn for_adversarial(self, env: impl Into<EnvSource>) -> BaselineKind {
        match (self, env.into().id()) {
            (
                BaselineKind::Auto,
                Some(EnvId::MountainCarV0 | EnvId::PendulumV1 | EnvId::MountainCarContinuousV0),
            ) => BaselineKind::Mlp,
            (BaselineKind::Auto, _) => BaselineKind::Linear,
            (k, _) => k,
        }
    }
}

impl Default for PolicyConfig {
    fn default() -> Self {
        PolicyConfig {
            hidden: [100, 100],
            activation: Activation::Tanh,
            gamma: 0.99,
            gae_lambda: 1.0,
            normalise_advantages: true,
            bootstrap_truncated: true,
            baseline: BaselineKind::Auto,
            value: ValueConfig::default(),
            trpo: TrpoConfig::default(),
            init_log_std: None,
        }
    }
}

impl PolicyConfig {
    /// Checks every setting.
    pub fn validate(&self) -> Result<(), String> {
        if self.hidden.iter().any(|&h| h == 0 || h > 4096) {
            return Err(format!(
                "policy.hidden sizes must be in 1..=4096, got {:?}",
                self.hidden
            ));
        }
        if !(self.gamma > 0.0 && self.gamma <= 1.0) {
            return Err(format!(
                "policy.gamma must be in (0, 1], got {}",
                self.gamma
            ));
        }
        if !(0.0..=1.0).contains(&self.gae_lambda) {
            return Err(format!(
                "policy.gae_lambda must be in [0, 1], got {}",
                self.gae_lambda
            ));
        }
        if let Some(ls) = self.init_log_std
            && !(ls.is_finite() && (-20.0..=2.0).contains(&ls))
        {
            return Err(format!("policy.init_log_std must be in [-20, 2], got {ls}"));
        }
        self.value.validate()?;
        self.trpo.validate()
    }

    /// The policy network for an environment: the categorical policy, or on a
    /// continuous-action environment the Gaussian head's mean network (see
    /// [`PolicyConfig::gaussian_shape`]).
    pub fn shape(&self, env: impl Into<EnvSource>) -> PolicyShape {
        let env = env.into();
        match self.gaussian_shape(env) {
            Some(g) => g.mean_net(),
            None => PolicyShape {
                obs_dim: env.obs_dim(),
                hidden: self.hidden,
                n_actions: env.n_actions(),
                activation: self.activation,
            },
        }
    }

    /// The diagonal Gaussian policy for a continuous-action environment (`None` for a
    /// discrete one).
    pub fn gaussian_shape(&self, env: impl Into<EnvSource>) -> Option<GaussianShape> {
        let env = env.into();
        env.action_dim().map(|action_dim| GaussianShape {
            obs_dim: env.obs_dim(),
            hidden: self.hidden,
            action_dim,
            activation: self.activation,
        })
    }
}

/// A policy, its baseline and its settings: everything the policy side carries between
/// iterations (and so everything a checkpoint must hold for it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyLearner {
    /// Settings.
    pub config: PolicyConfig,
    /// Network shape.
    pub shape: PolicyShape,
    /// Network parameters (the core's layout).
    pub params: Vec<f32>,
    /// The baseline, fitted on the previous batch.
    pub baseline: LinearBaseline,
    /// The MLP value function, when `config.baseline` is `mlp` (it then replaces
    /// `baseline`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value_net: Option<MlpBaseline>,
    /// The Gaussian head on a continuous-action environment: `shape` is then its mean
    /// network and `params` end with its `log_std`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gaussian: Option<GaussianShape>,
    /// The running statistics of the observations, when the policy sees them normalised
    /// ([`PolicyLearner::with_obs_norm`]); a checkpoint keeps them with the policy.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obs_norm: Option<ObsNorm>,
    /// Policy options ([`PolicyLearner::with_options`]): `params` are then the options
    /// policy's, `shape` every head's network, and the rollouts record the acting heads.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub options: Option<OptionsShape>,
}

impl PolicyLearner {
    /// A freshly initialised policy for `env`.
    pub fn new(env: impl Into<EnvSource>, config: PolicyConfig, rng: &mut Rng32) -> Self {
        let env = env.into();
        let shape = config.shape(env);
        let gaussian = config.gaussian_shape(env);
        let mut params = init::init_policy(&shape, rng);
        if let Some(g) = gaussian {
            let ls = config.init_log_std.unwrap_or(0.0) as f32;
            params.extend(std::iter::repeat_n(ls, g.action_dim));
        }
        // Drawn after the policy, and only for the MLP, so linear-baseline runs see exactly
        // the draws they always did.
        // `Auto` is linear here; adversarial runs resolve it first.
        let value_net = (config.baseline == BaselineKind::Mlp)
            .then(|| MlpBaseline::new(config.value, shape.obs_dim, &Streams::new(rng.next_u64())));
        PolicyLearner {
            config,
            shape,
            params,
            baseline: LinearBaseline::default(),
            value_net,
            gaussian,
            obs_norm: None,
            options: None,
        }
    }

    /// This learner as an options policy of `heads` heads in `layout` (none: unchanged).
    /// Head 0 keeps the parameters [`PolicyLearner::new`] drew; heads 1.. are drawn after
    /// them from `rng`, each a whole network of which [`Layout::Shared`] keeps layer 3
    /// (the trunk is head 0's). Only for categorical policies without observation
    /// normalisation (the configs refuse the rest).
    pub fn with_options(mut self, options: Option<(usize, Layout)>, rng: &mut Rng32) -> Self {
        let Some((heads, layout)) = options else {
            return self;
        };
        let shape = OptionsShape {
            head: self.shape,
            heads,
            layout,
        };
        // Head 0's network is `[trunk | own part]`; every later head appends its own part
        // (the whole network, or its layer 3): the options policy's layout.
        let trunk = shape.trunk_len();
        for _ in 1..heads {
            let p = init::init_policy(&self.shape, rng);
            self.params.extend_from_slice(&p[trunk..]);
        }
        self.options = Some(shape);
        self
    }

    /// This learner with its policy seeing normalised observations (if `on`): rollouts
    /// through [`PolicyLearner::actor`], updates on the batch mapped as it was collected,
    /// the statistics updated after each update, and the written policy
    /// [`PolicyLearner::exported`]. Only for categorical policies (the validations of the
    /// configs refuse it for a Gaussian one).
    pub fn with_obs_norm(mut self, on: bool) -> Self {
        self.obs_norm = on.then(|| ObsNorm::new(self.shape.obs_dim));
        self
    }

    /// The map the policy sees its observations through now, if it normalises them.
    pub fn input_map(&self) -> Option<InputMap> {
        self.obs_norm.as_ref().map(ObsNorm::input_map)
    }

    /// The actor of the current policy: the Gaussian head (its mean action when `greedy`),
    /// or the categorical policy seeing observations through `input`
    /// ([`PolicyLearner::input_map`]).
    pub fn actor<'a>(&'a self, input: Option<&'a InputMap>, greedy: bool) -> Actor<'a> {
        let (shape, params) = (&self.shape, &self.params[..]);
        if let Some(g) = &self.gaussian {
            return Actor::Gaussian {
                shape: g,
                params,
                deterministic: greedy,
            };
        }
        match input {
            Some(input) => Actor::NormalisedPolicy {
                shape,
                params,
                input,
                greedy,
            },
            None => Actor::Policy {
                shape,
                params,
                greedy,
            },
        }
    }

    /// The parameters to write as the runtime's plain MLP for `params` of this learner's
    /// network: the current input map folded into the first layer ([`InputMap::fold`]),
    /// or `params` as they are without normalisation.
    pub fn exported(&self, params: &[f32]) -> Vec<f32> {
        match self.input_map() {
            Some(map) => map.fold(&self.shape, params),
            None => params.to_vec(),
        }
    }

    /// Checks that restored statistics are present exactly when `obs_norm` is set, and fit.
    pub fn check_obs_norm(&self, obs_norm: bool) -> Result<(), String> {
        match (&self.obs_norm, obs_norm) {
            (Some(n), true) => n.check(self.shape.obs_dim),
            (None, false) => Ok(()),
            (Some(_), false) => Err(
                "the checkpoint has observation statistics, the configuration has obs_norm off"
                    .into(),
            ),
            (None, true) => Err(
                "the checkpoint has no observation statistics, the configuration has obs_norm on"
                    .into(),
            ),
        }
    }

    /// The parameter count of the policy (the Gaussian's with its `log_std`).
    pub fn param_count(&self) -> usize {
        match (&self.options, &self.gaussian) {
            (Some(o), _) => o.param_count(),
            (None, Some(g)) => g.param_count(),
            (None, None) => self.shape.param_count(),
        }
    }

    /// Checks restored state against the settings `config` that a fresh learner for `env`
    /// would get: shapes, parameter counts and the baseline's sizes.
    pub fn check(&self, env: impl Into<EnvSource>, config: &PolicyConfig) -> Result<(), String> {
        let env = env.into();
        if &self.config != config
            || self.shape != config.shape(env)
            || self.gaussian != config.gaussian_shape(env)
        {
            return Err("policy settings differ from the configuration".into());
        }
        let n = self.param_count();
        if self.params.len() != n {
            return Err(format!(
                "policy holds {} parameters, its shape needs {n}",
                self.params.len()
            ));
        }
        self.baseline.check(self.shape.obs_dim)?;
        match (&self.value_net, config.baseline == BaselineKind::Mlp) {
            (Some(v), true) => v.check(&config.value, self.shape.obs_dim),
            (None, false) => Ok(()),
            _ => Err("the value network does not match the configured baseline".into()),
        }
    }

    /// One policy update from `paths` with per-step rewards `rewards[p][t]`.
    pub fn update(&mut self, paths: &[Path], rewards: &[Vec<f64>]) -> TrpoStats {
        self.update_timed(paths, rewards).0
    }

    /// [`PolicyLearner::update`], and the wall time of its parts (advantages, the TRPO
    /// step's parts, the baseline fit); the same bits.
    ///
    /// With observation normalisation, the update (advantages, TRPO step, baseline fit)
    /// sees the batch's observations through the map it was collected with, and the
    /// statistics then take in the batch's raw observations.
    pub fn update_timed(&mut self, paths: &[Path], rewards: &[Vec<f64>]) -> (TrpoStats, IterTimes) {
        let Some(map) = self.input_map() else {
            return self.update_on(paths, rewards);
        };
        let mapped: Vec<Path> = paths.iter().map(|p| map.path(p)).collect();
        let out = self.update_on(&mapped, rewards);
        if let Some(norm) = &mut self.obs_norm {
            norm.observe(paths);
        }
        out
    }

    /// [`PolicyLearner::update_timed`] on `paths` as the policy sees them.
    fn update_on(&mut self, paths: &[Path], rewards: &[Vec<f64>]) -> (TrpoStats, IterTimes) {
        let mut laps = Laps::start();
        let d = self.shape.obs_dim;
        let c = &self.config;
        let mut batch = PolicyBatch::default();
        let mut continuous = Vec::new();
        let mut returns = Vec::with_capacity(paths.len());
        for (path, r) in paths.iter().zip(rewards) {
            let values = match &self.value_net {
                Some(v) => v.predict(path),
                None => self.baseline.predict(path, d),
            };
            let tail = if c.bootstrap_truncated && !path.terminated {
                values[path.len()]
            } else {
                0.0
            };
            batch
                .advantages
                .extend(gae(r, &values[..path.len()], tail, c.gamma, c.gae_lambda));
            batch.obs.extend_from_slice(&path.obs[..path.len() * d]);
            batch.actions.extend_from_slice(&path.actions);
            continuous.extend_from_slice(&path.continuous);
            returns.push(discounted_returns(r, c.gamma, tail));
        }
        if c.normalise_advantages {
            normalise(&mut batch.advantages);
        }
        let advantages_s = laps.lap();
        // The TRPO step and the baseline's refit read disjoint state (the step the new
        // advantages, the fit the returns), so they run side by side when a thread is free;
        // the fit's time then overlaps the step's.
        let PolicyLearner {
            config,
            shape,
            params,
            baseline,
            value_net,
            gaussian,
            options,
            ..
        } = self;
        let ((stats, mut times), baseline_s) = par::join(
            || match (&*gaussian, &*options) {
                (None, Some(o)) => {
                    let heads: Vec<u32> =
                        paths.iter().flat_map(|p| p.heads.iter().copied()).collect();
                    trpo_options::update_timed(o, params, &batch, &heads, &config.trpo)
                }
                (None, None) => trpo::update_timed(shape, params, &batch, &config.trpo),
                (Some(g), _) => {
                    let batch = GaussianBatch {
                        obs: batch.obs,
                        actions: continuous,
                        advantages: batch.advantages,
                    };
                    trpo_gaussian::update_timed(g, params, &batch, &config.trpo)
                }
            },
            || {
                let mut fit = Laps::start();
                match value_net {
                    Some(v) => v.fit(paths, &returns),
                    None => baseline.fit(paths, &returns, d),
                }
                fit.lap()
            },
        );
        times.advantages_s = advantages_s;
        times.baseline_s = baseline_s;
        (stats, times)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_baseline_is_the_mlp_only_for_adversarial_mountaincar() {
        use BaselineKind::*;
        assert_eq!(Auto.for_adversarial(EnvId::MountainCarV0), Mlp);
        assert_eq!(Auto.for_adversarial(EnvId::CartPoleV0), Linear);
        assert_eq!(Linear.for_adversarial(EnvId::MountainCarV0), Linear);
        assert_eq!(Mlp.for_adversarial(EnvId::CartPoleV1), Mlp);
        // For experts (and anything built directly), `Auto` has no value network.
        let mut rng = crate::rng::Streams::new(1).get(crate::rng::Purpose::Init, 0, 0);
        let p = PolicyLearner::new(EnvId::MountainCarV0, PolicyConfig::default(), &mut rng);
        assert!(p.value_net.is_none());
    }
}
