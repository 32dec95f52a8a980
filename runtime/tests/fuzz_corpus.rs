//! Replays the fuzz target's corpus (`fuzz/corpus/load_and_eval/`) through the very
//! function the target calls, so CI runs every seed and every crash ever added there.
//! Names: `valid-*` and `broken-*` are the generated seeds below (checked to load, or not);
//! `found-*` are inputs a 10-minute fuzz run added for new coverage; `crash-*` would be
//! minimised crashes, kept as regressions.
//!
//! Regenerate the seeds with `GAIRL_WRITE_CORPUS=1 cargo test -p gairl-runtime --test
//! fuzz_corpus`.

mod common;

use std::path::PathBuf;

use common::*;
use gairl_core::env::EnvId;
use gairl_core::math::Activation;
use gairl_core::reward::{Combine, RewardForm};
use gairl_runtime::fuzzing::load_and_eval;
use gairl_runtime::{HEADER_LEN, ModelEnvSpec, ModelSpec, encode};

fn corpus_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/load_and_eval")
}

/// A fuzz input: control byte, observation seed, file.
fn input(control: u8, seed: u64, file: &[u8]) -> Vec<u8> {
    [&[control][..], &seed.to_le_bytes(), file].concat()
}

/// The seed inputs: small valid models of every kind, and a few broken ones.
fn seeds() -> Vec<(&'static str, Vec<u8>)> {
    let tiny = tiny_file();
    let env = EnvId::MountainCarV0;
    let mc = encode(&ModelSpec {
        env: env.into(),
        policy: Some(policy_spec(env, [2, 3], Activation::Identity, 5)),
        reward: None,
        meta: meta(),
    })
    .unwrap();
    let env = EnvId::CartPoleV0;
    let mut shape = reward_shape(env, 3, 3, Combine::Top1, RewardForm::LogD);
    shape.disc.filters = [2, 2];
    shape.disc.hidden = 4;
    let cp_reward = encode(&ModelSpec {
        env: env.into(),
        policy: None,
        reward: Some(reward_spec(shape, 8)),
        meta: meta(),
    })
    .unwrap();
    let cp_policy = encode(&ModelSpec {
        env: env.into(),
        policy: Some(policy_spec(env, [8, 8], Activation::Relu, 9)),
        reward: None,
        meta: meta(),
    })
    .unwrap();
    let mut single = reward_shape(EnvId::CartPoleV1, 1, 1, Combine::Single, RewardForm::D);
    single.disc.filters = [1, 2];
    single.disc.hidden = 3;
    let mut s = tiny_spec();
    s.reward = Some(reward_spec(single, 10));
    let single = encode(&s).unwrap();
    // Format version 3: a registered Acrobot model and a user environment's.
    let env = EnvId::AcrobotV1;
    let mut shape = reward_shape(env, 2, 2, Combine::MixedLogit, RewardForm::D);
    shape.disc.filters = [2, 1];
    shape.disc.hidden = 3;
    let acrobot = encode(&ModelSpec {
        env: env.into(),
        policy: Some(policy_spec(env, [3, 3], Activation::Tanh, 11)),
        reward: Some(reward_spec(shape, 12)),
        meta: meta(),
    })
    .unwrap();
    let mut user = tiny_spec();
    user.env = ModelEnvSpec::User {
        name: "cart-on-a-spring".into(),
        obs_dim: 4,
        n_actions: 2,
    };
    let user = encode(&user).unwrap();
    vec![
        ("valid-acrobot-v3", input(0x1E, 9, &acrobot)),
        ("valid-user-env-v3", input(0x1F, 10, &user)),
        ("broken-user-env-name", {
            let mut f = user.clone();
            f[HEADER_LEN + 2] = b' ';
            input(0x01, 11, &f)
        }),
        ("valid-tiny-both", input(0x1E, 1, &tiny)),
        ("valid-tiny-both-fixheader", input(0x1F, 2, &tiny)),
        ("valid-mountaincar-policy", input(0x0E, 3, &mc)),
        ("valid-cartpole-reward-top1", input(0x1E, 4, &cp_reward)),
        ("valid-cartpole-policy-relu", input(0x10, 5, &cp_policy)),
        ("valid-single-window1", input(0x08, 6, &single)),
        ("broken-short-header", input(0x00, 7, &tiny[..20])),
        ("broken-bad-crc", {
            let mut f = tiny.clone();
            f[40] ^= 4;
            input(0x00, 8, &f)
        }),
    ]
}

#[test]
fn seeds_are_current() {
    let dir = corpus_dir();
    let write = std::env::var_os("GAIRL_WRITE_CORPUS").is_some();
    if write {
        std::fs::create_dir_all(&dir).unwrap();
    }
    for (name, bytes) in seeds() {
        let path = dir.join(name);
        if write {
            std::fs::write(&path, &bytes).unwrap();
        }
        let on_disk = std::fs::read(&path)
            .unwrap_or_else(|e| panic!("{}: {e} (set GAIRL_WRITE_CORPUS=1)", path.display()));
        assert!(
            on_disk == bytes,
            "{name} is stale: set GAIRL_WRITE_CORPUS=1"
        );
    }
}

#[test]
fn replay_corpus() {
    let mut n = 0;
    for entry in std::fs::read_dir(corpus_dir()).unwrap() {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let out = load_and_eval(&bytes);
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("valid-") {
            assert!(out.loaded, "{name} should load");
            assert!(out.policy_steps + out.reward_steps > 0, "{name}: {out:?}");
        }
        if name.starts_with("broken-") {
            assert!(!out.loaded, "{name} should not load");
        }
        n += 1;
    }
    assert!(n >= seeds().len());
}
