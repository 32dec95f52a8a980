//! Reading and writing model files (the format of `runtime/FORMAT.md`) from the trainer.

use crate::env_source::EnvSource;
use crate::formats::fsio;
use anyhow::{Context, Result, bail};
use gairl_core::env::EnvId;
use gairl_core::gaussian::GaussianShape;
use gairl_core::policy::PolicyShape;
pub use gairl_runtime::{
    GaussianSpec, MetaSpec, ModelEnvSpec, ModelSpec, OptionsSpec, PolicySpec, RewardSpec,
};
use std::io::Read;
use std::path::Path;

/// Version string written into every model's provenance.
pub const TRAINER_VERSION: &str = concat!("gairl-trainer ", env!("CARGO_PKG_VERSION"));

/// Provenance for a model trained by `algorithm` with `seed` for `iterations`.
pub fn meta(algorithm: &str, seed: u64, iterations: u64) -> MetaSpec {
    MetaSpec {
        algorithm: algorithm.into(),
        trainer_version: TRAINER_VERSION.into(),
        seed,
        iterations,
    }
}

/// Encodes and writes a model atomically.
pub fn save(path: &Path, spec: &ModelSpec) -> Result<()> {
    let bytes = gairl_runtime::encode(spec)
        .map_err(|e| anyhow::anyhow!("{}: cannot encode model: {e}", path.display()))?;
    fsio::write_atomic(path, &bytes)
}

/// Writes a model file holding only a policy (experts, behavioural cloning).
pub fn save_policy(
    path: &Path,
    env: impl Into<EnvSource>,
    shape: PolicyShape,
    weights: &[f32],
    meta: MetaSpec,
) -> Result<()> {
    let spec = ModelSpec {
        options: None,
        gaussian: None,
        env: env.into().model_env(),
        policy: Some(PolicySpec {
            shape,
            weights: weights.to_vec(),
        }),
        reward: None,
        meta,
    };
    save(path, &spec)
}

/// Writes a model file holding only a diagonal Gaussian policy for the registered
/// continuous environment `env` (format version 4, with the environment's action bounds).
pub fn save_gaussian(
    path: &Path,
    env: EnvId,
    shape: GaussianShape,
    weights: &[f32],
    meta: MetaSpec,
) -> Result<()> {
    let Some(gaussian) = GaussianSpec::for_env(env, shape, weights.to_vec()) else {
        bail!(
            "{}: {} has discrete actions; a Gaussian policy needs continuous ones",
            path.display(),
            env.name()
        );
    };
    let spec = ModelSpec {
        options: None,
        env: env.into(),
        policy: None,
        gaussian: Some(gaussian),
        reward: None,
        meta,
    };
    save(path, &spec)
}

/// Reads a model file's bytes, no more than its header justifies: the 28-byte header,
/// then `payload_len` bytes (at most `u32::MAX`, the format's maximum) and one more, so the
/// loader can tell a longer file. `/dev/zero` or a huge file costs at most that much.
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    let read = || -> std::io::Result<Vec<u8>> {
        let mut file = std::fs::File::open(path)?;
        let mut bytes = Vec::new();
        (&mut file)
            .take(gairl_runtime::HEADER_LEN as u64)
            .read_to_end(&mut bytes)?;
        if let Some(len) = bytes.get(20..24) {
            let payload = u32::from_le_bytes([len[0], len[1], len[2], len[3]]);
            file.take(u64::from(payload) + 1).read_to_end(&mut bytes)?;
        }
        Ok(bytes)
    };
    read().with_context(|| format!("{}: cannot read model", path.display()))
}

/// Reads and fully validates a model file.
pub fn load(path: &Path) -> Result<ModelSpec> {
    let bytes = read_bytes(path)?;
    let model =
        gairl_runtime::load(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Ok(model.to_spec())
}

/// The registered environment a loaded model was trained on. A user environment's model
/// (format version 3) is refused: the CLI steps registered environments only, a user's
/// dynamics live in the user's crate.
pub fn registered_env(spec: &ModelSpec, path: &Path) -> Result<EnvId> {
    match &spec.env {
        ModelEnvSpec::Registered(id) => Ok(*id),
        ModelEnvSpec::User {
            name,
            obs_dim,
            n_actions,
        } => bail!(
            "{}: the model is for the user environment '{name}' ({obs_dim} observation values, \
             {n_actions} actions), not a registered one; run it through the library with \
             that environment",
            path.display()
        ),
    }
}

/// Whether a policy trained in `trained` may act in `env`: only where the dynamics are the
/// same. CartPole-v0 and v1 share observations, actions and physics and differ only in the
/// time limit (200 or 500 steps), so a v0 policy acting in v1 is a fair question (does it
/// keep balancing?) and its demonstrations are true v1 episodes; MountainCar is another
/// task altogether.
pub fn same_dynamics(trained: EnvId, env: EnvId) -> bool {
    let cartpole = |e| matches!(e, EnvId::CartPoleV0 | EnvId::CartPoleV1);
    trained == env || (cartpole(trained) && cartpole(env))
}

/// The environment a model's policy is to act in: `env` if given (refused unless
/// [`same_dynamics`], with the kinds of actions named when they differ), else the model's.
fn acting_env(spec: &ModelSpec, path: &Path, env: Option<EnvId>) -> Result<EnvId> {
    let trained = registered_env(spec, path)?;
    let env = env.unwrap_or(trained);
    if same_dynamics(trained, env) {
        return Ok(env);
    }
    let kind = |e: EnvId| {
        if e.is_continuous() {
            "continuous"
        } else {
            "discrete"
        }
    };
    if trained.is_continuous() != env.is_continuous() {
        bail!(
            "{}: a policy for {} ({} actions) cannot act in {} ({} actions)",
            path.display(),
            trained.name(),
            kind(trained),
            env.name(),
            kind(env)
        );
    }
    bail!(
        "{}: a policy for {} cannot act in {}",
        path.display(),
        trained.name(),
        env.name()
    )
}

/// Reads a model that must hold a categorical policy, and returns the environment it is
/// to act in: `env` if given (refused unless [`same_dynamics`]), else the model's.
pub fn load_policy(path: &Path, env: Option<EnvId>) -> Result<(EnvId, PolicySpec)> {
    let spec = load(path)?;
    let env = acting_env(&spec, path, env)?;
    match spec.policy {
        Some(p) => Ok((env, p)),
        None if spec.gaussian.is_some() => bail!(
            "{}: the model holds a Gaussian (continuous-action) policy, not a categorical one",
            path.display()
        ),
        None if spec.options.is_some() => bail!(
            "{}: the model holds an options policy (heads picked by its reward's gate), not a plain categorical one",
            path.display()
        ),
        None => bail!("{}: the model holds no policy", path.display()),
    }
}

/// A model's policy, whichever head it has, with the environment it is to act in.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyPolicy {
    /// A categorical policy (discrete actions).
    Categorical(PolicySpec),
    /// A diagonal Gaussian policy (continuous actions).
    Gaussian(GaussianSpec),
}

/// Reads a model that must hold a policy of either head, as [`load_policy`] does.
pub fn load_any_policy(path: &Path, env: Option<EnvId>) -> Result<(EnvId, AnyPolicy)> {
    let spec = load(path)?;
    let env = acting_env(&spec, path, env)?;
    match (spec.policy, spec.gaussian) {
        (Some(p), _) => Ok((env, AnyPolicy::Categorical(p))),
        (_, Some(g)) => Ok((env, AnyPolicy::Gaussian(g))),
        _ if spec.options.is_some() => bail!(
            "{}: the model holds an options policy; read it with load_options_policy",
            path.display()
        ),
        _ => bail!("{}: the model holds no policy", path.display()),
    }
}

/// An options policy (format version 5) with the reward whose gate picks its heads.
pub type OptionsPolicy = (OptionsSpec, RewardSpec);

/// Reads a model and, if it holds an options policy, returns it with its reward and the
/// environment it is to act in (as [`load_policy`]); `None` for any other model.
pub fn load_options_policy(
    path: &Path,
    env: Option<EnvId>,
) -> Result<Option<(EnvId, OptionsPolicy)>> {
    let spec = load(path)?;
    let (Some(o), Some(r)) = (spec.options.clone(), spec.reward.clone()) else {
        // The loader refuses an options policy without its reward.
        return Ok(None);
    };
    Ok(Some((acting_env(&spec, path, env)?, (o, r))))
}

/// Reads a model that must hold a policy for `env` (registered or a user's): a model of
/// any other environment, or of the same name with other sizes, is refused by name.
pub fn load_policy_for(path: &Path, env: EnvSource) -> Result<PolicySpec> {
    let spec = load(path)?;
    if !env.is_model_env(&spec.env) {
        let m = spec.env.as_model_env();
        bail!(
            "{}: the model is for {} ({} observation values, {} actions), not for {env} ({}, {})",
            path.display(),
            m.name(),
            m.obs_dim(),
            m.n_actions(),
            env.obs_dim(),
            env.n_actions()
        );
    }
    match spec.policy {
        Some(p) if p.shape.obs_dim == env.obs_dim() && p.shape.n_actions == env.n_actions() => {
            Ok(p)
        }
        Some(_) => bail!(
            "{}: the policy's network does not fit {env}",
            path.display()
        ),
        None => bail!("{}: the model holds no policy", path.display()),
    }
}
