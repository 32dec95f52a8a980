//! Format version 4: diagonal Gaussian policies for continuous actions. Written only for
//! them (and continuous environments); every check of the head is a named error.

mod common;

use common::*;
use gairl_core::env::EnvId;
use gairl_core::gaussian::{GaussianShape, clip_action};
use gairl_core::math::Activation;
use gairl_core::policy::PolicyShape;
use gairl_core::reward::{Combine, RewardForm};
use gairl_runtime::{
    EncodeError, EvalError, GaussianRunner, GaussianSpec, HEADER_LEN, LoadError, ModelEnvSpec,
    ModelSpec, PaperGaussianRunner, PolicySpec, SCHEMA_V4, SCHEMA_V4_HASH, Section,
    VERSION_GAUSSIAN, encode, load,
};

fn shape(env: EnvId) -> GaussianShape {
    GaussianShape {
        obs_dim: env.obs_dim(),
        hidden: [6, 5],
        action_dim: 1,
        activation: Activation::Tanh,
    }
}

/// A small Pendulum-v1 Gaussian policy; `log_std` -0.3 (the generator's weights before it).
fn pendulum_spec() -> ModelSpec {
    let env = EnvId::PendulumV1;
    let s = shape(env);
    let mut weights = Gen(21).weights(s.param_count(), 0.6);
    weights[s.log_std_offset()] = -0.3;
    ModelSpec {
        options: None,
        env: env.into(),
        policy: None,
        gaussian: GaussianSpec::for_env(env, s, weights),
        reward: None,
        meta: meta(),
    }
}

fn gaussian_of(spec: &mut ModelSpec) -> &mut GaussianSpec {
    spec.gaussian.as_mut().unwrap()
}

/// The load error of a spec (the encoder refuses exactly what the loader does).
fn refused(spec: &ModelSpec) -> LoadError {
    match encode(spec) {
        Err(EncodeError::Invalid(e)) => e,
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn a_gaussian_policy_is_version_4_and_round_trips() {
    let spec = pendulum_spec();
    let file = encode(&spec).unwrap();
    let model = load(&file).unwrap();
    assert_eq!(model.header().version, VERSION_GAUSSIAN);
    assert_eq!(model.header().schema_hash, SCHEMA_V4_HASH);
    assert_eq!(model.env_id(), Some(EnvId::PendulumV1));
    assert!(model.policy().is_none());
    let g = model.gaussian().unwrap();
    assert_eq!(*g.shape(), shape(EnvId::PendulumV1));
    assert_eq!(g.bounds(0), Some((-2.0, 2.0)));
    assert_eq!(g.bounds(1), None);
    assert_eq!(g.log_std(0), Some(-0.3));
    // Canonical: the loaded model re-encodes to the same bytes.
    assert_eq!(model.to_spec(), spec);
    assert_eq!(encode(&model.to_spec()).unwrap(), file);
    // The schema string hashes to the header's value and starts with its version.
    assert!(SCHEMA_V4.starts_with("gairl-model/4;"));
}

#[test]
fn actions_are_the_cores_mean_and_sample_clipped() {
    let spec = pendulum_spec();
    let file = encode(&spec).unwrap();
    let g = load(&file).unwrap().gaussian().unwrap();
    let (s, w) = (
        shape(EnvId::PendulumV1),
        &spec.gaussian.as_ref().unwrap().weights,
    );
    let mut runner = PaperGaussianRunner::new(g).unwrap();
    let mut core_scratch = vec![0.0; s.scratch_len()];
    let mut clipped_some = false;
    for k in 0..200 {
        let v = Gen(k).weights(3, 1.0);
        let obs = [v[0], v[1], 8.0 * v[2]];
        let z = [(k as f32 - 100.0) / 25.0];
        let mean = s.mean(&w[..], &obs, &mut core_scratch).unwrap()[0];
        assert_eq!(runner.mean(&obs).unwrap()[0].to_bits(), mean.to_bits());
        let mut want = [mean];
        clip_action(&mut want, &[-2.0], &[2.0]).unwrap();
        let mut got = [f32::NAN];
        runner.act(&obs, &mut got).unwrap();
        assert_eq!(got[0].to_bits(), want[0].to_bits());
        let mut want = [0.0];
        s.sample(&w[..], &obs, &z, &mut core_scratch, &mut want)
            .unwrap();
        clipped_some |= !(-2.0..=2.0).contains(&want[0]);
        clip_action(&mut want, &[-2.0], &[2.0]).unwrap();
        runner.act_sampled(&obs, &z, &mut got).unwrap();
        assert_eq!(got[0].to_bits(), want[0].to_bits(), "step {k}");
    }
    assert!(clipped_some, "the draws never reached the bounds");
}

#[test]
fn bad_calls_are_errors() {
    let file = encode(&pendulum_spec()).unwrap();
    let g = load(&file).unwrap().gaussian().unwrap();
    // 6 + 5 hidden values and the mean.
    assert_eq!(
        GaussianRunner::<11>::new(g).unwrap_err(),
        EvalError::ScratchTooSmall {
            needed: 12,
            capacity: 11
        }
    );
    let mut r = PaperGaussianRunner::new(g).unwrap();
    let obs = [1.0, 0.0, 0.5];
    let mut out = [0.0f32; 1];
    assert_eq!(
        r.act(&obs, &mut [0.0; 2]),
        Err(EvalError::ActionLen {
            expected: 1,
            got: 2
        })
    );
    assert_eq!(
        r.act_sampled(&obs, &[0.0, 1.0], &mut out),
        Err(EvalError::ActionLen {
            expected: 1,
            got: 2
        })
    );
    assert_eq!(
        r.act_sampled(&obs, &[f32::NAN], &mut out),
        Err(EvalError::NonFiniteNormal { index: 0 })
    );
    assert_eq!(
        r.act(&[1.0, f32::INFINITY, 0.0], &mut out),
        Err(EvalError::NonFiniteObs { index: 1 })
    );
    assert_eq!(
        r.act(&[1.0, 0.0], &mut out),
        Err(EvalError::ObsLen {
            expected: 3,
            got: 2
        })
    );
    // A refused call leaves the output as it was.
    assert_eq!(out, [0.0]);
}

#[test]
fn every_bad_head_is_a_named_error() {
    let log_std_at = shape(EnvId::PendulumV1).log_std_offset();
    let mut s = pendulum_spec();
    gaussian_of(&mut s).weights[log_std_at] = f32::INFINITY;
    assert_eq!(refused(&s), LoadError::NonFiniteLogStd { dim: 0 });

    let mut s = pendulum_spec();
    gaussian_of(&mut s).weights[3] = f32::NAN;
    assert_eq!(
        refused(&s),
        LoadError::NonFinite {
            section: Section::Policy,
            index: 3
        }
    );

    for bad_dim in [0, gairl_core::error::MAX_DIM + 1] {
        let mut s = pendulum_spec();
        let g = gaussian_of(&mut s);
        g.shape.action_dim = bad_dim;
        g.low = vec![-2.0; bad_dim];
        g.high = vec![2.0; bad_dim];
        assert_eq!(
            refused(&s),
            LoadError::BadActionDim {
                found: bad_dim as u64
            }
        );
    }

    // Two dimensions for Pendulum's one torque.
    let mut s = pendulum_spec();
    let g = gaussian_of(&mut s);
    g.shape.action_dim = 2;
    g.low = vec![-2.0; 2];
    g.high = vec![2.0; 2];
    assert!(matches!(
        refused(&s),
        LoadError::EnvMismatch {
            what: "action_dim",
            expected: 1,
            found: 2
        }
    ));

    let mut s = pendulum_spec();
    gaussian_of(&mut s).low = vec![-2.0, -2.0];
    assert_eq!(
        refused(&s),
        LoadError::BoundsLen {
            expected: 4,
            got: 8
        }
    );
    for (low, high) in [(f32::NAN, 2.0), (-2.0, f32::INFINITY), (2.0, -2.0)] {
        let mut s = pendulum_spec();
        let g = gaussian_of(&mut s);
        g.low = vec![low];
        g.high = vec![high];
        assert_eq!(refused(&s), LoadError::BadBounds { dim: 0 }, "{low} {high}");
    }
    // Finite and ordered, but not the environment's.
    for (low, high) in [(-1.0, 1.0), (-2.0, 2.5)] {
        let mut s = pendulum_spec();
        let g = gaussian_of(&mut s);
        g.low = vec![low];
        g.high = vec![high];
        assert_eq!(refused(&s), LoadError::BoundsMismatch { dim: 0 });
    }

    let mut s = pendulum_spec();
    gaussian_of(&mut s).weights.pop();
    assert!(matches!(refused(&s), LoadError::WeightLen { .. }));

    let mut s = pendulum_spec();
    gaussian_of(&mut s).shape.hidden = [0, 5];
    assert!(matches!(refused(&s), LoadError::Shape { .. }));
}

#[test]
fn heads_and_action_spaces_must_agree() {
    // A Gaussian policy for CartPole's discrete actions.
    let env = EnvId::CartPoleV1;
    let s = GaussianShape {
        obs_dim: 4,
        ..shape(env)
    };
    let spec = ModelSpec {
        options: None,
        env: env.into(),
        policy: None,
        gaussian: Some(GaussianSpec {
            shape: s,
            weights: vec![0.1; s.param_count()],
            low: vec![-1.0],
            high: vec![1.0],
        }),
        reward: None,
        meta: meta(),
    };
    assert_eq!(refused(&spec), LoadError::HeadMismatch { gaussian: true });
    assert!(GaussianSpec::for_env(env, s, vec![]).is_none());

    // A categorical policy for Pendulum's continuous torque.
    let cat = PolicyShape {
        obs_dim: 3,
        hidden: [4, 4],
        n_actions: 0,
        activation: Activation::Tanh,
    };
    let spec = ModelSpec {
        options: None,
        env: EnvId::PendulumV1.into(),
        policy: Some(PolicySpec {
            shape: cat,
            weights: vec![0.1; cat.param_count()],
        }),
        gaussian: None,
        reward: None,
        meta: meta(),
    };
    assert_eq!(refused(&spec), LoadError::HeadMismatch { gaussian: false });

    // Both policies at once.
    let mut both = pendulum_spec();
    both.policy = spec.policy;
    assert_eq!(encode(&both), Err(EncodeError::TwoPolicies));
}

#[test]
fn continuous_models_without_a_policy_and_user_environments() {
    // A reward-only Pendulum model needs version 4 too (versions 1 and 3 cannot name it).
    let env = EnvId::PendulumV1;
    let spec = ModelSpec {
        options: None,
        env: env.into(),
        policy: None,
        gaussian: None,
        reward: Some(reward_spec(
            reward_shape(env, 2, 1, Combine::Single, RewardForm::LogD),
            5,
        )),
        meta: meta(),
    };
    let file = encode(&spec).unwrap();
    assert_eq!(load(&file).unwrap().header().version, VERSION_GAUSSIAN);
    assert!(load(&file).unwrap().reward().is_some());

    // A user environment with no discrete actions is continuous; its bounds are its own.
    let s = GaussianShape {
        obs_dim: 2,
        hidden: [3, 3],
        action_dim: 2,
        activation: Activation::Relu,
    };
    let user = ModelSpec {
        options: None,
        env: ModelEnvSpec::User {
            name: "motor".into(),
            obs_dim: 2,
            n_actions: 0,
        },
        policy: None,
        gaussian: Some(GaussianSpec {
            shape: s,
            weights: Gen(3).weights(s.param_count(), 0.5),
            low: vec![-0.5, 0.0],
            high: vec![0.5, 0.0],
        }),
        reward: None,
        meta: meta(),
    };
    let file = encode(&user).unwrap();
    let g = load(&file).unwrap().gaussian().unwrap();
    let mut out = [9.0; 2];
    GaussianRunner::<8>::new(g)
        .unwrap()
        .act(&[0.3, -0.2], &mut out)
        .unwrap();
    assert!((-0.5..=0.5).contains(&out[0]) && out[1] == 0.0);
    // The same user environment with 3 discrete actions refuses a Gaussian head.
    let mut discrete = user.clone();
    discrete.env = ModelEnvSpec::User {
        name: "motor".into(),
        obs_dim: 2,
        n_actions: 3,
    };
    assert_eq!(
        refused(&discrete),
        LoadError::HeadMismatch { gaussian: true }
    );
}

#[test]
fn damaged_version_4_files_never_panic() {
    let file = encode(&pendulum_spec()).unwrap();
    let mut buf = file.clone();
    for at in HEADER_LEN..file.len() {
        for v in [0x00, 0x01, 0x02, 0x7f, 0x80, 0xff] {
            buf[at] = v;
            let f = with_header_as(&buf[HEADER_LEN..], VERSION_GAUSSIAN, SCHEMA_V4_HASH);
            if let Ok(m) = load(&f) {
                if let Some(g) = m.gaussian() {
                    let mut out = [0.0; 1];
                    let _ = PaperGaussianRunner::new(g).unwrap().act_sampled(
                        &[0.1, 0.2, 0.3],
                        &[0.5],
                        &mut out,
                    );
                }
            }
        }
        buf[at] = file[at];
    }
}

/// A file around `payload` with a correct header of `version` and `hash`.
fn with_header_as(payload: &[u8], version: u16, hash: u64) -> Vec<u8> {
    let h = gairl_runtime::Header::for_payload_as(payload, version, hash).unwrap();
    let mut f = h.to_bytes().to_vec();
    f.extend_from_slice(payload);
    f
}

/// FORMAT.md restates the version-4 schema string, its hash, and the example's bytes.
#[test]
fn format_md_states_the_v4_schema_its_hash_and_example() {
    let doc = include_str!("../FORMAT.md");
    let joined: String = SCHEMA_V4.split(';').collect::<Vec<_>>().join(";\n");
    assert!(
        doc.contains(&joined),
        "FORMAT.md must hold the v4 schema string, split after each ';':\n{joined}"
    );
    assert!(doc.contains(&format!("0x{SCHEMA_V4_HASH:016x}")));
    assert!(doc.contains(&format!("{} bytes, line breaks removed", SCHEMA_V4.len())));
    let file = encode(&pendulum_spec()).unwrap();
    let payload = &file[HEADER_LEN..];
    assert_eq!(&payload[..4], &[0x00, 0x04, 0x03, 0x00]);
    // hidden (6, 5) and tanh, then the head.
    let at = payload
        .windows(3)
        .position(|w| w == [0x06, 0x05, 0x01])
        .unwrap()
        + 3;
    let head = [0x01, 0x01, 0x04, 0, 0, 0, 0xc0, 0x04, 0, 0, 0, 0x40];
    assert_eq!(&payload[at..at + head.len()], &head);
    let hex: Vec<String> = head.iter().map(|b| format!("{b:02x}")).collect();
    assert!(doc.contains(&hex.join(" ")));
}
