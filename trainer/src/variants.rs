//! The environment variants ([`gairl_core::env::variant`]) as [`EnvSource`]s, and the one
//! rule for running a model in an environment other than its own.
//!
//! A variant trains and records like a user environment: a model trained on
//! `cartpole-v0.long-pole` records that name with CartPole's sizes in format version 3's
//! environment descriptor (no format change). Loading it for another environment is
//! refused as for any model ([`crate::formats::model::load_policy_for`]). Running a policy
//! *unchanged* in a variant of the task it was trained on (or on the base task of the
//! variant it was trained on) is the transfer test; it is never implicit: the library's
//! [`transfer_policy`] and `gairl eval --transfer` ask for it by name, and they still
//! refuse a model of another task.

use crate::data::eval::{self, EvalResult};
use crate::env_source::{EnvSource, UserEnv};
use crate::formats::model::{self, PolicySpec};
use anyhow::{Result, bail};
use gairl_core::env::variant::{self, Variant};
use gairl_core::env::{EnvId, Environment};
use gairl_runtime::ModelEnvSpec;
use std::path::Path;

/// Builds variant number `K` of [`variant::ALL`] (a plain `fn`, as [`UserEnv::make`] wants).
fn make_at<const K: usize>() -> Box<dyn Environment> {
    Box::new(variant::make(&variant::ALL[K]))
}

/// One maker per entry of [`variant::ALL`], in its order.
const MAKERS: [fn() -> Box<dyn Environment>; variant::ALL.len()] = [
    make_at::<0>,
    make_at::<1>,
    make_at::<2>,
    make_at::<3>,
    make_at::<4>,
    make_at::<5>,
];

/// The variant `name` of `base` as an environment source, or an error that lists the
/// variants `base` has.
pub fn source(base: EnvId, name: &str) -> Result<EnvSource> {
    let Some(k) = variant::ALL
        .iter()
        .position(|v| v.base == base && v.name.eq_ignore_ascii_case(name))
    else {
        bail!(
            "{} has no variant '{name}' (it has: {})",
            base.name(),
            names_of(base)
        );
    };
    let v = &variant::ALL[k];
    EnvSource::user(UserEnv {
        name: v.env_name,
        make: MAKERS[k],
        step_reward_bound: EnvSource::registered(base).step_reward_bound(),
        reward_threshold: Some(base.reward_threshold()),
    })
}

/// `base` itself (no variant) or its variant `name`.
pub fn resolve(base: EnvId, name: Option<&str>) -> Result<EnvSource> {
    match name {
        None => Ok(EnvSource::registered(base)),
        Some(n) => source(base, n),
    }
}

/// The variants of `base`, comma-separated (`none` if it has none).
pub fn names_of(base: EnvId) -> String {
    let names: Vec<&str> = variant::ALL
        .iter()
        .filter(|v| v.base == base)
        .map(|v| v.name)
        .collect();
    if names.is_empty() {
        "none".into()
    } else {
        names.join(", ")
    }
}

/// Every variant with what it changes, one per line (for `--help`).
pub fn help_list() -> String {
    variant::ALL
        .iter()
        .map(|v: &Variant| format!("{}: {}", v.env_name, v.description))
        .collect::<Vec<_>>()
        .join("; ")
}

/// The registered task a model's environment is, or is a variant of (`None`: a user's).
pub fn base_task(env: &ModelEnvSpec) -> Option<EnvId> {
    match env {
        ModelEnvSpec::Registered(id) => Some(*id),
        ModelEnvSpec::User { name, .. } => variant::by_env_name(name).map(|v| v.base),
    }
}

/// The registered task `env` is, or is a variant of.
pub fn base_of(env: EnvSource) -> Option<EnvId> {
    base_task(&env.model_env())
}

/// Whether a policy trained in `trained` may run unchanged in `env` for the transfer test:
/// both are the same task family (CartPole-v0 and v1 count as one, see
/// [`model::same_dynamics`]), each the base task or one of its variants.
pub fn transferable(trained: &ModelEnvSpec, env: EnvSource) -> bool {
    match (base_task(trained), base_of(env)) {
        (Some(a), Some(b)) => model::same_dynamics(a, b),
        _ => false,
    }
}

/// A policy read to run unchanged in another variant of its task: a plain one, or policy
/// options with the reward whose gate picks their heads (format version 5).
#[derive(Debug, Clone)]
pub enum TransferPolicy {
    /// One network (categorical).
    Plain(PolicySpec),
    /// Policy heads and the reward that selects them.
    Options(model::OptionsPolicy),
}

impl TransferPolicy {
    /// Its true return in `env` over `episodes` episodes from the evaluation streams of
    /// `seed`, as `gairl eval` reports it.
    pub fn evaluate(
        &self,
        env: EnvSource,
        episodes: usize,
        seed: u64,
        greedy: bool,
    ) -> Result<EvalResult> {
        match self {
            TransferPolicy::Plain(p) => {
                eval::evaluate(env, &p.shape, &p.weights, episodes, seed, greedy)
            }
            TransferPolicy::Options((o, r)) => eval::evaluate_options(
                env,
                &o.shape,
                &o.weights,
                (&r.shape, &r.weights),
                (episodes, seed, greedy),
            ),
        }
    }
}

/// Reads the policy of `path`, plain or options, to run it unchanged in `env`, which may
/// be another variant of the task it was trained on (see the module docs); a model of
/// another task is refused.
pub fn load_transfer(path: &Path, env: EnvSource) -> Result<TransferPolicy> {
    let spec = model::load(path)?;
    if !transferable(&spec.env, env) {
        let m = spec.env.as_model_env();
        bail!(
            "{}: the model is for {}, which is not {env} nor another variant of its task",
            path.display(),
            m.name()
        );
    }
    match (spec.policy, spec.options, spec.reward) {
        (Some(p), _, _) => Ok(TransferPolicy::Plain(p)),
        (None, Some(o), Some(r)) => Ok(TransferPolicy::Options((o, r))),
        _ => bail!("{}: the model holds no policy", path.display()),
    }
}

/// Reads the plain policy of `path` to run it unchanged in `env` ([`load_transfer`]
/// without policy options, which act only with their reward's gate).
pub fn transfer_policy(path: &Path, env: EnvSource) -> Result<PolicySpec> {
    match load_transfer(path, env)? {
        TransferPolicy::Plain(p) => Ok(p),
        TransferPolicy::Options(_) => bail!(
            "{}: the model's policy is policy options, whose heads its reward's gate picks (read it with load_transfer)",
            path.display()
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_variant_is_a_source_with_its_base_sizes() {
        for v in &variant::ALL {
            let s = source(v.base, v.name).unwrap();
            assert_eq!(s.name(), v.env_name);
            assert_eq!(
                (s.obs_dim(), s.n_actions()),
                (v.base.obs_dim(), v.base.n_actions())
            );
            assert_eq!(s.max_episode_steps(), v.base.max_episode_steps());
            assert_eq!(base_of(s), Some(v.base));
            assert!(s.id().is_none());
            assert!(transferable(&ModelEnvSpec::Registered(v.base), s));
        }
    }

    #[test]
    fn unknown_variants_and_other_tasks_are_refused() {
        let e = source(EnvId::CartPoleV0, "weak-engine")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "cartpole-v0 has no variant 'weak-engine' (it has: long-pole, heavy-cart)"
        );
        let e = source(EnvId::AcrobotV1, "x").unwrap_err().to_string();
        assert!(e.ends_with("(it has: heavy-link2)"), "{e}");
        let e = source(EnvId::PendulumV1, "x").unwrap_err().to_string();
        assert!(e.ends_with("(it has: none)"), "{e}");
        let weak = source(EnvId::MountainCarV0, "weak-engine").unwrap();
        assert!(!transferable(
            &ModelEnvSpec::Registered(EnvId::CartPoleV0),
            weak
        ));
        let user = ModelEnvSpec::User {
            name: "coin-v0".into(),
            obs_dim: 2,
            n_actions: 3,
        };
        assert!(!transferable(&user, weak));
        assert_eq!(resolve(EnvId::CartPoleV1, None).unwrap(), EnvId::CartPoleV1);
    }
}
