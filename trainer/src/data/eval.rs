//! Evaluating a policy on the true reward.

use crate::data::rollout::{self, Actor, Path};
use crate::env_source::EnvSource;
use crate::par;
use crate::rng::{Purpose, Streams};
use gairl_core::gaussian::GaussianShape;
use gairl_core::policy::PolicyShape;
use gairl_core::policy_options::OptionsShape;
use gairl_core::reward::RewardShape;
use serde::{Deserialize, Serialize};

/// Mean and spread of the true return over evaluation episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalResult {
    /// Environment.
    pub env: String,
    /// Episodes run.
    pub episodes: usize,
    /// Most likely actions instead of samples.
    pub greedy: bool,
    /// Seed of the evaluation streams.
    pub seed: u64,
    /// Mean true return.
    pub mean: f64,
    /// Population standard deviation of the return.
    pub std: f64,
    /// Smallest return.
    pub min: f64,
    /// Largest return.
    pub max: f64,
    /// Mean episode length.
    pub mean_length: f64,
    /// Every episode's return, in order.
    pub returns: Vec<f64>,
}

impl EvalResult {
    /// The result of the episodes `(count, greedy, seed)` of `env` from their returns and
    /// lengths: the float and the int8 evaluations report alike.
    pub(crate) fn from_episodes(
        env: &str,
        (episodes, greedy, seed): (usize, bool, u64),
        returns: Vec<f64>,
        lengths: &[f64],
    ) -> EvalResult {
        let (mean, std, min, max) = stats(&returns);
        let mean_length = lengths.iter().sum::<f64>() / lengths.len().max(1) as f64;
        EvalResult {
            env: env.into(),
            episodes,
            greedy,
            seed,
            mean,
            std,
            min,
            max,
            mean_length,
            returns,
        }
    }
}

/// Summary statistics `(mean, population std, min, max)` of `v` (zeros when empty).
pub(crate) fn stats(v: &[f64]) -> (f64, f64, f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0, 0.0, 0.0);
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (mean, libm::sqrt(var), min, max)
}

/// Episodes run at once. Only each episode's return and length are kept, so memory does
/// not grow with the episodes' steps; every episode has its own stream, so the waves
/// change nothing.
const WAVE: usize = 1024;

/// Runs `episodes` episodes of `env` from the `(Eval, 0, k)` streams of `seed`. Fails if
/// the policy's action probabilities are not finite, or (a user environment) at the first
/// episode the environment breaks (see [`rollout::run_episode_checked`]).
pub fn evaluate(
    env: impl Into<EnvSource>,
    shape: &PolicyShape,
    params: &[f32],
    episodes: usize,
    seed: u64,
    greedy: bool,
) -> anyhow::Result<EvalResult> {
    let actor = Actor::Policy {
        shape,
        params,
        greedy,
    };
    evaluate_actor(env, actor, shape.n_actions, (episodes, seed, greedy))
}

/// [`evaluate`] for a Gaussian policy: sampled actions, or the mean action when
/// `deterministic` (reported as `greedy`). Fails if an action is not finite.
pub fn evaluate_gaussian(
    env: impl Into<EnvSource>,
    shape: &GaussianShape,
    params: &[f32],
    episodes: usize,
    seed: u64,
    deterministic: bool,
) -> anyhow::Result<EvalResult> {
    let actor = Actor::Gaussian {
        shape,
        params,
        deterministic,
    };
    evaluate_actor(env, actor, 0, (episodes, seed, deterministic))
}

/// [`evaluate`] for an options policy (its parameters `params`), the head of each step
/// picked by the gate of `reward` on the window ending at that step's state, as in the
/// run's rollouts.
pub fn evaluate_options(
    env: impl Into<EnvSource>,
    shape: &OptionsShape,
    params: &[f32],
    reward: (&RewardShape, &[f32]),
    (episodes, seed, greedy): (usize, u64, bool),
) -> anyhow::Result<EvalResult> {
    let actor = Actor::Options {
        shape,
        params,
        reward,
        greedy,
    };
    evaluate_actor(env, actor, shape.head.n_actions, (episodes, seed, greedy))
}

/// The episodes of [`evaluate`] with any actor (`n_actions` sizes the probability check).
pub(crate) fn evaluate_actor(
    env: impl Into<EnvSource>,
    actor: Actor<'_>,
    n_actions: usize,
    episodes: (usize, u64, bool),
) -> anyhow::Result<EvalResult> {
    evaluate_actor_seeing(env, actor, n_actions, episodes, |_, _| ())
}

/// [`evaluate_actor`], showing every episode's path to `see` (its index and path, in
/// episode order) before it is reduced to its return: the same episodes, for reports that
/// need more of them than the return (which heads acted, the states visited).
pub(crate) fn evaluate_actor_seeing(
    env: impl Into<EnvSource>,
    actor: Actor<'_>,
    n_actions: usize,
    (episodes, seed, greedy): (usize, u64, bool),
    mut see: impl FnMut(usize, &Path),
) -> anyhow::Result<EvalResult> {
    let env = env.into();
    let streams = Streams::new(seed);
    let (mut returns, mut lengths) = (Vec::new(), Vec::new());
    for first in (0..episodes).step_by(WAVE) {
        let n = WAVE.min(episodes - first);
        let runs = par::map_indexed(n, |k| {
            env.run_episode(
                actor,
                &mut streams.get(Purpose::Eval, 0, (first + k) as u64),
            )
        });
        let mut paths = Vec::with_capacity(n);
        for (k, r) in runs.into_iter().enumerate() {
            paths.push(r.map_err(|e| anyhow::anyhow!("evaluation episode {}: {e}", first + k))?);
        }
        rollout::check_finite(&paths, n_actions, first).map_err(anyhow::Error::msg)?;
        for (k, p) in paths.iter().enumerate() {
            see(first + k, p);
        }
        returns.extend(paths.iter().map(Path::true_return));
        lengths.extend(paths.iter().map(|p| p.len() as f64));
    }
    Ok(EvalResult::from_episodes(
        env.name(),
        (episodes, greedy, seed),
        returns,
        &lengths,
    ))
}

impl std::fmt::Display for EvalResult {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: mean return {:.2} +/- {:.2} over {} {} episodes (min {}, max {}, mean length {:.1})",
            self.env,
            self.mean,
            self.std,
            self.episodes,
            if self.greedy { "greedy" } else { "sampled" },
            self.min,
            self.max,
            self.mean_length
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::rollout::BatchSize;
    use crate::grad::init;
    use gairl_core::env::EnvId;

    #[test]
    fn waves_give_the_bits_of_one_batch() {
        // An untrained policy: short episodes, so three waves stay fast.
        let shape = PolicyShape::paper(4, 2);
        let params = init::init_policy(&shape, &mut Streams::new(5).get(Purpose::Init, 0, 0));
        let n = 2 * WAVE + 7;
        let r = evaluate(EnvId::CartPoleV0, &shape, &params, n, 9, false).unwrap();
        let actor = Actor::Policy {
            shape: &shape,
            params: &params,
            greedy: false,
        };
        let paths = rollout::collect(
            EnvId::CartPoleV0,
            actor,
            &Streams::new(9),
            Purpose::Eval,
            0,
            BatchSize::Episodes(n),
        );
        let returns: Vec<f64> = paths.iter().map(Path::true_return).collect();
        assert_eq!(r.returns, returns);
        let len = paths.iter().map(|p| p.len() as f64).sum::<f64>() / n as f64;
        assert_eq!(r.mean_length.to_bits(), len.to_bits());
        assert_eq!(r.mean.to_bits(), stats(&returns).0.to_bits());
    }

    #[test]
    fn overflowing_outputs_are_an_error() {
        let shape = PolicyShape::paper(4, 2);
        let params = vec![3e38f32; shape.param_count()];
        let err = evaluate(EnvId::CartPoleV0, &shape, &params, 3, 0, true).unwrap_err();
        assert!(err.to_string().contains("not finite"), "{err}");
    }
}
