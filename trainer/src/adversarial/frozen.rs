//! `gairl train-on-reward`: a fresh TRPO policy trained on a frozen learned reward.
//!
//! The reward model of any GAIRL, MixGan or OptionGan model file scores every step exactly
//! as it did in the last iteration of its adversarial run (the window ending at `s_{t+1}`,
//! see [`super`]), but nothing updates it: only the policy learns. The environment may be
//! the task the reward was learned on or any variant of it ([`crate::variants`]), which is
//! the transfer test: does the learned reward still train a good policy when the dynamics
//! change? The log records the true return of every batch next to the learned reward.

use super::schedule::RewardDist;
use super::{TrainLogRow, score_paths, write_logs};
use crate::data::eval::{self, EvalResult};
use crate::data::rollout::{self, BatchSize, Path};
use crate::env::EnvSetting;
use crate::env_source::EnvSource;
use crate::formats::{fsio, model};
use crate::rl::pg::{PolicyConfig, PolicyLearner};
use crate::rl::written;
use crate::rng::{Purpose, Streams};
use crate::run::{self, driver};
use crate::timing::{Laps, RunTimes};
use crate::{limits, variants};
use anyhow::{Context, Result, bail};
use gairl_core::env::EnvId;
use gairl_core::reward::RewardShape;
use serde::{Deserialize, Serialize};
use std::path::Path as FsPath;

/// Settings of `gairl train-on-reward` (its `config.toml`). The defaults are Table 1's
/// CartPole policy side: 30 iterations of 4000-step batches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardTrainConfig {
    /// The base task (`cartpole-v0`, `cartpole-v1`, `mountaincar-v0`, `acrobot-v1`,
    /// `pendulum-v1`, `mountaincar-continuous-v0`).
    pub env: EnvSetting,
    /// A variant of the base task (e.g. `long-pole`; none: the task itself).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variant: Option<String>,
    /// Run seed (the policy's initialisation and the rollouts).
    pub seed: u64,
    /// TRPO iterations.
    pub iterations: u64,
    /// Whole episodes per iteration until at least this many steps.
    pub batch_steps: usize,
    /// Policy and TRPO settings (`baseline = "auto"` resolves as in adversarial runs, by
    /// the base task).
    pub policy: PolicyConfig,
    /// Episodes of the final evaluation on the true reward (sampled actions).
    pub eval_episodes: usize,
}

impl Default for RewardTrainConfig {
    fn default() -> Self {
        RewardTrainConfig {
            env: EnvId::CartPoleV0.into(),
            variant: None,
            seed: 1,
            iterations: 30,
            batch_steps: 4000,
            policy: PolicyConfig::default(),
            eval_episodes: 20,
        }
    }
}

impl RewardTrainConfig {
    /// The defaults for `env`: the iterations, batch and policy settings of an adversarial
    /// run there ([`TrainConfig::for_env`](super::TrainConfig::for_env); on the discrete
    /// tasks [`RewardTrainConfig::default`]'s), since the policy learns the same kind of
    /// reward.
    pub fn for_env(env: EnvId) -> RewardTrainConfig {
        let t = super::TrainConfig::for_env(env);
        RewardTrainConfig {
            env: env.into(),
            iterations: t.iterations,
            batch_steps: t.batch_steps,
            policy: t.policy,
            ..RewardTrainConfig::default()
        }
    }

    /// The environment the settings name (the base task or its variant), every setting
    /// checked.
    pub fn validate(&self) -> Result<EnvSource> {
        let env = variants::resolve(self.env.id(), self.variant.as_deref())?;
        self.validate_for(env)?;
        Ok(env)
    }

    /// Checks every setting for a run on `env` (whatever `env` and `variant` name).
    pub fn validate_for(&self, env: EnvSource) -> Result<()> {
        if self.iterations == 0 {
            bail!("iterations must be at least 1");
        }
        if self.batch_steps == 0 {
            bail!("batch_steps must be at least 1");
        }
        if self.eval_episodes == 0 {
            bail!("eval_episodes must be at least 1");
        }
        self.policy.validate().map_err(anyhow::Error::msg)?;
        limits::check_count(
            "eval_episodes",
            self.eval_episodes,
            limits::MAX_EVAL_EPISODES,
        )?;
        let step = limits::policy_step_bytes(&self.policy.shape(env));
        limits::check_batch(env, self.batch_steps, 0, step).context("batch_steps")?;
        Ok(())
    }

    /// The policy settings in force on `env`: `auto` baselines resolved by the base task.
    pub fn policy_for(&self, env: EnvSource) -> PolicyConfig {
        let task = variants::base_of(env).map_or(env, EnvSource::registered);
        PolicyConfig {
            baseline: self.policy.baseline.for_adversarial(task),
            ..self.policy
        }
    }
}

/// A frozen reward and where it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrozenReward {
    /// The reward model's shape.
    pub shape: RewardShape,
    /// Its parameters (the model file's).
    pub weights: Vec<f32>,
    /// The environment it was learned on (its model file's).
    pub learned_on: String,
    /// The algorithm that learned it (its model file's meta).
    pub algorithm: String,
}

/// Reads the reward of the model file `path` to train a policy in `env`: the file must
/// hold a reward, learned on `env`'s task or a variant of it.
pub fn load_reward(path: &FsPath, env: EnvSource) -> Result<FrozenReward> {
    let spec = model::load(path)?;
    let learned_on = spec.env.as_model_env().name().to_string();
    let Some(reward) = spec.reward else {
        bail!(
            "{}: the model holds no reward (an expert's or BC's policy file); give a GAIRL, MixGan or OptionGan model",
            path.display()
        );
    };
    if !(env.is_model_env(&spec.env) || variants::transferable(&spec.env, env)) {
        bail!(
            "{}: the reward was learned on {learned_on}, which is not {env} nor another variant of its task",
            path.display()
        );
    }
    if reward.shape.disc.obs_dim != env.obs_dim() {
        bail!(
            "{}: the reward reads {} observation values, {env} has {}",
            path.display(),
            reward.shape.disc.obs_dim,
            env.obs_dim()
        );
    }
    Ok(FrozenReward {
        shape: reward.shape,
        weights: reward.weights,
        learned_on,
        algorithm: spec.meta.algorithm,
    })
}

/// What a checkpoint of `gairl train-on-reward` holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RewardTrainState {
    /// Policy side.
    pub policy: PolicyLearner,
    /// The frozen reward it trains on.
    pub reward: FrozenReward,
    /// Log so far (the discriminator's columns are empty: it does not learn).
    pub log: Vec<TrainLogRow>,
}

/// What `--resume` checks: the policy's sizes and the run's progress.
impl run::Resumable<RewardTrainConfig> for RewardTrainState {
    fn check(&self, config: &RewardTrainConfig, iteration: u64) -> Result<()> {
        let env = config.validate()?;
        run::check_progress(iteration, config.iterations, self.log.len())
            .map_err(anyhow::Error::msg)?;
        self.policy
            .check(env, &config.policy_for(env))
            .map_err(anyhow::Error::msg)
    }
}

/// The result of a finished run (its `summary.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RewardTrainSummary {
    /// Final evaluation on the true reward (sampled actions).
    pub eval: EvalResult,
    /// A Gaussian policy's evaluation with its mean action, on the same episodes' streams
    /// (absent for a categorical policy).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eval_mean_action: Option<EvalResult>,
    /// The environment trained in.
    pub env: String,
    /// The environment the reward was learned on.
    pub reward_learned_on: String,
    /// The algorithm that learned the reward.
    pub reward_algorithm: String,
    /// Training wall time, seconds.
    pub train_time_s: f64,
    /// Iterations run.
    pub iterations: u64,
    /// Seconds per part of the run (wall times).
    pub time: RunTimes,
}

/// Trains a fresh policy on `reward` (frozen) in `env` into `out` (`env` replaces the
/// config's `env` and `variant`): `out/model.gairl` (the policy and the frozen reward),
/// `log.csv`, `log.jsonl`, `curve.svg`, `summary.json`.
pub fn run_in(
    out: &FsPath,
    env: EnvSource,
    config: &RewardTrainConfig,
    reward: &FrozenReward,
    resume: bool,
) -> Result<RewardTrainSummary> {
    config.validate_for(env)?;
    let method = OnReward {
        config,
        env,
        reward,
        streams: Streams::new(config.seed),
    };
    let trained = driver::train(out, &method, resume, None)?;
    let state = &trained.state;
    let iterations = state.log.len() as u64;
    let frozen = model::RewardSpec {
        shape: reward.shape,
        weights: reward.weights.clone(),
    };
    let meta = model::meta("trpo-on-reward", config.seed, iterations);
    let (learner, file) = (&state.policy, out.join("model.gairl"));
    let spec = written::model_spec(env, learner, &learner.params, Some(frozen), meta)?;
    model::save(&file, &spec)?;
    let t0 = std::time::Instant::now();
    let episodes = (config.eval_episodes, config.seed);
    let (eval, eval_mean_action) =
        written::evaluate(env, learner, &learner.params, episodes, &file)?;
    let (time, _) = run::target::summary_parts(
        &state.log,
        |r| (&r.time, r.return_mean),
        (trained.logs_s, t0.elapsed().as_secs_f64()),
        None,
    );
    let summary = RewardTrainSummary {
        eval,
        eval_mean_action,
        env: env.name().into(),
        reward_learned_on: reward.learned_on.clone(),
        reward_algorithm: reward.algorithm.clone(),
        train_time_s: trained.train_time_s,
        iterations,
        time,
    };
    fsio::write_json(&out.join(run::SUMMARY), &summary)?;
    Ok(summary)
}

/// A run on a frozen reward.
struct OnReward<'a> {
    config: &'a RewardTrainConfig,
    env: EnvSource,
    reward: &'a FrozenReward,
    streams: Streams,
}

impl driver::Method for OnReward<'_> {
    type Config = RewardTrainConfig;
    type State = RewardTrainState;

    fn config(&self) -> &RewardTrainConfig {
        self.config
    }

    fn iterations(&self) -> u64 {
        self.config.iterations
    }

    fn label(&self) -> String {
        "train-on-reward iterations".into()
    }

    fn write_config(&self, out: &FsPath) -> Result<()> {
        let r = self.reward;
        let record = format!(
            "# frozen reward: {} learned on {}\n",
            r.algorithm.replace(['\n', '\r'], " "),
            r.learned_on
        );
        let text = crate::rl::expert::user_env_note(self.env) + &record;
        let text = text + &toml::to_string(self.config)?;
        fsio::write_atomic(&out.join("config.toml"), text.as_bytes())
    }

    fn initial_state(&self) -> RewardTrainState {
        let policy = self.config.policy_for(self.env);
        let rng = &mut self.streams.get(Purpose::Init, 0, 0);
        RewardTrainState {
            policy: PolicyLearner::new(self.env, policy, rng),
            reward: self.reward.clone(),
            log: Vec::new(),
        }
    }

    fn check_resumed(&self, state: &RewardTrainState) -> Result<()> {
        if state.reward != *self.reward {
            bail!("the checkpoint trained on another reward; resume with the same --reward file");
        }
        Ok(())
    }

    fn step(&self, state: &mut RewardTrainState, it: u64, clock: &driver::Clock) -> Result<f64> {
        let env = self.env;
        let mut laps = Laps::start();
        let actor = state.policy.actor(None, false);
        let batch = BatchSize::MinSteps(self.config.batch_steps);
        let paths = rollout::collect_in(env, actor, &self.streams, Purpose::Rollout, it, batch)
            .map_err(|e| anyhow::anyhow!("iteration {it}: {e}"))?;
        rollout::check_finite(&paths, env.n_actions(), 0)
            .map_err(|e| anyhow::anyhow!("iteration {it}: {e}"))?;
        let rollout_s = laps.lap();
        let r = self.reward;
        let (rewards, gate_load) = score_paths(&r.shape, &r.weights, &paths);
        let flat: Vec<f64> = rewards.iter().flatten().copied().collect();
        if let Some(i) = flat.iter().position(|v| !v.is_finite()) {
            bail!("iteration {it}: the reward model's output for batch step {i} is not finite");
        }
        let dist = RewardDist::fit(&flat);
        let returns: Vec<f64> = paths.iter().map(Path::true_return).collect();
        let reward_s = laps.lap();
        let (stats, mut time) = state.policy.update_timed(&paths, &rewards);
        (time.rollout_s, time.reward_s) = (rollout_s, reward_s);
        let (rm, rs, _, _) = eval::stats(&returns);
        state.log.push(TrainLogRow {
            iteration: it,
            steps: flat.len(),
            episodes: paths.len(),
            return_mean: rm,
            return_std: rs,
            reward_mean: dist.mean,
            reward_std: dist.std,
            gate_load,
            kl: stats.kl,
            surrogate_gain: stats.surrogate_gain,
            accepted: stats.accepted,
            entropy: stats.entropy,
            wall_time_s: clock.seconds(),
            time,
            ..TrainLogRow::default()
        });
        Ok(rm)
    }

    fn record_checkpoint(&self, state: &mut RewardTrainState, seconds: f64) {
        if let Some(r) = state.log.last_mut() {
            r.time.checkpoint_s = seconds;
        }
    }

    fn write_logs(&self, out: &FsPath, state: &RewardTrainState) -> Result<()> {
        let r = self.reward;
        let title = format!(
            "TRPO on {}'s reward (from {}) in {}",
            r.algorithm, r.learned_on, self.env
        );
        write_logs(out, &state.log, &title, None)
    }
}
