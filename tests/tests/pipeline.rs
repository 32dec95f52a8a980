//! The whole pipeline across the three crates: the trainer learns a reward and a policy,
//! writes a model file, and the no_std runtime, reading that file, computes exactly the
//! bits the trainer computed (policy probabilities, actions, rewards, gate values and the
//! environment's states) over full episodes.
//!
//! The committed fixtures prove this for frozen models; these tests prove it for models
//! trained now, by the code as it is: each adversarial method on the committed expert's
//! demonstrations, and the whole path from scratch (a TRPO expert trained now, its
//! demonstrations, GAIRL on them), each model file replayed by the runtime.

use gairl_core::env::EnvId;
use gairl_trainer::adversarial::schedule::Schedule;
use gairl_trainer::adversarial::{self, Algo, TrainConfig};
use gairl_trainer::data::demos::{self, Demos};
use gairl_trainer::formats::model;
use gairl_trainer::rl::expert::{self, ExpertConfig};
use std::path::{Path, PathBuf};

fn workspace() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-pipeline-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p
}

/// Demonstrations of the committed CartPole expert, recorded by the trainer.
fn expert_demos() -> Demos {
    let expert = workspace().join("fixtures/cartpole-v0-expert.gairl");
    let (_, p) = model::load_policy(&expert, Some(EnvId::CartPoleV0)).unwrap();
    demos::record(
        EnvId::CartPoleV0,
        &p.shape,
        &p.weights,
        10,
        7,
        false,
        "fixture expert".into(),
    )
    .unwrap()
}

/// A short run of `algo` with a window of two states (so the runtime's window matters).
fn tiny(algo: Algo) -> TrainConfig {
    TrainConfig {
        algo,
        iterations: 2,
        batch_steps: 400,
        n_demos: 5,
        window: 2,
        schedule: Schedule::Fixed {
            epochs: 2,
            every: 1,
        },
        eval_episodes: 1,
        seed: 11,
        ..TrainConfig::default()
    }
}

/// The trainer records `episodes` of the model file at `path` (the golden file `gairl
/// fixtures` writes), and the runtime, reading the same bytes in place, replays them.
fn assert_runtime_replays(path: &Path, what: &str) {
    let bytes = std::fs::read(path).unwrap();
    let spec = model::load(path).unwrap();
    let golden = gairl_trainer::fixtures::golden(&spec, 3, 5).unwrap();
    let report = gairl_runtime::golden::verify(&bytes, &golden).unwrap();
    assert!(
        report.passed(),
        "{what}: the runtime differs from the trainer: {report:?}"
    );
}

#[test]
fn from_scratch_expert_demos_gairl_runtime() {
    let dir = tmp("scratch");
    let config = ExpertConfig {
        iterations: 2,
        batch_steps: 400,
        eval_episodes: 1,
        seed: 3,
        ..ExpertConfig::for_env(EnvId::CartPoleV0)
    };
    expert::run(&dir.join("expert"), &config, false).unwrap();
    let policy = dir.join("expert/policy.gairl");
    assert_runtime_replays(&policy, "expert");

    let (_, p) = model::load_policy(&policy, Some(EnvId::CartPoleV0)).unwrap();
    let demos = demos::record(
        EnvId::CartPoleV0,
        &p.shape,
        &p.weights,
        6,
        9,
        false,
        "now".into(),
    )
    .unwrap();
    let gairl = dir.join("gairl");
    adversarial::run(&gairl, &tiny(Algo::Gairl), &demos, false).unwrap();
    assert_runtime_replays(&gairl.join("model.gairl"), "GAIRL on the new expert");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn trained_models_replay_bit_for_bit_in_the_runtime() {
    let demos = expert_demos();
    for algo in [Algo::Gairl, Algo::Mixgan, Algo::Optiongan] {
        let dir = tmp(algo.name());
        adversarial::run(&dir, &tiny(algo), &demos, false).unwrap();
        let bytes = std::fs::read(dir.join("model.gairl")).unwrap();

        // The trainer's side: decode the file and record what the core computes on it.
        let spec = model::load(&dir.join("model.gairl")).unwrap();
        assert!(
            spec.policy.is_some() && spec.reward.is_some(),
            "{}",
            algo.name()
        );
        let golden = gairl_trainer::fixtures::golden(&spec, 3, 5).unwrap();

        // The runtime's side: the same file, read in place, replayed against those records.
        let report = gairl_runtime::golden::verify(&bytes, &golden).unwrap();
        assert!(
            report.passed(),
            "{}: the runtime differs from the trainer: {report:?}",
            algo.name()
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
