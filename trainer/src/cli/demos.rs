//! `gairl demos`: record demonstrations from a policy, or convert them between .json and .npz.

use crate::data::demos::{self, Demos};
use crate::env::EnvSetting;
use crate::formats::model;
use crate::formats::outputs::Files;
use crate::limits;
use anyhow::{Context, Result, bail};
use clap::Args;
use std::path::PathBuf;

/// `gairl demos`.
#[derive(Args, Debug)]
pub struct DemosArgs {
    /// Policy model to record (mutually exclusive with --from).
    #[arg(long, conflicts_with = "from")]
    pub model: Option<PathBuf>,
    /// Convert an existing demonstrations file (.json or .npz) instead of recording.
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Environment (defaults to the model's).
    #[arg(long)]
    pub env: Option<EnvSetting>,
    /// Episodes to record (at most 10000: they are held in memory and written as one file).
    #[arg(long, default_value_t = 100)]
    pub episodes: usize,
    /// Seed of the recording streams.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Record the most likely actions (a Gaussian policy's mean) instead of sampling (the
    /// paper sampled).
    #[arg(long)]
    pub greedy: bool,
    /// Output file: .json (gairl's format) or .npz (NumPy).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `gairl demos`.
pub fn demos(a: DemosArgs) -> Result<()> {
    let env = a.env.as_ref().map(EnvSetting::id);
    let mut files = Files::new().output("--out", &a.out);
    for (flag, p) in [("--model", &a.model), ("--from", &a.from)] {
        if let Some(p) = p {
            files = files.input(flag, p);
        }
    }
    files.check()?;
    let d = match (&a.model, &a.from) {
        (Some(m), None) => {
            if a.episodes == 0 {
                bail!("--episodes must be at least 1");
            }
            limits::check_count("--episodes", a.episodes, limits::MAX_DEMO_EPISODES)?;
            let source = format!("gairl demos --model {} --seed {}", m.display(), a.seed);
            if let Some((env, (o, r))) = model::load_options_policy(m, env)? {
                let reward = (&r.shape, &r.weights[..]);
                let episodes = (a.episodes, a.seed, a.greedy);
                demos::record_options(env, &o.shape, &o.weights, reward, episodes, source)
                    .with_context(|| m.display().to_string())?
            } else {
                let (env, p) = model::load_any_policy(m, env)?;
                match p {
                    model::AnyPolicy::Categorical(p) => demos::record(
                        env, &p.shape, &p.weights, a.episodes, a.seed, a.greedy, source,
                    ),
                    // --greedy records the mean action.
                    model::AnyPolicy::Gaussian(g) => demos::record_gaussian(
                        env, &g.shape, &g.weights, a.episodes, a.seed, a.greedy, source,
                    ),
                }
                .with_context(|| m.display().to_string())?
            }
        }
        (None, Some(f)) => Demos::load(f)?,
        _ => bail!("give either --model (record) or --from (convert)"),
    };
    if a.out.extension().is_some_and(|e| e == "npz") {
        d.save_npz(&a.out)?;
    } else {
        d.save(&a.out)?;
    }
    let (m, s) = d.return_stats();
    println!(
        "{} episodes ({} steps) of {}, return {m:.2} +/- {s:.2}; wrote {}",
        d.episodes.len(),
        d.steps(),
        d.env.name(),
        a.out.display()
    );
    Ok(())
}
