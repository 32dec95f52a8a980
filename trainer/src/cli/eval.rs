//! `gairl eval`: a policy on the true reward, float or int8.

use crate::data::eval::{self, EvalResult};
use crate::env::EnvSetting;
use crate::formats::model::{self, AnyPolicy};
use crate::variants;
use crate::{limits, quantize};
use anyhow::{Context, Result, bail};
use clap::Args;
use gairl_core::env::{EnvId, variant};
use gairl_runtime::{LoadError, ModelEnvSpec, int8};
use std::path::PathBuf;

/// `gairl eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Model file holding a policy (float, or int8 from `gairl quantize`).
    #[arg(long)]
    pub model: PathBuf,
    /// Environment (defaults to the model's; must have the same sizes).
    #[arg(long)]
    pub env: Option<EnvSetting>,
    /// Variant of the environment to act in (defaults to the model's own). Variants, named
    /// `<env>.<variant>` in model files: cartpole-v0 and cartpole-v1: long-pole (pole twice
    /// as long), heavy-cart (cart twice as heavy); mountaincar-v0: weak-engine (engine 20%
    /// weaker); acrobot-v1: heavy-link2 (second link twice as heavy).
    #[arg(long)]
    pub variant: Option<String>,
    /// Run a policy trained on another variant of the same task (or on the task itself)
    /// unchanged in this one: the transfer test. Without it a model acts only in the
    /// environment it was trained on.
    #[arg(long)]
    pub transfer: bool,
    /// Episodes (at most 1000000).
    #[arg(long, default_value_t = 20)]
    pub episodes: usize,
    /// Seed of the evaluation streams.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Most likely actions instead of samples (the mean action of a Gaussian policy).
    #[arg(long)]
    pub greedy: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gairl eval`: a float model (format versions 1, 3, 4 and 5: categorical, Gaussian
/// or options policy) or an int8 one (version 2), reported alike; the text report of an int8 one says
/// so.
pub fn eval(a: EvalArgs) -> Result<()> {
    if a.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    limits::check_count("--episodes", a.episodes, limits::MAX_EVAL_EPISODES)?;
    let env = a.env.as_ref().map(EnvSetting::id);
    let bytes = model::read_bytes(&a.model)?;
    let (r, numbers) = match gairl_runtime::load(&bytes) {
        // The int8 format is its own version: only then is the int8 loader the judge.
        Err(LoadError::UnsupportedVersion { found, .. }) if found == int8::VERSION => {
            if a.variant.is_some() || a.transfer {
                bail!("--variant and --transfer take a float model, not an int8 one");
            }
            (eval_int8(&a, &bytes, env)?, " (int8 weights)")
        }
        Ok(m) if a.variant.is_some() || a.transfer || is_variant(&m.to_spec().env) => {
            (eval_variant(&a, &m.to_spec().env, env)?, "")
        }
        Ok(m) if m.options().is_some() => (eval_options(&a, env)?, ""),
        _ => {
            let (env, p) = model::load_any_policy(&a.model, env)?;
            let (episodes, seed, greedy) = (a.episodes, a.seed, a.greedy);
            let r = match p {
                AnyPolicy::Categorical(p) => {
                    eval::evaluate(env, &p.shape, &p.weights, episodes, seed, greedy)
                }
                // --greedy: the mean action.
                AnyPolicy::Gaussian(g) => {
                    eval::evaluate_gaussian(env, &g.shape, &g.weights, episodes, seed, greedy)
                }
            }
            .with_context(|| a.model.display().to_string())?;
            (r, "")
        }
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!("{r}{numbers}");
    }
    Ok(())
}

/// An options policy (format version 5), its heads picked by the file's reward gate.
fn eval_options(a: &EvalArgs, env: Option<EnvId>) -> Result<EvalResult> {
    let Some((env, (o, r))) = model::load_options_policy(&a.model, env)? else {
        bail!("{}: the model holds no options policy", a.model.display());
    };
    let episodes = (a.episodes, a.seed, a.greedy);
    let reward = (&r.shape, &r.weights[..]);
    eval::evaluate_options(env, &o.shape, &o.weights, reward, episodes)
        .with_context(|| a.model.display().to_string())
}

/// Whether a model was trained on a variant.
fn is_variant(env: &ModelEnvSpec) -> bool {
    matches!(env, ModelEnvSpec::User { name, .. } if variant::by_env_name(name).is_some())
}

/// A float policy in a variant (or, with `--transfer`, in another variant of its task).
fn eval_variant(a: &EvalArgs, trained: &ModelEnvSpec, env: Option<EnvId>) -> Result<EvalResult> {
    let path = a.model.display();
    let Some(base) = env.or_else(|| variants::base_task(trained)) else {
        bail!(
            "{path}: the model is for the user environment '{}'; run it through the library",
            trained.as_model_env().name()
        );
    };
    let own = match trained {
        ModelEnvSpec::User { name, .. } if env.is_none() => {
            variant::by_env_name(name).map(|v| v.name)
        }
        _ => None,
    };
    let target = variants::resolve(base, a.variant.as_deref().or(own))?;
    let p = if a.transfer {
        variants::load_transfer(&a.model, target)?
    } else {
        let p = model::load_policy_for(&a.model, target).map_err(|e| {
            anyhow::anyhow!(
                "{e} (to run it unchanged in another variant of its task, add --transfer)"
            )
        })?;
        variants::TransferPolicy::Plain(p)
    };
    p.evaluate(target, a.episodes, a.seed, a.greedy)
        .with_context(|| path.to_string())
}

/// The int8 policy of a version-2 file, evaluated with the core's int8 kernels.
fn eval_int8(a: &EvalArgs, bytes: &[u8], env: Option<EnvId>) -> Result<EvalResult> {
    let path = a.model.display();
    let q = int8::load(bytes).map_err(|e| anyhow::anyhow!("{path}: {e}"))?;
    let env = env.unwrap_or(q.env);
    if !model::same_dynamics(q.env, env) {
        bail!(
            "{path}: a policy for {} cannot act in {}",
            q.env.name(),
            env.name()
        );
    }
    let Some(policy) = q.policy else {
        bail!("{path}: the model holds no policy");
    };
    quantize::evaluate(env, policy, a.episodes, a.seed, a.greedy).with_context(|| path.to_string())
}
