//! Wall time for an adversarial run to reach the expert's level:
//! `cargo bench -p gairl-trainer --bench time_to_solve`.
//!
//! * CartPole-v0, 10 demonstrations, 4000-step batches (the paper's setting): seconds of
//!   training until the batch mean true return first reaches 200, for GAIRL, MixGan and
//!   OptionGan.
//! * CartPole-v1, 20 demonstrations, GAIRL: seconds until the batch mean first reaches 475,
//!   the setting `imitation`'s GAIL needed about 130 s for on this kind of machine.
//!
//! The clock is the run's own `wall_time_s` log column: everything a user waits for
//! (rollouts, discriminator and TRPO updates, checkpoints and logs),
//! not the expert's training or the recording of demonstrations. The CartPole-v0
//! demonstrations come from the committed fixture expert; the CartPole-v1 expert is trained
//! once (about a minute) and kept in `target/`. Seeds: `GAIRL_BENCH_SEEDS` (default 3).
//! Results are printed and written to `target/time_to_solve.csv`.

use anyhow::{Context, Result};
use gairl_core::env::EnvId;
use gairl_trainer::adversarial::{self, Algo, TrainConfig};
use gairl_trainer::data::demos::{self, Demos};
use gairl_trainer::formats::model;
use gairl_trainer::rl::expert::{self, ExpertConfig};
use std::path::{Path, PathBuf};

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target"))
}

fn record(env: EnvId, policy: &Path, n: usize) -> Result<Demos> {
    let (_, p) = model::load_policy(policy, Some(env))?;
    demos::record(
        env,
        &p.shape,
        &p.weights,
        n,
        1000,
        false,
        format!("{} (sampled actions)", policy.display()),
    )
}

fn v1_expert(dir: &Path) -> Result<PathBuf> {
    let policy = dir.join("policy.gairl");
    if !dir.join("summary.json").exists() {
        eprintln!(
            "training the CartPole-v1 expert once into {}",
            dir.display()
        );
        let c = ExpertConfig {
            env: gairl_core::env::EnvId::CartPoleV1.into(),
            iterations: 100,
            ..ExpertConfig::default()
        };
        expert::run(dir, &c, false)?;
    }
    Ok(policy)
}

/// Seconds until the batch mean first reaches `level`, and the final batch mean.
fn time_to(dir: &Path, c: &TrainConfig, demos: &Demos, level: f64) -> Result<(Option<f64>, f64)> {
    let _ = std::fs::remove_dir_all(dir);
    adversarial::run(dir, c, demos, false)?;
    let text = std::fs::read_to_string(dir.join("log.jsonl"))?;
    let rows: Vec<adversarial::TrainLogRow> = text
        .lines()
        .map(serde_json::from_str)
        .collect::<Result<_, _>>()
        .context("log.jsonl")?;
    let first = rows
        .iter()
        .find(|r| r.return_mean >= level)
        .map(|r| r.wall_time_s);
    Ok((first, rows.last().map_or(f64::NAN, |r| r.return_mean)))
}

fn main() -> Result<()> {
    // `cargo bench` passes `--bench`; `cargo test --benches` would pass nothing: only run
    // when benchmarking.
    if !std::env::args().any(|a| a == "--bench") {
        return Ok(());
    }
    let seeds: u64 = std::env::var("GAIRL_BENCH_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let work = target_dir().join("time_to_solve");
    std::fs::create_dir_all(&work)?;
    let fixture =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/cartpole-v0-expert.gairl");
    let v0 = record(EnvId::CartPoleV0, &fixture, 10)?;
    let v1 = record(EnvId::CartPoleV1, &v1_expert(&work.join("expert-v1"))?, 20)?;
    let mut csv = String::from("env,algo,demos,seed,level,seconds_to_level,final_batch_mean\n");
    let settings: [(EnvId, Algo, &Demos, usize, u64, f64); 4] = [
        (EnvId::CartPoleV0, Algo::Gairl, &v0, 10, 30, 200.0),
        (EnvId::CartPoleV0, Algo::Mixgan, &v0, 10, 30, 200.0),
        (EnvId::CartPoleV0, Algo::Optiongan, &v0, 10, 30, 200.0),
        (EnvId::CartPoleV1, Algo::Gairl, &v1, 20, 40, 475.0),
    ];
    for (env, algo, demos, n_demos, iterations, level) in settings {
        let mut times = Vec::new();
        for seed in 1..=seeds {
            let c = TrainConfig {
                algo,
                env: env.into(),
                seed,
                iterations,
                n_demos,
                eval_episodes: 1,
                ..TrainConfig::default()
            };
            let dir = work.join(format!("{}-{}-s{seed}", env.name(), algo.name()));
            let (t, last) = time_to(&dir, &c, demos, level)?;
            let shown = t.map_or("not reached".to_string(), |t| format!("{t:.1} s"));
            println!(
                "{} {} {n_demos} demos seed {seed}: mean >= {level} after {shown} (final batch {last:.1})",
                env.name(),
                algo.name()
            );
            csv += &format!(
                "{},{},{n_demos},{seed},{level},{},{last}\n",
                env.name(),
                algo.name(),
                t.map_or(String::new(), |t| t.to_string())
            );
            times.extend(t);
        }
        if !times.is_empty() {
            times.sort_by(f64::total_cmp);
            println!(
                "  -> reached on {}/{seeds} seeds; median {:.1} s, range {:.1}..{:.1} s",
                times.len(),
                times[times.len() / 2],
                times[0],
                times[times.len() - 1]
            );
        }
    }
    let out = target_dir().join("time_to_solve.csv");
    std::fs::write(&out, csv)?;
    println!("wrote {}", out.display());
    Ok(())
}
