//! Adversarial inverse RL from expert states: GAIRL, MixGan and OptionGan.
//!
//! Each iteration collects a batch with the current policy, runs the discriminator updates
//! the [`Schedule`] asks for, scores every step with the reward model as it is at that
//! point, and takes one TRPO step on those rewards.
//!
//! Windows: step `t` of a path (action `a_t` from `s_t` to `s_{t+1}`) is rewarded with the
//! reward model's value on the backward window ending at `s_{t+1}`; the discriminator is
//! trained on the same windows (ending at `s_1 .. s_T`) of expert and novice paths, built by
//! [`gairl_core::window::path_window`], which repeats `s_0` at the start of a path exactly as
//! the runtime's `StateWindow` does. (The authors' code trained on forward windows and
//! rewarded `n` copies of one state.)

pub mod schedule;

use crate::adversarial::schedule::{AdaptiveState, RewardDist, Schedule};
use crate::data::demos::Demos;
use crate::data::eval::{self, EvalResult};
use crate::data::rollout::{self, Actor, BatchSize, Path};
use crate::formats::fsio;
use crate::formats::model;
use crate::formats::plot;
use crate::grad::init;
use crate::grad::reward_loss::{self, Batch, Diagnostics, LossKind, RewardLoss};
use crate::limits;
use crate::par;
use crate::rl::adam::{Adam, AdamConfig};
use crate::rl::pg::{PolicyConfig, PolicyLearner};
use crate::rng::{Purpose, Streams};
use crate::run::{self, Checkpoint};
use anyhow::{Context, Result, bail};
use gairl_core::discriminator::DiscShape;
use gairl_core::env::EnvId;
use gairl_core::math::Activation;
use gairl_core::reward::{Combine, RewardForm, RewardShape};
use gairl_core::window::path_window;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path as FsPath;
use std::time::Instant;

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
    /// Environment name.
    pub env: String,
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
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            algo: Algo::Gairl,
            env: "cartpole-v0".into(),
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
        }
    }
}

impl TrainConfig {
    /// Parses the environment and checks every setting.
    pub fn validate(&self) -> Result<EnvId> {
        let Some(env) = EnvId::parse(&self.env) else {
            bail!(
                "unknown environment '{}' (expected cartpole-v0, cartpole-v1 or mountaincar-v0)",
                self.env
            );
        };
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
        self.policy.validate().map_err(anyhow::Error::msg)?;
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
        Ok(env)
    }

    /// The reward form in force.
    pub fn effective_form(&self, env: EnvId) -> RewardForm {
        self.reward_form.unwrap_or(match env {
            EnvId::MountainCarV0 => RewardForm::DMinusOne,
            _ => RewardForm::D,
        })
    }

    /// The reward model's shape.
    pub fn reward_shape(&self, env: EnvId) -> RewardShape {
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

/// Every window ending at `s_1 .. s_T` of each path, concatenated.
pub fn path_windows(paths: &[Path], obs_dim: usize, n: usize) -> Vec<f32> {
    let len = n * obs_dim;
    let mut out = Vec::new();
    for p in paths {
        let start = out.len();
        out.resize(start + p.len() * len, 0.0);
        for (t, w) in out[start..].chunks_exact_mut(len).enumerate() {
            // Cannot fail: t + 1 <= T and the buffer is n * obs_dim long.
            let _ = path_window(&p.obs, obs_dim, n, t + 1, w);
        }
    }
    out
}

/// Rewards of every step of every path under the reward model, and the gate's mean load
/// per option over all steps (`[1.0]` without a gate).
pub fn score_paths(
    shape: &RewardShape,
    params: &[f32],
    paths: &[Path],
) -> (Vec<Vec<f64>>, Vec<f64>) {
    let d = shape.disc.obs_dim;
    let n = shape.disc.window;
    let per_path = par::map_indexed(paths.len(), |k| {
        let p = &paths[k];
        let mut scratch = vec![0.0f32; shape.scratch_len()];
        let mut w = vec![0.0f32; n * d];
        let mut load = vec![0.0f64; shape.options];
        let rewards = (0..p.len())
            .map(|t| {
                let _ = path_window(&p.obs, d, n, t + 1, &mut w);
                let v = shape.forward_unchecked(params, &w, &mut scratch);
                if let Some((_, g)) = shape.logits_and_gate(&scratch) {
                    for (l, &gi) in load.iter_mut().zip(g) {
                        *l += gi as f64;
                    }
                }
                v.reward as f64
            })
            .collect::<Vec<f64>>();
        (rewards, load)
    });
    let steps: usize = paths.iter().map(Path::len).sum();
    let mut load = vec![0.0; shape.options];
    let mut rewards = Vec::with_capacity(paths.len());
    for (r, l) in per_path {
        for (a, b) in load.iter_mut().zip(l) {
            *a += b;
        }
        rewards.push(r);
    }
    load.iter_mut().for_each(|v| *v /= steps.max(1) as f64);
    (rewards, load)
}

/// The reward model, its optimiser and the schedule's memory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RewardLearner {
    /// Shape.
    pub shape: RewardShape,
    /// Parameters (options, then the gate).
    pub params: Vec<f32>,
    /// Adam state.
    pub adam: Adam,
    /// Discriminator epochs run so far (numbers the shuffle streams).
    pub epochs_done: u64,
    /// Adaptive schedule state.
    pub adaptive: AdaptiveState,
}

/// The outcome of one discriminator epoch.
#[derive(Debug, Clone, Default)]
pub struct EpochStats {
    /// Mean minibatch loss.
    pub loss: f64,
    /// Diagnostics of the last minibatch-weighted pass (accuracies, gate load).
    pub diag: Option<Diagnostics>,
}

/// Labelled discriminator data: windows, labels (1 expert, 0 novice) and weights.
pub struct DiscData {
    windows: Vec<f32>,
    labels: Vec<f64>,
    weights: Vec<f64>,
}

impl DiscData {
    /// Builds the data of one update from expert windows and novice (and noise) windows.
    pub fn new(
        expert: &[f32],
        novice: &[f32],
        len: usize,
        class_weighting: bool,
        oversample: bool,
    ) -> Self {
        let (ne, nn) = (expert.len() / len, novice.len() / len);
        let repeat = if oversample {
            (nn / ne.max(1)).max(1)
        } else {
            1
        };
        let mut windows = Vec::with_capacity((ne * repeat + nn) * len);
        for _ in 0..repeat {
            windows.extend_from_slice(expert);
        }
        windows.extend_from_slice(novice);
        let n_exp = ne * repeat;
        let w_exp = if class_weighting && n_exp > 0 {
            nn as f64 / n_exp as f64
        } else {
            1.0
        };
        let mut labels = vec![1.0; n_exp];
        labels.resize(n_exp + nn, 0.0);
        let mut weights = vec![w_exp; n_exp];
        weights.resize(n_exp + nn, 1.0);
        DiscData {
            windows,
            labels,
            weights,
        }
    }

    /// Samples.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// `true` without samples.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }
}

impl RewardLearner {
    /// A freshly initialised reward model.
    pub fn new(shape: RewardShape, adam: AdamConfig, streams: &Streams) -> Self {
        let params = init::init_reward(&shape, &mut streams.get(Purpose::Init, 1, 0));
        let n = params.len();
        RewardLearner {
            shape,
            params,
            adam: Adam::new(adam, n),
            epochs_done: 0,
            adaptive: AdaptiveState::default(),
        }
    }

    /// One epoch of minibatch Adam steps over `data`, shuffled by its own stream.
    pub fn epoch(
        &mut self,
        data: &DiscData,
        loss: &RewardLoss,
        minibatch: usize,
        streams: &Streams,
    ) -> Result<EpochStats> {
        let len = self.shape.disc.input_len();
        let mut order: Vec<usize> = (0..data.len()).collect();
        streams
            .get(Purpose::Shuffle, self.epochs_done, 1)
            .shuffle(&mut order);
        self.epochs_done += 1;
        // A minibatch larger than the data is the whole data: reserve no more than that.
        let cap = minibatch.min(order.len());
        let mut windows = Vec::with_capacity(cap * len);
        let (mut labels, mut weights) = (Vec::with_capacity(cap), Vec::with_capacity(cap));
        let (mut total, mut count) = (0.0, 0usize);
        let mut last = None;
        for mb in order.chunks(minibatch) {
            windows.clear();
            labels.clear();
            weights.clear();
            for &i in mb {
                windows.extend_from_slice(&data.windows[i * len..(i + 1) * len]);
                labels.push(data.labels[i]);
                weights.push(data.weights[i]);
            }
            let out = reward_loss::reward_loss(
                &self.shape,
                &self.params,
                &Batch {
                    windows: &windows,
                    labels: &labels,
                    weights: &weights,
                },
                loss,
            )
            .map_err(|e| anyhow::anyhow!("discriminator loss: {e}"))?;
            if out.loss.is_finite() {
                total += out.loss;
                count += 1;
                self.adam.step(&mut self.params, &out.grad);
            }
            last = Some(out.diag);
        }
        Ok(EpochStats {
            loss: total / count.max(1) as f64,
            diag: last,
        })
    }

    /// Diagnostics (accuracies, mean D, gate load) of the model on `data`, no update.
    pub fn diagnose(&self, data: &DiscData, loss: &RewardLoss) -> Result<Diagnostics> {
        let out = reward_loss::reward_loss(
            &self.shape,
            &self.params,
            &Batch {
                windows: &data.windows,
                labels: &data.labels,
                weights: &data.weights,
            },
            loss,
        )
        .map_err(|e| anyhow::anyhow!("discriminator loss: {e}"))?;
        Ok(out.diag)
    }
}

/// One line of the per-iteration log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainLogRow {
    /// Iteration (0-based).
    pub iteration: u64,
    /// Steps in the batch.
    pub steps: usize,
    /// Episodes in the batch.
    pub episodes: usize,
    /// Mean true return of the batch.
    pub return_mean: f64,
    /// Standard deviation of the true return.
    pub return_std: f64,
    /// Mean learned reward per step.
    pub reward_mean: f64,
    /// Standard deviation of the learned reward per step.
    pub reward_std: f64,
    /// Discriminator epochs run before this iteration's policy update.
    pub disc_epochs: usize,
    /// Mean discriminator loss of those epochs (none if none ran).
    pub disc_loss: Option<f64>,
    /// Accuracy on expert windows after the update (none if none ran).
    pub acc_expert: Option<f64>,
    /// Accuracy on novice windows after the update (none if none ran).
    pub acc_novice: Option<f64>,
    /// Gate load per option on the batch (mean gate probability).
    pub gate_load: Vec<f64>,
    /// KL shift of the reward distribution caused by the policy since its phase began.
    pub policy_shift: f64,
    /// KL shift caused by this iteration's discriminator epochs (0 if none ran).
    pub disc_shift: f64,
    /// Mean KL of the TRPO step.
    pub kl: f64,
    /// Surrogate improvement of the TRPO step.
    pub surrogate_gain: f64,
    /// Whether TRPO accepted its step.
    pub accepted: bool,
    /// Mean entropy (nats) of the policy that sampled the batch (absent in older logs).
    #[serde(default)]
    pub entropy: f64,
    /// Wall time since the start, in seconds.
    pub wall_time_s: f64,
}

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
    pub fn check(&self, env: EnvId, config: &TrainConfig, iteration: u64) -> Result<(), String> {
        run::check_progress(iteration, config.iterations, self.log.len())?;
        let policy = PolicyConfig {
            baseline: config.policy.baseline.for_adversarial(env),
            ..config.policy
        };
        self.policy.check(env, &policy)?;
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
    /// Training wall time, seconds.
    pub train_time_s: f64,
    /// Demonstrations used (indices into the file).
    pub demo_indices: Vec<usize>,
}

/// A CSV cell: the number, or empty.
fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// Writes the log as CSV and JSON Lines and plots the true return and the learned reward.
pub fn write_logs(
    out: &FsPath,
    log: &[TrainLogRow],
    title: &str,
    expert_level: Option<f64>,
) -> Result<()> {
    let omega = log.first().map_or(0, |r| r.gate_load.len());
    let mut csv = String::from(
        "iteration,steps,episodes,return_mean,return_std,reward_mean,reward_std,disc_epochs,disc_loss,acc_expert,acc_novice,policy_shift,disc_shift,kl,surrogate_gain,accepted,entropy,wall_time_s",
    );
    for k in 0..omega {
        let _ = write!(csv, ",gate_{k}");
    }
    csv.push('\n');
    let mut jsonl = String::new();
    for r in log {
        let _ = write!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.3}",
            r.iteration,
            r.steps,
            r.episodes,
            r.return_mean,
            r.return_std,
            r.reward_mean,
            r.reward_std,
            r.disc_epochs,
            opt(r.disc_loss),
            opt(r.acc_expert),
            opt(r.acc_novice),
            r.policy_shift,
            r.disc_shift,
            r.kl,
            r.surrogate_gain,
            r.accepted,
            r.entropy,
            r.wall_time_s
        );
        for g in &r.gate_load {
            let _ = write!(csv, ",{g}");
        }
        csv.push('\n');
        jsonl.push_str(&serde_json::to_string(r)?);
        jsonl.push('\n');
    }
    fsio::write_atomic(&out.join("log.csv"), csv.as_bytes())?;
    fsio::write_atomic(&out.join("log.jsonl"), jsonl.as_bytes())?;
    let x: Vec<f64> = log.iter().map(|r| r.iteration as f64).collect();
    let ret = plot::Series::new(
        "true return",
        x.clone(),
        log.iter().map(|r| r.return_mean).collect(),
    )
    .with_band(
        log.iter().map(|r| r.return_mean - r.return_std).collect(),
        log.iter().map(|r| r.return_mean + r.return_std).collect(),
    );
    let mut panels = vec![plot::Panel {
        title: title.into(),
        x_label: "iteration".into(),
        y_label: "true return".into(),
        series: vec![ret],
        hlines: expert_level
            .map(|e| vec![("expert".to_string(), e)])
            .unwrap_or_default(),
        y_range: None,
    }];
    let mut gate = Vec::new();
    for k in 0..omega {
        gate.push(plot::Series::new(
            format!("option {k}"),
            x.clone(),
            log.iter().map(|r| r.gate_load[k]).collect(),
        ));
    }
    panels.push(plot::Panel {
        title: "learned reward and gate load".into(),
        x_label: "iteration".into(),
        y_label: "mean reward per step / gate load".into(),
        series: std::iter::once(plot::Series::new(
            "reward",
            x.clone(),
            log.iter().map(|r| r.reward_mean).collect(),
        ))
        .chain(if omega > 1 { gate } else { Vec::new() })
        .collect(),
        hlines: Vec::new(),
        y_range: None,
    });
    plot::write_svg(
        &out.join("curve.svg"),
        &plot::Figure {
            title: String::new(),
            panels,
            columns: 2,
        },
    )?;
    Ok(())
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

/// [`run`], stopping as an interruption would after `stop_after` iterations (for tests).
pub fn run_until(
    out: &FsPath,
    config: &TrainConfig,
    demos: &Demos,
    resume: bool,
    stop_after: Option<u64>,
) -> Result<TrainSummary> {
    let env = config.validate()?;
    if demos.env.obs_dim() != env.obs_dim() {
        bail!(
            "demonstrations of {} ({} observations) do not fit {}",
            demos.env.name(),
            demos.env.obs_dim(),
            env.name()
        );
    }
    let streams = Streams::new(config.seed);
    let (chosen, demo_indices) = demos.choose(config.n_demos, config.seed)?;
    let fingerprint = demos.fingerprint();
    let (_lock, restored): (_, Option<Checkpoint<TrainConfig, TrainState>>) =
        run::open(out, resume, config)?;
    // The demonstrations go in a comment: config.toml stays a TrainConfig that --config
    // and the experiments read as before.
    let record = format!(
        "# demonstrations: {} episodes of {}, content fnv1a-64 {fingerprint}, from: {}\n",
        demos.episodes.len(),
        demos.env.name(),
        demos.source.replace(['\n', '\r'], " ")
    );
    fsio::write_atomic(
        &out.join("config.toml"),
        (record + &toml::to_string(config)?).as_bytes(),
    )?;
    let shape = config.reward_shape(env);
    let (mut it, mut state, elapsed0) = match restored {
        // `run::open` has checked the state against the configuration (`Resumable`).
        Some(c) => {
            if c.state
                .demos_fingerprint
                .as_ref()
                .is_some_and(|f| *f != fingerprint)
            {
                bail!(
                    "{}: the demonstrations changed since the run started (content {}, now {fingerprint}); resume with the same demonstrations or start a new run in another --out",
                    out.display(),
                    c.state.demos_fingerprint.as_deref().unwrap_or_default()
                );
            }
            if c.state.demo_indices != demo_indices {
                bail!(
                    "{}: the run used other demonstrations; resume with the same --demos file",
                    out.display()
                );
            }
            (c.iteration, c.state, c.elapsed_s)
        }
        None => (
            0,
            TrainState {
                policy: PolicyLearner::new(
                    env,
                    PolicyConfig {
                        baseline: config.policy.baseline.for_adversarial(env),
                        ..config.policy
                    },
                    &mut streams.get(Purpose::Init, 0, 0),
                ),
                reward: RewardLearner::new(shape, config.disc_adam, &streams),
                demo_indices: demo_indices.clone(),
                demos_fingerprint: Some(fingerprint.clone()),
                log: Vec::new(),
            },
            0.0,
        ),
    };
    let len = shape.disc.input_len();
    let expert_windows = path_windows(&chosen.to_paths(), env.obs_dim(), config.window);
    let (expert_mean, _) = chosen.return_stats();
    let interrupt = run::interrupt_flag();
    let t0 = Instant::now();
    let pb = run::progress(
        config.iterations,
        &format!("{} iterations", config.algo.name()),
    );
    pb.set_position(it);
    while it < config.iterations {
        let actor = Actor::Policy {
            shape: &state.policy.shape,
            params: &state.policy.params,
            greedy: false,
        };
        let paths = rollout::collect(
            env,
            actor,
            &streams,
            Purpose::Rollout,
            it,
            BatchSize::MinSteps(config.batch_steps),
        );
        rollout::check_finite(&paths, env.n_actions(), 0)
            .map_err(|e| run::diverged(out, it, &e))?;
        let DiscPhase {
            epochs: disc_epochs,
            loss: disc_loss,
            diag,
            policy_shift,
            disc_shift,
        } = discriminator_phase(
            config,
            &mut state.reward,
            &paths,
            &expert_windows,
            len,
            it,
            &streams,
        )?;
        let (rewards, gate_load) = score_paths(&state.reward.shape, &state.reward.params, &paths);
        let flat: Vec<f64> = rewards.iter().flatten().copied().collect();
        if let Some(i) = flat.iter().position(|r| !r.is_finite()) {
            let why = format!("the reward model's output for batch step {i} is not finite");
            return Err(run::diverged(out, it, &why));
        }
        let dist = RewardDist::fit(&flat);
        let returns: Vec<f64> = paths.iter().map(Path::true_return).collect();
        let stats = state.policy.update(&paths, &rewards);
        let (rm, rs, _, _) = eval::stats(&returns);
        state.log.push(TrainLogRow {
            iteration: it,
            steps: flat.len(),
            episodes: paths.len(),
            return_mean: rm,
            return_std: rs,
            reward_mean: dist.mean,
            reward_std: dist.std,
            disc_epochs,
            disc_loss,
            acc_expert: diag.as_ref().and_then(|d| d.accuracy_expert),
            acc_novice: diag.as_ref().and_then(|d| d.accuracy_novice),
            gate_load,
            policy_shift,
            disc_shift,
            kl: stats.kl,
            surrogate_gain: stats.surrogate_gain,
            accepted: stats.accepted,
            entropy: stats.entropy,
            wall_time_s: elapsed0 + t0.elapsed().as_secs_f64(),
        });
        it += 1;
        run::save(
            out,
            &Checkpoint {
                config: config.clone(),
                iteration: it,
                elapsed_s: elapsed0 + t0.elapsed().as_secs_f64(),
                state: state.clone(),
            },
        )?;
        pb.set_position(it);
        pb.set_message(format!("return {rm:.1}"));
        let stop = interrupt.load(std::sync::atomic::Ordering::SeqCst)
            || stop_after.is_some_and(|k| it >= k);
        if stop && it < config.iterations {
            drop(pb);
            write_logs(
                out,
                &state.log,
                &format!("{} on {}", config.algo.name(), env.name()),
                Some(expert_mean),
            )?;
            bail!("interrupted after iteration {it}; continue with --resume");
        }
    }
    pb.finish_and_clear();
    let train_time_s = elapsed0 + t0.elapsed().as_secs_f64();
    write_logs(
        out,
        &state.log,
        &format!("{} on {}", config.algo.name(), env.name()),
        Some(expert_mean),
    )?;
    let spec = model::ModelSpec {
        env,
        policy: Some(model::PolicySpec {
            shape: state.policy.shape,
            weights: state.policy.params.clone(),
        }),
        reward: Some(model::RewardSpec {
            shape: state.reward.shape,
            weights: state.reward.params.clone(),
        }),
        meta: model::meta(config.algo.name(), config.seed, config.iterations),
    };
    model::save(&out.join("model.gairl"), &spec)?;
    let eval = eval::evaluate(
        env,
        &state.policy.shape,
        &state.policy.params,
        config.eval_episodes,
        config.seed,
        false,
    )
    .with_context(|| format!("{}/model.gairl", out.display()))?;
    let summary = TrainSummary {
        eval,
        train_time_s,
        demo_indices,
    };
    fsio::write_json(&out.join("summary.json"), &summary)?;
    Ok(summary)
}

/// What the discriminator updates of one iteration did.
struct DiscPhase {
    /// Epochs run (0 when the schedule asked for none).
    epochs: usize,
    /// Their mean loss.
    loss: Option<f64>,
    /// Diagnostics after the update.
    diag: Option<Diagnostics>,
    /// Reward shift the policy caused since its phase began (adaptive schedule).
    policy_shift: f64,
    /// Reward shift the updates caused.
    disc_shift: f64,
}

/// Runs the discriminator updates the schedule asks for at iteration `it` on the batch
/// `paths`.
fn discriminator_phase(
    config: &TrainConfig,
    reward: &mut RewardLearner,
    paths: &[Path],
    expert_windows: &[f32],
    len: usize,
    it: u64,
    streams: &Streams,
) -> Result<DiscPhase> {
    let env = EnvId::parse(&config.env).context("environment")?;
    let build = || {
        let noise = rollout::collect(
            env,
            Actor::Uniform,
            streams,
            Purpose::Noise,
            it,
            BatchSize::Episodes(config.noise_paths),
        );
        let mut novice = path_windows(paths, env.obs_dim(), config.window);
        novice.extend(path_windows(&noise, env.obs_dim(), config.window));
        DiscData::new(
            expert_windows,
            &novice,
            len,
            config.class_weighting,
            config.oversample,
        )
    };
    let rewards_now = |r: &RewardLearner| {
        let (rw, _) = score_paths(&r.shape, &r.params, paths);
        RewardDist::fit(&rw.into_iter().flatten().collect::<Vec<_>>())
    };
    let mut epochs = 0;
    let mut loss_sum = 0.0;
    let mut diag = None;
    let mut policy_shift = 0.0;
    let mut disc_shift = 0.0;
    match config.schedule {
        Schedule::Fixed { epochs: k, every } => {
            if it.is_multiple_of(every) {
                let data = build();
                let before = rewards_now(reward);
                for _ in 0..k {
                    loss_sum += reward
                        .epoch(&data, &config.loss, config.minibatch, streams)?
                        .loss;
                    epochs += 1;
                }
                disc_shift = before.kl(&rewards_now(reward));
                diag = Some(reward.diagnose(&data, &config.loss)?);
            }
        }
        Schedule::Adaptive {
            xi_policy,
            xi_disc,
            initial_policy_kl,
            initial_disc_kl,
            max_disc_epochs,
            max_policy_iters,
        } => {
            let now = rewards_now(reward);
            let st = &mut reward.adaptive;
            let switch = match st.phase_start {
                None => true,
                Some(start) => {
                    policy_shift = start.kl(&now);
                    let budget = st
                        .last_disc_shift
                        .map_or(initial_policy_kl, |s| xi_policy * s);
                    policy_shift > budget || st.policy_iters >= max_policy_iters
                }
            };
            if switch {
                if st.phase_start.is_some() {
                    st.last_policy_shift = Some(policy_shift);
                }
                let budget = st
                    .last_policy_shift
                    .map_or(initial_disc_kl, |s| xi_disc * s);
                let data = build();
                while epochs < max_disc_epochs {
                    loss_sum += reward
                        .epoch(&data, &config.loss, config.minibatch, streams)?
                        .loss;
                    epochs += 1;
                    disc_shift = now.kl(&rewards_now(reward));
                    if disc_shift > budget {
                        break;
                    }
                }
                diag = Some(reward.diagnose(&data, &config.loss)?);
                let start = rewards_now(reward);
                let st = &mut reward.adaptive;
                st.last_disc_shift = Some(disc_shift.max(1e-9));
                st.phase_start = Some(start);
                st.policy_iters = 0;
            }
            reward.adaptive.policy_iters += 1;
        }
    }
    let loss = (epochs > 0).then(|| loss_sum / epochs as f64);
    Ok(DiscPhase {
        epochs,
        loss,
        diag,
        policy_shift,
        disc_shift,
    })
}
