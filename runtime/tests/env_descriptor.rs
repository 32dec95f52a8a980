//! Format version 3: the environment descriptor (a registered tag or a user environment's
//! name with its sizes). Version 1 stays what the three first environments are written as.

mod common;

use common::*;
use gairl_core::env::EnvId;
use gairl_core::math::Activation;
use gairl_core::policy::PolicyShape;
use gairl_core::reward::{Combine, RewardForm};
use gairl_runtime::{
    EncodeError, LoadError, ModelEnv, ModelEnvSpec, ModelSpec, PaperPolicyRunner,
    PaperRewardRunner, PolicySpec, SCHEMA_V3, SCHEMA_V3_HASH, VERSION, VERSION_ENV, encode, load,
};

fn acrobot_spec() -> ModelSpec {
    let env = EnvId::AcrobotV1;
    ModelSpec {
        options: None,
        gaussian: None,
        env: env.into(),
        policy: Some(policy_spec(env, [100, 100], Activation::Tanh, 3)),
        reward: Some(reward_spec(
            reward_shape(env, 8, 8, Combine::Mixture, RewardForm::D),
            4,
        )),
        meta: meta(),
    }
}

/// A user environment with 3 observation values and 5 actions, policy only.
fn user_spec(name: &str) -> ModelSpec {
    let shape = PolicyShape {
        obs_dim: 3,
        hidden: [4, 4],
        n_actions: 5,
        activation: Activation::Relu,
    };
    let weights = Gen(9).weights(shape.param_count(), 0.5);
    ModelSpec {
        options: None,
        gaussian: None,
        env: ModelEnvSpec::User {
            name: name.into(),
            obs_dim: 3,
            n_actions: 5,
        },
        policy: Some(PolicySpec { shape, weights }),
        reward: None,
        meta: meta(),
    }
}

fn version(file: &[u8]) -> u16 {
    u16::from_le_bytes([file[8], file[9]])
}

#[test]
fn old_environments_stay_version_1_and_acrobot_is_version_3() {
    for env in [EnvId::CartPoleV0, EnvId::CartPoleV1, EnvId::MountainCarV0] {
        let mut spec = acrobot_spec();
        spec.env = env.into();
        spec.policy = Some(policy_spec(env, [5, 4], Activation::Tanh, 1));
        spec.reward = None;
        assert_eq!(version(&encode(&spec).unwrap()), VERSION, "{env:?}");
    }
    let file = encode(&acrobot_spec()).unwrap();
    assert_eq!(version(&file), VERSION_ENV);
    assert_eq!(&file[12..20], &SCHEMA_V3_HASH.to_le_bytes());
    let model = load(&file).unwrap();
    assert_eq!(model.env(), ModelEnv::Registered(EnvId::AcrobotV1));
    assert_eq!((model.obs_dim(), model.n_actions()), (6, 3));
    assert_eq!(model.to_spec(), acrobot_spec());
    assert_eq!(encode(&model.to_spec()).unwrap(), file);
    // The paper-sized runners hold Acrobot's six values.
    let mut pi = PaperPolicyRunner::new(model.policy().unwrap()).unwrap();
    let mut r = PaperRewardRunner::new(model.reward().unwrap()).unwrap();
    let obs = [1.0, 0.0, 1.0, 0.0, 0.1, -0.1];
    assert!(pi.act(&obs).unwrap() < 3);
    r.observe(&obs).unwrap();
    assert!(r.value().unwrap().reward.is_finite());
}

#[test]
fn a_user_environment_keeps_its_name_and_sizes() {
    let file = encode(&user_spec("double-integrator")).unwrap();
    assert_eq!(version(&file), VERSION_ENV);
    let model = load(&file).unwrap();
    assert_eq!(
        model.env(),
        ModelEnv::User {
            name: "double-integrator",
            obs_dim: 3,
            n_actions: 5
        }
    );
    assert_eq!(model.env_id(), None);
    assert_eq!(encode(&model.to_spec()).unwrap(), file);
    // The descriptor is the payload's first field: variant 1, then the name.
    assert_eq!(&file[28..31], &[1, 17, b'd']);
}

#[test]
fn bad_names_are_refused_by_writer_and_reader() {
    for bad in ["", "motor v1", "CartPole-v1", &"m".repeat(65)] {
        assert_eq!(
            encode(&user_spec(bad)).unwrap_err(),
            EncodeError::Invalid(LoadError::BadEnvName { len: bad.len() }),
            "{bad:?}"
        );
    }
    // A file edited to name a registered environment as a user's one.
    let mut p = payload(&encode(&user_spec("acrobot-v2")).unwrap());
    p[11] = b'1';
    assert_eq!(
        load(&with_v3_header(&p)).unwrap_err(),
        LoadError::BadEnvName { len: 10 }
    );
}

#[test]
fn bad_descriptors_are_refused() {
    let p = payload(&encode(&acrobot_spec()).unwrap());
    assert_eq!(&p[..2], &[0, 3]);
    let edited = |f: &dyn Fn(&mut Vec<u8>)| {
        let mut q = p.clone();
        f(&mut q);
        load(&with_v3_header(&q)).map(|_| ()).unwrap_err()
    };
    assert_eq!(edited(&|q| q[1] = 4), LoadError::UnknownEnv(4));
    // Variant 2 does not exist; postcard refuses it.
    assert!(matches!(edited(&|q| q[0] = 2), LoadError::Decode(_)));
    // A non-minimal variant index (0x80 0x00 for 0) decodes but is not canonical.
    assert_eq!(
        edited(&|q| q.splice(0..1, [0x80, 0x00]).for_each(drop)),
        LoadError::NonCanonical
    );
    // Acrobot's sizes are the registry's.
    assert_eq!(
        edited(&|q| q[2] = 4),
        LoadError::EnvMismatch {
            what: "obs_dim",
            expected: 6,
            found: 4
        }
    );
}

#[test]
fn a_model_of_one_environment_is_not_another() {
    // The runtime names the environment; a caller comparing it with its own gets a no.
    let model_file = encode(&user_spec("motor")).unwrap();
    let m = load(&model_file).unwrap();
    assert!(m.env() != EnvId::CartPoleV1);
    assert_eq!(m.env().name(), "motor");
}

/// FORMAT.md restates the version-3 schema string and hash.
#[test]
fn format_md_states_the_v3_schema_and_its_hash() {
    let doc = include_str!("../FORMAT.md");
    let joined: String = SCHEMA_V3.split(';').collect::<Vec<_>>().join(";\n");
    assert!(
        doc.contains(&joined),
        "FORMAT.md must hold the v3 schema string, split after each ';':\n{joined}"
    );
    assert!(doc.contains(&format!("0x{SCHEMA_V3_HASH:016x}")));
}
