//! Replays the fuzz target's corpus (`fuzz/corpus/load_and_eval/`) through the very
//! function the target calls, so CI runs every seed and every crash ever added there.
//! Names: `valid-*` and `broken-*` are the generated seeds below (checked to load, or not;
//! `broken-int8-*` are the int8 fixture with one bad quantised tensor each, checked to be
//! refused for that reason); `int8-*` are the int8 fixtures as they are; `found-*` are
//! inputs a 10-minute fuzz run added for new coverage; `crash-*` would be minimised
//! crashes, kept as regressions.
//!
//! Regenerate the seeds with `GAIRL_WRITE_CORPUS=1 cargo test -p gairl-runtime --test
//! fuzz_corpus`.

mod common;

use std::path::PathBuf;

use common::*;
use gairl_core::env::EnvId;
use gairl_core::gaussian::GaussianShape;
use gairl_core::math::Activation;
use gairl_core::reward::{Combine, RewardForm};
use gairl_runtime::fuzzing::load_and_eval;
use gairl_runtime::int8::wire::{
    QFinalWire, QInputWire, QPayload, QPolicyWire, QRewardWire, Tensor,
};
use gairl_runtime::int8::{self, QLoadError};
use gairl_runtime::{GaussianSpec, HEADER_LEN, LoadError, ModelEnvSpec, ModelSpec, encode};

fn corpus_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/load_and_eval")
}

/// A fuzz input: control byte, observation seed, file.
fn input(control: u8, seed: u64, file: &[u8]) -> Vec<u8> {
    [&[control][..], &seed.to_le_bytes(), file].concat()
}

/// The int8 fixture the broken int8 seeds start from (policy and GAIRL reward).
const INT8_N4: &[u8] = include_bytes!("../../fixtures/int8/gairl-n4.gairl");

/// `f32` values as little-endian bytes with value `i` replaced by `v`.
fn with_f32(t: &[u8], i: usize, v: f32) -> Vec<u8> {
    let mut b = t.to_vec();
    b[4 * i..4 * i + 4].copy_from_slice(&v.to_le_bytes());
    b
}

/// Whether an error is the one a broken seed must get.
type Named = fn(&QLoadError) -> bool;

/// The int8 fixture with one bad quantised tensor each (the bad inputs of FORMAT.md's int8
/// checks), and the error `int8::load` must name for it.
fn int8_broken() -> Vec<(&'static str, Vec<u8>, Named)> {
    let p: QPayload<'_> = postcard::from_bytes(&INT8_N4[HEADER_LEN..]).unwrap();
    let (pol, rew) = (p.policy.unwrap(), p.reward.unwrap());
    let with_policy = |q: QPolicyWire<'_>| {
        int8::encode(&QPayload {
            policy: Some(q),
            ..p
        })
    };
    let with_reward = |q: QRewardWire<'_>| {
        int8::encode(&QPayload {
            reward: Some(q),
            ..p
        })
    };
    let zero = with_f32(pol.input.inv_scale.0, 1, 0.0);
    let neg = with_f32(rew.out.scale.0, 0, -0.5);
    let mut mult = rew.layers[1].mult.0.to_vec();
    mult[..4].copy_from_slice(&0i32.to_le_bytes());
    let (mut low, mut high) = (
        pol.layers[0].shift.0.to_vec(),
        pol.layers[1].shift.0.to_vec(),
    );
    low[3] = (-32i8) as u8;
    high[0] = 31;
    let short = &pol.layers[1].table.0[..128];
    let table = |mut layers: [_; 2], i: usize, t| {
        layers[i] = gairl_runtime::int8::wire::QHiddenWire {
            table: Tensor(t),
            ..layers[i]
        };
        layers
    };
    let zero_input = QInputWire {
        inv_scale: Tensor(&zero),
        ..pol.input
    };
    let mut rl = rew.layers;
    rl[1].mult = Tensor(&mult);
    let (mut pl, mut ph) = (pol.layers, pol.layers);
    pl[0].shift = Tensor(&low);
    ph[1].shift = Tensor(&high);
    let files: [(&'static str, _, Named); 7] = [
        (
            "broken-int8-zero-scale",
            with_policy(QPolicyWire {
                input: zero_input,
                ..pol
            }),
            |e| matches!(e, QLoadError::BadScale { index: 1, .. }),
        ),
        (
            "broken-int8-negative-scale",
            with_reward(QRewardWire {
                out: QFinalWire {
                    scale: Tensor(&neg),
                    ..rew.out
                },
                ..rew
            }),
            |e| matches!(e, QLoadError::BadScale { index: 0, .. }),
        ),
        (
            "broken-int8-zero-multiplier",
            with_reward(QRewardWire { layers: rl, ..rew }),
            |e| {
                matches!(
                    e,
                    QLoadError::BadMultiplier {
                        layer: 2,
                        index: 0,
                        ..
                    }
                )
            },
        ),
        (
            "broken-int8-shift-below-range",
            with_policy(QPolicyWire { layers: pl, ..pol }),
            |e| matches!(e, QLoadError::BadShift { shift: -32, .. }),
        ),
        (
            "broken-int8-shift-above-range",
            with_policy(QPolicyWire { layers: ph, ..pol }),
            |e| matches!(e, QLoadError::BadShift { shift: 31, .. }),
        ),
        (
            "broken-int8-table-short",
            with_policy(QPolicyWire {
                layers: table(pol.layers, 1, short),
                ..pol
            }),
            |e| {
                matches!(
                    e,
                    QLoadError::TableLen {
                        got: 128,
                        expected: 256,
                        ..
                    }
                )
            },
        ),
        (
            // A table on the reward's ReLU dense layer, which takes none.
            "broken-int8-table-on-relu",
            with_reward(QRewardWire {
                layers: {
                    let mut l = rew.layers;
                    l[2].table = pol.layers[0].table;
                    l
                },
                ..rew
            }),
            |e| {
                matches!(
                    e,
                    QLoadError::TableLen {
                        expected: 0,
                        got: 256,
                        ..
                    }
                )
            },
        ),
    ];
    files
        .into_iter()
        .map(|(name, file, named)| (name, file.unwrap(), named))
        .collect()
}

/// A small Pendulum-v1 model: a 3-3-3-1 Gaussian policy and a window-2 reward.
fn pendulum_gaussian_spec() -> ModelSpec {
    let env = EnvId::PendulumV1;
    let shape = GaussianShape {
        obs_dim: 3,
        hidden: [3, 3],
        action_dim: 1,
        activation: Activation::Tanh,
    };
    let mut reward = reward_shape(env, 2, 1, Combine::Single, RewardForm::NegLogOneMinusD);
    reward.disc.filters = [2, 2];
    reward.disc.hidden = 3;
    ModelSpec {
        options: None,
        env: env.into(),
        policy: None,
        gaussian: GaussianSpec::for_env(env, shape, Gen(17).weights(shape.param_count(), 0.8)),
        reward: Some(reward_spec(reward, 18)),
        meta: meta(),
    }
}

/// Why each broken version-4 seed is refused: the one byte range it changes.
#[test]
fn broken_gaussian_seeds_are_refused_for_their_reason() {
    let named = [
        (
            "broken-gaussian-action-dim-0",
            LoadError::BadActionDim { found: 0 },
        ),
        ("broken-gaussian-nan-bound", LoadError::BadBounds { dim: 0 }),
        (
            "broken-gaussian-inf-log-std",
            LoadError::NonFiniteLogStd { dim: 0 },
        ),
    ];
    let seeds = seeds();
    for (name, want) in named {
        let (_, input) = seeds.iter().find(|(n, _)| *n == name).unwrap();
        let mut file = input[9..].to_vec();
        let fixed = gairl_runtime::Header::for_payload(&file[HEADER_LEN..]).unwrap();
        file[20..28].copy_from_slice(&fixed.to_bytes()[20..28]);
        assert_eq!(gairl_runtime::load(&file).unwrap_err(), want, "{name}");
    }
}

/// The seed inputs: small valid models of every kind, and a few broken ones.
fn seeds() -> Vec<(&'static str, Vec<u8>)> {
    let tiny = tiny_file();
    let env = EnvId::MountainCarV0;
    let mc = encode(&ModelSpec {
        options: None,
        gaussian: None,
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
        options: None,
        gaussian: None,
        env: env.into(),
        policy: None,
        reward: Some(reward_spec(shape, 8)),
        meta: meta(),
    })
    .unwrap();
    let cp_policy = encode(&ModelSpec {
        options: None,
        gaussian: None,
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
        options: None,
        gaussian: None,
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
    // Format version 4: Gaussian policies, a registered environment's with a reward and a
    // user environment's.
    let pendulum = encode(&pendulum_gaussian_spec()).unwrap();
    let mut user_g = pendulum_gaussian_spec();
    user_g.env = ModelEnvSpec::User {
        name: "servo".into(),
        obs_dim: 3,
        n_actions: 0,
    };
    user_g.reward = None;
    if let Some(g) = user_g.gaussian.as_mut() {
        g.low = vec![-0.25];
        g.high = vec![0.75];
    }
    let user_g = encode(&user_g).unwrap();
    // The head's position: after `hidden` (3, 3) and tanh.
    let head = HEADER_LEN
        + pendulum[HEADER_LEN..]
            .windows(4)
            .position(|w| w == [0x03, 0x03, 0x01, 0x01])
            .unwrap()
        + 3;
    let int8_seeds = int8_broken()
        .into_iter()
        .zip(20..)
        .map(|((name, file, _), seed)| (name, input(0x1E, seed, &file)));
    let mut seeds = vec![
        ("valid-acrobot-v3", input(0x1E, 9, &acrobot)),
        ("valid-user-env-v3", input(0x1F, 10, &user)),
        ("broken-user-env-name", {
            let mut f = user.clone();
            f[HEADER_LEN + 2] = b' ';
            input(0x01, 11, &f)
        }),
        ("valid-pendulum-gaussian-v4", input(0x1E, 12, &pendulum)),
        ("valid-user-gaussian-v4", input(0x1F, 13, &user_g)),
        ("broken-gaussian-action-dim-0", {
            let mut f = pendulum.clone();
            f[head + 1] = 0;
            input(0x01, 14, &f)
        }),
        ("broken-gaussian-nan-bound", {
            let mut f = pendulum.clone();
            f[head + 3..head + 7].copy_from_slice(&f32::NAN.to_le_bytes());
            input(0x01, 15, &f)
        }),
        ("broken-gaussian-inf-log-std", {
            let mut f = user_g.clone();
            // The last weight (the log-std), before the absent reward's option byte.
            let end = f.len() - 1;
            f[end - 4..end].copy_from_slice(&f32::INFINITY.to_le_bytes());
            input(0x01, 16, &f)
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
    ];
    seeds.extend(int8_seeds);
    seeds
}

#[test]
fn broken_int8_seeds_are_refused_for_their_reason() {
    // The fixture they start from loads: each refusal is its one changed tensor's.
    assert!(int8::load(INT8_N4).is_ok());
    for (name, file, named) in int8_broken() {
        let e = int8::load(&file).unwrap_err();
        assert!(named(&e), "{name}: {e:?}");
    }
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
