//! Where an iteration's wall time goes, for the standard settings:
//! `cargo bench -p gairl-trainer --bench breakdown`.
//!
//! Runs the CartPole-v0 expert (the paper's 4000-step batches), GAIRL, MixGan and
//! OptionGan on CartPole-v0 from 10 demonstrations of the committed fixture expert, the
//! MountainCar-v0 expert (10000-step batches) and GAIRL on MountainCar-v0 with Table 1's
//! settings (the MLP baseline), each for `GAIRL_BENCH_ITERS` iterations
//! (default 5) on `GAIRL_BENCH_THREADS` threads (default 1), and prints the milliseconds
//! per iteration of each part from the runs' own summaries (`time` in `summary.json`, the
//! same numbers every run logs per iteration in `log.jsonl`).

use anyhow::Result;
use gairl_core::env::EnvId;
use gairl_trainer::adversarial::{self, Algo, TrainConfig};
use gairl_trainer::data::demos;
use gairl_trainer::formats::model;
use gairl_trainer::par;
use gairl_trainer::rl::expert::{self, ExpertConfig};
use gairl_trainer::timing::RunTimes;
use std::path::{Path, PathBuf};

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target"))
}

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// One line: milliseconds per iteration of each part, and the steps per second.
fn show(name: &str, t: &RunTimes, iterations: u64, steps: usize, train_s: f64) {
    let it = &t.iterations;
    let ms = |s: f64| 1e3 * s / iterations as f64;
    println!(
        "{name:<28} {:>7.1} {:>6.1} {:>6.1} {:>6.1} {:>6.1} {:>6.1} {:>6.1} {:>5} {:>6.1} {:>6.1} {:>6.1} | {:>7.1} {:>8.0}",
        ms(it.rollout_s),
        ms(it.disc_s),
        ms(it.reward_s),
        ms(it.advantages_s),
        ms(it.policy_grad_s),
        ms(it.cg_s),
        ms(it.fvp_s),
        it.fvps / iterations.max(1),
        ms(it.line_search_s),
        ms(it.baseline_s),
        ms(it.checkpoint_s),
        ms(train_s),
        steps as f64 / train_s
    );
}

fn main() -> Result<()> {
    // `cargo bench` passes `--bench`; `cargo test --benches` would pass nothing.
    if !std::env::args().any(|a| a == "--bench") {
        return Ok(());
    }
    let iterations: u64 = env_or("GAIRL_BENCH_ITERS", 5);
    let threads: usize = env_or("GAIRL_BENCH_THREADS", 1);
    let work = target_dir().join("breakdown");
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work)?;
    println!(
        "ms per iteration ({iterations} iterations, {threads} thread(s)); fvp is part of cg; basel runs beside grad, cg and lsrch when a thread is free\n{:<28} {:>7} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>5} {:>6} {:>6} {:>6} | {:>7} {:>8}",
        "run",
        "rollout",
        "disc",
        "reward",
        "adv",
        "grad",
        "cg",
        "fvp",
        "fvps",
        "lsrch",
        "basel",
        "ckpt",
        "total",
        "steps/s"
    );
    par::with_threads(threads, || -> Result<()> {
        for env in [EnvId::CartPoleV0, EnvId::MountainCarV0] {
            let c = ExpertConfig {
                iterations,
                eval_episodes: 1,
                ..ExpertConfig::for_env(env)
            };
            let dir = work.join(format!("expert-{}", env.name()));
            let s = expert::run(&dir, &c, false)?;
            let steps = c.batch_steps * iterations as usize;
            let name = format!("expert {}", env.name());
            show(&name, &s.time, s.iterations, steps, s.train_time_s);
        }
        let fixture =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/cartpole-v0-expert.gairl");
        let (_, p) = model::load_policy(&fixture, Some(EnvId::CartPoleV0))?;
        let env = EnvId::CartPoleV0;
        let v0 = demos::record(env, &p.shape, &p.weights, 10, 1000, false, "fixture".into())?;
        for algo in [Algo::Gairl, Algo::Mixgan, Algo::Optiongan] {
            let c = TrainConfig {
                algo,
                iterations,
                eval_episodes: 1,
                ..TrainConfig::default()
            };
            let dir = work.join(format!("{}-cartpole-v0", algo.name()));
            let s = adversarial::run(&dir, &c, &v0, false)?;
            let steps = c.batch_steps * iterations as usize;
            let name = format!("{} cartpole-v0", algo.name());
            show(&name, &s.time, s.iterations, steps, s.train_time_s);
        }
        // Table 1's MountainCar GAIRL settings (10000-step batches, 50 demonstrations, the
        // MLP baseline), from 100 demonstrations of the committed seed-1 expert.
        let expert = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../results/experts/mountaincar-v0-s1/policy.gairl");
        let env = EnvId::MountainCarV0;
        let (_, p) = model::load_policy(&expert, Some(env))?;
        let mc = demos::record(env, &p.shape, &p.weights, 100, 1000, false, "expert".into())?;
        let c = TrainConfig {
            env: env.into(),
            iterations,
            batch_steps: 10_000,
            n_demos: 50,
            eval_episodes: 1,
            ..TrainConfig::for_env(env)
        };
        let s = adversarial::run(&work.join("gairl-mountaincar-v0"), &c, &mc, false)?;
        let steps = c.batch_steps * iterations as usize;
        show(
            "gairl mountaincar-v0",
            &s.time,
            s.iterations,
            steps,
            s.train_time_s,
        );
        Ok(())
    })
}
