//! Replaying a `.golden` file (`fixtures/README.md`) against an int8 model: the same
//! records as the float fixtures, where `probs` are the f32 softmax of the int8 policy's
//! dequantised logits, `greedy` its first largest logit, and the reward, top option and
//! gate the int8 reward model's.

use super::load::QModel;
use super::runner::{PaperQPolicyRunner, PaperQRewardRunner, QPolicyRunner, QRewardRunner};
use crate::error::EvalError;
use crate::golden::{Golden, GoldenError, ReplayPolicy, ReplayReward, Report, replay};

/// Replays `golden` against the loaded int8 `model` with the paper presets' buffers.
pub fn verify(model: &QModel<'_>, golden: &[u8]) -> Result<Report, GoldenError> {
    let golden = Golden::parse(golden)?;
    let h = *golden.header();
    if model.env != h.env {
        return Err(GoldenError::ModelMismatch);
    }
    let policy = model.policy.ok_or(GoldenError::NoPolicy)?;
    let mut pi = PaperQPolicyRunner::new(policy).map_err(GoldenError::Eval)?;
    let mut rr = match (model.reward, h.options) {
        (None, 0) => None,
        (Some(r), o) if o == r.shape.options => {
            Some(PaperQRewardRunner::new(r).map_err(GoldenError::Eval)?)
        }
        _ => return Err(GoldenError::ModelMismatch),
    };
    Ok(replay(&golden, &mut pi, rr.as_mut()))
}

impl<const I: usize, const A: usize, const F: usize> ReplayPolicy for QPolicyRunner<'_, I, A, F> {
    fn probs(&mut self, obs: &[f32]) -> Result<&[f32], EvalError> {
        QPolicyRunner::probs(self, obs)
    }
    fn act(&mut self, obs: &[f32]) -> Result<usize, EvalError> {
        QPolicyRunner::act(self, obs)
    }
    fn act_sampled(&mut self, obs: &[f32], u: f32) -> Result<usize, EvalError> {
        QPolicyRunner::act_sampled(self, obs, u)
    }
}

impl<const C: usize, const I: usize, const A: usize, const F: usize> ReplayReward
    for QRewardRunner<'_, C, I, A, F>
{
    fn reset(&mut self) {
        QRewardRunner::reset(self);
    }
    fn observe_value(&mut self, obs: &[f32]) -> Result<(f32, usize, &[f32]), EvalError> {
        self.observe(obs)?;
        let v = self.value()?;
        Ok((v.reward, v.top_option, self.logits_and_gate().1))
    }
}
