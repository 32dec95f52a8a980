//! `gairl quantize`: an int8 model (format version 2) from a float one, calibrated on
//! demonstration states and the float policy's own states, and what quantisation costs.
//!
//! The int8 file is loaded back with `gairl_runtime::int8::load` and evaluated with the
//! core's int8 kernels, the code firmware runs, so every number reported is the
//! deployed model's.

mod affine;
mod calibrate;
mod compare;
mod golden;
mod tensors;

pub use compare::{episode, float_actor, pearson};
pub use golden::golden;

use crate::data::demos::Demos;
use crate::data::eval;
use crate::formats::fsio;
use crate::formats::model::{self, ModelSpec};
use crate::formats::outputs::Files;
use crate::limits;
use crate::rng::{Purpose, Streams};
use anyhow::{Context, Result, bail};
use clap::Args;
use compare::RewardAgreement;
use gairl_runtime::int8::wire::{QMeta, QPayload};
use gairl_runtime::int8::{self, PaperQPolicyRunner};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// `gairl quantize`.
#[derive(Args, Debug)]
pub struct QuantizeArgs {
    /// The float model (policy, reward model or both).
    #[arg(long)]
    pub model: PathBuf,
    /// Demonstrations whose states calibrate the activation ranges (.json or .npz).
    #[arg(long)]
    pub demos: PathBuf,
    /// The int8 model to write; the report goes next to it with the extension `.json`.
    #[arg(long)]
    pub out: PathBuf,
    /// Evaluation episodes for the float and int8 policies (the same episodes).
    #[arg(long, default_value_t = 100)]
    pub episodes: usize,
    /// Seed of the evaluation episodes (`gairl eval --seed`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Float-policy episodes whose states join the calibration.
    #[arg(long, default_value_t = 10)]
    pub calibration_episodes: usize,
    /// Also write a `.golden` file of the int8 model (3 episodes, seed 11, as the float
    /// fixtures) for the runtime's and the firmware's bit-exact replay.
    #[arg(long)]
    pub golden: Option<PathBuf>,
}

/// True returns of the same greedy episodes.
#[derive(Debug, Clone, Serialize)]
pub struct Returns {
    /// Float policy's mean return.
    pub float_mean: f64,
    /// int8 policy's mean return.
    pub int8_mean: f64,
    /// Smallest int8 return.
    pub int8_min: f64,
    /// Episodes whose int8 return differs from the float one.
    pub episodes_differing: usize,
}

/// What `gairl quantize` writes next to the model.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The float model.
    pub model: String,
    /// Environment.
    pub env: String,
    /// Evaluation episodes and their seed.
    pub episodes: usize,
    /// Seed.
    pub seed: u64,
    /// Bytes of float weights (4 per parameter) in the float file.
    pub float_weight_bytes: u64,
    /// Bytes of int8 tensors (weights, biases, scales, tables) in the int8 file.
    pub int8_tensor_bytes: u64,
    /// Size of the int8 file.
    pub int8_file_bytes: u64,
    /// Greedy returns, float and int8 (absent without a policy).
    pub policy: Option<Returns>,
    /// Rewards on demonstration states (absent without a reward model).
    pub reward_demo_states: Option<RewardAgreement>,
    /// Rewards on the float policy's evaluation states.
    pub reward_policy_states: Option<RewardAgreement>,
}

/// Runs `gairl quantize`.
pub fn run(a: QuantizeArgs) -> Result<()> {
    let report_path = a.out.with_extension("json");
    let files = Files::new()
        .input("--model", &a.model)
        .input("--demos", &a.demos)
        .output("--out", &a.out)
        .output("--out (report)", &report_path);
    let files = match &a.golden {
        Some(g) => files.output("--golden", g),
        None => files,
    };
    files.check()?;
    if a.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    limits::check_count("--episodes", a.episodes, limits::MAX_EVAL_EPISODES)?;
    limits::check_count(
        "--calibration-episodes",
        a.calibration_episodes,
        limits::MAX_EVAL_EPISODES,
    )?;
    let spec = model::load(&a.model)?;
    let env = model::registered_env(&spec, &a.model)?;
    if gairl_runtime::schema::env_tag(env) >= gairl_runtime::schema::V1_ENV_TAGS {
        bail!(
            "{}: the int8 format (version 2) holds cartpole-v0, cartpole-v1 and mountaincar-v0 \
             models only, not {}",
            a.model.display(),
            env.name()
        );
    }
    let demos = Demos::load(&a.demos)?;
    if demos.env != env {
        bail!(
            "{}: demonstrations of {}, the model is for {}",
            a.demos.display(),
            demos.env.name(),
            env.name()
        );
    }
    let (bytes, report) =
        quantize(&spec, &demos, &a).with_context(|| a.model.display().to_string())?;
    let golden = match &a.golden {
        Some(_) => {
            let q = int8::load(&bytes).map_err(|e| anyhow::anyhow!("int8 model refused: {e}"))?;
            Some(golden::golden(&q, crate::fixtures::GOLDEN_EPISODES, 11)?)
        }
        None => None,
    };
    fsio::write_atomic(&a.out, &bytes)?;
    if let (Some(path), Some(g)) = (&a.golden, &golden) {
        fsio::write_atomic(path, g)?;
    }
    fsio::write_json(&report_path, &report)?;
    print(&report, &a.out);
    Ok(())
}

fn print(r: &Report, out: &Path) {
    println!(
        "wrote {} ({} bytes; int8 tensors {} bytes, float weights {} bytes: {:.2}x smaller)",
        out.display(),
        r.int8_file_bytes,
        r.int8_tensor_bytes,
        r.float_weight_bytes,
        r.float_weight_bytes as f64 / r.int8_tensor_bytes.max(1) as f64
    );
    if let Some(p) = &r.policy {
        println!(
            "policy: greedy return over {} episodes (seed {}): float {:.2}, int8 {:.2} (min {}); {} episodes differ",
            r.episodes, r.seed, p.float_mean, p.int8_mean, p.int8_min, p.episodes_differing
        );
    }
    for (what, a) in [
        ("demonstration", &r.reward_demo_states),
        ("policy", &r.reward_policy_states),
    ] {
        if let Some(a) = a {
            println!(
                "reward on {what} states ({} windows): Pearson {:.5}, max abs error {:.5} (float reward in [{:.4}, {:.4}])",
                a.windows, a.pearson, a.max_abs_error, a.float_range[0], a.float_range[1]
            );
        }
    }
}

/// The int8 file and its report.
pub fn quantize(spec: &ModelSpec, demos: &Demos, a: &QuantizeArgs) -> Result<(Vec<u8>, Report)> {
    let env = model::registered_env(spec, &a.model)?;
    let streams = Streams::new(a.seed);
    // Calibration: demonstration states, then the float policy's own.
    let mut states: Vec<f32> = demos
        .episodes
        .iter()
        .flat_map(|e| e.obs.iter().copied())
        .collect();
    let mut paths: Vec<Vec<f32>> = demos.episodes.iter().map(|e| e.obs.clone()).collect();
    if let Some(p) = &spec.policy {
        for k in 0..a.calibration_episodes {
            let mut rng = streams.get(Purpose::Other, 16, k as u64);
            let (_, obs) = episode(env, &mut rng, &mut float_actor(&p.shape, &p.weights))?;
            states.extend_from_slice(&obs);
            paths.push(obs);
        }
    }
    let qp = spec
        .policy
        .as_ref()
        .map(|p| tensors::policy(&p.shape, &p.weights, &states))
        .transpose()?;
    let windows = reward_windows(spec, &paths)?;
    let qr = spec
        .reward
        .as_ref()
        .map(|r| tensors::reward(&r.shape, &r.weights, &windows))
        .transpose()?;
    let payload = QPayload {
        env: gairl_runtime::schema::env_tag(env),
        obs_dim: env.obs_dim() as u32,
        n_actions: env.n_actions() as u32,
        meta: QMeta {
            algorithm: &spec.meta.algorithm,
            trainer_version: model::TRAINER_VERSION,
            seed: spec.meta.seed,
            iterations: spec.meta.iterations,
        },
        policy: qp.as_ref().map(tensors::Policy::wire),
        reward: qr.as_ref().map(tensors::Reward::wire),
    };
    let bytes = int8::encode(&payload).map_err(|e| anyhow::anyhow!("cannot encode: {e}"))?;
    let q = int8::load(&bytes).map_err(|e| anyhow::anyhow!("int8 model refused: {e}"))?;
    report(spec, demos, a, &q, &payload, bytes.len()).map(|r| (bytes.clone(), r))
}

/// Every window of every calibration path, back to back.
fn reward_windows(spec: &ModelSpec, paths: &[Vec<f32>]) -> Result<Vec<f32>> {
    let Some(r) = &spec.reward else {
        return Ok(Vec::new());
    };
    let d = r.shape.disc;
    let mut out = Vec::new();
    let mut win = vec![0.0f32; d.input_len()];
    for obs in paths {
        for t in 0..obs.len() / d.obs_dim {
            gairl_core::window::path_window(obs, d.obs_dim, d.window, t, &mut win)?;
            out.extend_from_slice(&win);
        }
    }
    Ok(out)
}

fn tensor_bytes(p: &QPayload<'_>) -> u64 {
    let mut n = 0;
    if let Some(w) = &p.policy {
        n += (w.input.inv_scale.0.len() + w.input.zp.0.len()) as u64;
        n += w.layers.iter().map(hidden_bytes).sum::<u64>();
        n += (w.out.in_zp.0.len()
            + w.out.weights.0.len()
            + w.out.bias.0.len()
            + w.out.scale.0.len()) as u64;
    }
    if let Some(w) = &p.reward {
        n += (w.input.inv_scale.0.len() + w.input.zp.0.len()) as u64;
        n += w.layers.iter().map(hidden_bytes).sum::<u64>();
        n += (w.out.in_zp.0.len()
            + w.out.weights.0.len()
            + w.out.bias.0.len()
            + w.out.scale.0.len()) as u64;
    }
    n
}

fn hidden_bytes(h: &gairl_runtime::int8::wire::QHiddenWire<'_>) -> u64 {
    [h.in_zp, h.weights, h.bias, h.mult, h.shift, h.zp, h.table]
        .iter()
        .map(|t| t.0.len() as u64)
        .sum()
}

fn report(
    spec: &ModelSpec,
    demos: &Demos,
    a: &QuantizeArgs,
    q: &int8::QModel<'_>,
    payload: &QPayload<'_>,
    file_len: usize,
) -> Result<Report> {
    let env = model::registered_env(spec, &a.model)?;
    let streams = Streams::new(a.seed);
    let mut policy = None;
    let mut policy_paths = Vec::new();
    if let (Some(p), Some(qp)) = (&spec.policy, q.policy) {
        let mut runner = PaperQPolicyRunner::new(qp)?;
        let (mut fr, mut qr) = (Vec::new(), Vec::new());
        for k in 0..a.episodes {
            let (f, obs) = episode(
                env,
                &mut streams.get(Purpose::Eval, 0, k as u64),
                &mut float_actor(&p.shape, &p.weights),
            )?;
            let mut act = |o: &[f32]| Ok(runner.act(o)?);
            let (g, _) = episode(env, &mut streams.get(Purpose::Eval, 0, k as u64), &mut act)?;
            fr.push(f);
            qr.push(g);
            policy_paths.push(obs);
        }
        policy = Some(Returns {
            float_mean: eval::stats(&fr).0,
            int8_mean: eval::stats(&qr).0,
            int8_min: eval::stats(&qr).2,
            episodes_differing: fr.iter().zip(&qr).filter(|(x, y)| x != y).count(),
        });
    }
    let (mut rd, mut rp) = (None, None);
    if let (Some(r), Some(qr)) = (&spec.reward, q.reward) {
        let demo_paths: Vec<Vec<f32>> = demos.episodes.iter().map(|e| e.obs.clone()).collect();
        rd = Some(compare::rewards(&r.shape, &r.weights, qr, &demo_paths)?);
        if !policy_paths.is_empty() {
            rp = Some(compare::rewards(&r.shape, &r.weights, qr, &policy_paths)?);
        }
    }
    let float_weight_bytes = 4
        * (spec.policy.as_ref().map_or(0, |p| p.weights.len())
            + spec.reward.as_ref().map_or(0, |r| r.weights.len())) as u64;
    Ok(Report {
        model: a.model.display().to_string(),
        env: env.name().into(),
        episodes: a.episodes,
        seed: a.seed,
        float_weight_bytes,
        int8_tensor_bytes: tensor_bytes(payload),
        int8_file_bytes: file_len as u64,
        policy,
        reward_demo_states: rd,
        reward_policy_states: rp,
    })
}
