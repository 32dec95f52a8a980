//! The library API on the continuous tasks (what the Python package calls): demonstrations
//! of a Gaussian model's sampled actions and BC into a version-4 policy, with the refusals
//! of a model or task of the other kind of actions.

use gairl_core::env::EnvId;
use gairl_trainer::api::{self, BcConfig, EnvSource};
use gairl_trainer::formats::model::{self, AnyPolicy};
use std::path::PathBuf;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-api-cont-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p
}

#[test]
fn record_demos_takes_a_gaussian_model_and_bc_clones_them() {
    let pendulum = EnvSource::from(EnvId::PendulumV1);
    let demos = api::record_demos(&fixture("pendulum-v1-expert.gairl"), pendulum, 3, 2).unwrap();
    assert_eq!(demos.episodes.len(), 3);
    for e in &demos.episodes {
        assert!(e.actions.is_empty());
        assert_eq!(e.continuous.len(), 200);
        assert!(
            e.continuous
                .iter()
                .all(|a| a.len() == 1 && a[0].is_finite())
        );
    }
    let again = api::record_demos(&fixture("pendulum-v1-expert.gairl"), pendulum, 3, 2).unwrap();
    assert_eq!(demos.episodes[2].continuous, again.episodes[2].continuous);

    let out = tmp("bc");
    let config = BcConfig {
        steps: 200,
        ..BcConfig::default()
    };
    let s = api::train_bc_gaussian(&out, pendulum, &config, &demos, 2).unwrap();
    assert!(s.train_mse.is_finite());
    assert_eq!(s.eval.returns.len(), 2);
    assert_eq!(s.curve.len(), 2);
    let (env, policy) = model::load_any_policy(&out.join("policy.gairl"), None).unwrap();
    assert_eq!(env, EnvId::PendulumV1);
    assert!(matches!(policy, AnyPolicy::Gaussian(_)));
    // A second run into the same folder is refused, and leaves it as it was.
    let err = api::train_bc_gaussian(&out, pendulum, &config, &demos, 2).unwrap_err();
    assert!(err.to_string().contains("exists"), "{err}");
    assert!(out.join("policy.gairl").exists());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_other_kind_of_actions_is_refused_in_one_line() {
    let pendulum = EnvSource::from(EnvId::PendulumV1);
    let cartpole = EnvSource::from(EnvId::CartPoleV0);
    let err = api::record_demos(&fixture("cartpole-v0-expert.gairl"), pendulum, 1, 0).unwrap_err();
    assert!(
        format!("{err:#}")
            .contains("(discrete actions) cannot act in pendulum-v1 (continuous actions)"),
        "{err:#}"
    );
    let err = api::record_demos(&fixture("pendulum-v1-expert.gairl"), cartpole, 1, 0).unwrap_err();
    assert!(
        format!("{err:#}").contains("not for cartpole-v0"),
        "{err:#}"
    );
    let demos = api::record_demos(&fixture("cartpole-v0-expert.gairl"), cartpole, 1, 0).unwrap();
    let out = tmp("discrete");
    let err = api::train_bc_gaussian(&out, cartpole, &BcConfig::default(), &demos, 1).unwrap_err();
    assert!(err.to_string().contains("discrete actions"), "{err}");
    assert!(!out.exists());
}
