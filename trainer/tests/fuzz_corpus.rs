//! Replays the fuzz targets' corpora (`fuzz/corpus/<target>/`) through the very functions
//! the targets call (`gairl_trainer::fuzzing`), so CI runs every seed and every crash ever
//! added there. Names: `valid-*` and `broken-*` are the generated seeds below (checked to
//! be accepted, or refused); `found-*` are inputs fuzz runs added for new coverage;
//! `crash-*` are minimised crashes, kept as regressions.
//!
//! Regenerate the seeds with `GAIRL_WRITE_CORPUS=1 cargo test -p gairl-trainer --test
//! fuzz_corpus`.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use gairl_core::env::EnvId;
use gairl_trainer::adversarial::schedule::Schedule;
use gairl_trainer::adversarial::{Algo, RewardLearner, TrainConfig, TrainState};
use gairl_trainer::bc::BcConfig;
use gairl_trainer::data::demos::{DemoEpisode, Demos};
use gairl_trainer::formats::npz::{self, NpyArray, NpyData};
use gairl_trainer::fuzzing;
use gairl_trainer::rl::adam::AdamConfig;
use gairl_trainer::rl::expert::{ExpertConfig, ExpertState};
use gairl_trainer::rl::pg::{BaselineKind, PolicyConfig, PolicyLearner};
use gairl_trainer::rl::value::ValueConfig;
use gairl_trainer::rng::{Purpose, Streams};
use gairl_trainer::run::Checkpoint;

type Target = fn(&[u8]) -> anyhow::Result<()>;

const TARGETS: [(&str, Target); 4] = [
    ("npz", fuzzing::npz),
    ("demos_json", fuzzing::demos_json),
    ("config_toml", fuzzing::config_toml),
    ("checkpoint", fuzzing::checkpoint),
];

fn corpus_dir(target: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target)
}

/// A fresh folder: both tests build the seeds at the same time.
fn scratch(name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let k = N.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("gairl-corpus-{}-{name}-{k}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Two short episodes of `env`, with observations that are easy to tell apart.
fn demos(env: EnvId) -> Demos {
    let d = env.obs_dim();
    let episode = |steps: usize, k: f32| DemoEpisode {
        obs: (0..(steps + 1) * d).map(|i| i as f32 * 0.25 - k).collect(),
        actions: (0..steps).map(|t| (t % env.n_actions()) as u32).collect(),
        continuous: vec![],
        ret: steps as f64,
        terminated: k > 0.5,
    };
    Demos {
        env: env.into(),
        source: "fuzz corpus".into(),
        episodes: vec![episode(3, 0.0), episode(2, 1.0)],
    }
}

/// The bytes `save` (JSON) or `save_npz` write for `demos`.
fn demo_file(demos: &Demos, npz: bool) -> Vec<u8> {
    let dir = scratch(if npz { "npz" } else { "json" });
    let path = dir.join(if npz { "d.npz" } else { "d.json" });
    if npz {
        demos.save_npz(&path).unwrap();
    } else {
        demos.save(&path).unwrap();
    }
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    bytes
}

fn npz_seeds() -> Vec<(&'static str, Vec<u8>)> {
    let cp = demo_file(&demos(EnvId::CartPoleV0), true);
    let mut nan_file = demo_file(&demos(EnvId::MountainCarV0), true);
    // The same archive with one observation's bytes replaced by a NaN (`save_npz` refuses
    // to write one): stored members keep the data as it is.
    let at = find(&nan_file, &0.5f32.to_le_bytes());
    nan_file[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let numpy = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/numpy_savez_compressed.npz");
    vec![
        ("valid-cartpole", cp.clone()),
        (
            "valid-mountaincar",
            demo_file(&demos(EnvId::MountainCarV0), true),
        ),
        ("broken-truncated", cp[..cp.len() / 2].to_vec()),
        ("broken-nan-observation", nan_file),
        // Deflated members, but no `ep_lengths`: reaches the inflate code.
        ("broken-numpy-compressed", std::fs::read(numpy).unwrap()),
        ("broken-ep-lengths-overflow", overflowing_lengths()),
    ]
}

/// Episode lengths whose sum overflows an i64 (it used to panic).
fn overflowing_lengths() -> Vec<u8> {
    let array = |shape: Vec<usize>, data| NpyArray::new(shape, data).unwrap();
    let obs = array(vec![3, 4], NpyData::F32(vec![0.0; 12]));
    let acts = array(vec![1], NpyData::I64(vec![0]));
    let lens = array(vec![2], NpyData::I64(vec![i64::MAX, 2]));
    let dir = scratch("overflow");
    let path = dir.join("d.npz");
    npz::write_npz(
        &path,
        &[("obs", &obs), ("acts", &acts), ("ep_lengths", &lens)],
    )
    .unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    bytes
}

/// Where `needle` first occurs in `hay`.
fn find(hay: &[u8], needle: &[u8]) -> usize {
    hay.windows(needle.len()).position(|w| w == needle).unwrap()
}

fn json_seeds() -> Vec<(&'static str, Vec<u8>)> {
    let cp = demo_file(&demos(EnvId::CartPoleV1), false);
    let text = String::from_utf8(cp.clone()).unwrap();
    vec![
        ("valid-cartpole-v1", cp),
        (
            "valid-mountaincar",
            demo_file(&demos(EnvId::MountainCarV0), false),
        ),
        (
            "broken-other-env",
            text.replace("cartpole-v1", "mountaincar-v0").into_bytes(),
        ),
        (
            "broken-action",
            text.replacen("\"actions\": [\n        0", "\"actions\": [\n        7", 1)
                .into_bytes(),
        ),
    ]
}

fn prefixed(kind: u8, text: &str) -> Vec<u8> {
    [&[kind][..], text.as_bytes()].concat()
}

fn config_seeds() -> Vec<(&'static str, Vec<u8>)> {
    let mixgan = TrainConfig {
        algo: Algo::Mixgan,
        schedule: Schedule::adaptive(),
        ..TrainConfig::default()
    };
    vec![
        ("valid-expert", prefixed(0, &toml(&ExpertConfig::default()))),
        (
            "valid-expert-mountaincar",
            prefixed(
                0,
                "env = \"mountaincar-v0\"\nseed = 3\n[policy.trpo]\nmax_kl = 0.02\n",
            ),
        ),
        ("valid-train", prefixed(1, &toml(&TrainConfig::default()))),
        ("valid-train-mixgan-adaptive", prefixed(1, &toml(&mixgan))),
        ("valid-bc", prefixed(2, &toml(&BcConfig::default()))),
        ("broken-unknown-key", prefixed(1, "windw = 4\n")),
        ("broken-window", prefixed(1, "window = 0\n")),
        (
            "broken-expert-lr",
            prefixed(0, "[policy.trpo]\nmax_kl = -1.0\n"),
        ),
    ]
}

fn toml<T: serde::Serialize>(config: &T) -> String {
    toml::to_string(config).unwrap()
}

/// Small networks, so that the seeds are short and the fuzzer fast.
fn tiny_policy(baseline: BaselineKind) -> PolicyConfig {
    PolicyConfig {
        hidden: [2, 3],
        baseline,
        value: ValueConfig {
            hidden: 2,
            ..ValueConfig::default()
        },
        ..PolicyConfig::default()
    }
}

fn expert_checkpoint(baseline: BaselineKind) -> Checkpoint<ExpertConfig, ExpertState> {
    let config = ExpertConfig {
        policy: tiny_policy(baseline),
        ..ExpertConfig::default()
    };
    let env = EnvId::CartPoleV0;
    let mut rng = Streams::new(1).get(Purpose::Init, 0, 0);
    let learner = PolicyLearner::new(env, config.policy, &mut rng);
    Checkpoint {
        config,
        iteration: 0,
        elapsed_s: 0.0,
        state: ExpertState {
            // No best iterate before the first iteration ends (a resume checks it).
            best: None,
            learner,
            log: Vec::new(),
        },
    }
}

fn train_checkpoint(algo: Algo) -> Checkpoint<TrainConfig, TrainState> {
    let config = TrainConfig {
        algo,
        env: EnvId::MountainCarV0.into(),
        n_demos: 2,
        window: 2,
        options: 2,
        filters: [1, 2],
        disc_hidden: 2,
        disc_adam: AdamConfig::default(),
        policy: tiny_policy(BaselineKind::Auto),
        ..TrainConfig::default()
    };
    let env = EnvId::MountainCarV0;
    let streams = Streams::new(1);
    let policy = PolicyConfig {
        baseline: config.policy.baseline.for_adversarial(env),
        ..config.policy
    };
    Checkpoint {
        state: TrainState {
            policy: PolicyLearner::new(env, policy, &mut streams.get(Purpose::Init, 0, 0)),
            reward: RewardLearner::new(config.reward_shape(env), config.disc_adam, &streams),
            demo_indices: vec![0, 3],
            log: Vec::new(),
            demos_fingerprint: None,
        },
        config,
        iteration: 0,
        elapsed_s: 0.0,
    }
}

fn checkpoint_seeds() -> Vec<(&'static str, Vec<u8>)> {
    let mut short = expert_checkpoint(BaselineKind::Linear);
    short.state.learner.params.pop();
    let mut rows = train_checkpoint(Algo::Gairl);
    rows.iteration = 1;
    vec![
        (
            "valid-expert",
            json(0, &expert_checkpoint(BaselineKind::Linear)),
        ),
        (
            "valid-expert-mlp",
            json(0, &expert_checkpoint(BaselineKind::Mlp)),
        ),
        ("valid-train-gairl", json(1, &train_checkpoint(Algo::Gairl))),
        (
            "valid-train-mixgan",
            json(1, &train_checkpoint(Algo::Mixgan)),
        ),
        ("broken-expert-short-params", json(0, &short)),
        ("broken-train-missing-log", json(1, &rows)),
    ]
}

/// A checkpoint target's input: the kind byte, then pretty JSON as checkpoints are written.
fn json<T: serde::Serialize>(kind: u8, checkpoint: &T) -> Vec<u8> {
    [vec![kind], serde_json::to_vec_pretty(checkpoint).unwrap()].concat()
}

fn seeds(target: &str) -> Vec<(&'static str, Vec<u8>)> {
    match target {
        "npz" => npz_seeds(),
        "demos_json" => json_seeds(),
        "config_toml" => config_seeds(),
        _ => checkpoint_seeds(),
    }
}

#[test]
fn seeds_are_current() {
    let write = std::env::var_os("GAIRL_WRITE_CORPUS").is_some();
    for (target, _) in TARGETS {
        let dir = corpus_dir(target);
        if write {
            std::fs::create_dir_all(&dir).unwrap();
        }
        for (name, bytes) in seeds(target) {
            let path = dir.join(name);
            if write {
                std::fs::write(&path, &bytes).unwrap();
            }
            let on_disk = std::fs::read(&path)
                .unwrap_or_else(|e| panic!("{}: {e} (set GAIRL_WRITE_CORPUS=1)", path.display()));
            assert!(
                on_disk == bytes,
                "{target}/{name} is stale: set GAIRL_WRITE_CORPUS=1"
            );
        }
    }
}

#[test]
fn replay_corpus() {
    for (target, run) in TARGETS {
        let mut n = 0;
        for entry in std::fs::read_dir(corpus_dir(target)).unwrap() {
            let path = entry.unwrap().path();
            let bytes = std::fs::read(&path).unwrap();
            let out = run(&bytes);
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if name.starts_with("valid-") {
                assert!(out.is_ok(), "{target}/{name}: {out:?}");
            }
            if name.starts_with("broken-") {
                assert!(out.is_err(), "{target}/{name} should be refused");
            }
            n += 1;
        }
        assert!(n >= seeds(target).len(), "{target}: {n} files");
    }
}
