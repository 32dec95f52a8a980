//! The named recipes in `recipes/` load as `--config` files and say what RESULTS.md
//! measured: the keys they set take their values, everything else is the environment's
//! default recipe (which stays the default).

use gairl_core::env::EnvId;
use gairl_trainer::cli::expert_config_from_bytes;
use gairl_trainer::rl::expert::ExpertConfig;
use std::path::Path;

/// The named recipe `recipes/NAME`, loaded as `--config` loads it and validated.
fn recipe(name: &str) -> ExpertConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../recipes")
        .join(name);
    let bytes = std::fs::read(&path).unwrap();
    let c = expert_config_from_bytes(&bytes, &path, None).unwrap();
    c.validate().unwrap();
    c
}

#[test]
fn the_fast_cartpole_v1_expert_recipe_is_the_default_but_its_own_keys() {
    let c = recipe("expert-cartpole-v1-fast.toml");
    let mut want = ExpertConfig::for_env(EnvId::CartPoleV1);
    want.iterations = 200;
    want.batch_steps = 2000;
    want.target = Some(475.0);
    want.policy.trpo.fvp_subsample = 5;
    assert_eq!(c, want);
    // The paper's recipe is untouched: no target, every sample in the FVPs.
    let paper = ExpertConfig::for_env(EnvId::CartPoleV1);
    assert_eq!((paper.target, paper.policy.trpo.fvp_subsample), (None, 1));
}

#[test]
fn the_fast_mountaincar_expert_recipe_is_the_default_but_its_own_keys() {
    let c = recipe("expert-mountaincar-v0-fast.toml");
    let mut want = ExpertConfig::for_env(EnvId::MountainCarV0);
    want.target = Some(-110.0);
    want.policy.trpo.fvp_subsample = 5;
    assert_eq!(c, want);
    // Table 1's expert recipe is untouched.
    let table1 = ExpertConfig::for_env(EnvId::MountainCarV0);
    assert_eq!((table1.target, table1.policy.trpo.fvp_subsample), (None, 1));
}

#[test]
fn the_acrobot_default_is_the_critic_recipe_and_the_linear_one_is_the_old_default() {
    let old = recipe("expert-acrobot-v1-linear.toml");
    // The default before issue 12's critic recipe: what made the first Acrobot experts.
    let want_old = ExpertConfig {
        env: EnvId::AcrobotV1.into(),
        iterations: 200,
        batch_steps: 5_000,
        ..ExpertConfig::default()
    };
    assert_eq!(old, want_old);
    // The default is the old one but for the critic side and the entropy bonus.
    let mut want = want_old;
    want.policy.baseline = gairl_trainer::rl::pg::BaselineKind::Mlp;
    want.policy.gae_lambda = 0.95;
    want.policy.trpo.entropy_coef = 0.01;
    assert_eq!(ExpertConfig::for_env(EnvId::AcrobotV1), want);
}
