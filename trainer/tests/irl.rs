//! The adversarial methods' mechanisms, each shown to work: the importance weight changes
//! training, OptionGan's gate learns and splits the state space, and runs are
//! deterministic across thread counts and resumable bit for bit.

use gairl_core::env::EnvId;
use gairl_trainer::adversarial::schedule::Schedule;
use gairl_trainer::adversarial::{self, Algo, TrainConfig, TrainState};
use gairl_trainer::data::demos::{self, Demos};
use gairl_trainer::formats::model;
use gairl_trainer::par;
use gairl_trainer::run::Checkpoint;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-irl-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p
}

/// Demonstrations of the committed fixture expert.
fn expert_demos() -> Demos {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/cartpole-v0-expert.gairl");
    let (_, p) = model::load_policy(&path, Some(EnvId::CartPoleV0)).unwrap();
    demos::record(
        EnvId::CartPoleV0,
        &p.shape,
        &p.weights,
        20,
        1,
        false,
        "fixture expert".into(),
    )
    .unwrap()
}

fn small(algo: Algo) -> TrainConfig {
    TrainConfig {
        algo,
        iterations: 3,
        batch_steps: 800,
        n_demos: 10,
        window: 2,
        schedule: Schedule::Fixed {
            epochs: 3,
            every: 1,
        },
        eval_episodes: 2,
        ..TrainConfig::default()
    }
}

fn state(dir: &Path) -> Checkpoint<TrainConfig, TrainState> {
    gairl_trainer::formats::fsio::read_json(&dir.join("checkpoint.json")).unwrap()
}

/// Coefficient of variation of a vector.
fn cv(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len() as f64;
    var.sqrt() / m
}

#[test]
fn importance_weight_changes_the_gate_balance() {
    let d = expert_demos();
    let mut cvs = Vec::new();
    for w in [0.0, 0.5] {
        let dir = tmp(&format!("imp{w}"));
        let mut c = small(Algo::Mixgan);
        c.loss.importance_weight = w;
        adversarial::run(&dir, &c, &d, false).unwrap();
        let load = &state(&dir).state.log.last().unwrap().gate_load.clone();
        cvs.push(cv(load));
        std::fs::remove_dir_all(dir).unwrap();
    }
    // The authors' weight was always zero, so their sweeps changed nothing; ours must.
    assert!(
        cvs[1] < 0.5 * cvs[0],
        "gate load CV with w = 0: {}, with w = 0.5: {}",
        cvs[0],
        cvs[1]
    );
}

#[test]
fn optiongan_gate_learns_and_options_split_the_states() {
    let d = expert_demos();
    let dir = tmp("option");
    let mut c = small(Algo::Optiongan);
    c.window = 1;
    c.loss.importance_weight = 0.25;
    adversarial::run(&dir, &c, &d, false).unwrap();
    let trained = state(&dir).state.reward;
    let shape = trained.shape;
    let init = gairl_trainer::grad::init::init_reward(
        &shape,
        &mut gairl_trainer::rng::Streams::new(c.seed).get(gairl_trainer::rng::Purpose::Init, 1, 0),
    );
    let gate = shape.gate_offset()..shape.param_count();
    let moved = trained.params[gate.clone()]
        .iter()
        .zip(&init[gate.clone()])
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        moved * 2 > gate.len(),
        "only {moved} of {} gate weights moved",
        gate.len()
    );
    // Which option the gate picks for every expert state: at least two options each take a
    // real share, and the states they take differ.
    let mut scratch = vec![0.0f32; shape.scratch_len()];
    let mut by_option: Vec<Vec<[f32; 4]>> = vec![Vec::new(); shape.options];
    for ep in &d.episodes {
        for s in ep.obs.chunks_exact(4) {
            let v = shape.forward(&trained.params[..], s, &mut scratch).unwrap();
            by_option[v.top_option].push([s[0], s[1], s[2], s[3]]);
        }
    }
    let total: usize = by_option.iter().map(Vec::len).sum();
    let used: Vec<usize> = (0..shape.options)
        .filter(|&k| by_option[k].len() * 20 >= total)
        .collect();
    assert!(
        used.len() >= 2,
        "the gate sends {:?} states to each option",
        by_option.iter().map(Vec::len).collect::<Vec<_>>()
    );
    let mean = |k: usize, dim: usize| {
        by_option[k].iter().map(|s| s[dim] as f64).sum::<f64>() / by_option[k].len() as f64
    };
    let differs = (0..4).any(|dim| {
        let all: Vec<f64> = by_option.iter().flatten().map(|s| s[dim] as f64).collect();
        let m = all.iter().sum::<f64>() / all.len() as f64;
        let sd = (all.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / all.len() as f64).sqrt();
        (mean(used[0], dim) - mean(used[1], dim)).abs() > 0.25 * sd
    });
    assert!(
        differs,
        "options {} and {} take states with the same means",
        used[0], used[1]
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn training_is_deterministic_across_threads_and_resumable() {
    let d = expert_demos();
    let c = TrainConfig {
        iterations: 4,
        schedule: Schedule::adaptive(),
        ..small(Algo::Mixgan)
    };
    let (a, b, r) = (tmp("a"), tmp("b"), tmp("r"));
    par::with_threads(1, || adversarial::run(&a, &c, &d, false)).unwrap();
    par::with_threads(2, || adversarial::run(&b, &c, &d, false)).unwrap();
    let bytes = |p: &Path| std::fs::read(p.join("model.gairl")).unwrap();
    assert!(
        bytes(&a) == bytes(&b),
        "1 and 2 threads gave different models"
    );
    assert!(adversarial::run_until(&r, &c, &d, false, Some(2)).is_err());
    adversarial::run(&r, &c, &d, true).unwrap();
    assert!(bytes(&a) == bytes(&r), "the resumed run ended differently");
    // A finished 2-iteration run continued to 4 (`--resume --iterations 4`) is the 4-iteration run.
    let e = tmp("e");
    adversarial::run(
        &e,
        &TrainConfig {
            iterations: 2,
            ..c.clone()
        },
        &d,
        false,
    )
    .unwrap();
    adversarial::run(&e, &c, &d, true).unwrap();
    assert!(
        bytes(&a) == bytes(&e),
        "the continued run ended differently"
    );
    for p in [a, b, r, e] {
        std::fs::remove_dir_all(p).unwrap();
    }
}

/// `obs_norm` in an adversarial run: the same bits on one and two threads and resumed, a
/// policy other than the plain run's, statistics in the checkpoint, and the summary's
/// evaluation is the written file's policy (the normalisation folded into it) evaluated.
#[test]
fn obs_norm_training_is_deterministic_resumable_and_written_folded() {
    let d = expert_demos();
    let c = TrainConfig {
        obs_norm: true,
        ..small(Algo::Gairl)
    };
    let (a, b, r, plain) = (tmp("na"), tmp("nb"), tmp("nr"), tmp("nplain"));
    let s = par::with_threads(1, || adversarial::run(&a, &c, &d, false)).unwrap();
    par::with_threads(2, || adversarial::run(&b, &c, &d, false)).unwrap();
    assert!(adversarial::run_until(&r, &c, &d, false, Some(2)).is_err());
    adversarial::run(&r, &c, &d, true).unwrap();
    adversarial::run(&plain, &small(Algo::Gairl), &d, false).unwrap();
    let bytes = |p: &Path| std::fs::read(p.join("model.gairl")).unwrap();
    assert!(bytes(&a) == bytes(&b), "1 and 2 threads differ");
    assert!(bytes(&a) == bytes(&r), "the resumed run ended differently");
    assert!(bytes(&a) != bytes(&plain), "normalisation changed nothing");
    let norm = state(&a)
        .state
        .policy
        .obs_norm
        .expect("statistics checkpointed");
    assert_eq!(Some(norm), state(&r).state.policy.obs_norm);
    assert!(state(&plain).state.policy.obs_norm.is_none());
    let (_, p) = model::load_policy(&a.join("model.gairl"), Some(EnvId::CartPoleV0)).unwrap();
    let e = gairl_trainer::data::eval::evaluate(
        EnvId::CartPoleV0,
        &p.shape,
        &p.weights,
        c.eval_episodes,
        c.seed,
        false,
    )
    .unwrap();
    assert_eq!(e.returns, s.eval.returns);
    for p in [a, b, r, plain] {
        std::fs::remove_dir_all(p).unwrap();
    }
}
