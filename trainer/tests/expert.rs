//! The expert end to end: it solves CartPole, its results do not depend on the thread count,
//! and an interrupted run resumed from its checkpoint ends with the same bytes (also with
//! observation normalisation).

use gairl_trainer::par;
use gairl_trainer::rl::expert::{self, ExpertConfig};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p
}

fn small() -> ExpertConfig {
    ExpertConfig {
        iterations: 4,
        batch_steps: 1000,
        eval_episodes: 2,
        ..ExpertConfig::default()
    }
}

#[test]
fn same_seed_same_bytes_on_one_and_two_threads() {
    let (a, b) = (tmp("t1"), tmp("t2"));
    par::with_threads(1, || expert::run(&a, &small(), false)).unwrap();
    par::with_threads(2, || expert::run(&b, &small(), false)).unwrap();
    let model = |d: &PathBuf| std::fs::read(d.join("policy.gairl")).unwrap();
    assert!(
        model(&a) == model(&b),
        "1 and 2 threads gave different models"
    );
    let other = tmp("t3");
    expert::run(&other, &ExpertConfig { seed: 2, ..small() }, false).unwrap();
    assert_ne!(
        model(&a),
        model(&other),
        "a different seed must give a different policy"
    );
    for d in [a, b, other] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn interrupted_and_resumed_equals_uninterrupted() {
    let (whole, parts) = (tmp("whole"), tmp("parts"));
    let c = small();
    expert::run(&whole, &c, false).unwrap();
    let err = expert::run_until(&parts, &c, false, Some(2)).unwrap_err();
    assert!(err.to_string().contains("--resume"), "{err}");
    assert!(!parts.join("policy.gairl").exists());
    // Without --resume the folder is refused; with it the run continues.
    assert!(expert::run(&parts, &c, false).is_err());
    assert!(
        expert::run(
            &parts,
            &ExpertConfig {
                seed: 9,
                ..c.clone()
            },
            true
        )
        .is_err(),
        "changed config must be refused"
    );
    expert::run(&parts, &c, true).unwrap();
    for f in ["policy.gairl", "checkpoint.json"] {
        let strip = |d: &PathBuf| {
            let text = std::fs::read(d.join(f)).unwrap();
            if f.ends_with(".json") {
                // Wall times differ between runs; everything else must not.
                let mut v: serde_json::Value = serde_json::from_slice(&text).unwrap();
                v["elapsed_s"] = 0.into();
                for row in v["state"]["log"].as_array_mut().unwrap() {
                    row["wall_time_s"] = 0.into();
                    row["time"] = 0.into();
                }
                serde_json::to_vec(&v).unwrap()
            } else {
                text
            }
        };
        // Compare without printing kilobytes of bytes on failure.
        assert!(
            strip(&whole) == strip(&parts),
            "{f} differs between the whole and the resumed run"
        );
    }
    std::fs::remove_dir_all(whole).unwrap();
    std::fs::remove_dir_all(parts).unwrap();
}

/// `--resume` with more iterations continues a finished run, to the bytes of a run started
/// with that many; fewer than it has done, or any other change, is refused.
#[test]
fn a_finished_run_continued_for_more_iterations_equals_a_longer_run() {
    let (long, short) = (tmp("long"), tmp("short"));
    let c = small();
    expert::run(&long, &c, false).unwrap();
    expert::run(
        &short,
        &ExpertConfig {
            iterations: 2,
            ..c.clone()
        },
        false,
    )
    .unwrap();
    let model = |d: &PathBuf| std::fs::read(d.join("policy.gairl")).unwrap();
    let two = model(&short);
    let err = expert::run(
        &short,
        &ExpertConfig {
            iterations: 1,
            ..c.clone()
        },
        true,
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("has done 2 iterations"), "{err}");
    let err = expert::run(
        &short,
        &ExpertConfig {
            seed: 9,
            ..c.clone()
        },
        true,
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("only --iterations"), "{err}");
    assert!(model(&short) == two, "a refused resume changed the model");
    // A continuation interrupted before its end leaves no summary: the run is unfinished.
    assert!(short.join("summary.json").exists());
    assert!(expert::run_until(&short, &c, true, Some(3)).is_err());
    assert!(!short.join("summary.json").exists(), "stale summary kept");
    let s = expert::run(&short, &c, true).unwrap();
    assert_eq!(s.iterations, 4);
    assert!(model(&short) == model(&long), "continued run differs");
    std::fs::remove_dir_all(long).unwrap();
    std::fs::remove_dir_all(short).unwrap();
}

#[test]
fn cartpole_expert_reaches_200() {
    let out = tmp("solve");
    let s = expert::run(
        &out,
        &ExpertConfig {
            iterations: 40,
            ..ExpertConfig::default()
        },
        false,
    )
    .unwrap();
    assert_eq!(s.eval.mean, 200.0, "{}", s.eval);
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn mlp_baseline_is_used_deterministic_and_resumable() {
    use gairl_trainer::rl::pg::BaselineKind;
    let mut c = small();
    c.policy.baseline = BaselineKind::Mlp;
    let (one, two, parts, linear) = (tmp("m1"), tmp("m2"), tmp("mparts"), tmp("mlin"));
    par::with_threads(1, || expert::run(&one, &c, false)).unwrap();
    par::with_threads(2, || expert::run(&two, &c, false)).unwrap();
    assert!(expert::run_until(&parts, &c, false, Some(2)).is_err());
    expert::run(&parts, &c, true).unwrap();
    expert::run(&linear, &small(), false).unwrap();
    let model = |d: &PathBuf| std::fs::read(d.join("policy.gairl")).unwrap();
    assert!(model(&one) == model(&two), "1 and 2 threads differ");
    assert!(model(&one) == model(&parts), "resumed run differs");
    assert!(
        model(&one) != model(&linear),
        "the MLP baseline must change the advantages, so the policy"
    );
    let cp: serde_json::Value =
        serde_json::from_slice(&std::fs::read(one.join("checkpoint.json")).unwrap()).unwrap();
    assert!(
        cp.to_string().contains("value_net"),
        "the value network must be checkpointed"
    );
    for d in [one, two, parts, linear] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// With observation normalisation the run is the same bits on one and two threads and
/// when interrupted and resumed (the checkpoint keeps the statistics), the statistics have
/// taken in every step the policy acted in, and the written policy is a plain MLP that
/// differs from the unnormalised run's. Without it, nothing new is written to the config.
#[test]
fn obs_norm_is_deterministic_resumable_and_checkpointed() {
    // The last iterate: its written policy folds in the statistics of every batch.
    let c = ExpertConfig {
        obs_norm: true,
        keep: expert::Keep::Last,
        ..small()
    };
    assert!(!toml::to_string(&small()).unwrap().contains("obs_norm"));
    assert!(toml::to_string(&c).unwrap().contains("obs_norm = true"));
    let (one, two, parts, plain) = (tmp("n1"), tmp("n2"), tmp("nparts"), tmp("nplain"));
    par::with_threads(1, || expert::run(&one, &c, false)).unwrap();
    par::with_threads(2, || expert::run(&two, &c, false)).unwrap();
    assert!(expert::run_until(&parts, &c, false, Some(2)).is_err());
    let off = ExpertConfig {
        obs_norm: false,
        ..c.clone()
    };
    assert!(
        expert::run(&parts, &off, true).is_err(),
        "resuming with obs_norm off must be refused"
    );
    expert::run(&parts, &c, true).unwrap();
    expert::run(&plain, &small(), false).unwrap();
    let model = |d: &PathBuf| std::fs::read(d.join("policy.gairl")).unwrap();
    assert!(model(&one) == model(&two), "1 and 2 threads differ");
    assert!(model(&one) == model(&parts), "resumed run differs");
    assert!(
        model(&one) != model(&plain),
        "normalisation changed nothing"
    );
    let state = |d: &PathBuf| {
        let cp: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join("checkpoint.json")).unwrap()).unwrap();
        cp["state"].clone()
    };
    let norm = state(&one)["learner"]["obs_norm"].clone();
    assert_eq!(norm, state(&parts)["learner"]["obs_norm"]);
    assert_eq!(norm, state(&two)["learner"]["obs_norm"]);
    assert_eq!(state(&one)["best"], state(&parts)["best"]);
    let steps: u64 = state(&one)["log"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["steps"].as_u64().unwrap())
        .sum();
    assert_eq!(norm["count"].as_u64(), Some(steps), "{norm}");
    assert!(state(&plain)["learner"].get("obs_norm").is_none());
    for d in [one, two, parts, plain] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// A Gaussian policy's file has no input scaling: obs_norm is refused there, with why.
#[test]
fn obs_norm_is_refused_for_a_gaussian_policy() {
    use gairl_core::env::EnvId;
    let c = ExpertConfig {
        obs_norm: true,
        ..ExpertConfig::for_env(EnvId::PendulumV1)
    };
    let err = c.validate().unwrap_err().to_string();
    assert!(
        err.contains("obs_norm") && err.contains("continuous"),
        "{err}"
    );
}
