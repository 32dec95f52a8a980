//! The policy a finished run writes and evaluates, whichever head it has: its model-file
//! section (a categorical MLP, or version 4's Gaussian head with the environment's action
//! bounds) and its final evaluation on the true reward (sampled actions, and a Gaussian
//! policy's mean action as well, SB3's and the zoo's protocol). The expert, the adversarial
//! runs and `train-on-reward` share it.

use crate::data::eval::{self, EvalResult};
use crate::env_source::EnvSource;
use crate::formats::model::{GaussianSpec, MetaSpec, ModelSpec, PolicySpec, RewardSpec};
use crate::rl::pg::PolicyLearner;
use anyhow::{Context, Result, bail};
use std::path::Path;

/// The model file of `learner`'s policy with the parameters `params` (as written, any
/// observation normalisation folded in) and, if given, a reward model. A Gaussian policy
/// is written for a registered continuous environment only (the file takes its bounds).
pub fn model_spec(
    env: EnvSource,
    learner: &PolicyLearner,
    params: &[f32],
    reward: Option<RewardSpec>,
    meta: MetaSpec,
) -> Result<ModelSpec> {
    let (policy, gaussian) = match &learner.gaussian {
        None => (
            Some(PolicySpec {
                shape: learner.shape,
                weights: params.to_vec(),
            }),
            None,
        ),
        Some(g) => {
            let Some(id) = env.id() else {
                bail!(
                    "{env}: a Gaussian policy is written for a registered continuous environment"
                );
            };
            let Some(spec) = GaussianSpec::for_env(id, *g, params.to_vec()) else {
                bail!("{env} has discrete actions; a Gaussian policy needs continuous ones");
            };
            (None, Some(spec))
        }
    };
    Ok(ModelSpec {
        options: None,
        env: env.model_env(),
        policy,
        gaussian,
        reward,
        meta,
    })
}

/// The final evaluations of `learner`'s policy with `params` over `episodes` episodes of
/// the `(Eval, 0, k)` streams of `seed`: sampled actions, and for a Gaussian policy its
/// mean action on the same streams (`None` for a categorical one). `file` names the
/// written model in errors.
pub fn evaluate(
    env: EnvSource,
    learner: &PolicyLearner,
    params: &[f32],
    (episodes, seed): (usize, u64),
    file: &Path,
) -> Result<(EvalResult, Option<EvalResult>)> {
    let named = || file.display().to_string();
    match &learner.gaussian {
        None => {
            let sampled = eval::evaluate(env, &learner.shape, params, episodes, seed, false)
                .with_context(named)?;
            Ok((sampled, None))
        }
        Some(g) => {
            let sampled = eval::evaluate_gaussian(env, g, params, episodes, seed, false)
                .with_context(named)?;
            let mean = eval::evaluate_gaussian(env, g, params, episodes, seed, true)
                .with_context(named)?;
            Ok((sampled, Some(mean)))
        }
    }
}
