//! The trainer as a library: everything `gairl expert`, `demos`, `bc`, `train` and `eval`
//! do, on any [`EnvSource`], a registered environment or a user's own
//! [`Task`](gairl_core::env::Task) in a [`TimeLimit`](gairl_core::env::TimeLimit).
//!
//! A run function writes the same files into its `out` folder as the command does
//! (`config.toml`, logs, curves, `summary.json` and the model file, which records the
//! environment: a user environment's name and sizes, format version 3). On bad input
//! (an invalid setting, demonstrations or a model of another environment, a user
//! environment that reports a NaN, an observation of another size, or an episode that
//! does not end within its time limit) it returns one clear error, and whatever it had
//! written into `out` is removed again: the folder is as it was. Runs on a user
//! environment start fresh (resuming one is a registered-environment feature of the CLI).
//!
//! The whole pipeline on a task written here, with tiny iteration counts:
//!
//! ```
//! use gairl_core::env::{Action, EnvError, Space, Step, Task, TimeLimit};
//! use gairl_trainer::api::{self, EnvSource, ExpertConfig, TrainConfig, UserEnv};
//!
//! /// Pays 1 per step for action 1 and 0 for action 0, for 20 steps; the observation is
//! /// the time left.
//! #[derive(Default)]
//! struct Coin {
//!     left: f64,
//! }
//! impl Task for Coin {
//!     fn obs_dim(&self) -> usize { 1 }
//!     fn action_space(&self) -> Space<'_> { Space::Discrete(2) }
//!     fn reset_with(&mut self, _: &mut dyn FnMut() -> f64) { self.left = 1.0 }
//!     fn step(&mut self, a: Action<'_>) -> Result<Step, EnvError> {
//!         self.left -= 0.05;
//!         let reward = if a == Action::Discrete(1) { 1.0 } else { 0.0 };
//!         Ok(Step { reward, terminated: false, truncated: false })
//!     }
//!     fn observe(&self, obs: &mut [f32]) { obs[0] = self.left as f32 }
//! }
//!
//! let env = EnvSource::user(UserEnv {
//!     name: "coin-v0",
//!     make: || Box::new(TimeLimit::new(Coin::default(), 20)),
//!     step_reward_bound: 1.0,
//!     reward_threshold: Some(20.0),
//! })?;
//! let dir = std::env::temp_dir().join(format!("gairl-api-doc-{}", std::process::id()));
//! let expert = ExpertConfig { iterations: 3, batch_steps: 200, eval_episodes: 5, ..ExpertConfig::default() };
//! let e = api::train_expert(&dir.join("expert"), env, &expert)?;
//! println!("expert: {}", e.eval);
//! let demos = api::record_demos(&dir.join("expert/policy.gairl"), env, 5, 0)?;
//! demos.save(&dir.join("demos.json"))?;
//! let demos = api::load_demos(&dir.join("demos.json"), env)?;
//! let gairl = TrainConfig {
//!     iterations: 2, batch_steps: 200, n_demos: 5, eval_episodes: 5, ..TrainConfig::default()
//! };
//! let g = api::train_adversarial(&dir.join("gairl"), env, &gairl, &demos)?;
//! let eval = api::evaluate(&dir.join("gairl/model.gairl"), env, 10, 0, false)?;
//! assert_eq!(eval.returns.len(), 10);
//! assert_eq!(g.eval.env, "coin-v0");
//! // The model records its environment; another one's is refused by name.
//! let cartpole = EnvSource::from(gairl_core::env::EnvId::CartPoleV0);
//! let err = api::evaluate(&dir.join("gairl/model.gairl"), cartpole, 1, 0, false).unwrap_err();
//! assert!(err.to_string().contains("the model is for coin-v0"), "{err}");
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), anyhow::Error>(())
//! ```

pub use crate::adversarial::frozen::{RewardTrainConfig, RewardTrainSummary};
pub use crate::adversarial::{Algo, TrainConfig, TrainSummary};
pub use crate::bc::{BcConfig, BcResult};
pub use crate::data::demos::Demos;
pub use crate::data::eval::EvalResult;
pub use crate::env_source::{EnvFactory, EnvSource, SharedUserEnv, UserEnv};
pub use crate::rl::expert::{ExpertConfig, ExpertSummary};

use crate::data::{demos, eval};
use crate::formats::{fsio, model};
use crate::{adversarial, bc, limits, rl, run};
use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Trains a TRPO expert on `env`'s true reward into `out` (as `gairl expert`; the
/// config's `env` setting is replaced by `env`): `out/policy.gairl` and its evaluation.
pub fn train_expert(out: &Path, env: EnvSource, config: &ExpertConfig) -> Result<ExpertSummary> {
    fresh_run(out, || rl::expert::run_in(out, env, config, false, None))
}

/// Records `episodes` demonstrations of the policy in `model` (which must be one of
/// `env`'s) acting in `env` with sampled actions, as the paper did, from the evaluation
/// streams of `seed`. On a continuous task the model holds a Gaussian policy and the
/// demonstrations its sampled actions as drawn, before the environment clips them (as
/// `gairl demos`).
pub fn record_demos(model: &Path, env: EnvSource, episodes: usize, seed: u64) -> Result<Demos> {
    if episodes == 0 {
        bail!("episodes must be at least 1");
    }
    limits::check_count("episodes", episodes, limits::MAX_DEMO_EPISODES)?;
    let source = format!("record_demos({}, seed {seed})", model.display());
    // Continuous actions: a registered task and a Gaussian policy (format version 4).
    if let Some(id) = env.id().filter(|id| id.is_continuous()) {
        let model::AnyPolicy::Gaussian(g) = model::load_any_policy(model, Some(id))?.1 else {
            bail!("{}: a discrete policy cannot act in {env}", model.display());
        };
        return demos::record_gaussian(id, &g.shape, &g.weights, episodes, seed, false, source)
            .with_context(|| model.display().to_string());
    }
    let p = model::load_policy_for(model, env)?;
    demos::record(env, &p.shape, &p.weights, episodes, seed, false, source)
        .with_context(|| model.display().to_string())
}

/// Reads demonstrations of `env` (a user environment's as `.json`), refusing those of any
/// other environment.
pub fn load_demos(path: &Path, env: EnvSource) -> Result<Demos> {
    Demos::load_for(path, env)
}

/// Trains GAIRL, MixGan or OptionGan (`config.algo`) from the states of `demos` into
/// `out` (as `gairl train`; the config's `env` setting is replaced by `env`):
/// `out/model.gairl` (policy and reward) and its evaluation on the true reward.
pub fn train_adversarial(
    out: &Path,
    env: EnvSource,
    config: &TrainConfig,
    demos: &Demos,
) -> Result<TrainSummary> {
    check_demos_env(demos, env)?;
    fresh_run(out, || {
        adversarial::run_in(out, env, config, demos, false, None)
    })
}

/// What [`train_bc`] writes into `summary.json` (besides the policy).
#[derive(Debug, Clone, Serialize)]
pub struct BcSummary {
    /// Greedy evaluation on the true reward.
    pub eval: EvalResult,
    /// Fraction of demonstrated steps whose action is the policy's most likely one.
    pub train_accuracy: f64,
    /// `(step, mean minibatch loss)` every 100 steps.
    pub curve: Vec<(usize, f64)>,
}

/// Behavioural cloning from the actions of `demos` (of `env`) into `out`:
/// `out/policy.gairl`, evaluated greedily over `eval_episodes` episodes, as `gairl bc`
/// does, and `out/summary.json`.
pub fn train_bc(
    out: &Path,
    env: EnvSource,
    config: &BcConfig,
    demos: &Demos,
    eval_episodes: usize,
) -> Result<BcSummary> {
    check_demos_env(demos, env)?;
    let files = bc_files(out, eval_episodes)?;
    let r = bc::train(demos, config)?;
    let episodes = eval_episodes.max(1);
    let ev = eval::evaluate(env, &r.shape, &r.params, episodes, config.seed, true)?;
    let summary = BcSummary {
        eval: ev,
        train_accuracy: r.train_accuracy,
        curve: r.curve,
    };
    write_bc(out, &files, config, &summary, |path, meta| {
        model::save_policy(path, env, r.shape, &r.params, meta)
    })?;
    Ok(summary)
}

/// What [`train_bc_gaussian`] writes into `summary.json` (besides the policy).
#[derive(Debug, Clone, Serialize)]
pub struct BcGaussianSummary {
    /// Evaluation with the mean action on the true reward.
    pub eval: EvalResult,
    /// Mean squared distance between the policy's mean action and the demonstrated one.
    pub train_mse: f64,
    /// `(step, mean minibatch negative log-likelihood)` every 100 steps.
    pub curve: Vec<(usize, f64)>,
}

/// Behavioural cloning from the continuous actions of `demos` (of `env`, a registered
/// continuous task) into `out`, as `gairl bc` does for them: a diagonal Gaussian policy
/// by its negative log-likelihood, `out/policy.gairl` (format version 4), evaluated with
/// its mean action over `eval_episodes` episodes, and `out/summary.json`.
pub fn train_bc_gaussian(
    out: &Path,
    env: EnvSource,
    config: &BcConfig,
    demos: &Demos,
    eval_episodes: usize,
) -> Result<BcGaussianSummary> {
    check_demos_env(demos, env)?;
    let Some(id) = env.id().filter(|id| id.is_continuous()) else {
        bail!("{env}: discrete actions; train_bc clones them");
    };
    let files = bc_files(out, eval_episodes)?;
    let r = bc::train_gaussian(demos, config)?;
    let episodes = eval_episodes.max(1);
    let ev = eval::evaluate_gaussian(env, &r.shape, &r.params, episodes, config.seed, true)?;
    let summary = BcGaussianSummary {
        eval: ev,
        train_mse: r.train_mse,
        curve: r.curve,
    };
    write_bc(out, &files, config, &summary, |path, meta| {
        model::save_gaussian(path, id, r.shape, &r.params, meta)
    })?;
    Ok(summary)
}

/// The two files a BC run writes into `out` (policy, summary), after checking
/// `eval_episodes`; refused if either exists already.
fn bc_files(out: &Path, eval_episodes: usize) -> Result<[PathBuf; 2]> {
    limits::check_count("eval_episodes", eval_episodes, limits::MAX_EVAL_EPISODES)?;
    let files = [out.join("policy.gairl"), out.join(run::SUMMARY)];
    if let Some(f) = files.iter().find(|f| f.exists()) {
        bail!("{} exists; choose another out folder", f.display());
    }
    Ok(files)
}

/// Writes a BC run under the run lock, leaving `out` as it was on failure: the policy by
/// `save(path, metadata)`, then `summary`.
fn write_bc(
    out: &Path,
    files: &[PathBuf; 2],
    config: &BcConfig,
    summary: &impl Serialize,
    save: impl FnOnce(&Path, model::MetaSpec) -> Result<()>,
) -> Result<()> {
    fresh_run(out, || {
        let _lock = run::lock(out)?;
        save(
            &files[0],
            model::meta("bc", config.seed, config.steps as u64),
        )?;
        fsio::write_json(&files[1], summary)
    })
}

/// Evaluates the policy in `model` (which must be one of `env`'s) on `env`'s true reward
/// over `episodes` episodes from the evaluation streams of `seed`.
pub fn evaluate(
    model: &Path,
    env: EnvSource,
    episodes: usize,
    seed: u64,
    greedy: bool,
) -> Result<EvalResult> {
    check_episodes(episodes)?;
    let p = model::load_policy_for(model, env)?;
    eval::evaluate(env, &p.shape, &p.weights, episodes, seed, greedy)
        .with_context(|| model.display().to_string())
}

/// Trains a fresh TRPO policy on the reward of `reward_model` (a GAIRL, MixGan or
/// OptionGan model file), frozen, in `env` (the task the reward was learned on or a
/// variant of it, see [`crate::variants`]), into `out` (as `gairl train-on-reward`; the
/// config's `env` and `variant` are replaced by `env`): `out/model.gairl` (the policy and
/// the frozen reward, recording `env`), the logs with the true return of every batch, and
/// its evaluation on `env`'s true reward.
pub fn train_on_reward(
    out: &Path,
    env: EnvSource,
    config: &RewardTrainConfig,
    reward_model: &Path,
) -> Result<RewardTrainSummary> {
    config.validate_for(env)?;
    let reward = adversarial::frozen::load_reward(reward_model, env)?;
    fresh_run(out, || {
        adversarial::frozen::run_in(out, env, config, &reward, false)
    })
}

/// Evaluates the policy in `model` (plain, or policy options whose heads the model's reward
/// gate picks) unchanged in `env`, which may be another variant of the task it was trained
/// on (or that task itself): the transfer test, asked for by name so that it is never an
/// accident; a model of another task is refused.
pub fn evaluate_transfer(
    model: &Path,
    env: EnvSource,
    episodes: usize,
    seed: u64,
    greedy: bool,
) -> Result<EvalResult> {
    check_episodes(episodes)?;
    crate::variants::load_transfer(model, env)?
        .evaluate(env, episodes, seed, greedy)
        .with_context(|| model.display().to_string())
}

/// An evaluation's episode count, checked before any file is read.
fn check_episodes(episodes: usize) -> Result<()> {
    if episodes == 0 {
        bail!("episodes must be at least 1");
    }
    limits::check_count("episodes", episodes, limits::MAX_EVAL_EPISODES)
}

/// Refuses demonstrations of another environment (a user environment's must name it).
fn check_demos_env(demos: &Demos, env: EnvSource) -> Result<()> {
    if demos.env != env {
        bail!("demonstrations of {}, not of {env}", demos.env);
    }
    Ok(())
}

/// Runs `f`, which writes into `out`; if it fails, removes what it added, so that `out`
/// is as it was (absent, or holding only what it held before).
fn fresh_run<T>(out: &Path, f: impl FnOnce() -> Result<T>) -> Result<T> {
    let existed = out.exists();
    let before = entries(out);
    let result = f();
    if result.is_err() {
        if existed {
            for added in entries(out).difference(&before) {
                let _ = std::fs::remove_file(added);
            }
        } else {
            let _ = std::fs::remove_dir_all(out);
        }
    }
    result
}

/// The files in `dir` (none if it does not exist).
fn entries(dir: &Path) -> BTreeSet<PathBuf> {
    std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default()
}
