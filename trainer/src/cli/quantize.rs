//! `gairl quantize`: its flags, the checks of its files, and what it prints.

use crate::data::demos::Demos;
use crate::formats::fsio;
use crate::formats::model;
use crate::formats::outputs::Files;
use crate::limits;
use crate::quantize::{self, Report, Settings};
use anyhow::{Context, Result, bail};
use clap::Args;
use gairl_runtime::int8;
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

/// Runs `gairl quantize`.
pub fn quantize(a: QuantizeArgs) -> Result<()> {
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
    let demos = Demos::load(&a.demos)?;
    if demos.env != spec.env {
        bail!(
            "{}: demonstrations of {}, the model is for {}",
            a.demos.display(),
            demos.env.name(),
            spec.env.name()
        );
    }
    let settings = Settings {
        model: a.model.display().to_string(),
        episodes: a.episodes,
        seed: a.seed,
        calibration_episodes: a.calibration_episodes,
    };
    let (bytes, report) = quantize::quantize(&spec, &demos, &settings)
        .with_context(|| a.model.display().to_string())?;
    let golden = match &a.golden {
        Some(_) => {
            let q = int8::load(&bytes).map_err(|e| anyhow::anyhow!("int8 model refused: {e}"))?;
            Some(quantize::golden(&q, crate::fixtures::GOLDEN_EPISODES, 11)?)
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

/// Prints what the report says: sizes, returns, reward agreement.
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
