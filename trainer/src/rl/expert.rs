//! The expert: TRPO on the environment's true reward.
//!
//! MountainCar needs exploration: a uniformly random policy never reaches the flag in 200
//! steps, so every return is -200 and the policy gradient is zero. The expert therefore
//! trains with potential-based shaping on the car's mechanical energy (Ng et al. 1999:
//! adding `gamma Phi(s') - Phi(s)` leaves the optimal policy unchanged), which rewards
//! pumping energy into the swing. Evaluation and the logged returns always use the true
//! reward.

use crate::data::eval::{self, EvalResult};
use crate::data::rollout::{self, BatchSize, Path};
use crate::env_source::EnvSource;
use crate::formats::csvlog;
use crate::formats::fsio;
use crate::formats::model;
use crate::formats::plot;
use crate::limits;
use crate::rl::pg::{BaselineKind, PolicyConfig, PolicyLearner};
use crate::rl::written;
use crate::rng::{Purpose, Streams};
use crate::run::target::{self, TargetStop};
use crate::run::{self, driver};
use crate::timing::{IterTimes, Laps, RunTimes};
use anyhow::{Context, Result, bail};
use gairl_core::env::{EnvId, mountaincar};
use serde::{Deserialize, Serialize};
use std::path::Path as FsPath;

/// Reward shaping used while training the expert (never in evaluation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind", deny_unknown_fields)]
pub enum Shaping {
    /// The true reward alone.
    None,
    /// `gamma Phi(s') - Phi(s)` with `Phi = scale * (v^2 / 2 + g/3 sin(3 p))`, the
    /// MountainCar's mechanical energy.
    Energy {
        /// Multiplier of the energy.
        scale: f64,
    },
}

/// Settings of `gairl expert`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExpertConfig {
    /// Environment name (`cartpole-v0`, `cartpole-v1`, `mountaincar-v0`, `acrobot-v1`).
    pub env: crate::env::EnvSetting,
    /// Run seed.
    pub seed: u64,
    /// TRPO iterations.
    pub iterations: u64,
    /// Whole episodes per iteration until at least this many steps.
    pub batch_steps: usize,
    /// Policy and TRPO settings.
    pub policy: PolicyConfig,
    /// Training-time shaping; by default energy shaping on MountainCar, none elsewhere.
    pub shaping: Option<Shaping>,
    /// Episodes of the final evaluation.
    pub eval_episodes: usize,
    /// Which policy to keep: the last iterate, or the one whose batch had the highest mean
    /// true return (the latest on ties). TRPO always steps a full trust region, even when
    /// every episode is already perfect and the advantages are pure noise, so a solved
    /// CartPole policy drifts; keeping the best iterate makes the expert reliable. Only the
    /// expert may do this: it is trained on the true reward.
    pub keep: Keep,
    /// Stop after the first iteration whose batch mean true return reaches this (none: run
    /// every iteration); see [`run::target`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<f64>,
    /// Let the policy see its observations normalised by their running mean and
    /// variance ([`crate::rl::obs_norm`]; categorical policies only). The written policy
    /// is still the runtime's plain MLP: the normalisation is folded into its first layer.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub obs_norm: bool,
}

/// Which iterate an expert run keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Keep {
    /// The final policy.
    Last,
    /// The policy whose training batch had the highest mean true return.
    BestBatch,
}

impl Default for ExpertConfig {
    fn default() -> Self {
        ExpertConfig {
            env: EnvId::CartPoleV0.into(),
            seed: 1,
            iterations: 60,
            batch_steps: 4000,
            policy: PolicyConfig::default(),
            shaping: None,
            eval_episodes: 20,
            keep: Keep::BestBatch,
            target: None,
            obs_norm: false,
        }
    }
}

impl ExpertConfig {
    /// The defaults for `env`: [`ExpertConfig::default`] on CartPole; on Acrobot 200
    /// iterations of 5000 steps with an MLP value function, GAE 0.95 and an entropy bonus
    /// of 0.01 (measured in RESULTS.md); on MountainCar the
    /// recipe that reached the goal on seeds 1-5 (200 iterations of 10000 steps and an
    /// entropy bonus of 0.01; without the bonus seed 3 never found the goal).
    pub fn for_env(env: EnvId) -> ExpertConfig {
        let mut c = ExpertConfig {
            env: env.into(),
            ..ExpertConfig::default()
        };
        match env {
            EnvId::MountainCarV0 => {
                c.iterations = 200;
                c.batch_steps = 10_000;
                c.policy.trpo.entropy_coef = 0.01;
            }
            // Episodes of up to 500 steps: batches of at least 10 of them. The zoo's critic
            // side (an MLP value function, GAE 0.95) and MountainCar's entropy bonus: with the
            // linear baseline 2 of 5 seeds met -85, with this 5 of 5; without the bonus seed
            // 2 never solved an episode (results/acrobot-v1/expert-critic/).
            // `recipes/expert-acrobot-v1-linear.toml` is the recipe before it.
            EnvId::AcrobotV1 => {
                c.iterations = 200;
                c.batch_steps = 5_000;
                c.policy.baseline = BaselineKind::Mlp;
                c.policy.gae_lambda = 0.95;
                c.policy.trpo.entropy_coef = 0.01;
            }
            EnvId::CartPoleV0 | EnvId::CartPoleV1 => {}
            // The Gaussian head (see `recipes/expert-pendulum-v1.toml`): 50 iterations of
            // 2000 steps (100k, the zoo's budget), zoo TRPO's discount 0.9 and GAE 0.95,
            // the MLP value function (the value of a swing-up depends on the angle and
            // speed together, beyond the linear features).
            EnvId::PendulumV1 => {
                c.iterations = 50;
                c.batch_steps = 2_000;
                c.policy.gamma = 0.9;
                c.policy.gae_lambda = 0.95;
                c.policy.baseline = BaselineKind::Mlp;
            }
            // The stand-still trap: a policy that pays 0.1 a^2 per step for nothing learns
            // to stop pushing before it ever sees the flag. Two things against it: the energy
            // shaping of MountainCar-v0 (the same gravity; rewards pumping the swing), and
            // an initial log-std of 0 (sigma 1, as large as the force range) so that early
            // episodes swing. 10 episodes of 999 steps per batch.
            EnvId::MountainCarContinuousV0 => {
                c.iterations = 100;
                c.batch_steps = 10_000;
                c.policy.init_log_std = Some(0.0);
            }
        }
        c
    }

    /// Parses the environment and checks every setting.
    pub fn validate(&self) -> Result<EnvId> {
        let env = self.env.id();
        self.validate_for(env.into())?;
        Ok(env)
    }

    /// Checks every setting for a run on `env` (whatever the `env` setting names).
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
        if let Some(Shaping::Energy { scale }) = self.shaping {
            if !scale.is_finite() {
                bail!("shaping.scale must be finite");
            }
            // A variant of MountainCar keeps its gravity, so the energy is the same quantity.
            if !matches!(
                crate::variants::base_of(env),
                Some(EnvId::MountainCarV0 | EnvId::MountainCarContinuousV0)
            ) {
                bail!("energy shaping is MountainCar's; {env} has none");
            }
        }
        self.policy.validate().map_err(anyhow::Error::msg)?;
        if self.obs_norm && env.action_dim().is_some() {
            bail!(
                "obs_norm is for categorical policies; {env} has continuous actions (its policy file has no input scaling)"
            );
        }
        run::target::validate(self.target).map_err(anyhow::Error::msg)?;
        limits::check_count(
            "eval_episodes",
            self.eval_episodes,
            limits::MAX_EVAL_EPISODES,
        )?;
        let step = limits::policy_step_bytes(&self.policy.shape(env));
        limits::check_batch(env, self.batch_steps, 0, step).context("batch_steps")?;
        Ok(())
    }

    /// The shaping in force: the configured one, or the environment's default.
    pub(crate) fn effective_shaping(&self, env: EnvSource) -> Shaping {
        match (self.shaping, env.id()) {
            (Some(s), _) => s,
            (None, Some(EnvId::MountainCarV0 | EnvId::MountainCarContinuousV0)) => {
                Shaping::Energy { scale: 1e4 }
            }
            (None, _) => Shaping::None,
        }
    }
}

/// MountainCar's mechanical energy per unit mass (up to a constant) at an observation.
fn energy(obs: &[f32]) -> f64 {
    let (p, v) = (obs[0] as f64, obs[1] as f64);
    0.5 * v * v + mountaincar::GRAVITY / 3.0 * libm::sin(3.0 * p)
}

/// Per-step training rewards of `path`: true reward plus shaping.
pub(crate) fn training_rewards(
    path: &Path,
    env: EnvSource,
    shaping: Shaping,
    gamma: f64,
) -> Vec<f64> {
    match shaping {
        Shaping::None => path.rewards.clone(),
        Shaping::Energy { scale } => {
            let d = env.obs_dim();
            (0..path.len())
                .map(|t| {
                    let phi = scale * energy(&path.obs[t * d..(t + 1) * d]);
                    let phi_next = scale * energy(&path.obs[(t + 1) * d..(t + 2) * d]);
                    path.rewards[t] + gamma * phi_next - phi
                })
                .collect()
        }
    }
}

/// One line of the per-iteration log.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ExpertLogRow {
    /// Iteration (0-based).
    pub iteration: u64,
    /// Steps in the batch.
    pub steps: usize,
    /// Episodes in the batch.
    pub episodes: usize,
    /// Mean true return of the batch's episodes.
    pub return_mean: f64,
    /// Standard deviation of the true return.
    pub return_std: f64,
    /// Smallest true return.
    pub return_min: f64,
    /// Largest true return.
    pub return_max: f64,
    /// Mean KL of the accepted TRPO step.
    pub kl: f64,
    /// Surrogate improvement of the step.
    pub surrogate_gain: f64,
    /// Whether TRPO accepted a step.
    pub accepted: bool,
    /// Mean entropy (nats) of the policy that sampled the batch (absent in older logs).
    #[serde(default)]
    pub entropy: f64,
    /// Wall time since the run started, in seconds (excluded from determinism checks).
    pub wall_time_s: f64,
    /// Seconds per part of the iteration (wall times, excluded from determinism checks;
    /// absent in older logs).
    #[serde(default)]
    pub time: IterTimes,
}

/// What a checkpoint of the expert holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExpertState {
    /// Policy and baseline.
    pub learner: PolicyLearner,
    /// Log rows so far.
    pub log: Vec<ExpertLogRow>,
    /// The best iterate so far: (batch mean return, iteration, parameters as written, i.e.
    /// with the observation normalisation of its batch folded in, if any).
    pub best: Option<(f64, u64, Vec<f32>)>,
}

impl ExpertState {
    /// Checks a restored state against the configuration: a checkpoint edited or cut short
    /// must be refused, not resumed with networks of the wrong size.
    pub fn check(
        &self,
        env: impl Into<EnvSource>,
        config: &ExpertConfig,
        iteration: u64,
    ) -> Result<(), String> {
        run::check_progress(iteration, config.iterations, self.log.len())?;
        self.learner.check(env, &config.policy)?;
        self.learner.check_obs_norm(config.obs_norm)?;
        match &self.best {
            Some((_, it, p)) if *it >= iteration || p.len() != self.learner.params.len() => {
                Err(format!(
                    "the best iterate (iteration {it}, {} parameters) does not fit",
                    p.len()
                ))
            }
            None if iteration > 0 => Err("no best iterate after iteration 0".into()),
            _ => Ok(()),
        }
    }
}

/// What `--resume` and the checkpoint fuzz target check: [`ExpertState::check`].
impl run::Resumable<ExpertConfig> for ExpertState {
    fn check(&self, config: &ExpertConfig, iteration: u64) -> Result<()> {
        let env = config.validate()?;
        ExpertState::check(self, env, config, iteration).map_err(anyhow::Error::msg)
    }
}

/// The result of a finished expert run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExpertSummary {
    /// Final evaluation with sampled actions (the paper's protocol).
    pub eval: EvalResult,
    /// A Gaussian policy's evaluation with its mean action (SB3's and the zoo's
    /// protocol), on the same episodes' streams; absent for discrete policies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eval_mean_action: Option<EvalResult>,
    /// Wall time of training, in seconds.
    pub train_time_s: f64,
    /// Iterations run.
    pub iterations: u64,
    /// The iteration whose policy was kept.
    pub kept_iteration: u64,
    /// Seconds per part of the run (wall times; absent in older summaries).
    #[serde(default)]
    pub time: RunTimes,
    /// Where the run stopped for its target, if it had one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<TargetStop>,
}

/// A line of `log.csv`: an [`ExpertLogRow`]'s fields in its order, floats as `Display`
/// writes them and the wall time to the millisecond.
#[derive(Serialize)]
struct ExpertCsvRow {
    iteration: u64,
    steps: usize,
    episodes: usize,
    #[serde(serialize_with = "csvlog::display")]
    return_mean: f64,
    #[serde(serialize_with = "csvlog::display")]
    return_std: f64,
    #[serde(serialize_with = "csvlog::display")]
    return_min: f64,
    #[serde(serialize_with = "csvlog::display")]
    return_max: f64,
    #[serde(serialize_with = "csvlog::display")]
    kl: f64,
    #[serde(serialize_with = "csvlog::display")]
    surrogate_gain: f64,
    accepted: bool,
    #[serde(serialize_with = "csvlog::display")]
    entropy: f64,
    #[serde(serialize_with = "csvlog::millis")]
    wall_time_s: f64,
}

impl From<&ExpertLogRow> for ExpertCsvRow {
    fn from(r: &ExpertLogRow) -> Self {
        ExpertCsvRow {
            iteration: r.iteration,
            steps: r.steps,
            episodes: r.episodes,
            return_mean: r.return_mean,
            return_std: r.return_std,
            return_min: r.return_min,
            return_max: r.return_max,
            kl: r.kl,
            surrogate_gain: r.surrogate_gain,
            accepted: r.accepted,
            entropy: r.entropy,
            wall_time_s: r.wall_time_s,
        }
    }
}

/// The comment that opens a run's `config.toml` on a user environment (none on a
/// registered one, whose `env` setting is the one trained on): the setting does not apply.
pub(crate) fn user_env_note(env: EnvSource) -> String {
    match env.id() {
        Some(_) => String::new(),
        None => format!(
            "# environment: the user environment {env} ({} observation values, {} actions); the env setting below does not apply\n",
            env.obs_dim(),
            env.n_actions()
        ),
    }
}

/// Writes the per-iteration log as CSV and JSON Lines, and the learning curve as SVG.
pub(crate) fn write_logs(
    out: &FsPath,
    log: &[ExpertLogRow],
    title: &str,
    reference: Option<f64>,
) -> Result<()> {
    let rows: Vec<ExpertCsvRow> = log.iter().map(ExpertCsvRow::from).collect();
    let blank = ExpertLogRow::default();
    let csv = csvlog::to_csv(&rows, &ExpertCsvRow::from(&blank))?;
    let mut jsonl = String::new();
    for r in log {
        jsonl.push_str(&serde_json::to_string(r)?);
        jsonl.push('\n');
    }
    fsio::write_atomic(&out.join("log.csv"), csv.as_bytes())?;
    fsio::write_atomic(&out.join("log.jsonl"), jsonl.as_bytes())?;
    let x: Vec<f64> = log.iter().map(|r| r.iteration as f64).collect();
    let mean: Vec<f64> = log.iter().map(|r| r.return_mean).collect();
    let lo: Vec<f64> = log.iter().map(|r| r.return_mean - r.return_std).collect();
    let hi: Vec<f64> = log.iter().map(|r| r.return_mean + r.return_std).collect();
    let panel = plot::Panel {
        title: title.into(),
        x_label: "iteration".into(),
        y_label: "true return (batch mean +/- std)".into(),
        series: vec![plot::Series {
            name: "return".into(),
            x,
            y: mean,
            band: Some((lo, hi)),
            dashed: false,
        }],
        hlines: reference
            .map(|r| vec![("solved".to_string(), r)])
            .unwrap_or_default(),
        y_range: None,
    };
    let fig = plot::Figure {
        title: String::new(),
        panels: vec![panel],
        columns: 1,
    };
    plot::write_svg(&out.join("curve.svg"), &fig)?;
    Ok(())
}

/// Trains an expert into `out` (resuming from its checkpoint if `resume`).
pub fn run(out: &FsPath, config: &ExpertConfig, resume: bool) -> Result<ExpertSummary> {
    run_until(out, config, resume, None)
}

/// [`run()`], stopping as an interruption would once `stop_after` iterations are done (for
/// tests of resumption).
pub fn run_until(
    out: &FsPath,
    config: &ExpertConfig,
    resume: bool,
    stop_after: Option<u64>,
) -> Result<ExpertSummary> {
    let env = config.validate()?;
    run_in(out, env.into(), config, resume, stop_after)
}

/// [`run_until`] on any environment: `env` replaces the config's `env` setting (the run's
/// `config.toml` says so in a comment for a user environment).
pub fn run_in(
    out: &FsPath,
    env: EnvSource,
    config: &ExpertConfig,
    resume: bool,
    stop_after: Option<u64>,
) -> Result<ExpertSummary> {
    config.validate_for(env)?;
    let method = Expert {
        out,
        config,
        env,
        shaping: config.effective_shaping(env),
        streams: Streams::new(config.seed),
    };
    let trained = driver::train(out, &method, resume, stop_after)?;
    method.finish(&trained.state, trained.train_time_s, trained.logs_s)
}

/// An expert run: TRPO on the true reward (plus the training-time shaping).
struct Expert<'a> {
    out: &'a FsPath,
    config: &'a ExpertConfig,
    env: EnvSource,
    shaping: Shaping,
    streams: Streams,
}

impl Expert<'_> {
    /// The policy kept (the last iterate or the best batch's) as written (any observation
    /// normalisation folded in) and its iteration.
    fn kept(&self, state: &ExpertState) -> (Vec<f32>, u64) {
        match (&self.config.keep, &state.best) {
            (Keep::BestBatch, Some((_, it, best))) => (best.clone(), *it),
            _ => {
                let l = &state.learner;
                (l.exported(&l.params), state.log.len() as u64)
            }
        }
    }

    /// Saves the kept policy, evaluates it and writes the summary.
    fn finish(&self, state: &ExpertState, train_time_s: f64, logs_s: f64) -> Result<ExpertSummary> {
        let (config, out, env) = (self.config, self.out, self.env);
        let (params, kept_iteration) = self.kept(state);
        // Iterations run: the configured count, unless the target stopped the run early.
        let iterations = state.log.len() as u64;
        let meta = model::meta("expert-trpo", config.seed, iterations);
        let file = out.join("policy.gairl");
        let spec = written::model_spec(env, &state.learner, &params, None, meta)?;
        model::save(&file, &spec)?;
        let t0 = std::time::Instant::now();
        // The file's policy on raw observations is evaluated, as the runtime runs it; with
        // normalisation it differs from the trained function only by rounding (see
        // `InputMap::fold`).
        let episodes = (config.eval_episodes, config.seed);
        let (eval, eval_mean_action) =
            written::evaluate(env, &state.learner, &params, episodes, &file)?;
        let (time, target) = target::summary_parts(
            &state.log,
            |r| (&r.time, r.return_mean),
            (logs_s, t0.elapsed().as_secs_f64()),
            config.target,
        );
        let summary = ExpertSummary {
            eval,
            eval_mean_action,
            train_time_s,
            iterations,
            kept_iteration,
            time,
            target,
        };
        fsio::write_json(&out.join(run::SUMMARY), &summary)?;
        Ok(summary)
    }
}

impl driver::Method for Expert<'_> {
    type Config = ExpertConfig;
    type State = ExpertState;

    fn config(&self) -> &ExpertConfig {
        self.config
    }

    fn iterations(&self) -> u64 {
        self.config.iterations
    }

    fn label(&self) -> String {
        "expert iterations".into()
    }

    fn write_config(&self, out: &FsPath) -> Result<()> {
        let text = user_env_note(self.env) + &toml::to_string(self.config)?;
        fsio::write_atomic(&out.join("config.toml"), text.as_bytes())
    }

    fn initial_state(&self) -> ExpertState {
        let rng = &mut self.streams.get(Purpose::Init, 0, 0);
        ExpertState {
            learner: PolicyLearner::new(self.env, self.config.policy, rng)
                .with_obs_norm(self.config.obs_norm),
            log: Vec::new(),
            best: None,
        }
    }

    fn step(&self, state: &mut ExpertState, it: u64, clock: &driver::Clock) -> Result<f64> {
        let (env, config) = (self.env, self.config);
        let mut laps = Laps::start();
        let l = &mut state.learner;
        // Frozen for the batch: the statistics change in the update, after the rollouts.
        let input = l.input_map();
        let actor = l.actor(input.as_ref(), false);
        let batch = BatchSize::MinSteps(config.batch_steps);
        let paths = rollout::collect_in(env, actor, &self.streams, Purpose::Rollout, it, batch)
            .map_err(|e| anyhow::anyhow!("iteration {it}: {e}"))?;
        rollout::check_finite(&paths, env.n_actions(), 0)
            .map_err(|e| run::diverged(self.out, it, &e))?;
        let rollout_s = laps.lap();
        let rewards: Vec<Vec<f64>> = paths
            .iter()
            .map(|p| training_rewards(p, env, self.shaping, l.config.gamma))
            .collect();
        let returns: Vec<f64> = paths.iter().map(Path::true_return).collect();
        let (mean, std, min, max) = eval::stats(&returns);
        if state.best.as_ref().is_none_or(|(m, _, _)| mean >= *m) {
            // The policy that collected this batch, with the map it saw folded in.
            state.best = Some((mean, it, l.exported(&l.params)));
        }
        let shaping_s = laps.lap();
        let (stats, mut time) = l.update_timed(&paths, &rewards);
        time.rollout_s = rollout_s;
        time.advantages_s += shaping_s;
        state.log.push(ExpertLogRow {
            iteration: it,
            steps: paths.iter().map(Path::len).sum(),
            episodes: paths.len(),
            return_mean: mean,
            return_std: std,
            return_min: min,
            return_max: max,
            kl: stats.kl,
            surrogate_gain: stats.surrogate_gain,
            accepted: stats.accepted,
            entropy: stats.entropy,
            wall_time_s: clock.seconds(),
            time,
        });
        Ok(mean)
    }

    fn target_reached(&self, state: &ExpertState) -> bool {
        run::target::reached(self.config.target, state.log.last().map(|r| r.return_mean))
    }

    fn record_checkpoint(&self, state: &mut ExpertState, seconds: f64) {
        if let Some(r) = state.log.last_mut() {
            r.time.checkpoint_s = seconds;
        }
    }

    fn write_logs(&self, out: &FsPath, state: &ExpertState) -> Result<()> {
        let title = format!("expert on {}", self.env.name());
        write_logs(out, &state.log, &title, self.env.reward_threshold())
    }
}

#[cfg(test)]
mod log_tests {
    use super::*;

    /// `log.csv` and `log.jsonl` hold the same rows: each column its field's value.
    #[test]
    fn csv_columns_hold_the_fields_they_name() {
        let dir = std::env::temp_dir().join(format!("gairl-expert-log-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let log: Vec<ExpertLogRow> = (0..3)
            .map(|i| ExpertLogRow {
                iteration: i,
                steps: 4000,
                episodes: 21,
                return_mean: 0.1 + 0.2 * i as f64,
                return_std: 1.0 / 3.0,
                return_min: -200.0,
                return_max: 1e300,
                kl: 0.01,
                surrogate_gain: -2.5e-10,
                accepted: i != 1,
                entropy: 0.5,
                wall_time_s: 0.0005 + i as f64,
                time: IterTimes::default(),
            })
            .collect();
        write_logs(&dir, &log, "t", None).unwrap();
        let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
        csvlog::assert_same_records(&read("log.csv"), &read("log.jsonl"), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
