//! Writing and reading back: every field survives, the bytes are canonical, and FORMAT.md
//! agrees with the code.

mod common;

use common::*;
use gairl_core::env::EnvId;
use gairl_core::math::Activation;
use gairl_core::reward::{Combine, RewardForm};
use gairl_runtime::{
    EncodeError, HEADER_LEN, LoadError, MAGIC, ModelSpec, PolicySpec, SCHEMA, SCHEMA_HASH, Section,
    VERSION, encode, load,
};

#[test]
fn round_trip_keeps_every_field() {
    let spec = tiny_spec();
    let file = encode(&spec).unwrap();
    let model = load(&file).unwrap();
    assert_eq!(model.env(), EnvId::CartPoleV1);
    assert_eq!((model.obs_dim(), model.n_actions()), (4, 2));
    let m = model.meta();
    assert_eq!(
        (m.algorithm, m.trainer_version, m.seed, m.iterations),
        ("gairl", "test", 7, 3)
    );
    let p = model.policy().unwrap();
    assert_eq!(*p.shape(), spec.policy.as_ref().unwrap().shape);
    let r = model.reward().unwrap();
    assert_eq!(*r.shape(), spec.reward.as_ref().unwrap().shape);
    // Weights are borrowed in place, not copied.
    let w = p.weights().bytes();
    let range = file.as_ptr_range();
    assert!(range.contains(&w.as_ptr()));
    assert_eq!(model.to_spec(), spec);
    assert_eq!(encode(&model.to_spec()).unwrap(), file);
    let h = model.header();
    assert_eq!(
        (h.version, h.reserved, h.schema_hash),
        (VERSION, 0, SCHEMA_HASH)
    );
    assert_eq!(h.payload_len as usize, file.len() - HEADER_LEN);
    assert_eq!(&file[..8], &MAGIC);
}

#[test]
fn every_tag_round_trips() {
    let env = EnvId::MountainCarV0;
    let acts = [
        Activation::Identity,
        Activation::Tanh,
        Activation::Relu,
        Activation::Sigmoid,
    ];
    let forms = [
        RewardForm::D,
        RewardForm::DMinusOne,
        RewardForm::LogD,
        RewardForm::NegLogOneMinusD,
    ];
    let combines = [
        (Combine::Single, 1),
        (Combine::Mixture, 3),
        (Combine::MixedLogit, 2),
        (Combine::Top1, 4),
    ];
    for (i, act) in acts.into_iter().enumerate() {
        for (j, form) in forms.into_iter().enumerate() {
            let (combine, options) = combines[(i + j) % 4];
            let mut shape = reward_shape(env, 1 + j, options, combine, form);
            shape.disc.conv_activation = act;
            shape.disc.hidden = 6;
            let spec = ModelSpec {
                options: None,
                gaussian: None,
                env: env.into(),
                policy: Some(policy_spec(env, [5, 4], act, i as u64)),
                reward: Some(reward_spec(shape, j as u64)),
                meta: meta(),
            };
            let file = encode(&spec).unwrap();
            assert_eq!(load(&file).unwrap().to_spec(), spec);
        }
    }
}

#[test]
fn policy_only_and_reward_only_files() {
    let mut spec = tiny_spec();
    let reward = spec.reward.take();
    let m = load(&encode(&spec).unwrap()).unwrap().to_spec();
    assert!(m.reward.is_none() && m.policy.is_some());
    spec.reward = reward;
    spec.policy = None;
    let m = load(&encode(&spec).unwrap()).unwrap().to_spec();
    assert!(m.policy.is_none() && m.reward.is_some());
    spec.reward = None;
    assert_eq!(encode(&spec), Err(EncodeError::Invalid(LoadError::Empty)));
}

#[test]
fn encoder_refuses_what_the_loader_refuses() {
    let mut spec = tiny_spec();
    spec.policy.as_mut().unwrap().weights.pop();
    assert!(matches!(
        encode(&spec),
        Err(EncodeError::Invalid(LoadError::WeightLen {
            section: Section::Policy,
            expected: 116,
            got: 112
        }))
    ));
    let mut spec = tiny_spec();
    spec.reward.as_mut().unwrap().weights[5] = f32::NAN;
    assert_eq!(
        encode(&spec),
        Err(EncodeError::Invalid(LoadError::NonFinite {
            section: Section::Reward,
            index: 5
        }))
    );
    let mut spec = tiny_spec();
    spec.policy.as_mut().unwrap().shape.obs_dim = 2;
    assert!(matches!(
        encode(&spec),
        Err(EncodeError::Invalid(LoadError::EnvMismatch { .. }))
    ));
    let mut spec = tiny_spec();
    spec.meta.algorithm = "x".repeat(65);
    assert!(matches!(
        encode(&spec),
        Err(EncodeError::Invalid(LoadError::MetaTooLong { .. }))
    ));
    // A size past u32 only exists where usize is 64 bits.
    #[cfg(target_pointer_width = "64")]
    {
        let mut spec = tiny_spec();
        spec.policy.as_mut().unwrap().shape.hidden[0] = 1 << 33;
        assert!(matches!(encode(&spec), Err(EncodeError::TooLarge(_))));
    }
}

/// FORMAT.md restates the schema string and hash; they must be the code's.
#[test]
fn format_md_states_the_schema_and_its_hash() {
    let doc = include_str!("../FORMAT.md");
    let joined: String = SCHEMA.split(';').collect::<Vec<_>>().join(";\n");
    assert!(
        doc.contains(&joined),
        "FORMAT.md must hold the schema string, split after each ';':\n{joined}"
    );
    assert!(doc.contains(&format!("0x{SCHEMA_HASH:016x}")));
}

/// The example in FORMAT.md: a MountainCar policy 2-1-1-3, byte for byte.
pub fn format_example() -> ModelSpec {
    let env = EnvId::MountainCarV0;
    ModelSpec {
        options: None,
        gaussian: None,
        env: env.into(),
        policy: Some(PolicySpec {
            shape: gairl_core::policy::PolicyShape {
                obs_dim: 2,
                hidden: [1, 1],
                n_actions: 3,
                activation: Activation::Identity,
            },
            #[rustfmt::skip]
            weights: vec![
                1.0, -1.0, 0.0,     // layer 1: W[0][0], W[1][0], b[0]
                2.0, 0.5,           // layer 2: W[0][0], b[0]
                1.0, 0.0, -1.0,     // layer 3: W[0][0..3]
                0.0, 0.25, 0.0,     // layer 3: b[0..3]
            ],
        }),
        reward: None,
        meta: gairl_runtime::MetaSpec {
            algorithm: "gairl".into(),
            trainer_version: "0.1.0".into(),
            seed: 42,
            iterations: 300,
        },
    }
}

fn hex_dump(bytes: &[u8]) -> String {
    bytes
        .chunks(16)
        .enumerate()
        .map(|(i, row)| {
            let hex: Vec<String> = row.iter().map(|b| format!("{b:02x}")).collect();
            format!("{:04x}: {}\n", i * 16, hex.join(" "))
        })
        .collect()
}

#[test]
fn format_md_example_is_byte_exact() {
    let file = encode(&format_example()).unwrap();
    let dump = hex_dump(&file);
    let doc = include_str!("../FORMAT.md");
    assert!(
        doc.contains(&dump),
        "FORMAT.md's example hex dump must be:\n{dump}"
    );
    // And it evaluates as the document says: obs (0.5, 0.25) -> h1 = 0.25, h2 = 1.0,
    // logits (1.0, 0.25, -1.0) -> greedy action 0.
    let model = load(&file).unwrap();
    let mut runner = gairl_runtime::PaperPolicyRunner::new(model.policy().unwrap()).unwrap();
    assert_eq!(runner.act(&[0.5, 0.25]).unwrap(), 0);
}
