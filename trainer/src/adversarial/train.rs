//! An adversarial run: its checkpointed state, and one iteration (rollouts, the
//! discriminator phase, scoring, a TRPO step) for the training driver.

use super::disc_phase::discriminator_phase;
use super::{RewardLearner, TrainConfig, TrainLogRow, path_windows, score_paths, write_logs};
use crate::adversarial::schedule::RewardDist;
use crate::data::demos::Demos;
use crate::data::eval::{self, EvalResult};
use crate::data::rollout::{self, Actor, BatchSize, Path};
use crate::env_source::EnvSource;
use crate::formats::fsio;
use crate::formats::model;
use crate::rl::pg::{PolicyConfig, PolicyLearner};
use crate::rl::written;
use crate::rng::{Purpose, Streams};
use crate::run::target::{self, TargetStop};
use crate::run::{self, driver};
use crate::timing::{Laps, RunTimes};
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::path::Path as FsPath;

/// What a checkpoint of `gairl train` holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainState {
    /// Policy side.
    pub policy: PolicyLearner,
    /// Reward side.
    pub reward: RewardLearner,
    /// Indices of the demonstrations used.
    pub demo_indices: Vec<usize>,
    /// [`Demos::fingerprint`] of the demonstrations file the run started from (absent in
    /// checkpoints written before it was recorded, which are resumed unchecked).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demos_fingerprint: Option<String>,
    /// Log so far.
    pub log: Vec<TrainLogRow>,
}

impl TrainState {
    /// Checks a restored state against the configuration: a checkpoint edited or cut short
    /// must be refused, not resumed with networks of the wrong size.
    pub fn check(
        &self,
        env: impl Into<EnvSource>,
        config: &TrainConfig,
        iteration: u64,
    ) -> Result<(), String> {
        let env = env.into();
        run::check_progress(iteration, config.iterations, self.log.len())?;
        let policy = PolicyConfig {
            baseline: config.policy.baseline.for_adversarial(env),
            ..config.policy
        };
        self.policy.check(env, &policy)?;
        self.policy.check_obs_norm(config.obs_norm)?;
        let heads = self.policy.options.map(|o| (o.heads, o.layout));
        if heads != config.options_policy() {
            return Err("the policy's options differ from the configuration".into());
        }
        let r = &self.reward;
        if r.shape != config.reward_shape(env) {
            return Err("reward model shape differs from the configuration".into());
        }
        let n = r.shape.param_count();
        if r.params.len() != n {
            return Err(format!(
                "reward model holds {} parameters, its shape needs {n}",
                r.params.len()
            ));
        }
        r.adam
            .check(&config.disc_adam, n)
            .map_err(|e| format!("reward model: {e}"))?;
        if self.demo_indices.len() != config.n_demos {
            return Err(format!(
                "{} demonstrations recorded, the run uses {}",
                self.demo_indices.len(),
                config.n_demos
            ));
        }
        // The plots index every row's gate load by the first row's length.
        let gates = self.log.first().map_or(0, |r| r.gate_load.len());
        if self.log.iter().any(|r| r.gate_load.len() != gates) {
            return Err("the log's gate loads differ in length".into());
        }
        Ok(())
    }
}

/// What `--resume` and the checkpoint fuzz target check: [`TrainState::check`].
impl run::Resumable<TrainConfig> for TrainState {
    fn check(&self, config: &TrainConfig, iteration: u64) -> Result<()> {
        let env = config.validate()?;
        TrainState::check(self, env, config, iteration).map_err(anyhow::Error::msg)
    }
}

/// The result of a finished run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainSummary {
    /// Final evaluation on the true reward (sampled actions).
    pub eval: EvalResult,
    /// A Gaussian policy's evaluation with its mean action, on the same episodes' streams
    /// (absent for a categorical policy).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eval_mean_action: Option<EvalResult>,
    /// Training wall time, seconds.
    pub train_time_s: f64,
    /// Demonstrations used (indices into the file).
    pub demo_indices: Vec<usize>,
    /// Iterations run (absent in older summaries).
    #[serde(default)]
    pub iterations: u64,
    /// Seconds per part of the run (wall times; absent in older summaries).
    #[serde(default)]
    pub time: RunTimes,
    /// Where the run stopped for its target, if it had one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<TargetStop>,
}

/// Trains a reward and a policy from `demos` into `out`.
pub fn run(
    out: &FsPath,
    config: &TrainConfig,
    demos: &Demos,
    resume: bool,
) -> Result<TrainSummary> {
    run_until(out, config, demos, resume, None)
}

/// [`run()`], stopping as an interruption would after `stop_after` iterations (for tests).
pub fn run_until(
    out: &FsPath,
    config: &TrainConfig,
    demos: &Demos,
    resume: bool,
    stop_after: Option<u64>,
) -> Result<TrainSummary> {
    let env = config.validate()?;
    run_in(out, env.into(), config, demos, resume, stop_after)
}

/// [`run_until`] on any environment: `env` replaces the config's `env` setting (the run's
/// `config.toml` says so in a comment for a user environment).
pub fn run_in(
    out: &FsPath,
    env: EnvSource,
    config: &TrainConfig,
    demos: &Demos,
    resume: bool,
    stop_after: Option<u64>,
) -> Result<TrainSummary> {
    let method = Adversarial::new(out, env, config, demos)?;
    let trained = driver::train(out, &method, resume, stop_after)?;
    method.finish(&trained.state, trained.train_time_s, trained.logs_s)
}

/// An adversarial run and what it derives once from its inputs.
struct Adversarial<'a> {
    out: &'a FsPath,
    config: &'a TrainConfig,
    demos: &'a Demos,
    env: EnvSource,
    streams: Streams,
    /// Indices (into the file) of the demonstrations the run uses.
    demo_indices: Vec<usize>,
    /// The demonstrations' content hash.
    fingerprint: String,
    /// The chosen demonstrations' windows: the discriminator's expert class.
    expert_windows: Vec<f32>,
    /// The chosen demonstrations' mean return: the curve's expert level.
    expert_mean: f64,
    /// Length of one discriminator input (a window).
    disc_input: usize,
}

impl<'a> Adversarial<'a> {
    fn new(
        out: &'a FsPath,
        env: EnvSource,
        config: &'a TrainConfig,
        demos: &'a Demos,
    ) -> Result<Self> {
        config.validate_for(env)?;
        // A user environment's demonstrations must be its own; a registered one's may be
        // of another with the observations it has (as before).
        if demos.env.obs_dim() != env.obs_dim() || (env.id().is_none() && demos.env != env) {
            bail!(
                "demonstrations of {} ({} observations) do not fit {}",
                demos.env.name(),
                demos.env.obs_dim(),
                env.name()
            );
        }
        check_action_space(demos.env, env)?;
        let (chosen, demo_indices) = demos.choose(config.n_demos, config.seed)?;
        Ok(Adversarial {
            out,
            config,
            demos,
            env,
            streams: Streams::new(config.seed),
            demo_indices,
            fingerprint: demos.fingerprint(),
            expert_windows: path_windows(&chosen.to_paths(), env.obs_dim(), config.window),
            expert_mean: chosen.return_stats().0,
            disc_input: config.reward_shape(env).disc.input_len(),
        })
    }

    /// Saves the model (policy and reward), evaluates the policy and writes the summary.
    fn finish(&self, state: &TrainState, train_time_s: f64, logs_s: f64) -> Result<TrainSummary> {
        let (config, out) = (self.config, self.out);
        // Iterations run: the configured count, unless the target stopped the run early.
        let iterations = state.log.len() as u64;
        let (eval, eval_mean_action, eval_s) = self.save_and_evaluate(state, iterations)?;
        let (time, target) = target::summary_parts(
            &state.log,
            |r| (&r.time, r.return_mean),
            (logs_s, eval_s),
            config.target,
        );
        let summary = TrainSummary {
            eval,
            eval_mean_action,
            train_time_s,
            demo_indices: self.demo_indices.clone(),
            iterations,
            time,
            target,
        };
        fsio::write_json(&out.join(run::SUMMARY), &summary)?;
        Ok(summary)
    }

    /// Writes `model.gairl` (policy and reward) and evaluates the file's policy: the
    /// evaluation, its mean-action one for a Gaussian policy, and its seconds.
    fn save_and_evaluate(
        &self,
        state: &TrainState,
        iterations: u64,
    ) -> Result<(EvalResult, Option<EvalResult>, f64)> {
        let (config, out, env) = (self.config, self.out, self.env);
        // A plain MLP: any observation normalisation folded into its first layer. The file's
        // policy on raw observations is evaluated, as the runtime runs it. A Gaussian policy
        // is written with its head (format version 4) next to the reward.
        let weights = state.policy.exported(&state.policy.params);
        let reward = model::RewardSpec {
            shape: state.reward.shape,
            weights: state.reward.params.clone(),
        };
        let meta = model::meta(config.algo.name(), config.seed, iterations);
        let file = out.join("model.gairl");
        let spec = match &state.policy.options {
            // Format version 5: the heads' parameters as trained (obs_norm is refused with
            // policy options, so nothing is folded) and the reward that picks them.
            Some(shape) => model::ModelSpec {
                env: env.model_env(),
                policy: None,
                gaussian: None,
                options: Some(model::OptionsSpec {
                    shape: *shape,
                    weights: state.policy.params.clone(),
                }),
                reward: Some(reward),
                meta,
            },
            None => written::model_spec(env, &state.policy, &weights, Some(reward), meta)?,
        };
        model::save(&file, &spec)?;
        let t0 = std::time::Instant::now();
        let (eval, eval_mean_action) = match &spec.options {
            // The file's heads and gate, with the episodes' streams a plain run would use.
            Some(o) => {
                let reward = spec.reward.as_ref().map(|r| (&r.shape, &r.weights[..]));
                let Some(reward) = reward else {
                    bail!("{}: an options policy needs its reward", file.display());
                };
                let episodes = (config.eval_episodes, config.seed, false);
                let eval = eval::evaluate_options(env, &o.shape, &o.weights, reward, episodes)
                    .with_context(|| file.display().to_string())?;
                (eval, None)
            }
            None => {
                let episodes = (config.eval_episodes, config.seed);
                written::evaluate(env, &state.policy, &weights, episodes, &file)?
            }
        };
        Ok((eval, eval_mean_action, t0.elapsed().as_secs_f64()))
    }
}

/// The sampling actor of an options policy, its heads picked by the run's reward gate as
/// it is now (`None` for a plain policy).
fn options_actor(state: &TrainState) -> Option<Actor<'_>> {
    let shape = state.policy.options.as_ref()?;
    Some(Actor::Options {
        shape,
        params: &state.policy.params,
        reward: (&state.reward.shape, &state.reward.params),
        greedy: false,
    })
}

/// Refuses demonstrations whose actions are of another kind or size than `env`'s: the
/// runs see only their states, but a continuous task's demonstrations for a discrete
/// task (or a 1-D force's for a 2-D one) are a mix-up, not a transfer.
fn check_action_space(demos: EnvSource, env: EnvSource) -> Result<()> {
    let kind = |e: EnvSource| match e.action_dim() {
        Some(d) => format!("continuous actions of {d} values"),
        None => format!("{} discrete actions", e.n_actions()),
    };
    if demos.action_dim() != env.action_dim()
        || (env.action_dim().is_none() && demos.n_actions() != env.n_actions())
    {
        bail!(
            "demonstrations of {} ({}) do not fit {} ({})",
            demos.name(),
            kind(demos),
            env.name(),
            kind(env)
        );
    }
    Ok(())
}

impl driver::Method for Adversarial<'_> {
    type Config = TrainConfig;
    type State = TrainState;

    fn config(&self) -> &TrainConfig {
        self.config
    }

    fn iterations(&self) -> u64 {
        self.config.iterations
    }

    fn label(&self) -> String {
        format!("{} iterations", self.config.algo.name())
    }

    /// The demonstrations go in a comment: config.toml stays a TrainConfig that --config
    /// and the experiments read as before.
    fn write_config(&self, out: &FsPath) -> Result<()> {
        let demos = self.demos;
        let record = format!(
            "# demonstrations: {} episodes of {}, content fnv1a-64 {}, from: {}\n",
            demos.episodes.len(),
            demos.env.name(),
            self.fingerprint,
            demos.source.replace(['\n', '\r'], " ")
        );
        let note = crate::rl::expert::user_env_note(self.env);
        let text = note + &record + &toml::to_string(self.config)?;
        fsio::write_atomic(&out.join("config.toml"), text.as_bytes())
    }

    fn initial_state(&self) -> TrainState {
        let (config, env) = (self.config, self.env);
        let policy = PolicyConfig {
            baseline: config.policy.baseline.for_adversarial(env),
            ..config.policy
        };
        let shape = config.reward_shape(env);
        let mut rng = self.streams.get(Purpose::Init, 0, 0);
        TrainState {
            policy: PolicyLearner::new(env, policy, &mut rng)
                .with_obs_norm(config.obs_norm)
                .with_options(config.options_policy(), &mut rng),
            reward: RewardLearner::new(shape, config.disc_adam, &self.streams),
            demo_indices: self.demo_indices.clone(),
            demos_fingerprint: Some(self.fingerprint.clone()),
            log: Vec::new(),
        }
    }

    fn check_resumed(&self, state: &TrainState) -> Result<()> {
        let fingerprint = &self.fingerprint;
        if let Some(f) = state
            .demos_fingerprint
            .as_ref()
            .filter(|f| *f != fingerprint)
        {
            bail!(
                "{}: the demonstrations changed since the run started (content {f}, now {fingerprint}); resume with the same demonstrations or start a new run in another --out",
                self.out.display(),
            );
        }
        if state.demo_indices != self.demo_indices {
            bail!(
                "{}: the run used other demonstrations; resume with the same --demos file",
                self.out.display()
            );
        }
        Ok(())
    }

    fn step(&self, state: &mut TrainState, it: u64, clock: &driver::Clock) -> Result<f64> {
        let (config, env, out) = (self.config, self.env, self.out);
        let mut laps = Laps::start();
        // Frozen for the batch: the statistics change in the policy update.
        let input = state.policy.input_map();
        let actor =
            options_actor(state).unwrap_or_else(|| state.policy.actor(input.as_ref(), false));
        let batch = BatchSize::MinSteps(config.batch_steps);
        let paths = rollout::collect_in(env, actor, &self.streams, Purpose::Rollout, it, batch)
            .map_err(|e| anyhow::anyhow!("iteration {it}: {e}"))?;
        rollout::check_finite(&paths, env.n_actions(), 0)
            .map_err(|e| run::diverged(out, it, &e))?;
        let rollout_s = laps.lap();
        let (windows, len) = (&self.expert_windows, self.disc_input);
        let reward = &mut state.reward;
        let inputs = (env, &paths[..], &windows[..], len);
        let disc = discriminator_phase(config, reward, inputs, it, &self.streams)?;
        let disc_s = laps.lap();
        let (rewards, gate_load) = score_paths(&state.reward.shape, &state.reward.params, &paths);
        let flat: Vec<f64> = rewards.iter().flatten().copied().collect();
        if let Some(i) = flat.iter().position(|r| !r.is_finite()) {
            let why = format!("the reward model's output for batch step {i} is not finite");
            return Err(run::diverged(out, it, &why));
        }
        let dist = RewardDist::fit(&flat);
        let returns: Vec<f64> = paths.iter().map(Path::true_return).collect();
        let reward_s = laps.lap();
        let (stats, mut time) = state.policy.update_timed(&paths, &rewards);
        (time.rollout_s, time.disc_s, time.reward_s) = (rollout_s, disc_s, reward_s);
        let (rm, rs, _, _) = eval::stats(&returns);
        state.log.push(TrainLogRow {
            iteration: it,
            steps: flat.len(),
            episodes: paths.len(),
            return_mean: rm,
            return_std: rs,
            reward_mean: dist.mean,
            reward_std: dist.std,
            disc_epochs: disc.epochs,
            disc_loss: disc.loss,
            acc_expert: disc.diag.as_ref().and_then(|d| d.accuracy_expert),
            acc_novice: disc.diag.as_ref().and_then(|d| d.accuracy_novice),
            gate_load,
            policy_shift: disc.policy_shift,
            disc_shift: disc.disc_shift,
            kl: stats.kl,
            surrogate_gain: stats.surrogate_gain,
            accepted: stats.accepted,
            entropy: stats.entropy,
            wall_time_s: clock.seconds(),
            time,
        });
        Ok(rm)
    }

    fn target_reached(&self, state: &TrainState) -> bool {
        run::target::reached(self.config.target, state.log.last().map(|r| r.return_mean))
    }

    fn record_checkpoint(&self, state: &mut TrainState, seconds: f64) {
        if let Some(r) = state.log.last_mut() {
            r.time.checkpoint_s = seconds;
        }
    }

    fn write_logs(&self, out: &FsPath, state: &TrainState) -> Result<()> {
        let title = format!("{} on {}", self.config.algo.name(), self.env.name());
        write_logs(out, &state.log, &title, Some(self.expert_mean))
    }
}
